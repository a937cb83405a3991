//! The pointing ray: from the palm centre through the fingertip to the surface it meets.

use crate::frame::{Frame, Intrinsics};

/// Marches the palm → fingertip ray beyond the tip until it meets the depth surface (a pixel
/// behind the hand band whose depth the ray reaches); the pixel there.
pub(super) fn pointed_surface(
    frame: &Frame,
    k: &Intrinsics,
    palm: [f64; 3],
    tip: [f64; 3],
    behind_hand: f64,
) -> Option<[f64; 2]> {
    let d = [tip[0] - palm[0], tip[1] - palm[1], tip[2] - palm[2]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(l > 1e-4) {
        return None;
    }
    let d = [d[0] / l, d[1] / l, d[2] / l];
    let (w, h) = (k.width as i64, k.height as i64);
    let mut s = 0.02;
    while s < 1.5 {
        let q = [tip[0] + d[0] * s, tip[1] + d[1] * s, tip[2] + d[2] * s];
        let [u, v] = k.project(q)?;
        let (x, y) = (u.round() as i64, v.round() as i64);
        if x < 0 || y < 0 || x >= w || y >= h {
            return None;
        }
        let z = frame.depth[(y * w + x) as usize] as f64 / 1000.0;
        if z > 0.0 && z > behind_hand.min(q[2] + 0.1) && q[2] >= z - 0.01 {
            return Some([u, v]);
        }
        s += 0.005;
    }
    None
}
