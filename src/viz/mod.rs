//! Pictures for people: colourised depth, skeleton and marker drawing into RGB images.

pub mod display;
pub mod live;
pub mod overlay;
pub mod plot;
pub mod window;

use crate::frame::{Body, Intrinsics, TrackingState, BONES};

/// An RGB8 image.
#[derive(Clone, Debug)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// Turbo-like colour ramp for t in 0..1 (near = red, far = blue).
pub fn ramp(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let r = 0.1357 + t * (4.5974 - t * (42.3277 - t * (130.5887 - t * (150.5666 - t * 58.1375))));
    let g = 0.0914 + t * (2.1856 + t * (4.8052 - t * (14.0195 - t * (4.2109 + t * 2.7747))));
    let b = 0.1067 + t * (12.5925 - t * (60.1097 - t * (109.0745 - t * (88.5066 - t * 26.8183))));
    let c = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    [c(r), c(g), c(b)]
}

impl Canvas {
    /// Colourises depth (mm) between its 2nd and 98th percentile; no-data pixels are black.
    pub fn from_depth(width: u32, height: u32, depth: &[u16]) -> Canvas {
        let mut valid: Vec<u16> = depth.iter().copied().filter(|&d| d != 0).collect();
        let (lo, hi) = if valid.is_empty() {
            (0.0, 1.0)
        } else {
            // Two selections instead of a sort: the display draws this for every frame.
            let n = valid.len();
            let lo = *valid.select_nth_unstable(n / 50).1 as f64;
            let hi = *valid.select_nth_unstable(n * 49 / 50).1 as f64;
            (lo, hi)
        };
        let span = (hi - lo).max(1.0);
        // The ramp through a table of 1024 steps (finer than 8-bit colour can show).
        const STEPS: usize = 1024;
        let lut: Vec<[u8; 3]> = (0..STEPS)
            .map(|i| ramp(i as f64 / (STEPS - 1) as f64))
            .collect();
        let scale = (STEPS - 1) as f64 / span;
        let mut rgb = Vec::with_capacity(depth.len() * 3);
        for &d in depth {
            if d == 0 {
                rgb.extend_from_slice(&[0, 0, 0]);
            } else {
                let i = ((hi - d as f64) * scale)
                    .round()
                    .clamp(0.0, (STEPS - 1) as f64);
                rgb.extend_from_slice(&lut[i as usize]);
            }
        }
        Canvas { width, height, rgb }
    }

    /// Sets one pixel when inside the image.
    pub fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = (y as usize * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Draws a line (Bresenham-like, by steps of one pixel).
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], c: [u8; 3]) {
        let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).clamp(1, 10_000);
        for s in 0..=n {
            let t = s as f64 / n as f64;
            self.put(
                (a[0] + t * (b[0] - a[0])).round() as i64,
                (a[1] + t * (b[1] - a[1])).round() as i64,
                c,
            );
        }
    }

    /// Draws a circle outline.
    pub fn circle(&mut self, centre: [f64; 2], r: f64, c: [u8; 3]) {
        let n = ((r * 8.0).ceil() as usize).clamp(8, 20_000);
        for s in 0..n {
            let a = s as f64 / n as f64 * std::f64::consts::TAU;
            self.put(
                (centre[0] + r * a.cos()).round() as i64,
                (centre[1] + r * a.sin()).round() as i64,
                c,
            );
        }
    }

    /// Draws a filled square marker.
    pub fn dot(&mut self, p: [f64; 2], half: i64, c: [u8; 3]) {
        for dy in -half..=half {
            for dx in -half..=half {
                self.put(p[0].round() as i64 + dx, p[1].round() as i64 + dy, c);
            }
        }
    }

    /// Draws a skeleton: bones white (tracked) or grey (inferred), joints as dots.
    pub fn skeleton(&mut self, body: &Body, k: &Intrinsics) {
        let px = |name: &str| {
            body.tracked(name)
                .and_then(|j| k.project(j.p).map(|p| (p, j.state)))
        };
        for (a, b) in BONES {
            if let (Some((pa, sa)), Some((pb, sb))) = (px(a), px(b)) {
                let c = if sa == TrackingState::Tracked && sb == TrackingState::Tracked {
                    [255, 255, 255]
                } else {
                    [128, 128, 128]
                };
                self.line(pa, pb, c);
            }
        }
        for (_, j) in body.joints.iter() {
            if j.state != TrackingState::NotTracked {
                if let Some(p) = k.project(j.p) {
                    self.dot(p, 1, [255, 255, 0]);
                }
            }
        }
    }
}
