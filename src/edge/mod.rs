//! The edge between two planes: boundary adjacency of their regions gives edge points; the
//! paper's variant fits a 3D line through them, the accurate variant intersects the fitted planes
//! and takes the start and end from the robust extent of the edge points along that line.

pub mod json;

use crate::plane::fit::{fit, FittedPlane};
use crate::plane::{NormalFrame, Plane, PlaneError, Region};
use nalgebra::{Matrix3, Vector3};

/// How the line and its end points are found.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's: total-least-squares 3D line through the edge points, ends at the extreme
    /// projections.
    Paper,
    /// Plane–plane intersection; ends from the trimmed extent of the edge points.
    Accurate,
}

/// Edge-finding settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EdgeParams {
    /// Boundary pixels of the two regions pair up when within this many pixels…
    pub pixel_tol: u32,
    /// …and this 3D distance, metres.
    pub dist_tol_m: f64,
    /// Smallest angle between the planes, degrees (below: "nearly parallel").
    pub min_angle_deg: f64,
    /// Fewest edge points for a line.
    pub min_edge_points: usize,
    /// Fraction trimmed at each end of the edge points' extent (accurate variant).
    pub trim: f64,
    /// Erosion of each region before its plane fit, pixels.
    pub erode_px: usize,
    /// Factor on the growing thresholds for the one retry when a region comes out too small.
    pub retry_relax: f64,
    /// At a concave crease (an inside corner), points nearer the crease line than this are
    /// left out of both plane fits, metres: there a time-of-flight camera's light bounces
    /// between the faces (multipath) and measures them too far away, which tilts both planes
    /// and moves the line away from the camera.
    pub crease_exclusion_m: f64,
}

impl Default for EdgeParams {
    fn default() -> Self {
        EdgeParams {
            pixel_tol: 3,
            dist_tol_m: 0.015,
            min_angle_deg: 20.0,
            min_edge_points: 10,
            trim: 0.01,
            erode_px: 2,
            retry_relax: 1.6,
            crease_exclusion_m: 0.03,
        }
    }
}

/// A 3D line: a point and a unit direction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Line {
    pub point: [f64; 3],
    pub direction: [f64; 3],
}

/// One variant's answer.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Segment {
    pub line: Line,
    pub start: [f64; 3],
    pub end: [f64; 3],
}

/// Everything the edge finder produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EdgeResult {
    pub planes: [FittedPlane; 2],
    pub angle_deg: f64,
    /// Edge points, metres, camera frame.
    pub edge_points: Vec<[f64; 3]>,
    /// Their pixel indices (for overlays).
    #[serde(skip)]
    pub edge_pixels: Vec<usize>,
    pub paper: Segment,
    pub accurate: Segment,
}

impl EdgeResult {
    /// The segment of the chosen variant.
    pub fn segment(&self, m: Method) -> &Segment {
        match m {
            Method::Paper => &self.paper,
            Method::Accurate => &self.accurate,
        }
    }
}

/// Why no edge was found.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EdgeError {
    #[error(transparent)]
    Plane(#[from] PlaneError),
    #[error("both seeds grew the same plane ({overlap:.0} % of the smaller region is shared): point at two different faces")]
    SamePlane { overlap: f64 },
    #[error("the planes are nearly parallel ({angle:.1}° apart, at least {min:.1}° needed)")]
    NearlyParallel { angle: f64, min: f64 },
    #[error("the two regions share no boundary ({found} edge points, at least {min} needed): are the faces adjacent?")]
    NoSharedBoundary { found: usize, min: usize },
}

fn inner_boundary(mask: &[bool], w: usize, h: usize) -> Vec<usize> {
    (0..w * h)
        .filter(|&i| {
            mask[i] && {
                let (x, y) = (i % w, i / w);
                x == 0
                    || y == 0
                    || x + 1 == w
                    || y + 1 == h
                    || !mask[i - 1]
                    || !mask[i + 1]
                    || !mask[i - w]
                    || !mask[i + w]
            }
        })
        .collect()
}

