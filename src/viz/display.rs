//! The operator display's picture of one frame: the colourised depth with the followed hand
//! (contour, palm, fingertip), the published gesture and mode, the planes saved so far with
//! their seeds, the edge and its corners, the menu tiles with the one under the hand lit, and a
//! banner with the reason while the engine is paused. `teach --view-png` writes these.

use super::Canvas;
use crate::frame::{Frame, Intrinsics};
use crate::hand::HandDetection;
use crate::teach::Mode;
use plotters::prelude::*;

/// What the display shows besides the frame. Owned, so that a snapshot can cross to the
/// display thread.
#[derive(Clone, Debug, Default)]
pub struct DisplayState {
    pub hand: Option<HandDetection>,
    /// The published gesture's name.
    pub gesture: Option<&'static str>,
    pub mode: Mode,
    /// Why the engine is paused, while it is.
    pub paused: Option<String>,
    /// The tile under the hand while the menu is open.
    pub menu_tile: Option<usize>,
    /// How far a fist is toward confirming the lit tile (0..1).
    pub confirm: Option<f64>,
    /// The saved planes' region masks (image pixels) and seeds.
    pub planes: Vec<(std::sync::Arc<Vec<bool>>, [i64; 2])>,
    /// The edge's corners (camera frame, metres) once found.
    pub edge: Option<([f64; 3], [f64; 3])>,
    /// A seam's corners in order, once it has two edges (drawn instead of the edge).
    pub seam: Vec<[f64; 3]>,
    /// While jogging: where the hand is (camera frame, metres), the direction it was moved
    /// (camera frame, unit) and the commanded speed, m/s.
    pub jog: Option<([f64; 3], [f64; 3], f64)>,
    /// The robot link, in words ("not connected", "UR at HOST: sent", ...).
    pub link: String,
    /// Frames per second of the loop.
    pub fps: f64,
    /// Arrival of the frame → its processing done, ms (live input).
    pub latency_ms: Option<f64>,
    /// Frames per second the window paints (filled in by the window).
    pub display_fps: Option<f64>,
}

/// Tint colours of the first and second saved plane.
pub const PLANE_TINTS: [[u8; 3]; 2] = [[40, 90, 230], [40, 200, 90]];
/// The banner's colour while paused.
pub const PAUSED_RGB: [u8; 3] = [200, 20, 20];
/// A menu tile's colour, and the lit one's.
pub const TILE_RGB: [u8; 3] = [60, 60, 60];
pub const TILE_LIT_RGB: [u8; 3] = [240, 170, 0];
/// The jog arrow's colour.
pub const JOG_RGB: [u8; 3] = [0, 230, 255];

/// Height of the paused banner and of the menu tiles, as a share of the image height.
pub const BANNER_SHARE: f64 = 0.16;

