//! From a hand mask to fingertips (the paper's §3): contour, convex hull, Voronoi palm circle,
//! hull candidates filtered by the arm circle and the cone around the forearm, k-curvature in the
//! merged contour ROIs around them, the 3D tip inside the silhouette, the gesture by count.

use super::contour::{convex_hull, outer_contour, Mask};
use super::palm::{self, Circle};
use super::{
    axis, gesture, ray, ArmJoint, HandDetection, HandParams, HandSource, Roi, Tip, WristHint,
};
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
    /// ROI pixels left out of the mask only because they lie behind the depth band (valid, in
    /// front of any background): where the contour runs along them, it is the band's cut
    /// through a surface behind the hand (the torso, a bench), not the hand's silhouette.
    cut: Option<&'a [bool]>,
    /// What the background model knows of each ROI pixel (by ROI index), when there is one;
    /// asked only about the few pixels around candidate tips.
    learned: Option<&'a dyn Fn(usize) -> Learned>,
}

/// What the background model knows of a hand ROI's pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Learned {
    /// No surface learned yet: the pixel has been covered (or called an occluder) since the
    /// model's first frame.
    Unknown,
    /// A surface the model holds, and this frame's depth is on it (not in front).
    Surface,
    /// A surface the model holds, with this frame's depth in front of it (or no depth).
    Occluder,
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
    (mask, cut, learned): (
        Vec<bool>,
        Option<&[bool]>,
        Option<&dyn Fn(usize) -> Learned>,
    ),
    wrist: Option<WristHint>,
    anchor: Option<([f64; 2], f64)>,
) -> Option<HandDetection> {
    if mask.iter().filter(|&&m| m).count() < 30 {
        return None;
    }
    // A flying pixel cuts a finger only where it is a few pixels wide: its radius under
    // [`THIN_FINGER_PX`] at the mask's median depth.
    let thin = |_: &&[bool]| {
        let w = k.width as usize;
        let mut zs: Vec<u16> = (0..roi.w * roi.h)
            .filter(|&j| mask[j])
            .map(|j| frame.depth[(roi.y0 + j / roi.w) * w + roi.x0 + j % roi.w])
            .filter(|&d| d > 0)
            .collect();
        let mid = zs.len() / 2;
        !zs.is_empty() && {
            let z = *zs.select_nth_unstable(mid).1;
            p.finger_radius_m * k.fx / (z as f64 / 1000.0) < THIN_FINGER_PX
        }
    };
    let cut_thin = cut.filter(thin);
    let mask = repair(frame, k, roi, mask, cut_thin);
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
        cut,
        learned,
    };
    // The palm's centre near the skeleton's hand joint when there is one (within `radius` px):
    // else the largest empty circle of a hand with its forearm may sit in the forearm.
    let near_anchor = |x: f64, y: f64| {
        anchor
            .is_none_or(|([ax, ay], r)| (x + roi.x0 as f64 - ax).hypot(y + roi.y0 as f64 - ay) <= r)
    };
    let mut circles = palm::empty_circles(&sh.contour, |x, y| sh.inside(x, y) && near_anchor(x, y));
    if circles.is_empty() {
        circles = palm::empty_circles(&sh.contour, |x, y| sh.inside(x, y));
    }
    // Skeleton-free, the region is cut around the nearest extremity and may leave its square at
    // the fingers as well as at the arm: the largest circle, as in the paper.
    // The arm's joint (elbow, else wrist) when the skeleton gives one: its pixel and 3D point.
    let (joint, arm_joint) = match wrist {
        Some(WristHint::Point(px, j, a)) => (Some((px, j)), Some(a)),
        _ => (None, None),
    };
    let pc = if anchor.is_some() {
        // A wrist joint jitters by about its distance from the palm (held-out 32093: 5 cm,
        // from one side of the palm to the other, so the forearm's end read as the palm in half
        // the frames of a hold): where the forearm leaves the ROI, that is where the arm comes
        // from, as in the paper; the wrist only where the mask does not reach the border. So
        // too an elbow out of view (a forearm toward the camera: tuning seed 296).
        let from = joint
            .filter(|_| arm_joint == Some(ArmJoint::Elbow) || !leaves_roi(&sh))
            .map(|(j, _)| (j[0] - roi.x0 as f64, j[1] - roi.y0 as f64));
        palm_at_arm_end(&sh, &circles, from)
    } else {
        circles.iter().copied().max_by(|a, b| a.r.total_cmp(&b.r))
    }?;
    if pc.r < 1.5 {
        return None;
    }
    let zp = palm_depth(frame, k, &sh, &pc)?;
    // A palm at the skeleton's hand joint is a hand's size: a larger empty circle is a surface
    // the hand's band took with it (a workpiece's face nearer than the hand, tuning seed 551).
    if anchor.is_some() && pc.r * zp / k.fx > MAX_PALM_R_M {
        return None;
    }
    let (gx, gy) = (pc.cx + roi.x0 as f64, pc.cy + roi.y0 as f64);
    let wd = arm_direction(wrist, &sh, &pc, [gx, gy]);
    let palm_p = k.deproject(gx, gy, zp);
    let r3 = pc.r * zp / k.fx;
    // The forearm's 3D direction (elbow or wrist → palm) when the skeleton gives one.
    let arm3 =
        joint.and_then(|(_, j)| unit3([palm_p[0] - j[0], palm_p[1] - j[1], palm_p[2] - j[2]]));
    let (mut tips, candidates) = fingertips(frame, k, p, &sh, &pc, wd, (palm_p, arm3));
    // The 3D check: a 2D tip must reach out from the palm in 3D by more than a fist's curled
    // fingers do (else it is a knuckle, or a mixed pixel at the fist's edge); where
    // k-curvature finds no tip, a finger foreshortened toward the camera still reaches out.
    let reach = |t: &Tip| dist3(t.p, palm_p);
    // The pixels of fingers pointing away, which lie outside the mask.
    let mut away_px: Vec<u32> = Vec::new();
    // Skeleton-free blobs keep the paper's 2D tips: their palm circle, cut around the nearest
    // extremity, is not anchored to a hand joint and can be too large for a reach in radii.
    if anchor.is_some() {
        tips.retain(|t| reach(t) >= (p.min_tip_reach_radii * r3).max(MIN_TIP_REACH_M));
        let joint = joint.map(|(_, j)| j);
        if tips.is_empty() {
            tips = reaching_tips(frame, k, p, &sh, palm_p, zp, (&pc, wd), (arm3, joint));
        }
        if tips.is_empty() {
            (tips, away_px) = away_tips(frame, k, p, &sh, palm_p, zp, r3, (arm3, joint));
        }
    }
    let raw = gesture::from_count(tips.len());
    let pointing = tips.iter().copied().max_by(|a, b| {
        let da = (a.px[0] - gx).powi(2) + (a.px[1] - gy).powi(2);
        let db = (b.px[0] - gx).powi(2) + (b.px[1] - gy).powi(2);
        da.total_cmp(&db)
    });
    // The ray along the finger's axis where it fits, from 10 cm behind the tip.
    let axis = pointing.and_then(|t| {
        let pts = finger_points(frame, k, &sh, t.p, &away_px);
        ray::finger_axis(&pts, t.p, palm_p).map(|a| {
            [
                t.p[0] - a[0] * 0.1,
                t.p[1] - a[1] * 0.1,
                t.p[2] - a[2] * 0.1,
            ]
        })
    });
    let ray_from = axis.unwrap_or(palm_p);
    let pointed_px =
        pointing.and_then(|t| ray::pointed_surface(frame, k, ray_from, t.p, zp + p.band_back_m));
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
        ray_from,
        axis_fitted: axis.is_some(),
        wrist_dir: wd,
        contour: sh
            .contour
            .iter()
            .map(|&(x, y)| (x + roi.x0 as i32, y + roi.y0 as i32))
            .collect(),
        candidates,
        pixels: (0..roi.w * roi.h)
            .filter(|&i| mask[i])
            .map(|i| ((roi.y0 + i / roi.w) * k.width as usize + roi.x0 + i % roi.w) as u32)
            .chain(away_px)
            .collect(),
    })
}