fn v3(q: [f32; 4]) -> [f64; 3] {
    [q[0] as f64, q[1] as f64, q[2] as f64]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

fn at(l: &Line, t: f64) -> [f64; 3] {
    [
        l.point[0] + t * l.direction[0],
        l.point[1] + t * l.direction[1],
        l.point[2] + t * l.direction[2],
    ]
}

/// The line where two planes meet, through the point of it nearest to `near`.
pub fn intersect(a: &Plane, b: &Plane, near: [f64; 3]) -> Option<Line> {
    let d = cross(a.normal, b.normal);
    if dot(d, d) < 1e-12 {
        return None;
    }
    let d = norm(d);
    // Solve n_a·x = −d_a, n_b·x = −d_b, d·x = d·near.
    let m = Matrix3::new(
        a.normal[0],
        a.normal[1],
        a.normal[2],
        b.normal[0],
        b.normal[1],
        b.normal[2],
        d[0],
        d[1],
        d[2],
    );
    let x = m.lu().solve(&Vector3::new(-a.d, -b.d, dot(d, near)))?;
    Some(Line {
        point: [x.x, x.y, x.z],
        direction: d,
    })
}

/// Total-least-squares line through points: centroid and principal direction.
pub fn fit_line(pts: &[[f64; 3]]) -> Option<Line> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let c = pts.iter().fold([0.0; 3], |s, p| {
        [s[0] + p[0] / n, s[1] + p[1] / n, s[2] + p[2] / n]
    });
    let mut s = Matrix3::zeros();
    for p in pts {
        let d = Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        s += d * d.transpose();
    }
    let svd = s.svd(false, true);
    let vt = svd.v_t?;
    let k = (0..3).max_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))?;
    Some(Line {
        point: c,
        direction: norm([vt[(k, 0)], vt[(k, 1)], vt[(k, 2)]]),
    })
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Orders a segment so that `start` is the end further left in the image.
fn ordered(nf: &NormalFrame, line: Line, t0: f64, t1: f64) -> Segment {
    let (a, b) = (at(&line, t0), at(&line, t1));
    let ua = nf.k.project(a).map(|p| p[0]).unwrap_or(0.0);
    let ub = nf.k.project(b).map(|p| p[0]).unwrap_or(0.0);
    let (start, end) = if ua <= ub { (a, b) } else { (b, a) };
    let dir = norm(sub(end, start));
    Segment {
        line: Line {
            point: line.point,
            direction: if dot(dir, line.direction) < 0.0 {
                [-line.direction[0], -line.direction[1], -line.direction[2]]
            } else {
                line.direction
            },
        },
        start,
        end,
    }
}

