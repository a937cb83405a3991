//! Fingertips and gestures from the depth image (the paper's §3): skeleton hand joint → ROI →
//! depth-band foreground → contour → Voronoi largest empty circle (palm) → k-curvature in merged
//! contour ROIs around the hull's candidates → 3.5·r arm circle and 110° cone filters → finger
//! count → gesture → debounce. Without a skeleton the hands are the nearest hand-sized extremities.

pub mod contour;
pub mod gesture;
pub mod palm;
pub mod track;

use crate::frame::{Body, Frame, Intrinsics, TrackingState};
use contour::{convex_hull, outer_contour, Mask};
use gesture::Gesture;
use palm::Circle;
use serde::Serialize;

/// Detector settings. The paper's numbers are marked with their section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HandParams {
    /// Side of the ROI at the hand's depth, metres (§3: the ROI scales with 1/z).
    pub roi_m: f64,
    /// Foreground band in front of / behind the hand's depth, metres. Behind, it must hold a
    /// thumb or finger pointing away from the camera (up to ~10 cm behind the knuckles) and
    /// still leave out the body behind the hand.
    pub band_front_m: f64,
    pub band_back_m: f64,
    /// The band behind the hand's depth when a background is given, metres: the background
    /// already removes the surface, so a finger pointing away from the camera (down onto a
    /// bench, 10 cm deeper than the knuckles) is kept whole.
    pub band_back_bg_m: f64,
    /// Candidates beyond this many palm radii from the palm centre are the arm (§3: 3.5·r).
    pub arm_circle: f64,
    /// Candidates more than this many degrees from the wrist → hand-centre direction are
    /// dropped (§3: 110°).
    pub max_angle_deg: f64,
    /// Candidates nearer than this many palm radii are knuckles, not fingertips.
    pub min_tip_radii: f64,
    /// k of the k-curvature, as a fraction of the palm radius in pixels.
    pub k_frac: f64,
    /// A contour point is a fingertip peak when its k-curvature angle is at most this, degrees.
    pub tip_angle_deg: f64,
    /// Half-length of the contour ROI around each candidate, in multiples of k.
    pub roi_frac: f64,
    /// Finger radius, metres: the 3D tip is taken this far inside the silhouette.
    pub finger_radius_m: f64,
    /// Frames a gesture must repeat before it is published.
    pub debounce: usize,
    /// With a background depth: how far in front of it a pixel must be to be foreground, m.
    pub bg_margin_m: f64,
}

impl HandParams {
    /// The band behind the hand's depth: wider when a background removes the surface.
    fn band_back(&self, with_bg: bool) -> f64 {
        if with_bg {
            self.band_back_bg_m
        } else {
            self.band_back_m
        }
    }
}

/// Pixel `i` of depth `d` (mm) is valid and, with a background, at least `margin` mm in front of
/// it (a pixel the background has no depth for counts as in front).
fn in_front(d: u16, bg: Option<&[u16]>, i: usize, margin: i32) -> bool {
    d > 0 && bg.is_none_or(|b| b[i] == 0 || (d as i32) < b[i] as i32 - margin)
}

impl Default for HandParams {
    fn default() -> Self {
        HandParams {
            roi_m: 0.45,
            band_front_m: 0.10,
            band_back_m: 0.12,
            band_back_bg_m: 0.15,
            arm_circle: 4.5,
            max_angle_deg: 110.0,
            min_tip_radii: 1.4,
            k_frac: 0.9,
            tip_angle_deg: 70.0,
            roi_frac: 1.5,
            finger_radius_m: 0.008,
            debounce: gesture::DEBOUNCE_FRAMES,
            bg_margin_m: 0.015,
        }
    }
}

/// Which hand, and from what it was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HandSource {
    Right,
    Left,
    /// No skeleton: the nearest compact blob.
    Blob,
}

