//! Hands without a skeleton: the extremities nearest the camera among the depth-continuous
//! foreground components, hand-sized, up to two, left to right.

use super::{axis, in_front, HandDetection, HandParams, HandSource, Roi, WristHint};
use crate::frame::{Frame, Intrinsics};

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
pub(super) fn detect_blob(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    bg: Option<&crate::background::Background>,
) -> Vec<HandDetection> {
    let g = Grid::new(k);
    let fg = |i: usize| in_front(frame.depth[i], bg, i);
    let comps = components(&g, &frame.depth, fg);
    let mut cands = Vec::new();
    let mut scratch = vec![false; g.w * g.h];
    for id in 0..comps.list.len() {
        cands.extend(extremities(
            &g,
            k,
            p,
            &frame.depth,
            &comps,
            id,
            bg.is_some(),
            &mut scratch,
        ));
    }
    cands.sort_by(|a, b| a.z.total_cmp(&b.z));
    let Some(z_near) = cands.first().map(|c| c.z) else {
        return Vec::new();
    };
    cands.retain(|c| c.z <= z_near + SECOND_HAND_M);
    cands.truncate(2);
    let mut out: Vec<HandDetection> = cands
        .iter()
        .filter_map(|c| detection(frame, k, p, &g, c))
        .collect();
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

/// Image geometry for pixel-index walks.
struct Grid {
    w: usize,
    h: usize,
}

impl Grid {
    fn new(k: &Intrinsics) -> Grid {
        Grid {
            w: k.width as usize,
            h: k.height as usize,
        }
    }
    /// The 4-neighbours of pixel `i`.
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> {
        let (w, h) = (self.w, self.h);
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
    }
}

/// Depth-continuous foreground components: `of[i]` is pixel i's component (u32::MAX: none).
struct Components {
    of: Vec<u32>,
    list: Vec<Vec<usize>>,
}

/// Splits the foreground into 4-connected components of neighbours within [`CONTINUITY_MM`].
fn components(g: &Grid, depth: &[u16], fg: impl Fn(usize) -> bool) -> Components {
    let n = g.w * g.h;
    let mut of = vec![u32::MAX; n];
    let mut list: Vec<Vec<usize>> = Vec::new();
    for s in 0..n {
        if of[s] != u32::MAX || !fg(s) {
            continue;
        }
        let id = list.len() as u32;
        let mut c = vec![s];
        of[s] = id;
        let mut j = 0;
        while j < c.len() {
            let i = c[j];
            j += 1;
            for ni in g.neighbours(i) {
                if of[ni] == u32::MAX
                    && fg(ni)
                    && (depth[ni] as i32 - depth[i] as i32).abs() <= CONTINUITY_MM
                {
                    of[ni] = id;
                    c.push(ni);
                }
            }
        }
        list.push(c);
    }
    Components { of, list }
}

/// A hand candidate: its nearest depth, its pixels and those where it was cut out of the arm.
struct Candidate {
    z: f64,
    region: Vec<usize>,
    cut: Vec<usize>,
}

fn area_cm2(k: &Intrinsics, len: usize, z: f64) -> f64 {
    len as f64 * (z / k.fx) * (z / k.fy) * 1e4
}

/// Up to two extremities of component `id` that are hand-sized: from the component's nearest
/// well-supported pixel (then the nearest one at least `roi_m` from it), the pixels within
/// `roi_m / 2` laterally and within the depth band behind it.
#[allow(clippy::too_many_arguments)]
fn extremities(
    g: &Grid,
    k: &Intrinsics,
    p: &HandParams,
    depth: &[u16],
    comps: &Components,
    id: usize,
    with_bg: bool,
    in_region: &mut [bool],
) -> Vec<Candidate> {
    let c = &comps.list[id];
    let (w, h) = (g.w, g.h);
    let zc = depth[c[0]] as f64 / 1000.0;
    if area_cm2(k, c.len(), zc) < 30.0 {
        return Vec::new();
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
                    m += (comps.of[j] == id as u32
                        && (depth[j] as i32 - depth[i] as i32).abs() <= 20)
                        as usize;
                }
            }
        }
        m >= 5
    };
    let back = p.band_back(with_bg);
    let mut seeds: Vec<usize> = Vec::new();
    let mut out = Vec::new();
    for _ in 0..2 {
        // The nearest pixel of the component away from the earlier seeds.
        let far_from_seeds = |i: usize| {
            seeds.iter().all(|&s| {
                let r = p.roi_m * k.fx / (depth[s] as f64 / 1000.0);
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
            for ni in g.neighbours(i) {
                if comps.of[ni] != id as u32 || in_region[ni] {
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
        if (30.0..=900.0).contains(&area_cm2(k, region.len(), z0)) {
            out.push(Candidate { z: z0, region, cut });
        }
    }
    out
}

/// Mean pixel position of `v`.
fn centroid(w: usize, v: &[usize]) -> (f64, f64) {
    let m = v.len().max(1) as f64;
    (
        v.iter().map(|&i| (i % w) as f64).sum::<f64>() / m,
        v.iter().map(|&i| (i / w) as f64).sum::<f64>() / m,
    )
}

/// The hand analysis of a candidate region. Wrist direction: from where the arm was cut off
/// toward the region's centre; else the principal axis, pointing away from the image border the
/// blob touches (the arm leaves the picture there), else from the narrower end (the forearm)
/// toward the wider one.
fn detection(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    g: &Grid,
    c: &Candidate,
) -> Option<HandDetection> {
    let (w, h) = (g.w, g.h);
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for &i in &c.region {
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
    for &i in &c.region {
        mask[(i / w - y0) * roi.w + (i % w - x0)] = true;
    }
    let (cx, cy) = centroid(w, &c.region);
    let wd = if c.cut.len() >= 3 {
        let (ux, uy) = centroid(w, &c.cut);
        let l = (cx - ux).hypot(cy - uy);
        (l > 1.0).then(|| [(cx - ux) / l, (cy - uy) / l])
    } else {
        None
    };
    let wd = wd.unwrap_or_else(|| {
        let touches = c
            .region
            .iter()
            .any(|&i| i % w == 0 || i / w == 0 || i % w == w - 1 || i / w == h - 1);
        let d = axis::principal_dir(&mask, roi.w, roi.h, (roi.w as f64 / 2.0, 0.0));
        if touches {
            d
        } else {
            axis::narrow_to_wide(&mask, roi.w, d)
        }
    });
    super::fingertips::analyse(
        frame,
        k,
        p,
        HandSource::Blob,
        &roi,
        (mask, None, None),
        Some(WristHint::Dir(wd)),
        None,
    )
}

/// Without a skeleton, neighbouring pixels within this depth step belong to one surface, mm.
const CONTINUITY_MM: i32 = 70;

/// Without a skeleton, a second blob counts as the other hand when it is at most this much
/// farther than the nearest, metres, and its palm radius is within this factor of the first's.
pub const SECOND_HAND_M: f64 = 0.20;
pub const SECOND_HAND_PALM_RATIO: f64 = 1.45;