/// Finds the edge between two grown regions.
pub fn find_edge(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    p: &EdgeParams,
) -> Result<EdgeResult, EdgeError> {
    let (w, h) = (nf.k.width as usize, nf.k.height as usize);
    let shared = a
        .mask
        .iter()
        .zip(&b.mask)
        .filter(|(x, y)| **x && **y)
        .count();
    let overlap = 100.0 * shared as f64 / a.pixels.min(b.pixels).max(1) as f64;
    if overlap > 50.0 {
        return Err(EdgeError::SamePlane { overlap });
    }
    let min_px = 50;
    let mut fa = fit(nf, &a.mask, p.erode_px, min_px)?;
    let mut fb = fit(nf, &b.mask, p.erode_px, min_px)?;
    let angle = fa.plane.angle_deg(&fb.plane);
    if angle < p.min_angle_deg {
        return Err(EdgeError::NearlyParallel {
            angle,
            min: p.min_angle_deg,
        });
    }
    if let Some((ra, rb)) = crease_refit(nf, a, b, &fa, &fb, p, min_px) {
        (fa, fb) = (ra, rb);
    }
    let angle = fa.plane.angle_deg(&fb.plane);
    // Boundary adjacency: boundary pixels of one region near boundary pixels of the other.
    let ba = inner_boundary(&a.mask, w, h);
    let bb = inner_boundary(&b.mask, w, h);
    let mut is_bb = vec![false; w * h];
    for &i in &bb {
        is_bb[i] = true;
    }
    let mut is_ba = vec![false; w * h];
    for &i in &ba {
        is_ba[i] = true;
    }
    let near = |i: usize, other: &[bool], t: i64, tol2: f64| -> bool {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let pi = v3(nf.vertices[i]);
        for yy in (y - t).max(0)..=(y + t).min(h as i64 - 1) {
            for xx in (x - t).max(0)..=(x + t).min(w as i64 - 1) {
                let j = yy as usize * w + xx as usize;
                if other[j] && nf.vertices[j][3] > 0.0 {
                    let d = sub(v3(nf.vertices[j]), pi);
                    if dot(d, d) <= tol2 {
                        return true;
                    }
                }
            }
        }
        false
    };
    // Where noisy normals (structured-light depth steps, say) leave a band between the regions,
    // widen the pairing tolerances (×2, then ×3) before giving up.
    let mut edge_pixels = Vec::new();
    for scale in [1.0, 2.0, 3.0] {
        let t = (p.pixel_tol as f64 * scale).round() as i64;
        let tol2 = (p.dist_tol_m * scale).powi(2);
        edge_pixels = ba
            .iter()
            .copied()
            .filter(|&i| nf.vertices[i][3] > 0.0 && near(i, &is_bb, t, tol2))
            .collect();
        edge_pixels.extend(
            bb.iter()
                .copied()
                .filter(|&i| nf.vertices[i][3] > 0.0 && near(i, &is_ba, t, tol2)),
        );
        if edge_pixels.len() >= p.min_edge_points {
            break;
        }
    }
    if edge_pixels.len() < p.min_edge_points {
        return Err(EdgeError::NoSharedBoundary {
            found: edge_pixels.len(),
            min: p.min_edge_points,
        });
    }
    let pts: Vec<[f64; 3]> = edge_pixels.iter().map(|&i| v3(nf.vertices[i])).collect();
    // Paper variant.
    let pl = fit_line(&pts).ok_or(EdgeError::NoSharedBoundary {
        found: pts.len(),
        min: p.min_edge_points,
    })?;
    let ts: Vec<f64> = pts
        .iter()
        .map(|q| dot(sub(*q, pl.point), pl.direction))
        .collect();
    let (t0, t1) = ts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    let paper = ordered(nf, pl, t0, t1);
    // Accurate variant.
    let centroid = pl.point;
    let al = intersect(&fa.plane, &fb.plane, centroid).ok_or(EdgeError::NearlyParallel {
        angle,
        min: p.min_angle_deg,
    })?;
    let mut ts: Vec<f64> = pts
        .iter()
        .map(|q| dot(sub(*q, al.point), al.direction))
        .collect();
    ts.sort_by(|a, b| a.total_cmp(b));
    let (lo, hi) = (quantile(&ts, p.trim), quantile(&ts, 1.0 - p.trim));
    let mid = quantile(&ts, 0.5);
    // Walk the line outward from the middle while the observed surface lies on it; where a third
    // face closes the edge, the corner is where the three fitted planes meet.
    let mut t_lo = support_end(nf, &al, mid, -1.0, lo).unwrap_or(lo);
    let mut t_hi = support_end(nf, &al, mid, 1.0, hi).unwrap_or(hi);
    for (t, sign) in [(&mut t_lo, -1.0), (&mut t_hi, 1.0)] {
        if let Some(c) = third_plane_corner(nf, a, b, &fa.plane, &fb.plane, &al, *t, sign, p) {
            *t = dot(sub(c, al.point), al.direction);
        } else if let Some(ext) = silhouette_extension(nf, &al, *t, sign) {
            *t += sign * ext;
        }
    }
    let accurate = ordered(nf, al, t_lo, t_hi);
    Ok(EdgeResult {
        planes: [fa, fb],
        angle_deg: angle,
        edge_points: pts,
        edge_pixels,
        paper,
        accurate,
    })
}

/// Centroid of the valid vertices of `mask`.
fn centroid(nf: &NormalFrame, mask: &[bool]) -> Option<[f64; 3]> {
    let (mut c, mut n) = ([0.0; 3], 0usize);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        if nf.vertices[i][3] > 0.0 {
            let q = v3(nf.vertices[i]);
            for k in 0..3 {
                c[k] += q[k];
            }
            n += 1;
        }
    }
    (n > 0).then(|| c.map(|x| x / n as f64))
}