/// One fingertip.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tip {
    /// Contour peak, pixels.
    pub px: [f64; 2],
    /// The 3D fingertip (inside the silhouette, robust depth), metres.
    pub p: [f64; 3],
    /// Its k-curvature angle, degrees.
    pub angle_deg: f64,
}

/// A detected hand.
#[derive(Clone, Debug, Serialize)]
pub struct HandDetection {
    pub source: HandSource,
    pub palm: Circle,
    /// Palm centre, metres.
    pub palm_p: [f64; 3],
    /// Palm radius, metres.
    pub palm_r_m: f64,
    pub tips: Vec<Tip>,
    /// Gesture of this frame's finger count (before debouncing).
    pub raw: Option<Gesture>,
    /// The pointing fingertip: the tip farthest from the palm centre.
    pub pointing: Option<Tip>,
    /// Where the palm → fingertip ray meets the scene, pixels (beyond the paper).
    pub pointed_px: Option<[f64; 2]>,
    /// Wrist → palm direction used by the cone filter (image, unit).
    pub wrist_dir: [f64; 2],
    /// For overlays: the contour (pixels) and the hull candidates kept/dropped.
    #[serde(skip)]
    pub contour: Vec<(i32, i32)>,
    #[serde(skip)]
    pub candidates: Vec<((i32, i32), bool)>,
}

struct Roi {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
}

/// Detects the hands of one frame: the skeleton's hands when a body is tracked, else the nearest
/// compact blob. Returns no detection (never an error) for a hand that is not there.
pub fn detect(frame: &Frame, k: &Intrinsics, p: &HandParams) -> Vec<HandDetection> {
    detect_bg(frame, k, p, None)
}

/// As [`detect`], with a background depth (mm, the scene without the operator's hands, e.g. the
/// normal frame): only pixels at least `bg_margin_m` in front of it are foreground, which keeps
/// a hand apart from the surface it points at closely.
pub fn detect_bg(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    bg: Option<&[u16]>,
) -> Vec<HandDetection> {
    let bg = bg.filter(|b| b.len() == k.len());
    if frame.depth.len() != k.len() {
        return Vec::new();
    }
    let mut out = Vec::new();
    let body = frame.bodies.first();
    let mut from_skeleton = false;
    if let Some(b) = body {
        for (side, hand, wrist) in [
            (HandSource::Right, "HandRight", ["ElbowRight", "WristRight"]),
            (HandSource::Left, "HandLeft", ["ElbowLeft", "WristLeft"]),
        ] {
            if let Some(d) = detect_at_joint(frame, k, p, b, side, hand, wrist, bg) {
                out.push(d);
            }
            from_skeleton |= b.tracked(hand).is_some();
        }
    }
    if !from_skeleton {
        out.extend(detect_blob(frame, k, p, bg));
    }
    out
}

fn joint_px(b: &Body, name: &str, k: &Intrinsics) -> Option<([f64; 2], f64)> {
    let j = b.tracked(name)?;
    if j.state == TrackingState::NotTracked || !(j.p[2] > 0.1) {
        return None;
    }
    Some((k.project(j.p)?, j.p[2]))
}

