//! The operator display's picture of one frame: the colourised depth with the followed hand
//! (contour, palm, fingertip), the published gesture and mode, the planes saved so far with
//! their seeds, the edge and its corners, the menu tiles with the one under the hand lit, and a
//! banner with the reason while the engine is paused. `teach --view-png` writes these.

use super::Canvas;
use crate::frame::{Frame, Intrinsics};
use crate::hand::HandDetection;
use crate::teach::Mode;
use plotters::prelude::*;

/// What the display shows besides the frame.
pub struct DisplayState<'a> {
    pub hand: Option<&'a HandDetection>,
    /// The published gesture's name.
    pub gesture: Option<&'a str>,
    pub mode: Mode,
    /// Why the engine is paused, while it is.
    pub paused: Option<&'a str>,
    /// The tile under the hand while the menu is open.
    pub menu_tile: Option<usize>,
    /// The saved planes' region masks (image pixels) and seeds.
    pub planes: Vec<(&'a [bool], [i64; 2])>,
    /// The edge's corners (camera frame, metres) once found.
    pub edge: Option<([f64; 3], [f64; 3])>,
    /// Frames per second of the loop, for the status line.
    pub fps: f64,
}

/// Tint colours of the first and second saved plane.
pub const PLANE_TINTS: [[u8; 3]; 2] = [[40, 90, 230], [40, 200, 90]];
/// The banner's colour while paused.
pub const PAUSED_RGB: [u8; 3] = [200, 20, 20];
/// A menu tile's colour, and the lit one's.
pub const TILE_RGB: [u8; 3] = [60, 60, 60];
pub const TILE_LIT_RGB: [u8; 3] = [240, 170, 0];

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
    if let Some((a, b)) = s.edge {
        if let (Some(a), Some(b)) = (k.project(a), k.project(b)) {
            c.line(a, b, [255, 255, 0]);
            c.circle(a, 6.0, [255, 255, 0]);
            c.circle(b, 6.0, [255, 255, 0]);
        }
    }
    if let Some(h) = s.hand {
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
        }
    }
    text(&mut c, s, bar)?;
    Ok(c)
}

/// The words: status line, banner reason, tile labels.
fn text(c: &mut Canvas, s: &DisplayState, bar: u32) -> Result<(), String> {
    super::plot::register_fonts();
    let (w, h) = (c.width, c.height);
    let root = BitMapBackend::with_buffer(&mut c.rgb, (w, h)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let size = (h as f64 * 0.045).max(10.0);
    let small = ("sans-serif", size).into_font().color(&WHITE);
    let status = format!(
        "{} | {} | {:.0} frames/s",
        s.mode.label(),
        s.gesture.unwrap_or("no gesture"),
        s.fps
    );
    let y_status = if s.paused.is_some() {
        bar as i32 + 4
    } else {
        4
    };
    root.draw_text(&status, &small, (6, y_status)).map_err(e)?;
    if let Some(why) = s.paused {
        let big = ("sans-serif", size * 1.5).into_font().color(&WHITE);
        root.draw_text("PAUSED", &big, (6, 2)).map_err(e)?;
        root.draw_text(why, &small, (6, (2.0 + size * 1.6) as i32))
            .map_err(e)?;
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
                hand: None,
                gesture: None,
                mode: Mode::TeachPoints,
                paused: None,
                menu_tile: None,
                planes: Vec::new(),
                edge: None,
                fps: 30.0,
            },
        )
        .unwrap();
        let s = DisplayState {
            hand: None,
            gesture: Some("fist"),
            mode: Mode::TeachPoints,
            paused: Some("the right hand is below the navel"),
            menu_tile: Some(1),
            planes: vec![(&mask, [10, 10])],
            edge: None,
            fps: 30.0,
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
    }
}