/// At a concave crease (each face in front of the other's plane, as seen from the camera), the
/// planes refitted without the points within `crease_exclusion_m` of their intersection line;
/// `None` at a convex edge, or when too few points would remain.
fn crease_refit(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    fa: &FittedPlane,
    fb: &FittedPlane,
    p: &EdgeParams,
    min_px: usize,
) -> Option<(FittedPlane, FittedPlane)> {
    if p.crease_exclusion_m <= 0.0 {
        return None;
    }
    let (ca, cb) = (centroid(nf, &a.mask)?, centroid(nf, &b.mask)?);
    if fb.plane.dist(ca) <= 0.0 || fa.plane.dist(cb) <= 0.0 {
        return None;
    }
    let l = intersect(
        &fa.plane,
        &fb.plane,
        [
            (ca[0] + cb[0]) / 2.0,
            (ca[1] + cb[1]) / 2.0,
            (ca[2] + cb[2]) / 2.0,
        ],
    )?;
    let r2 = p.crease_exclusion_m.powi(2);
    let away = |m: &[bool]| -> Vec<bool> {
        m.iter()
            .enumerate()
            .map(|(i, &on)| {
                on && {
                    let c = cross(sub(v3(nf.vertices[i]), l.point), l.direction);
                    dot(c, c) > r2
                }
            })
            .collect()
    };
    let (ma, mb) = (away(&a.mask), away(&b.mask));
    let enough = |m: &[bool]| m.iter().filter(|&&x| x).count() >= 4 * min_px;
    if !enough(&ma) || !enough(&mb) {
        return None;
    }
    Some((
        fit(nf, &ma, p.erode_px, min_px).ok()?,
        fit(nf, &mb, p.erode_px, min_px).ok()?,
    ))
}

/// Where the observed surface stops lying on the line, walking from `t0` in direction `sign`:
/// the last line point whose nearest pixel's depth is within max(4 mm, 3σ) of it, plus half a
/// step; the walk ends after 2.5 pixels' worth of misses. `None` when the start is unsupported.
fn support_end(nf: &NormalFrame, l: &Line, t0: f64, sign: f64, hint: f64) -> Option<f64> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let step = 0.0005;
    let supported = |t: f64| -> bool {
        let q = at(l, t);
        let Some([u, v]) = nf.k.project(q) else {
            return false;
        };
        let (x, y) = (u.round() as i64, v.round() as i64);
        if x < 0 || y < 0 || x >= w || y >= h {
            return false;
        }
        let z = nf.depth_mm[(y * w + x) as usize] as f64 / 1000.0;
        let tol = (3.0 * crate::scene::noise::axial_sigma_mm(q[2], 0.0) / 1000.0).max(0.004);
        z > 0.0 && (z - q[2]).abs() <= tol
    };
    let px_m = at(l, t0)[2] / nf.k.fx;
    let max_miss = ((2.5 * px_m) / step).ceil() as usize;
    // The edge points end near the true end (their trimmed extent); the walk refines that, so it
    // may not run more than 2 cm past it (specular outliers can line up with the edge).
    let limit = (hint - t0).abs() + 0.02;
    let mut last = None;
    let mut miss = 0;
    let mut d = 0.0;
    while d <= limit {
        let t = t0 + sign * d;
        if supported(t) {
            last = Some(t);
            miss = 0;
        } else {
            miss += 1;
            if miss > max_miss {
                break;
            }
        }
        d += step;
    }
    last.map(|t| t + sign * step * 0.5)
}

