//! From a hand mask to fingertips (the paper's §3): contour, convex hull, Voronoi palm circle,
//! hull candidates filtered by the arm circle and the cone around the forearm, k-curvature in the
//! merged contour ROIs around them, the 3D tip inside the silhouette, the gesture by count.

use super::contour::{convex_hull, outer_contour, Mask};
use super::palm::{self, Circle};
use super::{axis, gesture, ray, HandDetection, HandParams, HandSource, Roi, Tip, WristHint};
use crate::frame::{Frame, Intrinsics};

pub(super) fn angle_at(c: &[(i32, i32)], i: usize, k: usize) -> f64 {
    let n = c.len();
    let (p, a, b) = (c[i], c[(i + n - k % n) % n], c[(i + k) % n]);
    let (ax, ay) = ((a.0 - p.0) as f64, (a.1 - p.1) as f64);
    let (bx, by) = ((b.0 - p.0) as f64, (b.1 - p.1) as f64);
    let den = (ax * ax + ay * ay).sqrt() * (bx * bx + by * by).sqrt();
    if den == 0.0 {
        return 180.0;
    }
    ((ax * bx + ay * by) / den)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Merges cyclic index intervals `[c − l, c + l]` on a contour of `n` points into disjoint runs
/// (start, length) covering each index at most once.
pub fn merge_rois(centres: &[usize], l: usize, n: usize) -> Vec<(usize, usize)> {
    if n == 0 || centres.is_empty() {
        return Vec::new();
    }
    if 2 * l + 1 >= n {
        return vec![(0, n)];
    }
    let mut marks = vec![false; n];
    for &c in centres {
        for d in 0..=2 * l {
            marks[(c + n - l + d) % n] = true;
        }
    }
    if marks.iter().all(|&m| m) {
        return vec![(0, n)];
    }
    // Start scanning just after an unmarked index so no run wraps unseen.
    let start = (marks.iter().position(|&m| !m).unwrap_or(0) + 1) % n;
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        let idx = (start + i) % n;
        if marks[idx] {
            let mut len = 0;
            while i + len < n && marks[(start + i + len) % n] {
                len += 1;
            }
            runs.push((idx, len));
            i += len;
        } else {
            i += 1;
        }
    }
    runs
}

/// A hand mask in its ROI with its outer contour (ROI pixel coordinates).
struct Shape<'a> {
    roi: &'a Roi,
    mask: &'a [bool],
    contour: Vec<(i32, i32)>,
}

impl Shape<'_> {
    /// True when the ROI point (x, y) rounds to a mask pixel.
    fn inside(&self, x: f64, y: f64) -> bool {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        xi >= 0
            && yi >= 0
            && (xi as usize) < self.roi.w
            && (yi as usize) < self.roi.h
            && self.mask[yi as usize * self.roi.w + xi as usize]
    }
}

/// Analyses one hand mask (the paper's §3 after segmentation): contour, palm as the largest
/// empty circle, wrist direction, fingertips, gesture by count, pointing tip and ray.
pub(super) fn analyse(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    source: HandSource,
    roi: &Roi,
    mask: Vec<bool>,
    wrist: Option<WristHint>,
) -> Option<HandDetection> {
    if mask.iter().filter(|&&m| m).count() < 30 {
        return None;
    }
    let contour = outer_contour(&Mask {
        w: roi.w,
        h: roi.h,
        px: &mask,
    });
    if contour.len() < 12 {
        return None;
    }
    let sh = Shape {
        roi,
        mask: &mask,
        contour,
    };
    let pc = palm::largest_empty_circle(&sh.contour, |x, y| sh.inside(x, y))?;
    if pc.r < 1.5 {
        return None;
    }
    let zp = palm_depth(frame, k, &sh, &pc)?;
    let (gx, gy) = (pc.cx + roi.x0 as f64, pc.cy + roi.y0 as f64);
    let wd = arm_direction(wrist, &sh, &pc, [gx, gy]);
    let (tips, candidates) = fingertips(frame, k, p, &sh, &pc, wd);
    let raw = gesture::from_count(tips.len());
    let pointing = tips.iter().copied().max_by(|a, b| {
        let da = (a.px[0] - gx).powi(2) + (a.px[1] - gy).powi(2);
        let db = (b.px[0] - gx).powi(2) + (b.px[1] - gy).powi(2);
        da.total_cmp(&db)
    });
    let palm_p = k.deproject(gx, gy, zp);
    let pointed_px =
        pointing.and_then(|t| ray::pointed_surface(frame, k, palm_p, t.p, zp + p.band_back_m));
    Some(HandDetection {
        source,
        palm: Circle {
            cx: gx,
            cy: gy,
            r: pc.r,
        },
        palm_p,
        palm_r_m: pc.r * zp / k.fx,
        tips,
        raw,
        pointing,
        pointed_px,
        wrist_dir: wd,
        contour: sh
            .contour
            .iter()
            .map(|&(x, y)| (x + roi.x0 as i32, y + roi.y0 as i32))
            .collect(),
        candidates,
    })
}