/// Draws the display for frame `f` (camera `k`) as RGB.
pub fn draw(f: &Frame, k: &Intrinsics, s: &DisplayState) -> Result<Canvas, String> {
    let mut c = Canvas::from_depth(k.width, k.height, &f.depth);
    for (n, (mask, seed)) in s.planes.iter().enumerate() {
        let t = PLANE_TINTS[n % 2];
        for (i, &m) in mask.iter().enumerate() {
            if m {
                let px = &mut c.rgb[i * 3..i * 3 + 3];
                for ch in 0..3 {
                    px[ch] = ((px[ch] as u16 + 2 * t[ch] as u16) / 3) as u8;
                }
            }
        }
        c.dot([seed[0] as f64, seed[1] as f64], 3, [255, 0, 255]);
    }
    if let Some((at, dir, _)) = s.jog {
        let to = [
            at[0] + 0.2 * dir[0],
            at[1] + 0.2 * dir[1],
            at[2] + 0.2 * dir[2],
        ];
        if let (Some(a), Some(b)) = (k.project(at), k.project(to)) {
            arrow(&mut c, a, b, JOG_RGB);
        }
    }
    if s.seam.len() > 2 {
        super::overlay::polyline(&mut c, k, &s.seam);
    } else if let Some((a, b)) = s.edge {
        if let (Some(a), Some(b)) = (k.project(a), k.project(b)) {
            c.line(a, b, [255, 255, 0]);
            c.circle(a, 6.0, [255, 255, 0]);
            c.circle(b, 6.0, [255, 255, 0]);
        }
    }
    if let Some(h) = &s.hand {
        for &(x, y) in &h.contour {
            c.put(x as i64, y as i64, [255, 255, 255]);
        }
        c.circle([h.palm.cx, h.palm.cy], h.palm.r, [0, 255, 0]);
        if let Some(t) = h.pointing {
            c.dot(t.px, 2, [255, 0, 0]);
        }
    }
    let (w, hgt) = (k.width, k.height);
    let bar = ((hgt as f64 * BANNER_SHARE).round() as u32).max(12);
    let fill = |c: &mut Canvas, y0: u32, y1: u32, x0: u32, x1: u32, rgb: [u8; 3]| {
        for y in y0..y1.min(hgt) {
            for x in x0..x1.min(w) {
                c.put(x as i64, y as i64, rgb);
            }
        }
    };
    if s.paused.is_some() {
        fill(&mut c, 0, bar, 0, w, PAUSED_RGB);
    }
    if let Some(lit) = s.menu_tile {
        for (i, _) in Mode::TILES.iter().enumerate() {
            let (x0, x1) = (i as u32 * w / 2 + 4, (i as u32 + 1) * w / 2 - 4);
            let rgb = if i == lit { TILE_LIT_RGB } else { TILE_RGB };
            fill(&mut c, hgt - bar, hgt - 4, x0, x1, rgb);
            if let (true, Some(p)) = (i == lit, s.confirm) {
                // The confirm progress: a white bar along the lit tile's top.
                let x = x0 + ((x1 - x0) as f64 * p.clamp(0.0, 1.0)) as u32;
                fill(&mut c, hgt - bar, hgt - bar + 4, x0, x, [255, 255, 255]);
            }
        }
    }
    text(&mut c, s, bar)?;
    Ok(c)
}