/// When the line runs off a depth discontinuity at `t_end` (the walked end, on a pixel border),
/// how far along the line the surface really reaches into the next, mixed pixel: a
/// time-of-flight pixel straddling a silhouette reports a blend of foreground and background
/// depth, weighted by how much of it each covers, so the coverage is
/// α = (z_bg − z_mixed) / (z_bg − z_fg). Returns α times one pixel's length along the line, or
/// `None` when there is no discontinuity (a receding side face changes depth smoothly).
fn silhouette_extension(nf: &NormalFrame, l: &Line, t_end: f64, sign: f64) -> Option<f64> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let e = at(l, t_end);
    let pe = nf.k.project(e)?;
    let p2 = nf.k.project(at(l, t_end + sign * 0.001))?;
    let px_per_m = ((p2[0] - pe[0]).powi(2) + (p2[1] - pe[1]).powi(2)).sqrt() / 0.001;
    if px_per_m < 1e-6 {
        return None;
    }
    let m_per_px = 1.0 / px_per_m;
    let sample = |k: f64| -> (f64, f64) {
        let q = at(l, t_end + sign * k * m_per_px);
        match nf.k.project(q) {
            Some([u, v]) => {
                let (x, y) = (u.round() as i64, v.round() as i64);
                let z = if x < 0 || y < 0 || x >= w || y >= h {
                    0.0
                } else {
                    nf.depth_mm[(y * w + x) as usize] as f64 / 1000.0
                };
                (z, q[2])
            }
            None => (0.0, q[2]),
        }
    };
    // A receding side face ramps away smoothly (steps under the 4 cm a silhouette jumps, at a
    // steady rate): no silhouette, no extension.
    let ramp: Vec<f64> = [0.5, 1.5, 2.5].iter().map(|&k| sample(k).0).collect();
    if ramp.iter().all(|&z| z > 0.0) {
        let (d1, d2) = (ramp[1] - ramp[0], ramp[2] - ramp[1]);
        if d1.abs() < 0.04 && d2.abs() < 0.04 && (d2 - d1).abs() < 0.01 {
            return None;
        }
    }
    // Background: the first valid sample 3–6 px out that lies well behind the line (the
    // nearest: the surface behind a part often recedes, and the straddling pixels blend with
    // the background next to them, not with a median farther out).
    let bgs: Vec<f64> = (6..=12)
        .map(|k| sample(k as f64 * 0.5))
        .filter(|&(z, zl)| z > zl + 0.05)
        .map(|(z, _)| z)
        .collect();
    let valid_beyond = (6..=12).filter(|&k| sample(k as f64 * 0.5).0 > 0.0).count();
    if bgs.is_empty() {
        // Nothing measured beyond: the surface ends against no data (range limit, dropouts).
        return (valid_beyond == 0).then_some(0.5 * m_per_px);
    }
    let zb = bgs[0];
    // Coverage of the next pixels (their centres ½, 1½, 2½ px out), summed until one is
    // background; a dropped pixel counts half.
    let mut cover = 0.0;
    for k in [0.5, 1.5, 2.5] {
        let (zm, zfg) = sample(k);
        if zb - zfg < 0.02 {
            break;
        }
        let alpha = if zm > 0.0 {
            ((zb - zm) / (zb - zfg)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        if alpha < 0.1 {
            break;
        }
        cover += alpha;
    }
    Some(cover * m_per_px)
}

/// Looks past an end of the edge for a third face meeting both planes (a box corner): grows it
/// from a pixel just beyond the end and, when it is a plane clearly unlike both, returns the
/// point where the three planes meet (if it is within 2.5 pixels of the walked end).
fn third_plane_corner(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    pa: &Plane,
    pb: &Plane,
    l: &Line,
    t_end: f64,
    sign: f64,
    p: &EdgeParams,
) -> Option<[f64; 3]> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let end = at(l, t_end);
    let end_px = nf.k.project(end)?;
    let beyond = nf.k.project(at(l, t_end + sign * 0.01))?;
    let (du, dv) = (beyond[0] - end_px[0], beyond[1] - end_px[1]);
    let len = (du * du + dv * dv).sqrt().max(1e-9);
    let gp = crate::plane::GrowParams {
        min_pixels: 30,
        max_angle_deg: 25.0,
        max_dist_m: 0.01,
        seed_patch: 6,
        ..Default::default()
    };
    let m_per_px = 0.01 / len;
    // Try seeds 4–12 px beyond the end, on either side of the line's image direction.
    for dist in [4.0, 6.0, 9.0, 12.0] {
        for side in [0.0, 4.0, -4.0] {
            let u = end_px[0] + du / len * dist - dv / len * side;
            let v = end_px[1] + dv / len * dist + du / len * side;
            let (x, y) = (u.round() as i64, v.round() as i64);
            if x < 0 || y < 0 || x >= w || y >= h {
                continue;
            }
            let i = (y * w + x) as usize;
            if a.mask[i] || b.mask[i] || !nf.has_normal(i) {
                continue;
            }
            let Ok(r) = crate::plane::grow_parallel(nf, x, y, &gp, None) else {
                continue;
            };
            let Ok(fc) = crate::plane::fit::fit(nf, &r.mask, p.erode_px, 50) else {
                continue;
            };
            // It must close the edge: touch both regions near the end, and pass through the end.
            if !touches_near(&r.mask, &a.mask, end_px, 10, w as usize, h as usize)
                || !touches_near(&r.mask, &b.mask, end_px, 10, w as usize, h as usize)
            {
                continue;
            }
            if fc.plane.dist(end).abs() > 3.0 * m_per_px {
                continue;
            }
            if fc.plane.angle_deg(pa) < 30.0 || fc.plane.angle_deg(pb) < 30.0 || fc.rms_m > 0.006 {
                continue;
            }
            let m = Matrix3::new(
                pa.normal[0],
                pa.normal[1],
                pa.normal[2],
                pb.normal[0],
                pb.normal[1],
                pb.normal[2],
                fc.plane.normal[0],
                fc.plane.normal[1],
                fc.plane.normal[2],
            );
            let c = m.lu().solve(&Vector3::new(-pa.d, -pb.d, -fc.plane.d))?;
            let c = [c.x, c.y, c.z];
            let off = sub(c, end);
            // The walk ends within a pixel or two of the true end; a corner further off belongs
            // to some other face (a support block under the part, say).
            if dot(off, off).sqrt() <= 2.5 * m_per_px {
                return Some(c);
            }
        }
    }
    None
}