/// `arm`: the joints that give the direction toward the hand, in order of preference. The paper
/// uses wrist → hand; the skeleton's wrist and hand joints are only centimetres apart and jitter
/// by centimetres, so the forearm (elbow → detected palm centre) is tried first.
#[allow(clippy::too_many_arguments)]
fn detect_at_joint(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    b: &Body,
    side: HandSource,
    hand: &str,
    arm: [&str; 2],
    bg: Option<&[u16]>,
) -> Option<HandDetection> {
    let (hp, hz) = joint_px(b, hand, k)?;
    let (w, h) = (k.width as i64, k.height as i64);
    let (hu, hv) = (hp[0].round() as i64, hp[1].round() as i64);
    if hu < 0 || hv < 0 || hu >= w || hv >= h {
        return None;
    }
    let wrist_px = arm.iter().find_map(|j| joint_px(b, j, k)).map(|(wp, _)| wp);
    // The hand's depth: the nearest surface around the joint (the joint jitters by centimetres,
    // and the hand is in front of what it points at).
    let r = (0.05 * k.fx / hz).ceil() as i64;
    let mut ds: Vec<u16> = Vec::new();
    for y in (hv - r).max(0)..=(hv + r).min(h - 1) {
        for x in (hu - r).max(0)..=(hu + r).min(w - 1) {
            let d = frame.depth[(y * w + x) as usize];
            if d > 0 && (d as f64 / 1000.0 - hz).abs() < 0.20 {
                ds.push(d);
            }
        }
    }
    if ds.len() < 4 {
        return None;
    }
    ds.sort_unstable();
    let zh = ds[ds.len() / 10] as f64 / 1000.0;
    let half = (p.roi_m * 0.5 * k.fx / zh).ceil() as i64;
    let roi = Roi {
        x0: (hu - half).max(0) as usize,
        y0: (hv - half).max(0) as usize,
        w: ((hu + half).min(w - 1) - (hu - half).max(0) + 1) as usize,
        h: ((hv + half).min(h - 1) - (hv - half).max(0) + 1) as usize,
    };
    let margin = (p.bg_margin_m * 1000.0) as i32;
    let back = p.band_back(bg.is_some());
    let band = |i: usize, d: u16| {
        in_front(d, bg, i, margin) && {
            let z = d as f64 / 1000.0;
            z >= zh - p.band_front_m && z <= zh + back
        }
    };
    let mask = band_component(frame, k, &roi, band, (hu as usize, hv as usize), r as usize)?;
    analyse(
        frame,
        k,
        p,
        side,
        &roi,
        mask,
        wrist_px.map(WristHint::Point),
    )
}

/// Where the arm comes from: a joint's pixel (the direction is taken to the detected palm centre)
/// or a direction.
#[derive(Clone, Copy, Debug)]
enum WristHint {
    Point([f64; 2]),
    Dir([f64; 2]),
}

/// The 4-connected component of `band` pixels in the ROI nearest to `near` (within `search` px).
fn band_component(
    frame: &Frame,
    k: &Intrinsics,
    roi: &Roi,
    band: impl Fn(usize, u16) -> bool,
    near: (usize, usize),
    search: usize,
) -> Option<Vec<bool>> {
    let w = k.width as usize;
    let inb = |x: usize, y: usize| {
        let i = (roi.y0 + y) * w + roi.x0 + x;
        band(i, frame.depth[i])
    };
    let (nx, ny) = (near.0 as i64 - roi.x0 as i64, near.1 as i64 - roi.y0 as i64);
    let mut seed = None;
    'outer: for rad in 0..=search as i64 {
        for dy in -rad..=rad {
            for dx in -rad..=rad {
                if dx.abs().max(dy.abs()) != rad {
                    continue;
                }
                let (x, y) = (nx + dx, ny + dy);
                if x >= 0
                    && y >= 0
                    && (x as usize) < roi.w
                    && (y as usize) < roi.h
                    && inb(x as usize, y as usize)
                {
                    seed = Some((x as usize, y as usize));
                    break 'outer;
                }
            }
        }
    }
    let (sx, sy) = seed?;
    let mut mask = vec![false; roi.w * roi.h];
    let mut stack = vec![(sx, sy)];
    mask[sy * roi.w + sx] = true;
    while let Some((x, y)) = stack.pop() {
        for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
            if xx < 0 || yy < 0 || xx as usize >= roi.w || yy as usize >= roi.h {
                continue;
            }
            let (xx, yy) = (xx as usize, yy as usize);
            if !mask[yy * roi.w + xx] && inb(xx, yy) {
                mask[yy * roi.w + xx] = true;
                stack.push((xx, yy));
            }
        }
    }
    Some(mask)
}