/// A line with a head at `b`.
fn arrow(c: &mut Canvas, a: [f64; 2], b: [f64; 2], rgb: [u8; 3]) {
    for o in [-1.0, 0.0, 1.0] {
        c.line([a[0] + o, a[1]], [b[0] + o, b[1]], rgb);
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let n = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (ux, uy) = (dx / n, dy / n);
    for side in [-1.0, 1.0] {
        let h = [
            b[0] - 10.0 * ux - 6.0 * side * uy,
            b[1] - 10.0 * uy + 6.0 * side * ux,
        ];
        c.line(b, h, rgb);
    }
}

/// Splits `text` at spaces into lines of at most `n` characters (a longer word stands alone).
fn wrap(text: &str, n: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= n => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// The words: status line, banner reason, tile labels.
fn text(c: &mut Canvas, s: &DisplayState, bar: u32) -> Result<(), String> {
    super::plot::register_fonts();
    let (w, h) = (c.width, c.height);
    let root = BitMapBackend::with_buffer(&mut c.rgb, (w, h)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let size = (h as f64 * 0.045).max(10.0);
    let small = ("sans-serif", size).into_font().color(&WHITE);
    let mut status = format!(
        "{} | {} | {:.0} frames/s",
        s.mode.label(),
        s.gesture.unwrap_or("no gesture"),
        s.fps
    );
    if let Some(l) = s.latency_ms {
        status += &format!(" | latency {l:.1} ms");
    }
    if let Some(d) = s.display_fps {
        status += &format!(" | display {d:.0}/s");
    }
    let line2 = match s.jog {
        Some((_, _, v)) => format!("jog {:.0} mm/s | robot: {}", v * 1000.0, s.link),
        None => format!("robot: {}", s.link),
    };
    let y_status = if s.paused.is_some() {
        bar as i32 + 4
    } else {
        4
    };
    root.draw_text(&status, &small, (6, y_status)).map_err(e)?;
    root.draw_text(&line2, &small, (6, y_status + (size * 1.2) as i32))
        .map_err(e)?;
    if let Some(why) = &s.paused {
        let big = ("sans-serif", size * 1.5).into_font().color(&WHITE);
        root.draw_text("PAUSED", &big, (6, 2)).map_err(e)?;
        // The reason beside the word, wrapped when long (at most ~0.45 of the font size per
        // character, so the banner's right end stays clear).
        let x0 = (6.0 + size * 5.6) as i32;
        let per_line = ((w as f64 - x0 as f64 - 6.0) / (size * 0.5)).max(10.0) as usize;
        for (n, line) in wrap(why, per_line).iter().take(3).enumerate() {
            let y = (2.0 + size * 0.2 + n as f64 * size * 1.1) as i32;
            root.draw_text(line, &small, (x0, y)).map_err(e)?;
        }
    }
    if s.menu_tile.is_some() {
        for (i, m) in Mode::TILES.iter().enumerate() {
            let x = (i as u32 * w / 2 + 10) as i32;
            let y = (h - bar + bar / 3) as i32;
            root.draw_text(m.label(), &small, (x, y)).map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_reasons_wrap_at_spaces() {
        assert_eq!(wrap("a bb ccc dd", 5), ["a bb", "ccc", "dd"]);
        assert_eq!(wrap("abcdefgh ij", 4), ["abcdefgh", "ij"]);
        assert_eq!(wrap("short", 40), ["short"]);
    }

    #[test]
    fn the_banner_the_lit_tile_and_the_planes_are_where_they_belong() {
        let k = Intrinsics {
            width: 160,
            height: 120,
            fx: 120.0,
            fy: 120.0,
            cx: 80.0,
            cy: 60.0,
        };
        let f = Frame {
            index: 0,
            t_ms: 0.0,
            width: 160,
            height: 120,
            depth: vec![1500; 160 * 120],
            bodies: Vec::new(),
        };
        let mut mask = vec![false; 160 * 120];
        mask[60 * 160 + 40] = true;
        let at = |c: &Canvas, x: u32, y: u32| {
            let i = ((y * c.width + x) * 3) as usize;
            [c.rgb[i], c.rgb[i + 1], c.rgb[i + 2]]
        };
        let plain = draw(
            &f,
            &k,
            &DisplayState {
                fps: 30.0,
                ..Default::default()
            },
        )
        .unwrap();
        let s = DisplayState {
            gesture: Some("fist"),
            paused: Some("the right hand is below the navel".into()),
            menu_tile: Some(1),
            planes: vec![(std::sync::Arc::new(mask), [10, 10])],
            fps: 30.0,
            ..Default::default()
        };
        let c = draw(&f, &k, &s).unwrap();
        // The banner across the top (its right end has no words).
        assert_eq!(at(&c, 157, 2), PAUSED_RGB);
        // The right tile lit, the left one not (bottom corners, clear of the labels).
        assert_eq!(at(&c, 150, 112), TILE_LIT_RGB);
        assert_eq!(at(&c, 8, 112), TILE_RGB);
        // The saved plane tinted toward its colour, the rest untouched.
        assert_ne!(at(&c, 40, 60), at(&plain, 40, 60));
        assert_eq!(at(&c, 41, 60), at(&plain, 41, 60));
        // Without a pause or a menu, none of it.
        assert_ne!(at(&plain, 157, 2), PAUSED_RGB);
        assert_ne!(at(&plain, 150, 112), TILE_LIT_RGB);

        // The confirm progress: half of the lit tile's top edge white, the rest lit colour.
        let bar = (120.0 * BANNER_SHARE).round() as u32;
        let s = DisplayState {
            menu_tile: Some(1),
            confirm: Some(0.5),
            ..Default::default()
        };
        let c = draw(&f, &k, &s).unwrap();
        let (x0, x1) = (84, 156);
        assert_eq!(at(&c, x0 + 5, 120 - bar + 1), [255, 255, 255]);
        assert_eq!(at(&c, x1 - 5, 120 - bar + 1), TILE_LIT_RGB);
        // The jog arrow from the hand along its motion (to the right in the image).
        let s = DisplayState {
            jog: Some(([0.0, 0.0, 1.5], [1.0, 0.0, 0.0], 0.1)),
            ..Default::default()
        };
        let c = draw(&f, &k, &s).unwrap();
        let cyan = |x0: u32, x1: u32| (x0..x1).filter(|&x| at(&c, x, 60) == JOG_RGB).count();
        // 0.2 m at 1.5 m is 16 px at fx 120.
        assert!(cyan(81, 95) >= 10, "{}", cyan(81, 95));
        assert_eq!(cyan(60, 78), 0);
    }
}