/// True when some pixel of `c` within `r` px of `at` has a pixel of `other` within `GAP` px (a
/// face's crease pixels, whose normals blend both faces, belong to neither region).
fn touches_near(c: &[bool], other: &[bool], at: [f64; 2], r: i64, w: usize, h: usize) -> bool {
    const GAP: i64 = 3;
    let (cx, cy) = (at[0].round() as i64, at[1].round() as i64);
    let (wi, hi) = (w as i64, h as i64);
    for y in (cy - r).max(0)..=(cy + r).min(hi - 1) {
        for x in (cx - r).max(0)..=(cx + r).min(wi - 1) {
            if !c[(y * wi + x) as usize] {
                continue;
            }
            for yy in (y - GAP).max(0)..=(y + GAP).min(hi - 1) {
                for xx in (x - GAP).max(0)..=(x + GAP).min(wi - 1) {
                    if other[(yy * wi + xx) as usize] {
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// Grows the two regions from their seeds ([`crate::plane::grow_with_retry`]).
pub fn grow_regions(
    nf: &NormalFrame,
    seeds: [(i64, i64); 2],
    grower: crate::plane::Grower,
    gp: &crate::plane::GrowParams,
    ep: &EdgeParams,
    mut gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<[Region; 2], EdgeError> {
    let ra = crate::plane::grow_with_retry(
        nf,
        seeds[0],
        grower,
        gp,
        ep.retry_relax,
        gpu.as_deref_mut(),
    )?;
    let rb = crate::plane::grow_with_retry(nf, seeds[1], grower, gp, ep.retry_relax, gpu)?;
    Ok([ra, rb])
}

/// Grows both regions from their seeds and finds the edge between them.
pub fn edge_from_seeds(
    nf: &NormalFrame,
    seeds: [(i64, i64); 2],
    grower: crate::plane::Grower,
    gp: &crate::plane::GrowParams,
    ep: &EdgeParams,
    gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<(EdgeResult, [Region; 2]), EdgeError> {
    let [ra, rb] = grow_regions(nf, seeds, grower, gp, ep, gpu)?;
    let e = find_edge(nf, &ra, &rb, ep)?;
    Ok((e, [ra, rb]))
}