fn angle_at(c: &[(i32, i32)], i: usize, k: usize) -> f64 {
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

fn analyse(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    source: HandSource,
    roi: &Roi,
    mask: Vec<bool>,
    wrist: Option<WristHint>,
) -> Option<HandDetection> {
    let w = k.width as usize;
    let area = mask.iter().filter(|&&m| m).count();
    if area < 30 {
        return None;
    }
    let m = Mask {
        w: roi.w,
        h: roi.h,
        px: &mask,
    };
    let local = outer_contour(&m);
    if local.len() < 12 {
        return None;
    }
    let inside = |x: f64, y: f64| {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        xi >= 0
            && yi >= 0
            && (xi as usize) < roi.w
            && (yi as usize) < roi.h
            && mask[yi as usize * roi.w + xi as usize]
    };
    let pc = palm::largest_empty_circle(&local, inside)?;
    if pc.r < 1.5 {
        return None;
    }
    // Palm depth: median of the mask pixels within r/2 of the centre.
    let mut pd: Vec<u16> = Vec::new();
    let rr = (pc.r * 0.5).max(1.0);
    for y in (pc.cy - rr).floor().max(0.0) as usize..=((pc.cy + rr).ceil() as usize).min(roi.h - 1)
    {
        for x in
            (pc.cx - rr).floor().max(0.0) as usize..=((pc.cx + rr).ceil() as usize).min(roi.w - 1)
        {
            if mask[y * roi.w + x] {
                pd.push(frame.depth[(roi.y0 + y) * w + roi.x0 + x]);
            }
        }
    }
    pd.sort_unstable();
    let zp = *pd.get(pd.len() / 2)? as f64 / 1000.0;
    let (gx, gy) = (pc.cx + roi.x0 as f64, pc.cy + roi.y0 as f64);
    // Wrist → hand direction: from the skeleton, else the component's principal axis pointing
    // away from where it touches the ROI border (the arm).
    let wd = match wrist {
        Some(WristHint::Point(wp)) if (gx - wp[0]).hypot(gy - wp[1]) > 0.5 * pc.r => {
            [gx - wp[0], gy - wp[1]]
        }
        Some(WristHint::Dir(d)) => d,
        _ => principal_dir(&mask, roi.w, roi.h, (pc.cx, pc.cy)),
    };
    let wl = (wd[0] * wd[0] + wd[1] * wd[1]).sqrt().max(1e-9);
    let wd = [wd[0] / wl, wd[1] / wl];
    let kk = ((p.k_frac * pc.r).round() as usize).clamp(3, 40);
    let cos_max = p.max_angle_deg.to_radians().cos();
    let keep = |q: (i32, i32)| -> bool {
        let (dx, dy) = (q.0 as f64 - pc.cx, q.1 as f64 - pc.cy);
        let d = (dx * dx + dy * dy).sqrt();
        d <= p.arm_circle * pc.r
            && d >= p.min_tip_radii * pc.r
            && (dx * wd[0] + dy * wd[1]) / d.max(1e-9) >= cos_max
    };
    // Candidates: the convex hull's vertices, filtered by the arm circle and the cone.
    let hull = convex_hull(&local);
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
    // k-curvature inside the merged contour ROIs: each contour point is examined once; in each
    // run the sharpest convex peaks (local minima of the angle, k apart) are fingertips.
    let n = local.len();
    let l = ((p.roi_frac * kk as f64).round() as usize).max(1);
    let mut tips: Vec<Tip> = Vec::new();
    for (start, len) in merge_rois(&centres, l, n) {
        let angles: Vec<(usize, f64)> = (0..len)
            .map(|j| ((start + j) % n, angle_at(&local, (start + j) % n, kk)))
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
            if !inside(mid.0, mid.1) || !keep(q) {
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
                    &mask,
                    (q.0 as f64, q.1 as f64),
                    (pc.cx, pc.cy),
                ),
                angle_deg: ang,
            });
        }
    }
    let raw = gesture::from_count(tips.len());
    let pointing = tips.iter().copied().max_by(|a, b| {
        let da = (a.px[0] - gx).powi(2) + (a.px[1] - gy).powi(2);
        let db = (b.px[0] - gx).powi(2) + (b.px[1] - gy).powi(2);
        da.total_cmp(&db)
    });
    let palm_p = k.deproject(gx, gy, zp);
    let pointed_px =
        pointing.and_then(|t| pointed_surface(frame, k, palm_p, t.p, zp + p.band_back_m));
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
        contour: local
            .iter()
            .map(|&(x, y)| (x + roi.x0 as i32, y + roi.y0 as i32))
            .collect(),
        candidates,
    })
}