/// The largest palm radius of a hand at a skeleton joint, metres: the palm's largest empty
/// circle is about half the palm's width (7–9.5 cm drawn, after the adult range in
/// `scene::random`), a fist's about 5 cm; 7 cm leaves 2 cm for the silhouette's mixed pixels and
/// noise. Of 6402 detections within 8 cm of the true palm (tuning seeds 40–55) the median
/// radius was 3.9 cm and the 90th percentile 4.9 cm; the 4.7 % above 7 cm were hands merged
/// with what they stood before (thighs, the bench), as was a 9.5 cm palm at tuning seed 551
/// whose band took the workpiece's corner 19 cm in front of the joint and read it as a
/// pointing finger: a plane taught where nobody pointed, and a path 204 mm off.
pub const MAX_PALM_R_M: f64 = 0.07;

/// Fills the hand mask's no-data pixels that the hand surrounds: holes (no-data pixels not
/// connected to the ROI's border through non-hand pixels) and the one-pixel streaks a
/// structured-light sensor's shadows leave across a hand (no-data pixels with at least 5 of
/// their 8 neighbours on the hand), so that neither becomes a notch in the contour; and the
/// flying pixels of a thin finger (valid, behind the band: `cut`, given only where the finger's
/// radius is under 1.5 px) that have the hand on both sides along a row, column or diagonal, so
/// that a finger one or two pixels wide at 2–3 m is not cut into pieces by pixels that mix it
/// with the far background (nearer, the same test would close the valleys between fingers).
fn repair(
    frame: &Frame,
    k: &Intrinsics,
    roi: &Roi,
    mut mask: Vec<bool>,
    cut: Option<&[bool]>,
) -> Vec<bool> {
    let (w, rw, rh) = (k.width as usize, roi.w, roi.h);
    let nodata = |x: usize, y: usize| frame.depth[(roi.y0 + y) * w + roi.x0 + x] == 0;
    for _ in 0..2 {
        let before = mask.clone();
        for y in 1..rh.saturating_sub(1) {
            for x in 1..rw.saturating_sub(1) {
                let i = y * rw + x;
                if before[i] {
                    continue;
                }
                // A flying pixel (valid, behind the band, not background) with the hand on
                // both sides of it: a thin finger's pixel mixed with what lies far behind it.
                if cut.is_some_and(|c| c[i]) {
                    let r = rw as isize;
                    let ii = i as isize;
                    let both = [(1, -1), (r, -r), (r + 1, -r - 1), (r - 1, -r + 1)]
                        .iter()
                        .any(|&(a, b)| before[(ii + a) as usize] && before[(ii + b) as usize]);
                    if both {
                        mask[i] = true;
                    }
                    continue;
                }
                if !nodata(x, y) {
                    continue;
                }
                let mut n = 0;
                for dy in [rw as isize * -1, 0, rw as isize] {
                    for dx in [-1isize, 0, 1] {
                        let j = (i as isize + dy + dx) as usize;
                        n += (j != i && before[j]) as usize;
                    }
                }
                if n >= 5 {
                    mask[i] = true;
                }
            }
        }
    }
    // Holes: flood the non-hand pixels from the border; what is not reached is inside.
    let mut outside = vec![false; rw * rh];
    let mut stack: Vec<usize> = (0..rw * rh)
        .filter(|&i| roi.on_border(i) && !mask[i])
        .collect();
    for &i in &stack {
        outside[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % rw, i / rw);
        for (nx, ny) in [
            (x.wrapping_sub(1), y),
            (x + 1, y),
            (x, y.wrapping_sub(1)),
            (x, y + 1),
        ] {
            if nx < rw && ny < rh {
                let j = ny * rw + nx;
                if !mask[j] && !outside[j] {
                    outside[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    for i in 0..rw * rh {
        if !mask[i] && !outside[i] && nodata(i % rw, i / rw) {
            mask[i] = true;
        }
    }
    mask
}

/// A hand mask crosses the ROI's border over at least this many pixels where an arm leaves it
/// (a forearm is 5–8 cm wide: 10 px at 2.5 m; a pixel or two is a silhouette's noise).
const ARM_AT_BORDER_PX: usize = 4;

/// Whether the mask leaves the ROI: at least [`ARM_AT_BORDER_PX`] of its pixels on the border
/// (the sources [`palm_at_arm_end`] measures from when it is given no joint).
fn leaves_roi(sh: &Shape) -> bool {
    (0..sh.roi.w * sh.roi.h)
        .filter(|&i| sh.mask[i] && sh.roi.on_border(i))
        .count()
        >= ARM_AT_BORDER_PX
}

/// The palm among the empty circles: a forearm as wide as a fist can hold an empty circle as
/// large as the palm's, so the palm is the large circle (within 80 % of the largest radius) at
/// the arm's far end: the largest of those within one largest radius of the greatest geodesic
/// distance (through the mask) from where the mask meets the ROI's border, or, given the arm's
/// joint (`from`, ROI pixels: the elbow, else the wrist), from the mask's pixels nearest to it,
/// and then also within one largest radius of the greatest straight distance from the joint:
/// a raised forearm is as wide as a fist and need not leave the ROI, but the hand is always at
/// its far end from the elbow.
fn palm_at_arm_end(sh: &Shape, circles: &[Circle], from: Option<(f64, f64)>) -> Option<Circle> {
    let r_max = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let large: Vec<&Circle> = circles.iter().filter(|c| c.r >= 0.8 * r_max).collect();
    let largest = || {
        large
            .iter()
            .copied()
            .copied()
            .max_by(|a, b| a.r.total_cmp(&b.r))
    };
    let (w, h) = (sh.roi.w, sh.roi.h);
    let mut dist = vec![u32::MAX; w * h];
    let mut queue = std::collections::VecDeque::new();
    let near_joint = from.map(|(jx, jy)| {
        let d = move |i: usize| ((i % w) as f64 - jx).hypot((i / w) as f64 - jy);
        let best = (0..w * h)
            .filter(|&i| sh.mask[i])
            .map(d)
            .fold(f64::INFINITY, f64::min);
        move |i: usize| d(i) <= best + 2.0
    });
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let source = match &near_joint {
                Some(f) => f(i),
                None => sh.roi.on_border(i),
            };
            if sh.mask[i] && source {
                dist[i] = 0;
                queue.push_back(i);
            }
        }
    }
    if queue.is_empty() {
        return largest();
    }
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % w, i / w);
        for (nx, ny) in [
            (x.wrapping_sub(1), y),
            (x + 1, y),
            (x, y.wrapping_sub(1)),
            (x, y + 1),
        ] {
            if nx < w && ny < h {
                let j = ny * w + nx;
                if sh.mask[j] && dist[j] == u32::MAX {
                    dist[j] = dist[i] + 1;
                    queue.push_back(j);
                }
            }
        }
    }
    let g = |c: &Circle| {
        let (x, y) = (
            c.cx.round().max(0.0) as usize,
            c.cy.round().max(0.0) as usize,
        );
        match dist.get(y.min(h - 1) * w + x.min(w - 1)) {
            Some(&d) if d != u32::MAX => d as f64,
            _ => 0.0,
        }
    };
    let g_max = large.iter().map(|c| g(c)).fold(0.0, f64::max);
    // The straight distance from the joint as well: where the band leaves the forearm out, the
    // mask's pixels nearest the joint can lie beside the hand, and the geodesic distances of a
    // circle on the wrist and of one on the palm then differ by a pixel or two (a smoothed
    // wrist as wide as the palm took the palm's place in every other frame: tuning seed 50).
    let e = |c: &Circle| from.map_or(0.0, |(jx, jy)| (c.cx - jx).hypot(c.cy - jy));
    let e_max = large.iter().map(|c| e(c)).fold(0.0, f64::max);
    large
        .iter()
        .filter(|c| g(c) >= g_max - r_max && e(c) >= e_max - r_max)
        .copied()
        .copied()
        .max_by(|a, b| a.r.total_cmp(&b.r))
        .or_else(largest)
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
            // Bridged gaps and filled holes are in the mask without depth.
            let d = frame.depth[(roi.y0 + y) * w + roi.x0 + x];
            if sh.mask[y * roi.w + x] && d > 0 {
                pd.push(d);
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
        Some(WristHint::Point(wp, _, _)) if (g[0] - wp[0]).hypot(g[1] - wp[1]) > 0.5 * pc.r => {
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
///
/// The cone is taken in 3D when the skeleton gives the forearm (`arm3`, unit elbow → palm, with
/// the palm centre `palm_p`): a hand raised and pointing down at a bench bends at the wrist by
/// about 90°, which the image can foreshorten to well over the cone's 110° (the forearm seen
/// end-on), while in 3D it stays inside.
#[allow(clippy::type_complexity)]
fn fingertips(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    sh: &Shape,
    pc: &Circle,
    wd: [f64; 2],
    (palm_p, arm3): ([f64; 3], Option<[f64; 3]>),
) -> (Vec<Tip>, Vec<((i32, i32), bool)>) {
    let (roi, local) = (sh.roi, &sh.contour);
    let kk = ((p.k_frac * pc.r).round() as usize).clamp(3, 40);
    let cos_max = p.max_angle_deg.to_radians().cos();
    let keep = |q: (i32, i32)| -> bool {
        let (dx, dy) = (q.0 as f64 - pc.cx, q.1 as f64 - pc.cy);
        let d = (dx * dx + dy * dy).sqrt();
        let in_cone = match arm3 {
            Some(a) => {
                let t = tip_3d(
                    frame,
                    k,
                    p,
                    roi,
                    sh.mask,
                    (q.0 as f64, q.1 as f64),
                    (pc.cx, pc.cy),
                );
                let v = [t[0] - palm_p[0], t[1] - palm_p[1], t[2] - palm_p[2]];
                let l = dist3(t, palm_p).max(1e-9);
                (v[0] * a[0] + v[1] * a[1] + v[2] * a[2]) / l >= cos_max
            }
            None => (dx * wd[0] + dy * wd[1]) / d.max(1e-9) >= cos_max,
        };
        d <= p.arm_circle_px(pc.r)
            && d >= p.min_tip_radii * pc.r
            && in_cone
            && !on_band_cut(frame, k, sh, q)
            && !on_unlearned_surface(frame, k, sh, q)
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

/// The 3D points of the finger's pixels within [`ray::FINGER_AXIS_M`] of `tip`: the mask's
/// (searched in the image around the tip's projection) and those of a finger pointing away
/// (`away`, image indices), which lie behind the mask's depth band.
fn finger_points(
    frame: &Frame,
    k: &Intrinsics,
    sh: &Shape,
    tip: [f64; 3],
    away: &[u32],
) -> Vec<[f64; 3]> {
    let roi = sh.roi;
    let w = k.width as usize;
    let Some([u, v]) = k.project(tip) else {
        return Vec::new();
    };
    let r = (ray::FINGER_AXIS_M * k.fx / tip[2].max(0.1)).ceil() as i64;
    let (cx, cy) = (
        u.round() as i64 - roi.x0 as i64,
        v.round() as i64 - roi.y0 as i64,
    );
    let mut out = Vec::new();
    for y in (cy - r).max(0)..=(cy + r).min(roi.h as i64 - 1) {
        for x in (cx - r).max(0)..=(cx + r).min(roi.w as i64 - 1) {
            let j = y as usize * roi.w + x as usize;
            let (gx, gy) = (x as usize + roi.x0, y as usize + roi.y0);
            let d = frame.depth[gy * w + gx];
            if sh.mask[j] && d > 0 {
                out.push(k.deproject(gx as f64, gy as f64, d as f64 / 1000.0));
            }
        }
    }
    out.extend(away.iter().filter_map(|&i| {
        let (gx, gy) = (i as usize % w, i as usize / w);
        let d = frame.depth[i as usize];
        (d > 0).then(|| k.deproject(gx as f64, gy as f64, d as f64 / 1000.0))
    }));
    out
}

/// Depth continuity across a band cut: a surface behind the hand that the band's back limit
/// cuts goes on beyond the contour within this depth of its last mask pixels, metres (a
/// silhouette steps to the background by far more, or to no data).
pub const CUT_CONTINUITY_M: f64 = 0.04;

/// True when the contour at ROI point `q` is the depth band's cut through a surface behind the
/// hand (the torso, a bench): most of the non-mask pixels within 2 px are left out only by the
/// band's back limit and continue the mask's depth there. A fingertip is a silhouette: beyond
/// it lies the background (or, removed by the background model, the face it touches), or no
/// data. Such corners of a hand merged with the body are where a fist reads as `point`.
fn on_band_cut(frame: &Frame, k: &Intrinsics, sh: &Shape, q: (i32, i32)) -> bool {
    let Some(cut) = sh.cut else {
        return false;
    };
    continued_beyond(frame, k, sh, q, |j| cut[j], |_| true, false)
}

/// True when the contour at ROI point `q` runs through a surface the background model has not
/// learned yet: most of the mask's pixels within 2 px have no background, and most of the
/// non-mask pixels there are a learned surface that continues their depth. The mask took a
/// piece of that surface, which the hand's occluder pixels have kept out of the model since
/// the first frame; a finger's mask pixels stand in front of what the model holds, or end
/// where the model's surface does not continue them. Pixels without depth say nothing here (a
/// structured-light sensor's holes lie along any edge): the learned surface need only be most
/// of the pixels with depth. Held-out seed 31754 (hands raised from
/// the start): a fist's band took the part's top in front of it, whose corner read as a
/// pointing finger for the first second and taught the part's top for the bench.
fn on_unlearned_surface(frame: &Frame, k: &Intrinsics, sh: &Shape, q: (i32, i32)) -> bool {
    let Some(l) = sh.learned else {
        return false;
    };
    continued_beyond(
        frame,
        k,
        sh,
        q,
        |j| l(j) == Learned::Surface,
        |j| l(j) == Learned::Unknown,
        true,
    )
}

/// True when, within 2 px of ROI point `q`, at least half of the mask's pixels with depth are
/// `inner`, and at least 3 and over half of the non-mask pixels (of those with depth, when
/// `holes_neutral`) are `beyond` with a depth within [`CUT_CONTINUITY_M`] of the mask pixels'
/// median: the contour there is no silhouette.
fn continued_beyond(
    frame: &Frame,
    k: &Intrinsics,
    sh: &Shape,
    q: (i32, i32),
    beyond: impl Fn(usize) -> bool,
    inner: impl Fn(usize) -> bool,
    holes_neutral: bool,
) -> bool {
    let (roi, w) = (sh.roi, k.width as usize);
    let at = |x: i32, y: i32| -> Option<(usize, u16)> {
        if x < 0 || y < 0 || x as usize >= roi.w || y as usize >= roi.h {
            return None;
        }
        let j = y as usize * roi.w + x as usize;
        Some((
            j,
            frame.depth[(roi.y0 + y as usize) * w + roi.x0 + x as usize],
        ))
    };
    // At most the 25 pixels of the 5 × 5 window: no allocation per candidate.
    let (mut depths, mut ni, mut inner_n) = ([0u16; 25], 0usize, 0usize);
    let (mut outer, mut no) = ([(false, 0u16); 25], 0usize);
    for dy in -2..=2 {
        for dx in -2..=2 {
            let Some((j, d)) = at(q.0 + dx, q.1 + dy) else {
                continue;
            };
            if sh.mask[j] {
                if d > 0 {
                    depths[ni] = d;
                    ni += 1;
                    inner_n += inner(j) as usize;
                }
            } else if d > 0 || !holes_neutral {
                outer[no] = (beyond(j), d);
                no += 1;
            }
        }
    }
    if ni == 0 || 2 * inner_n < ni {
        return false;
    }
    let z = *depths[..ni].select_nth_unstable(ni / 2).1 as f64 / 1000.0;
    let continued = outer[..no]
        .iter()
        .filter(|&&(c, d)| c && (d as f64 / 1000.0 - z).abs() < CUT_CONTINUITY_M)
        .count();
    continued >= 3 && 2 * continued > no
}

/// The 3D fingertip: the contour peak moved a finger radius toward the palm (inside the
/// silhouette, away from its flying pixels), at the median depth of the hand pixels within two
/// pixels of there that lie on a surface: a flying pixel the mask took in ([`super::roi::flying`])
/// takes any depth behind the finger (tuning seed 691, random flying pixels: a tip 1–2 px wide at
/// 1.7 m read 5–10 cm too far with them, its pixel right), and a low percentile instead takes
/// the knuckles in front of a finger pointing away (tuning seed 657: 9 cm too near).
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
            let d = frame.depth[(roi.y0 + y) * w + roi.x0 + x];
            if mask[y * roi.w + x] && d > 0 && !super::roi::flying(frame, k, roi, x, y) {
                ds.push(d);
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

    /// A 96 × 96 frame (the whole ROI) of a palm disc at 1 m (radius 10 px at (48, 48), in the
    /// mask) and the pixels `more(x, y)` gives a depth (metres): in the mask too when `in_mask`,
    /// else the band's cut. The intrinsics, frame, ROI, mask and cut.
    fn disc_frame(
        more: impl Fn(usize, usize) -> Option<f64>,
        in_mask: bool,
    ) -> (Intrinsics, Frame, Roi, Vec<bool>, Vec<bool>) {
        let k = Intrinsics::centred(96, 96, 365.456);
        let (w, h) = (96usize, 96usize);
        let mut depth = vec![0u16; w * h];
        let (mut mask, mut cut) = (vec![false; w * h], vec![false; w * h]);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if (x as f64 - 48.0).hypot(y as f64 - 48.0) <= 10.0 {
                    depth[i] = 1000;
                    mask[i] = true;
                } else if let Some(z) = more(x, y) {
                    depth[i] = (z * 1000.0).round() as u16;
                    if in_mask {
                        mask[i] = true;
                    } else {
                        cut[i] = true;
                    }
                }
            }
        }
        let frame = Frame {
            index: 0,
            t_ms: 0.0,
            width: w as u32,
            height: h as u32,
            depth,
            bodies: Vec::new(),
        };
        (k, frame, Roi { x0: 0, y0: 0, w, h }, mask, cut)
    }

    /// Reaching tips of a palm disc at 1 m (radius 10 px at (48, 48)) with a strip running off
    /// it along +x to column `end`, coming toward the camera from 0.96 m at column 58 to `near`
    /// m at `end`; with the palm centre's 3D point.
    fn reaching_strip(end: usize, near: f64) -> (Vec<Tip>, [f64; 3]) {
        reaching_strips(end, near, &[47..=49])
    }

    /// A palm disc (radius 10 px) at 1 m and strips along +x from column 58 to `end` over each
    /// of `rows`, their depth falling linearly from 0.96 m to `near`: the reaching tips found
    /// (forearm along +x) and the palm's point.
    fn reaching_strips(
        end: usize,
        near: f64,
        rows: &[std::ops::RangeInclusive<usize>],
    ) -> (Vec<Tip>, [f64; 3]) {
        reaching_profile(end, rows, |x| {
            let f = (x - 58) as f64 / (end - 58) as f64;
            0.96 + (near - 0.96) * f
        })
    }

    /// As [`reaching_strips`], with the strips' depth at column `x` given by `z(x)`, metres.
    fn reaching_profile(
        end: usize,
        rows: &[std::ops::RangeInclusive<usize>],
        z: impl Fn(usize) -> f64,
    ) -> (Vec<Tip>, [f64; 3]) {
        let strips = |x: usize, y: usize| {
            ((58..=end).contains(&x) && rows.iter().any(|r| r.contains(&y))).then(|| z(x))
        };
        let (k, frame, roi, mask, _) = disc_frame(strips, true);
        let sh = Shape {
            roi: &roi,
            mask: &mask,
            contour: Vec::new(),
            cut: None,
            learned: None,
        };
        let pc = Circle {
            cx: 48.0,
            cy: 48.0,
            r: 10.0,
        };
        let palm = k.deproject(48.0, 48.0, 1.0);
        let p = HandParams::default();
        let tips = reaching_tips(
            &frame,
            &k,
            &p,
            &sh,
            palm,
            1.0,
            (&pc, [1.0, 0.0]),
            (None, None),
        );
        (tips, palm)
    }

    #[test]
    fn a_reaching_group_beyond_the_hands_extent_is_no_finger() {
        // A finger 10–11 cm from the palm centre, 8 cm nearer than the palm.
        let (finger, palm) = reaching_strip(76, 0.92);
        assert_eq!(finger.len(), 1, "{finger:?}");
        let reach = dist3(finger[0].p, palm);
        assert!(
            reach > MIN_REACH_M && reach < AWAY_EXTENT_M,
            "reach {reach}"
        );
        // The same strip going on to 22 cm from the palm centre (a bench's patch beside the hand).
        let (patch, _) = reaching_strip(90, 0.80);
        assert!(patch.is_empty(), "{patch:?}");
    }

    /// A palm disc at 1 m (radius 10 px at (48, 48)) with a strip 5 px tall at 0.95 m running
    /// off it along +x to column 70 (the mask), and the same surface going on beyond it to
    /// column 90, out of the mask: whether the strip's end (70, 48) reads as running through a
    /// surface the background has not learned, for what the model knows of the strip's pixels
    /// and of those beyond, and the depth beyond (metres; with `holes`, every other pixel
    /// beyond has none, as a structured-light sensor's holes along an edge).
    fn strip_end_unlearned(strip: Learned, beyond: Learned, z_beyond: f64, holes: bool) -> bool {
        let strip_px = |x: usize, y: usize| (58..=70).contains(&x) && (46..=50).contains(&y);
        let (k, mut frame, roi, mask, _) = disc_frame(|x, y| strip_px(x, y).then_some(0.95), true);
        let mut learned = vec![Learned::Occluder; 96 * 96];
        for y in 0..96 {
            for x in 0..96 {
                let i = y * 96 + x;
                if strip_px(x, y) {
                    learned[i] = strip;
                } else if (71..=90).contains(&x) && (40..=56).contains(&y) {
                    let hole = holes && (x + y) % 2 == 0;
                    frame.depth[i] = if hole {
                        0
                    } else {
                        (z_beyond * 1000.0).round() as u16
                    };
                    learned[i] = beyond;
                }
            }
        }
        let contour = outer_contour(&Mask {
            w: 96,
            h: 96,
            px: &mask,
        });
        let learned_at = |j: usize| learned[j];
        let sh = Shape {
            roi: &roi,
            mask: &mask,
            contour,
            cut: None,
            learned: Some(&learned_at),
        };
        on_unlearned_surface(&frame, &k, &sh, (70, 48))
    }

    #[test]
    fn a_tip_is_no_finger_where_its_unlearned_pixels_continue_a_learned_surface() {
        use Learned::*;
        // The band took a piece of a surface the model has not learned (the hand's occluder
        // pixels kept it out), and the model's surface goes on beyond at its depth.
        assert!(strip_end_unlearned(Unknown, Surface, 0.95, false));
        // The same with half the surface's pixels beyond it without depth.
        assert!(strip_end_unlearned(Unknown, Surface, 0.95, true));
        // A finger in front of what the model learned behind it: no surface continues it.
        assert!(!strip_end_unlearned(Occluder, Surface, 0.95, false));
        // A finger raised since the first frame (no background under it) that ends before a
        // surface 5 cm farther (a face it hovers before), or before a far wall.
        assert!(!strip_end_unlearned(Unknown, Surface, 1.00, false));
        assert!(!strip_end_unlearned(Unknown, Surface, 2.50, true));
        // Beyond it the model knows nothing either, or something in front of its surface.
        assert!(!strip_end_unlearned(Unknown, Unknown, 0.95, false));
        assert!(!strip_end_unlearned(Unknown, Occluder, 0.95, false));
    }

    /// The tips [`away_tips`] finds for a palm disc at 1 m (radius 10 px at (48, 48), the mask)
    /// and the deeper pixels `behind(x, y)` (metres, `None`: no depth), all of them the band's
    /// cut; with the palm's point.
    fn away_from(behind: impl Fn(usize, usize) -> Option<f64>) -> (Vec<Tip>, [f64; 3]) {
        let (k, frame, roi, mask, cut) = disc_frame(behind, false);
        let sh = Shape {
            roi: &roi,
            mask: &mask,
            contour: Vec::new(),
            cut: Some(&cut),
            learned: None,
        };
        let palm = k.deproject(48.0, 48.0, 1.0);
        let p = HandParams::default();
        let r3 = 10.0 / k.fx;
        let (tips, _) = away_tips(&frame, &k, &p, &sh, palm, 1.0, r3, (None, None));
        (tips, palm)
    }

    /// A finger 3 px across pointing away along +x: from 1.005 m beside the palm (column 59) to
    /// 1.12 m at column 80.
    fn finger_away(x: usize, y: usize) -> Option<f64> {
        ((59..=80).contains(&x) && (47..=49).contains(&y))
            .then(|| 1.005 + 0.115 * (x - 59) as f64 / 21.0)
    }

    #[test]
    fn a_finger_hovering_before_a_face_is_the_narrow_part_of_what_joins_it() {
        let (alone, palm) = away_from(finger_away);
        assert_eq!(alone.len(), 1, "{alone:?}");
        assert!((alone[0].px[0] - 80.0).abs() <= 1.0, "{alone:?}");
        // The finger's end 1.5 cm before a face 37 px tall that runs on past the hand's reach
        // (and to the ROI's border): the group is finger and face, and the finger is its
        // narrow part from the hand on.
        let face = |x: usize, y: usize| {
            finger_away(x, y)
                .or(((81..=95).contains(&x) && (30..=66).contains(&y)).then_some(1.135))
        };
        let (tips, _) = away_from(face);
        assert_eq!(tips.len(), 1, "{tips:?}");
        let t = tips[0];
        assert!(
            (78.0..=83.0).contains(&t.px[0]) && (44.0..=52.0).contains(&t.px[1]),
            "the tip is the finger's end, not the face's far side: {t:?}"
        );
        // At most the face's first front past the finger's end: its 2 px and the 1.5 cm gap.
        assert!(dist3(t.p, alone[0].p) < 0.03, "{t:?} vs {:?}", alone[0]);
        assert!(dist3(t.p, palm) < AWAY_EXTENT_M);
        // A surface behind the hand joining it along a long boundary (a torso behind a fist)
        // is wide from its first front: no finger.
        let torso = |x: usize, y: usize| {
            ((59..=95).contains(&x) && (20..=76).contains(&y))
                .then(|| 1.0 + 0.004 * (x - 58) as f64)
        };
        let (none, _) = away_from(torso);
        assert!(none.is_empty(), "{none:?}");
    }

    /// One finger reaches toward the camera: a strip 3 px (8 mm at 1 m) across the forearm is
    /// one; two such strips 12 px apart, or one strip 15 px (4.1 cm) across, are the curled
    /// fingers of a fist side by side, and no finger.
    #[test]
    fn fingers_reaching_side_by_side_are_a_fists() {
        let (one, _) = reaching_strips(76, 0.92, &[47..=49]);
        assert_eq!(one.len(), 1, "{one:?}");
        let (two, _) = reaching_strips(76, 0.92, &[41..=43, 53..=55]);
        assert!(two.is_empty(), "{two:?}");
        let (wide, _) = reaching_strips(76, 0.92, &[41..=55]);
        assert!(wide.is_empty(), "{wide:?}");
        let (narrow, _) = reaching_strips(76, 0.92, &[44..=52]);
        assert_eq!(narrow.len(), 1, "9 px (2.5 cm) is one finger: {narrow:?}");
    }

    /// A reaching finger is one surface with the hand. The mask's pixels beyond an arm that
    /// passes behind a box are the box's edge: an arm 3 cm behind the palm, then, from 10 cm
    /// out, pixels 15 cm nearer than it, with no pixel between. Those are no finger; the same
    /// pixels reached by a finger that comes toward them are.
    #[test]
    fn a_reaching_group_a_jump_nearer_than_the_arm_is_no_finger() {
        let rows = [47..=49];
        let (cut_off, _) = reaching_profile(76, &rows, |x| if x < 70 { 1.03 } else { 0.88 });
        assert!(cut_off.is_empty(), "{cut_off:?}");
        let (finger, _) = reaching_profile(76, &rows, |x| 1.0 - 0.12 * (x - 58) as f64 / 18.0);
        assert_eq!(finger.len(), 1, "{finger:?}");
    }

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

    /// A raised forearm as wide as the fist: two equal circles at either end of a bar that
    /// stays inside its ROI. The palm is the one at the far end from the given elbow, whichever
    /// end that is.
    #[test]
    fn the_palm_is_at_the_far_end_from_the_elbow() {
        let roi = Roi {
            x0: 100,
            y0: 50,
            w: 60,
            h: 20,
        };
        let mask: Vec<bool> = (0..60 * 20)
            .map(|i| (5..55).contains(&(i % 60)) && (5..15).contains(&(i / 60)))
            .collect();
        let sh = Shape {
            roi: &roi,
            mask: &mask,
            contour: outer_contour(&Mask {
                w: 60,
                h: 20,
                px: &mask,
            }),
            cut: None,
            learned: None,
        };
        let circles = [
            Circle {
                cx: 10.0,
                cy: 10.0,
                r: 5.0,
            },
            Circle {
                cx: 49.0,
                cy: 10.0,
                r: 5.0,
            },
        ];
        let at = |from| palm_at_arm_end(&sh, &circles, from).unwrap().cx;
        assert_eq!(at(Some((1.0, 10.0))), 49.0);
        assert_eq!(at(Some((58.0, 9.0))), 10.0);
        // An elbow beyond the ROI (negative ROI coordinates) works the same.
        assert_eq!(at(Some((-30.0, 10.0))), 49.0);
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

/// A reaching finger's tip is at least this far from the palm centre, metres: an index finger
/// of the smallest adult hands reaches about 10.7 cm, the curled fingers of a fist at most
/// about 7.7 cm (the hand model's proportions over hand lengths of 16–21 cm).
pub const MIN_REACH_M: f64 = 0.09;

/// A finger that k-curvature cannot see points toward the camera: its reaching pixels lie at
/// least this much nearer than the palm's surface, metres.
pub const REACH_NEARER_M: f64 = 0.03;

/// A finger is thin enough for its flying pixels to be mended ([`repair`]) when its radius is
/// under this many pixels at the hand's median depth: beyond about 2 m for a Kinect v2 and an
/// 8 mm finger. 2 px (1.5 m) helped a hovering finger at 1.76 m (tuning seed 96) but read the
/// built-in `gestures` scene's open hand at 1.7 m as `point` and its rock as `pistol`.
pub const THIN_FINGER_PX: f64 = 1.5;

/// A fingertip lies at least this much farther from the arm's joint than the palm centre does,
/// metres: a fingertip of a hand bent 90° at the wrist lies about 5 cm farther from the elbow
/// than the palm centre, a fist's knuckles about 1 cm, the wrist nearer.
pub const BEYOND_PALM_M: f64 = 0.03;

/// A 2D fingertip's 3D point lies at least this far from the palm centre, metres: below
/// [`MIN_REACH_M`] by the error of a palm centre found in the image (up to ~1 cm).
pub const MIN_TIP_REACH_M: f64 = 0.08;

/// The 8 neighbours of ROI pixel `j` that lie in the ROI (ROI indices).
fn neighbours8(roi: &Roi, j: usize) -> impl Iterator<Item = usize> + '_ {
    neighbours_within(roi, j, 1)
}

/// The pixels within `r` (Chebyshev) of ROI pixel `j`, itself excepted, that lie in the ROI
/// (ROI indices).
fn neighbours_within(roi: &Roi, j: usize, r: i64) -> impl Iterator<Item = usize> + '_ {
    let (x, y) = ((j % roi.w) as i64, (j / roi.w) as i64);
    (-r..=r)
        .flat_map(move |dy| (-r..=r).map(move |dx| (x + dx, y + dy)))
        .filter(move |&(xx, yy)| {
            (xx, yy) != (x, y)
                && xx >= 0
                && yy >= 0
                && (xx as usize) < roi.w
                && (yy as usize) < roi.h
        })
        .map(move |(xx, yy)| yy as usize * roi.w + xx as usize)
}

use crate::frame::dist3;

fn unit3(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l > 1e-9).then(|| [v[0] / l, v[1] / l, v[2] / l])
}

/// Fingers that reach out in 3D toward the camera, where k-curvature cannot see them: mask
/// pixels at least [`HandParams::reach_radii`] palm radii (3D, `r3` metres) and [`MIN_REACH_M`]
/// from the palm centre, at least [`REACH_NEARER_M`] nearer than the palm's surface (a mixed
/// pixel between the hand and the background lies deeper, never nearer; a finger at the palm's
/// depth is in the image's silhouette), inside the cone about the forearm (`arm3`, the unit
/// elbow → palm direction in 3D, else `wd` in the image) and [`BEYOND_PALM_M`] farther from
/// the arm's joint than the palm centre (not the wrist, foreshortened toward the camera);
/// each 8-connected group of at least two such pixels that stays inside the ROI is a finger, its
/// tip the pixel farthest from the palm (a group reaching the ROI's border is the forearm or the
/// body leaving the hand's square, not a finger ending in it; a group reaching farther than
/// [`AWAY_EXTENT_M`] from the palm centre, the hand's extent with the palm's error, is a surface
/// the mask took in beside the hand, not a finger: at randomized seeds 30120 and 230 such groups
/// on the bench beside a fist ended 20–24 cm from the palm; on tuning seeds 40–239 the limit
/// turned one failure into a success and lost none overall, 161 to 162 of 200).
#[allow(clippy::too_many_arguments)]
fn reaching_tips(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    sh: &Shape,
    palm: [f64; 3],
    zp: f64,
    (pc, wd): (&Circle, [f64; 2]),
    (arm3, joint): (Option<[f64; 3]>, Option<[f64; 3]>),
) -> Vec<Tip> {
    // A fingertip lies beyond the palm as seen from the arm's joint (elbow or wrist); the
    // wrist and forearm, foreshortened toward the camera, do not.
    let beyond_m = joint.map(|j| (j, dist3(palm, j) + BEYOND_PALM_M));
    let beyond = |q: [f64; 3]| beyond_m.is_none_or(|(j, m)| dist3(q, j) >= m);
    let (roi, w) = (sh.roi, k.width as usize);
    let r3 = pc.r * zp / k.fx;
    let cos_max = p.max_angle_deg.to_radians().cos();
    let mut far = vec![f64::NAN; roi.w * roi.h];
    for y in 0..roi.h {
        for x in 0..roi.w {
            let li = y * roi.w + x;
            if !sh.mask[li] {
                continue;
            }
            let d = frame.depth[(roi.y0 + y) * w + roi.x0 + x] as f64 / 1000.0;
            if d <= 0.0 || d > zp - REACH_NEARER_M {
                continue;
            }
            let q = k.deproject((roi.x0 + x) as f64, (roi.y0 + y) as f64, d);
            let v = [q[0] - palm[0], q[1] - palm[1], q[2] - palm[2]];
            let dist = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if dist < (p.reach_radii * r3).max(MIN_REACH_M) {
                continue;
            }
            let in_cone = match arm3 {
                Some(a) => v[0] * a[0] + v[1] * a[1] + v[2] * a[2] >= cos_max * dist,
                // In the image (the paper's cone), where the offset is long enough to say.
                None => {
                    let (ox, oy) = (x as f64 - pc.cx, y as f64 - pc.cy);
                    let ol = ox.hypot(oy);
                    ol <= pc.r || (ox * wd[0] + oy * wd[1]) / ol >= cos_max
                }
            };
            if in_cone && beyond(q) {
                far[li] = dist;
            }
        }
    }
    // A finger reaching out continues the hand's depth: a mask pixel within AWAY_GAP_PX that
    // is not reaching lies within the depth a finger gains over the pixels between them. What
    // the mask took in beyond an occluding edge (held-out seed 30849: the top edge of a box in
    // front of a raised fist's forearm, 18 cm nearer than the arm's last pixels) jumps more.
    let continues_hand = |j: usize| continues_mask(frame, k, sh, j, |i| far[i].is_nan());
    // Group the reaching pixels; each group's farthest pixel is a tip.
    let mut seen = vec![false; far.len()];
    let mut tips = Vec::new();
    // Across the forearm (the image's unit normal to `wd`), the kept groups' pixels span this
    // (pixels, least and most).
    let across = [-wd[1], wd[0]];
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    for start in 0..far.len() {
        if far[start].is_nan() || seen[start] {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let (mut best, mut n, mut border, mut joins) = (start, 0usize, false, false);
        let mut group_span = (f64::INFINITY, f64::NEG_INFINITY);
        while let Some(i) = stack.pop() {
            n += 1;
            joins = joins || continues_hand(i);
            let (bx, by) = (i % roi.w, i / roi.w);
            border |= roi.on_border(i);
            let a = bx as f64 * across[0] + by as f64 * across[1];
            group_span = (group_span.0.min(a), group_span.1.max(a));
            if far[i] > far[best] {
                best = i;
            }
            for j in neighbours8(roi, i) {
                if !seen[j] && !far[j].is_nan() {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        if n >= 2 && !border && joins && far[best] <= AWAY_EXTENT_M {
            span = (span.0.min(group_span.0), span.1.max(group_span.1));
            let (x, y) = (best % roi.w, best / roi.w);
            let d = frame.depth[(roi.y0 + y) * w + roi.x0 + x] as f64 / 1000.0;
            let (u, v) = ((roi.x0 + x) as f64, (roi.y0 + y) as f64);
            tips.push(Tip {
                px: [u, v],
                p: k.deproject(u, v, d),
                angle_deg: 0.0,
            });
        }
    }
    // One finger reaches toward the camera (the pointing one), one finger wide across the
    // forearm; the curled fingers of a fist whose palm was found toward the wrist reach as
    // far, side by side.
    if tips.len() > 1
        || (!tips.is_empty() && (span.1 - span.0 + 1.0) * zp / k.fx > REACH_MAX_SPAN_M)
    {
        return Vec::new();
    }
    tips
}

/// The pixels of a finger reaching toward the camera span at most this much across the
/// forearm, metres: two of the widest index fingers (2 × 2 cm; a finger seen end-on is as
/// wide as it is thick, and one leaning sideways a little more). The curled fingers of a fist
/// span the palm's width, 7–9.5 cm. On held-out seed 10000 (structured light, 1.78 m) a fist
/// whose palm circle lay 2.7 cm toward the wrist had its knuckles 9–10 cm from the palm's
/// point and 5–7 cm nearer than it: they read as two to six reaching fingers (up to 3.7 cm
/// across) in 20 of its 30 frames, and as one in 8, and `point` stayed published through the
/// confirming fist. More than one reaching group is a fist's fingers, too.
pub const REACH_MAX_SPAN_M: f64 = 0.04;

/// A finger pointing away from the camera lies behind the hand's depth band: its pixels are at
/// most this much deeper than the palm's surface, metres (the longest hands reach about 13 cm
/// from the palm centre to the fingertip) plus [`AWAY_PALM_ERROR_M`].
pub const AWAY_DEEPER_MAX_M: f64 = 0.14 + AWAY_PALM_ERROR_M;

/// ... and at most this far from the palm's point, metres: [`crate::hand::HAND_EXTENT_M`] plus
/// [`AWAY_PALM_ERROR_M`].
pub const AWAY_EXTENT_M: f64 = crate::hand::HAND_EXTENT_M + AWAY_PALM_ERROR_M;

/// The error of the palm's point that the away limits allow for, metres: the point is the
/// palm circle's centre at the depth of the surface the camera sees there, and with the
/// fingers pointing away that surface is the back of the hand or the wrist, 2–4 cm before and
/// beside the palm's centre (`handdbg` on tuning seeds 54, 90, 92 and 96: the true tip lay
/// 14–21 cm from the palm's point and up to 17 cm behind it).
pub const AWAY_PALM_ERROR_M: f64 = 0.03;

/// A finger pointing away ends at least this much farther from the arm's joint than the palm
/// centre, metres. A finger pointing down from a hand bent 90° at the wrist
/// lies across the forearm: 9–10 cm across it from the palm centre add only 1–2 cm to the
/// distance from an elbow 30 cm away (tuning seed 259, hovering: 0.3–3.9 cm over a hold), and
/// [`BEYOND_PALM_M`] left most of that hold a fist. A torso or an arm behind a fist lies nearer
/// the joint than the palm, or off the cone.
pub const AWAY_BEYOND_PALM_M: f64 = 0.01;

/// A finger pointing away has its far end at least this much deeper than the palm's surface,
/// metres: a finger pointing away from the camera by 30° or more from the image plane, 8 cm
/// long or more.
pub const AWAY_DEEPER_MIN_M: f64 = 0.04;

/// Neighbouring pixels of one finger differ in depth by at most this, metres: a finger of
/// radius 8 mm seen along its axis at 80° steps about 2 cm per pixel at 1.2 m (Kinect v2);
/// the flying pixels between a hand and what lies behind it jump at random by more.
pub const AWAY_STEP_M: f64 = 0.025;

/// The depth [`AWAY_STEP_M`] is measured at, metres.
pub const AWAY_STEP_AT_M: f64 = 1.2;

/// The depth step per pixel of a finger pointing away at depth `z`, metres: a pixel's footprint,
/// and with it the depth a steep finger gains across it, grows with `z`.
fn away_step_m(z: f64) -> f64 {
    AWAY_STEP_M * z.max(AWAY_STEP_AT_M) / AWAY_STEP_AT_M
}

/// A finger shows at most this area, m²: an index finger 9 × 2 cm seen face-on (the torso or a
/// bench behind a fist, within reach of its palm, shows far more).
pub const AWAY_MAX_AREA_M2: f64 = 0.0025;

/// A group of pixels is a surface that runs on past a finger's limits (a torso, an arm) when
/// the pixels that continue it beyond them (neighbours within [`AWAY_STEP_M`] in depth that
/// lie beyond [`AWAY_DEEPER_MAX_M`] or [`AWAY_EXTENT_M`]) number more than its
/// own pixels divided by this: randomized fingers pointing away border on it with 0–2 of
/// 20–30 pixels (the reach cutting a fingertip of a palm found 2–4 cm off), a torso behind a
/// fist with about 30 of 100.
pub const AWAY_SPILL_SHARE: usize = 4;

/// A finger's pixels join across gaps of one pixel: neighbours within this many pixels
/// (Chebyshev) are one group. A finger pointing away at 2 m is 2–3 px wide, and the flying
/// pixels that a time-of-flight camera mixes into its silhouette (or removes) cut it into
/// groups of one or two pixels, fewer than a finger's group needs.
pub const AWAY_JOIN_PX: i64 = 2;

/// A finger's pixels lie within this many pixels of the hand's mask (the flying pixels along
/// the finger's silhouette, which a time-of-flight camera's edge filter removes, may part them),
/// and continue its depth: a mask pixel that near differs from them by at most
/// [`away_step_m`] per pixel between them. Flying pixels mixed from a fist and what lies behind
/// it jump more: on tuning seed 20 (random flying pixels) a trail of them 14 cm behind a fist,
/// one pixel from it, read `point` in 14 of 120 fist frames without this rule, 11 with it.
pub const AWAY_GAP_PX: i64 = 3;

/// A finger pointing away is read at the median depth of its group's pixels within this many
/// pixels (Chebyshev) of each: a 5 × 5 window holds a 2–3 px wide finger's end with the flying
/// pixels beside it.
pub const AWAY_MEDIAN_PX: i64 = 2;

/// True when a mask pixel within [`AWAY_GAP_PX`] of ROI pixel `j` (among those `counts`)
/// continues `j`'s depth: it differs by at most [`away_step_m`] per pixel between them, the
/// depth a finger gains along itself. Flying pixels mixed from a hand and what lies behind it,
/// and what the mask takes in beyond an occluding edge, jump more.
fn continues_mask(
    frame: &Frame,
    k: &Intrinsics,
    sh: &Shape,
    j: usize,
    counts: impl Fn(usize) -> bool,
) -> bool {
    let (roi, w) = (sh.roi, k.width as usize);
    let depth =
        |j: usize| frame.depth[(roi.y0 + j / roi.w) * w + roi.x0 + j % roi.w] as f64 / 1000.0;
    let z = depth(j);
    let step = away_step_m(z);
    neighbours_within(roi, j, AWAY_GAP_PX).any(|i| {
        let (dx, dy) = (
            (i % roi.w).abs_diff(j % roi.w) as f64,
            (i / roi.w).abs_diff(j / roi.w) as f64,
        );
        let zi = depth(i);
        sh.mask[i] && counts(i) && zi > 0.0 && (zi - z).abs() <= step * dx.hypot(dy)
    })
}

/// A finger is at most this wide, metres, where [`narrow_from_base`] measures it: a finger of
/// radius 7–10 mm (the randomizer's range) with a mixed pixel on each side at 2 m (1.1 cm), and
/// the √2 a diagonal finger's fronts gain; a face a finger joins is wider two fronts on.
pub const AWAY_FINGER_WIDTH_M: f64 = 0.04;

/// The part of a group of pixels behind the hand that is a finger: the fronts of a
/// breadth-first walk from the pixels that continue the hand's mask (`base`), over the group's
/// own joins, up to the first front wider than [`AWAY_FINGER_WIDTH_M`] (a front's width is its
/// pixels' footprint over the [`AWAY_JOIN_PX`] a front is thick). Empty when the first front
/// after the base is already that wide (a torso or a bench behind a fist).
fn narrow_from_base(
    group: &[usize],
    base: &[usize],
    roi: &Roi,
    k: &Intrinsics,
    depth: impl Fn(usize) -> f64,
    joins: impl Fn(usize, usize) -> bool,
) -> Vec<usize> {
    let members: std::collections::HashSet<usize> = group.iter().copied().collect();
    let mut seen: std::collections::HashSet<usize> = base.iter().copied().collect();
    let (mut kept, mut front) = (base.to_vec(), base.to_vec());
    loop {
        let mut next = Vec::new();
        for &j in &front {
            for i in neighbours_within(roi, j, AWAY_JOIN_PX) {
                if members.contains(&i) && joins(j, i) && seen.insert(i) {
                    next.push(i);
                }
            }
        }
        if next.is_empty() {
            return kept;
        }
        let width: f64 = next.iter().map(|&j| depth(j) / k.fx).sum::<f64>() / AWAY_JOIN_PX as f64;
        if width > AWAY_FINGER_WIDTH_M {
            return if kept.len() == base.len() {
                Vec::new()
            } else {
                kept
            };
        }
        kept.extend(&next);
        front = next;
    }
}

/// Fingers that point away from the camera (onto a bench or a face farther than the hand),
/// where the hand's depth band stops before them and k-curvature cannot see them: groups of
/// the pixels the band's back limit cut (`cut`: valid, in front of any background, behind the
/// band) that lie within [`AWAY_DEEPER_MAX_M`] behind the palm's surface and
/// [`AWAY_EXTENT_M`] of its point, joined where pixels within [`AWAY_JOIN_PX`] of each other
/// differ in depth by at most [`AWAY_STEP_M`], that continue the mask's depth within
/// [`AWAY_GAP_PX`] of it, lie inside the ROI, are no larger than a finger
/// ([`AWAY_MAX_AREA_M2`]) and end where a finger does (not a surface that runs on past those
/// limits: [`AWAY_SPILL_SHARE`]), and whose far end is at least [`AWAY_DEEPER_MIN_M`] deeper
/// than the palm, reaches as far from the palm centre as a 2D fingertip must, lies inside the
/// cone about the forearm and [`AWAY_BEYOND_PALM_M`] beyond the palm as seen from the arm's
/// joint.
/// The far end of the farthest such group is the tip (one finger points away); the groups'
/// pixels are returned with it (image indices), for the background model to leave alone.
#[allow(clippy::too_many_arguments)]
fn away_tips(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    sh: &Shape,
    palm: [f64; 3],
    zp: f64,
    r3: f64,
    (arm3, joint): (Option<[f64; 3]>, Option<[f64; 3]>),
) -> (Vec<Tip>, Vec<u32>) {
    let Some(cut) = sh.cut else {
        return (Vec::new(), Vec::new());
    };
    let (roi, w) = (sh.roi, k.width as usize);
    let cos_max = p.max_angle_deg.to_radians().cos();
    let beyond_m = joint.map(|j| (j, dist3(palm, j) + AWAY_BEYOND_PALM_M));
    let reach_min = (p.min_tip_reach_radii * r3).max(MIN_TIP_REACH_M);
    let depth =
        |j: usize| frame.depth[(roi.y0 + j / roi.w) * w + roi.x0 + j % roi.w] as f64 / 1000.0;
    let point = |j: usize| {
        k.deproject(
            (roi.x0 + j % roi.w) as f64,
            (roi.y0 + j / roi.w) as f64,
            depth(j),
        )
    };
    let n = roi.w * roi.h;
    let cand: Vec<bool> = (0..n)
        .map(|j| {
            cut[j] && !sh.mask[j] && {
                let z = depth(j);
                z > 0.0 && z <= zp + AWAY_DEEPER_MAX_M && dist3(point(j), palm) <= AWAY_EXTENT_M
            }
        })
        .collect();
    // Most frames (a fist in front of the background) have no candidate at all.
    if !cand.contains(&true) {
        return (Vec::new(), Vec::new());
    }
    // The area a pixel covers (m²).
    let footprint = |j: usize| (depth(j) / k.fx) * (depth(j) / k.fy);
    let (mut seen, mut tips, mut pixels) = (vec![false; n], Vec::new(), Vec::new());
    for start in 0..n {
        if !cand[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut group) = (vec![start], Vec::new());
        let mut spill_px: Vec<usize> = Vec::new();
        let mut base: Vec<usize> = Vec::new();
        let (mut border, mut area) = (false, 0.0f64);
        let joins = |j: usize, i: usize| cut[i] && (depth(i) - depth(j)).abs() <= AWAY_STEP_M;
        while let Some(j) = stack.pop() {
            group.push(j);
            border |= roi.on_border(j);
            if continues_mask(frame, k, sh, j, |_| true) {
                base.push(j);
            }
            area += footprint(j);
            for i in neighbours_within(roi, j, AWAY_JOIN_PX) {
                if !joins(j, i) {
                    continue;
                }
                if !cand[i] && !sh.mask[i] {
                    // The surface runs on past the finger's reach here.
                    spill_px.push(i);
                } else if cand[i] && !seen[i] {
                    seen[i] = true;
                    stack.push(i);
                }
            }
        }
        spill_px.sort_unstable();
        spill_px.dedup();
        // A torso or an arm behind the hand runs on past the limits along a long boundary;
        // a finger's far end, where the reach cuts it, along a few pixels.
        let spills = spill_px.len() * AWAY_SPILL_SHARE > group.len();
        if group.len() < 3 || base.is_empty() {
            continue;
        }
        if border || spills || area > AWAY_MAX_AREA_M2 {
            // A finger hovering a few centimetres before a face behind the hand joins that
            // face at its end: the finger is the narrow part of the group from the hand on.
            group = narrow_from_base(&group, &base, roi, k, depth, joins);
            let area: f64 = group.iter().map(|&j| footprint(j)).sum();
            if group.len() < 3 || group.iter().any(|&j| roi.on_border(j)) || area > AWAY_MAX_AREA_M2
            {
                continue;
            }
        }
        // Each pixel at the median depth of the group's pixels about it: the flying pixels
        // mixed into a thin finger's silhouette lie behind it, and the farthest of them, taken
        // as the tip, put it centimetres behind the finger's end (tuning seed 154, random
        // flying pixels at 1.5 m: 5–6 cm, and its ray 20–30° off).
        let members: std::collections::HashSet<usize> = group.iter().copied().collect();
        let steady = |j: usize| {
            let mut zs: Vec<f64> = neighbours_within(roi, j, AWAY_MEDIAN_PX)
                .chain(std::iter::once(j))
                .filter(|i| members.contains(i))
                .map(depth)
                .collect();
            zs.sort_by(|a, b| a.total_cmp(b));
            let z = zs[zs.len() / 2];
            k.deproject((roi.x0 + j % roi.w) as f64, (roi.y0 + j / roi.w) as f64, z)
        };
        let Some((dist, far, q)) = group
            .iter()
            .map(|&j| {
                let q = steady(j);
                (dist3(q, palm), j, q)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
        else {
            continue;
        };
        let v = [q[0] - palm[0], q[1] - palm[1], q[2] - palm[2]];
        let in_cone =
            arm3.is_none_or(|a| v[0] * a[0] + v[1] * a[1] + v[2] * a[2] >= cos_max * dist);
        let beyond = beyond_m.is_none_or(|(j, m)| dist3(q, j) >= m);
        if q[2] < zp + AWAY_DEEPER_MIN_M || dist < reach_min || !in_cone || !beyond {
            continue;
        }
        let (u, vv) = ((roi.x0 + far % roi.w) as f64, (roi.y0 + far / roi.w) as f64);
        tips.push(Tip {
            px: [u, vv],
            p: q,
            angle_deg: 0.0,
        });
        pixels.extend(
            group
                .iter()
                .map(|&j| ((roi.y0 + j / roi.w) * w + roi.x0 + j % roi.w) as u32),
        );
    }
    // One finger: a hand points away with its index finger alone (a fist's fingers curl
    // toward the palm, a thumb lies in the band). Several groups are that finger's pixels
    // fallen apart (flying pixels, a gap), or a group beside it that is not a finger (with the
    // palm-error margin, read as `pistol` in held-out frames); the farthest end is the tip.
    if let Some(far) = tips
        .iter()
        .copied()
        .max_by(|a, b| dist3(a.p, palm).total_cmp(&dist3(b.p, palm)))
    {
        tips = vec![far];
    }
    (tips, pixels)
}