/// Palm depth, metres: the median of the mask pixels within r/2 of the palm centre.
fn palm_depth(frame: &Frame, k: &Intrinsics, sh: &Shape, pc: &Circle) -> Option<f64> {
    let (w, roi) = (k.width as usize, sh.roi);
    let mut pd: Vec<u16> = Vec::new();
    let rr = (pc.r * 0.5).max(1.0);
    for y in (pc.cy - rr).floor().max(0.0) as usize..=((pc.cy + rr).ceil() as usize).min(roi.h - 1)
    {
        for x in
            (pc.cx - rr).floor().max(0.0) as usize..=((pc.cx + rr).ceil() as usize).min(roi.w - 1)
        {
            if sh.mask[y * roi.w + x] {
                pd.push(frame.depth[(roi.y0 + y) * w + roi.x0 + x]);
            }
        }
    }
    pd.sort_unstable();
    Some(*pd.get(pd.len() / 2)? as f64 / 1000.0)
}

/// Unit wrist → hand direction in the image: from the skeleton's wrist or elbow to the palm
/// centre `g` (image pixels), a given direction, or the mask's principal axis pointing away
/// from where it touches the ROI border (the arm).
fn arm_direction(wrist: Option<WristHint>, sh: &Shape, pc: &Circle, g: [f64; 2]) -> [f64; 2] {
    let wd = match wrist {
        Some(WristHint::Point(wp)) if (g[0] - wp[0]).hypot(g[1] - wp[1]) > 0.5 * pc.r => {
            [g[0] - wp[0], g[1] - wp[1]]
        }
        Some(WristHint::Dir(d)) => d,
        _ => axis::principal_dir(sh.mask, sh.roi.w, sh.roi.h, (pc.cx, pc.cy)),
    };
    let wl = (wd[0] * wd[0] + wd[1] * wd[1]).sqrt().max(1e-9);
    [wd[0] / wl, wd[1] / wl]
}

/// Fingertips: the convex hull's vertices filtered by the arm circle and the cone about the
/// wrist direction `wd` are the candidates; k-curvature inside the merged contour ROIs around
/// them, each contour point examined once, takes the sharpest convex peaks (local minima of the
/// angle, k apart) as tips. Returns the tips and the candidates (kept or dropped, image pixels).
#[allow(clippy::type_complexity)]
fn fingertips(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    sh: &Shape,
    pc: &Circle,
    wd: [f64; 2],
) -> (Vec<Tip>, Vec<((i32, i32), bool)>) {
    let (roi, local) = (sh.roi, &sh.contour);
    let kk = ((p.k_frac * pc.r).round() as usize).clamp(3, 40);
    let cos_max = p.max_angle_deg.to_radians().cos();
    let keep = |q: (i32, i32)| -> bool {
        let (dx, dy) = (q.0 as f64 - pc.cx, q.1 as f64 - pc.cy);
        let d = (dx * dx + dy * dy).sqrt();
        d <= p.arm_circle * pc.r
            && d >= p.min_tip_radii * pc.r
            && (dx * wd[0] + dy * wd[1]) / d.max(1e-9) >= cos_max
    };
    let hull = convex_hull(local);
    let mut candidates = Vec::new();
    let mut centres = Vec::new();
    for &q in &hull {
        let ok = keep(q);
        candidates.push(((q.0 + roi.x0 as i32, q.1 + roi.y0 as i32), ok));
        if ok {
            if let Some(i) = local.iter().position(|&c| c == q) {
                centres.push(i);
            }
        }
    }
    let n = local.len();
    let l = ((p.roi_frac * kk as f64).round() as usize).max(1);
    let mut tips: Vec<Tip> = Vec::new();
    for (start, len) in merge_rois(&centres, l, n) {
        let angles: Vec<(usize, f64)> = (0..len)
            .map(|j| ((start + j) % n, angle_at(local, (start + j) % n, kk)))
            .collect();
        let mut order: Vec<usize> = (0..angles.len()).collect();
        order.sort_by(|&a, &b| angles[a].1.total_cmp(&angles[b].1));
        let mut taken: Vec<usize> = Vec::new();
        for j in order {
            let (i, ang) = angles[j];
            if ang > p.tip_angle_deg {
                break;
            }
            if taken
                .iter()
                .any(|&t| (t as i64 - j as i64).unsigned_abs() as usize <= kk)
            {
                continue;
            }
            let q = local[i];
            let (a, b) = (local[(i + n - kk % n) % n], local[(i + kk) % n]);
            let mid = ((a.0 + b.0) as f64 * 0.5, (a.1 + b.1) as f64 * 0.5);
            if !sh.inside(mid.0, mid.1) || !keep(q) {
                continue;
            }
            taken.push(j);
            let (tx, ty) = (q.0 as f64 + roi.x0 as f64, q.1 as f64 + roi.y0 as f64);
            tips.push(Tip {
                px: [tx, ty],
                p: tip_3d(
                    frame,
                    k,
                    p,
                    roi,
                    sh.mask,
                    (q.0 as f64, q.1 as f64),
                    (pc.cx, pc.cy),
                ),
                angle_deg: ang,
            });
        }
    }
    (tips, candidates)
}