/// The 3D fingertip: the contour peak moved a finger radius toward the palm (inside the
/// silhouette, away from its flying pixels), at the median depth of the hand pixels within two
/// pixels of there.
fn tip_3d(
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

/// Principal axis of a mask through its pixels, pointing from the end that touches the ROI border
/// (the arm leaving the ROI) toward the other; from the centroid toward `c` otherwise.
fn principal_dir(mask: &[bool], w: usize, h: usize, c: (f64, f64)) -> [f64; 2] {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        n += 1.0;
        sx += (i % w) as f64;
        sy += (i / w) as f64;
    }
    let (mx, my) = (sx / n, sy / n);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    let mut border = (0.0, 0.0, 0.0);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        cxx += (x - mx) * (x - mx);
        cxy += (x - mx) * (y - my);
        cyy += (y - my) * (y - my);
        if x == 0.0 || y == 0.0 || x == (w - 1) as f64 || y == (h - 1) as f64 {
            border = (border.0 + x, border.1 + y, border.2 + 1.0);
        }
    }
    let ang = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let mut d = [ang.cos(), ang.sin()];
    // Orient: away from the border contact (the arm), or toward the palm centre.
    let (fx, fy) = if border.2 > 0.0 {
        (mx - border.0 / border.2, my - border.1 / border.2)
    } else {
        (c.0 - mx, c.1 - my)
    };
    if d[0] * fx + d[1] * fy < 0.0 {
        d = [-d[0], -d[1]];
    }
    d
}

/// Orients axis `d` from the mask's narrower end toward its wider end (perpendicular extent of
/// the pixels beyond a third of the half-length on each side).
fn narrow_to_wide(mask: &[bool], w: usize, d: [f64; 2]) -> [f64; 2] {
    let pts: Vec<(f64, f64)> = mask
        .iter()
        .enumerate()
        .filter(|(_, &m)| m)
        .map(|(i, _)| ((i % w) as f64, (i / w) as f64))
        .collect();
    let n = pts.len().max(1) as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let along = |p: &(f64, f64)| (p.0 - mx) * d[0] + (p.1 - my) * d[1];
    let across = |p: &(f64, f64)| -(p.0 - mx) * d[1] + (p.1 - my) * d[0];
    let half = pts.iter().map(|p| along(p).abs()).fold(0.0, f64::max);
    let extent = |sign: f64| {
        let v: Vec<f64> = pts
            .iter()
            .filter(|p| along(p) * sign > half / 3.0)
            .map(across)
            .collect();
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let (pos, neg) = (extent(1.0), extent(-1.0));
    if pos.is_finite() && neg.is_finite() && pos < neg {
        [-d[0], -d[1]]
    } else {
        d
    }
}

/// Marches the palm → fingertip ray beyond the tip until it meets the depth surface (a pixel
/// behind the hand band whose depth the ray reaches); the pixel there.
fn pointed_surface(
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

/// Skeleton-free: the hands are the extremities nearest the camera. The foreground (in front of
/// the background when one is given) splits into depth-continuous components; each component's
/// nearest point seeds a hand region: the pixels of the component within `roi_m / 2` of it
/// (laterally) and within the depth band behind it. A region between 30 and 900 cm² is a hand
/// (a table, a wall or the torso fills far more). Up to two extremities per component (the
/// second at least `roi_m` from the first, so two pointing arms joined through the body both
/// count); the nearest hand and the next one within [`SECOND_HAND_M`] behind it are returned,
/// left to right in the image, so with the operator facing the camera the first is their right
/// hand. Where the region was cut out of a larger component the arm leaves it there, which gives
/// the wrist direction; an isolated blob uses its principal axis.
fn detect_blob(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    bg: Option<&[u16]>,
) -> Vec<HandDetection> {
    let (w, h) = (k.width as usize, k.height as usize);
    let n = w * h;
    let margin = (p.bg_margin_m * 1000.0) as i32;
    let depth = &frame.depth;
    let fg = |i: usize| in_front(depth[i], bg, i, margin);
    let back = p.band_back(bg.is_some());
    let neighbours = |i: usize| {
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
    };
    // Depth-continuous components (neighbours within CONTINUITY_MM).
    let mut comp_of = vec![u32::MAX; n];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for s in 0..n {
        if comp_of[s] != u32::MAX || !fg(s) {
            continue;
        }
        let id = comps.len() as u32;
        let mut c = vec![s];
        comp_of[s] = id;
        let mut j = 0;
        while j < c.len() {
            let i = c[j];
            j += 1;
            for ni in neighbours(i) {
                if comp_of[ni] == u32::MAX
                    && fg(ni)
                    && (depth[ni] as i32 - depth[i] as i32).abs() <= CONTINUITY_MM
                {
                    comp_of[ni] = id;
                    c.push(ni);
                }
            }
        }
        comps.push(c);
    }
    let area_cm2 = |len: usize, z: f64| len as f64 * (z / k.fx) * (z / k.fy) * 1e4;
    // (nearest depth, region, cut pixels) per hand candidate.
    let mut cands: Vec<(f64, Vec<usize>, Vec<usize>)> = Vec::new();
    let mut in_region = vec![false; n];
    for (id, c) in comps.iter().enumerate() {
        let zc = depth[c[0]] as f64 / 1000.0;
        if area_cm2(c.len(), zc) < 30.0 {
            continue;
        }
        // A seed needs neighbours at its depth: a lone noisy pixel is no extremity.
        let supported = |i: usize| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let mut m = 0;
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (xx, yy) = (x + dx, y + dy);
                    if (dx, dy) != (0, 0)
                        && xx >= 0
                        && yy >= 0
                        && (xx as usize) < w
                        && (yy as usize) < h
                    {
                        let j = yy as usize * w + xx as usize;
                        m += (comp_of[j] == id as u32
                            && (depth[j] as i32 - depth[i] as i32).abs() <= 20)
                            as usize;
                    }
                }
            }
            m >= 5
        };
        let mut seeds: Vec<usize> = Vec::new();
        for _ in 0..2 {
            // The nearest pixel of the component away from the earlier seeds.
            let far_from_seeds = |i: usize| {
                seeds.iter().all(|&s| {
                    let zs = depth[s] as f64 / 1000.0;
                    let r = p.roi_m * k.fx / zs;
                    let (dx, dy) = (
                        (i % w) as f64 - (s % w) as f64,
                        (i / w) as f64 - (s / w) as f64,
                    );
                    dx * dx + dy * dy > r * r
                })
            };
            let Some(&s) = c
                .iter()
                .filter(|&&i| far_from_seeds(i) && supported(i))
                .min_by_key(|&&i| depth[i])
            else {
                break;
            };
            seeds.push(s);
            let z0 = depth[s] as f64 / 1000.0;
            let r = p.roi_m * 0.5 * k.fx / z0;
            let (sx, sy) = ((s % w) as f64, (s / w) as f64);
            let zmax = ((z0 + back) * 1000.0) as i32;
            let inside = |i: usize| {
                let (dx, dy) = ((i % w) as f64 - sx, (i / w) as f64 - sy);
                dx * dx + dy * dy <= r * r && (depth[i] as i32) <= zmax
            };
            let mut region = vec![s];
            in_region[s] = true;
            let mut cut = Vec::new();
            let mut j = 0;
            while j < region.len() {
                let i = region[j];
                j += 1;
                let mut at_cut = false;
                for ni in neighbours(i) {
                    if comp_of[ni] != id as u32 || in_region[ni] {
                        continue;
                    }
                    if inside(ni) {
                        in_region[ni] = true;
                        region.push(ni);
                    } else {
                        at_cut = true;
                    }
                }
                if at_cut {
                    cut.push(i);
                }
            }
            for &i in &region {
                in_region[i] = false;
            }
            if (30.0..=900.0).contains(&area_cm2(region.len(), z0)) {
                cands.push((z0, region, cut));
            }
        }
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(z_near) = cands.first().map(|c| c.0) else {
        return Vec::new();
    };
    cands.retain(|c| c.0 <= z_near + SECOND_HAND_M);
    cands.truncate(2);
    let mut out = Vec::new();
    for (_, comp, cut) in cands {
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for &i in &comp {
            x0 = x0.min(i % w);
            y0 = y0.min(i / w);
            x1 = x1.max(i % w);
            y1 = y1.max(i / w);
        }
        let (x0, y0) = (x0.saturating_sub(2), y0.saturating_sub(2));
        let (x1, y1) = ((x1 + 2).min(w - 1), (y1 + 2).min(h - 1));
        let roi = Roi {
            x0,
            y0,
            w: x1 - x0 + 1,
            h: y1 - y0 + 1,
        };
        let mut mask = vec![false; roi.w * roi.h];
        for &i in &comp {
            mask[(i / w - y0) * roi.w + (i % w - x0)] = true;
        }
        let centroid = |v: &[usize]| {
            let m = v.len().max(1) as f64;
            (
                v.iter().map(|&i| (i % w) as f64).sum::<f64>() / m,
                v.iter().map(|&i| (i / w) as f64).sum::<f64>() / m,
            )
        };
        // Wrist direction: from where the arm was cut off toward the region's centre; else the
        // principal axis, pointing away from the image border the blob touches (the arm leaves
        // the picture there), else from the narrower end (the forearm) toward the wider one.
        let (cx, cy) = centroid(&comp);
        let wd = if cut.len() >= 3 {
            let (ux, uy) = centroid(&cut);
            let l = (cx - ux).hypot(cy - uy);
            (l > 1.0).then(|| [(cx - ux) / l, (cy - uy) / l])
        } else {
            None
        };
        let wd = wd.unwrap_or_else(|| {
            let touches = comp
                .iter()
                .any(|&i| i % w == 0 || i / w == 0 || i % w == w - 1 || i / w == h - 1);
            let d = principal_dir(&mask, roi.w, roi.h, (roi.w as f64 / 2.0, 0.0));
            if touches {
                d
            } else {
                narrow_to_wide(&mask, roi.w, d)
            }
        });
        out.extend(analyse(
            frame,
            k,
            p,
            HandSource::Blob,
            &roi,
            mask,
            Some(WristHint::Dir(wd)),
        ));
    }
    // The other hand has a palm of about the same size; clutter behind the hand rarely does.
    if let [a, b] = out.as_slice() {
        let ratio = b.palm_r_m / a.palm_r_m.max(1e-6);
        if !(1.0 / SECOND_HAND_PALM_RATIO..=SECOND_HAND_PALM_RATIO).contains(&ratio) {
            out.truncate(1);
        }
    }
    out.sort_by(|a, b| a.palm.cx.total_cmp(&b.palm.cx));
    out
}

/// Without a skeleton, neighbouring pixels within this depth step belong to one surface, mm.
const CONTINUITY_MM: i32 = 70;

/// Without a skeleton, a second blob counts as the other hand when it is at most this much
/// farther than the nearest, metres, and its palm radius is within this factor of the first's.
pub const SECOND_HAND_M: f64 = 0.20;
pub const SECOND_HAND_PALM_RATIO: f64 = 1.45;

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