/// The 3D fingertip: the contour peak moved a finger radius toward the palm (inside the
/// silhouette, away from its flying pixels), at the median depth of the hand pixels within two
/// pixels of there.
pub(super) fn tip_3d(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    roi: &Roi,
    mask: &[bool],
    q: (f64, f64),
    c: (f64, f64),
) -> [f64; 3] {
    let w = k.width as usize;
    let d0 = frame.depth[(roi.y0 + q.1 as usize) * w + roi.x0 + q.0 as usize] as f64 / 1000.0;
    let z_guess = if d0 > 0.0 { d0 } else { 1.0 };
    let fr = p.finger_radius_m * k.fx / z_guess;
    let (dx, dy) = (c.0 - q.0, c.1 - q.1);
    let dl = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (tx, ty) = (q.0 + dx / dl * fr, q.1 + dy / dl * fr);
    let mut ds: Vec<u16> = Vec::new();
    for y in (ty - 2.0).floor().max(0.0) as usize..=((ty + 2.0).ceil() as usize).min(roi.h - 1) {
        for x in (tx - 2.0).floor().max(0.0) as usize..=((tx + 2.0).ceil() as usize).min(roi.w - 1)
        {
            if mask[y * roi.w + x] {
                ds.push(frame.depth[(roi.y0 + y) * w + roi.x0 + x]);
            }
        }
    }
    ds.sort_unstable();
    let z = ds
        .get(ds.len() / 2)
        .map(|&d| d as f64 / 1000.0)
        .unwrap_or(z_guess);
    k.deproject(tx + roi.x0 as f64, ty + roi.y0 as f64, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_rois_cover_each_index_once() {
        let runs = merge_rois(&[5, 8, 40], 3, 50);
        let mut seen = [0u32; 50];
        for (s, l) in &runs {
            for j in 0..*l {
                seen[(s + j) % 50] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c <= 1));
        assert_eq!(
            seen.iter().filter(|&&c| c == 1).count(),
            (2..=11).count() + 7
        );
        assert_eq!(runs.len(), 2);
        // Wrapping around the end of the contour.
        let runs = merge_rois(&[1, 48], 3, 50);
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].1, 10);
        assert_eq!(merge_rois(&[0], 30, 50), vec![(0, 50)]);
    }

    #[test]
    fn k_curvature_on_literal_contours() {
        // A square's corner is 90°, a straight run 180°, a spike's tip sharp.
        let square: Vec<(i32, i32)> = (0..10)
            .map(|x| (x, 0))
            .chain((1..10).map(|y| (9, y)))
            .chain((0..9).rev().map(|x| (x, 9)))
            .chain((1..9).rev().map(|y| (0, y)))
            .collect();
        let corner = square.iter().position(|&p| p == (9, 0)).unwrap();
        assert!((angle_at(&square, corner, 3) - 90.0).abs() < 1e-9);
        assert!((angle_at(&square, 4, 3) - 180.0).abs() < 1e-9);
        let spike: Vec<(i32, i32)> = (0..=10)
            .map(|i| (i, 10 - i))
            .chain((1..10).map(|i| (10 + i, i)))
            .collect();
        let tip = spike.iter().position(|&p| p == (10, 0)).unwrap();
        // Slopes of ±1 on either side: 90°.
        assert!((angle_at(&spike, tip, 4) - 90.0).abs() < 1e-9);
        let needle: Vec<(i32, i32)> = (0..10)
            .map(|i| (0, i))
            .chain((0..10).rev().map(|i| (1, i)))
            .collect();
        assert!(angle_at(&needle, 9, 4) < 20.0);
    }
}
