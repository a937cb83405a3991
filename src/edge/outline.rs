//! Outline edges: where a confirmed face ends against nothing the camera sees (the far edges of
//! a box lid border side faces out of view). The edge is a line fitted to the face region's
//! boundary on the face's plane, from boundary pixels where the surface beyond falls away behind
//! the plane (a depth jump), with the sub-pixel position of the silhouette between the last
//! face pixel and the first settled background pixel.
//!
//! Evidence per boundary pixel and outward direction (one of four), walking up to
//! [`OutlineParams::walk_px`] pixels out:
//! - a pixel of the region again: a hole in the face, no edge;
//! - the first measured pixel in front of the plane: an occluder (a hand, a taller wall at a
//!   concave crease), no edge;
//! - the first measured pixel on a surface continuous with the face (a crease to a visible side
//!   face: consecutive points less than [`OutlineParams::jump_px`] pixel footprints apart), no
//!   edge;
//! - otherwise a silhouette: the surface beyond lies behind the plane with a gap. The edge lies
//!   ½ pixel beyond the last face pixel plus the face's share of every pixel before the settled
//!   background: a dropped pixel counts ½ (unknown), a mixed pixel its coverage
//!   α = (z_bg − z) / (z_bg − z_plane), as in [`super::ends::silhouette_extension`]. Nothing
//!   measured within the walk counts as ½ pixel (range limit, absorbing background).
//!
//! The samples (rays through those sub-pixel positions, met with the plane) are split into
//! straight runs by sequential RANSAC; the run nearest the pointed spot is refitted by total
//! least squares and trimmed to its contiguous extent.

use super::line::{arr, fit_line, v};
use super::{EdgeError, Line, Segment};
use crate::plane::{NormalFrame, Plane, Region};
use nalgebra::Vector3;

/// Outline settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OutlineParams {
    /// How far out from the face a boundary pixel looks for the surface beyond, pixels.
    pub walk_px: usize,
    /// A gap wider than this many pixel footprints between the last face point and the first
    /// point beyond is a silhouette (a side face seen at more than about 12° from grazing has
    /// its points closer).
    pub jump_px: f64,
    /// A gap of at least this much is a silhouette at any range, metres.
    pub jump_min_m: f64,
    /// RANSAC inlier distance: this many pixel footprints, and at least `inlier_min_m`.
    pub inlier_px: f64,
    pub inlier_min_m: f64,
    /// Fewest samples in a straight run.
    pub min_points: usize,
    /// Gaps wider than this along a run split it, metres.
    pub max_gap_m: f64,
    /// The chosen run must pass within this distance of the pointed spot, metres.
    pub max_reach_m: f64,
}

impl Default for OutlineParams {
    fn default() -> Self {
        OutlineParams {
            walk_px: 8,
            jump_px: 5.0,
            jump_min_m: 0.02,
            inlier_px: 0.6,
            inlier_min_m: 0.0015,
            min_points: 15,
            max_gap_m: 0.04,
            max_reach_m: 0.15,
        }
    }
}

/// An outline edge of a face.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutlineEdge {
    /// The face's plane.
    pub plane: Plane,
    /// The plane through the edge perpendicular to the face, its normal pointing out of the
    /// face (where a box's hidden side face would be): the seam's stand-in for the missing face.
    pub boundary: Plane,
    /// The edge, start further left in the image.
    pub segment: Segment,
    /// Silhouette samples on the line (metres, camera frame).
    pub points: Vec<[f64; 3]>,
    /// Their RMS distance from the line, metres.
    pub rms_m: f64,
    /// Silhouette samples of the whole face before the line was chosen.
    pub candidates: usize,
    /// Boundary pixel indices of the line's samples (for overlays).
    #[serde(skip)]
    pub pixels: Vec<usize>,
}

/// The point where the ray through pixel (u, v) meets `plane`, and its depth.
fn on_plane(nf: &NormalFrame, plane: &Plane, u: f64, v: f64) -> Option<[f64; 3]> {
    let k = nf.k;
    let r = Vector3::new((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    let den = Vector3::from(plane.normal).dot(&r);
    if den.abs() < 1e-9 {
        return None;
    }
    let t = -plane.d / den;
    (t > 0.0 && t.is_finite()).then(|| arr(r * t))
}

/// How far from the plane a measured depth still lies on it: 3σ of the axial noise, at least
/// 4 mm, metres.
fn on_tol(z: f64) -> f64 {
    (3.0 * crate::sensor::axial_sigma_mm(z.min(10.0), 0.0) / 1000.0).max(0.004)
}

/// One silhouette sample: pixel index and the edge point on the plane.
fn samples(
    nf: &NormalFrame,
    region: &Region,
    plane: &Plane,
    p: &OutlineParams,
) -> Vec<(usize, [f64; 3])> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let depth = |x: i64, y: i64| nf.depth_mm[(y * w + x) as usize] as f64 / 1000.0;
    let mut out = Vec::new();
    // Reused for every boundary pixel and direction.
    let mut walk: Vec<(f64, f64, f64)> = Vec::with_capacity(p.walk_px);
    let mut measured: Vec<usize> = Vec::with_capacity(p.walk_px);
    for (i, &m) in region.mask.iter().enumerate() {
        if !m || nf.vertices[i][3] <= 0.0 {
            continue;
        }
        let (x0, y0) = (i as i64 % w, i as i64 / w);
        let last = nf.vertices[i];
        let last = Vector3::new(last[0] as f64, last[1] as f64, last[2] as f64);
        let foot = last.z / nf.k.fx;
        for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (x1, y1) = (x0 + dx, y0 + dy);
            if x1 < 0 || y1 < 0 || x1 >= w || y1 >= h || region.mask[(y1 * w + x1) as usize] {
                continue;
            }
            // (offset in pixels, measured depth, plane depth) out along the direction, after
            // the face's own pixels that the region stopped short of (rounded normals at its
            // rim): they are on the plane, and the last of them is the last face pixel.
            walk.clear();
            let (mut face_j, mut last) = (0i64, last);
            let mut inside = false;
            for j in 1..=p.walk_px as i64 {
                let (x, y) = (x0 + dx * j, y0 + dy * j);
                if x < 0 || y < 0 || x >= w || y >= h {
                    break;
                }
                if region.mask[(y * w + x) as usize] {
                    inside = true;
                    break;
                }
                let zp = on_plane(nf, plane, x as f64, y as f64).map_or(f64::INFINITY, |q| q[2]);
                let z = depth(x, y);
                if walk.is_empty() && z > 0.0 && (z - zp).abs() <= on_tol(zp) {
                    face_j = j;
                    last = Vector3::from(nf.k.deproject(x as f64, y as f64, z));
                    continue;
                }
                walk.push(((j - face_j) as f64, z, zp));
            }
            if inside {
                continue;
            }
            measured.clear();
            measured.extend((0..walk.len()).filter(|&k| walk[k].1 > 0.0));
            let share = match measured.first() {
                None if walk.is_empty() => continue, // the walk stayed on the face
                None => face_j as f64 + 0.5,
                Some(&f) => {
                    let (steps, z, zp) = walk[f];
                    if z < zp - on_tol(zp) {
                        continue; // an occluder in front of the face
                    }
                    let jj = face_j + steps as i64;
                    let (x, y) = (x0 + dx * jj, y0 + dy * jj);
                    let q = nf.k.deproject(x as f64, y as f64, z);
                    let gap = (Vector3::from(q) - last).norm();
                    if gap < (p.jump_px * foot * steps).max(p.jump_min_m) {
                        continue; // a surface continuous with the face: a crease
                    }
                    // The settled background: the first measured pixel whose next measured
                    // pixel lies within a quarter of its own gap behind the plane.
                    let settled = measured
                        .iter()
                        .position(|&k| {
                            let next = measured.iter().find(|&&n| n > k);
                            match next {
                                None => true,
                                Some(&n) => {
                                    let (dk, dn) = (walk[k].1 - walk[k].2, walk[n].1 - walk[n].2);
                                    (dn - dk).abs() <= 0.25 * dk.abs().max(0.01)
                                }
                            }
                        })
                        .map(|s| measured[s])
                        .unwrap_or(f);
                    let zb = walk[settled].1;
                    face_j as f64
                        + 0.5
                        + walk[..settled]
                            .iter()
                            .map(|&(_, z, zp)| {
                                if z <= 0.0 {
                                    0.5
                                } else if zb - zp > 0.02 {
                                    ((zb - z) / (zb - zp)).clamp(0.0, 1.0)
                                } else {
                                    0.5
                                }
                            })
                            .sum::<f64>()
                }
            };
            let (u, v) = (x0 as f64 + dx as f64 * share, y0 as f64 + dy as f64 * share);
            if let Some(q) = on_plane(nf, plane, u, v) {
                out.push((i, q));
            }
        }
    }
    out
}

/// Inlier distance at `q`: `inlier_px` footprints, at least `inlier_min_m`.
fn tol(nf: &NormalFrame, p: &OutlineParams, q: [f64; 3]) -> f64 {
    (p.inlier_px * q[2] / nf.k.fx).max(p.inlier_min_m)
}

/// The members of `pool` within tolerance of `line`.
fn inliers(
    nf: &NormalFrame,
    p: &OutlineParams,
    pts: &[(usize, [f64; 3])],
    pool: &[usize],
    line: &Line,
) -> Vec<usize> {
    pool.iter()
        .copied()
        .filter(|&k| line.distance(pts[k].1) <= tol(nf, p, pts[k].1))
        .collect()
}

/// Projects a direction onto the plane (so the line lies in it) and normalises it.
fn in_plane(plane: &Plane, d: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v(plane.normal);
    let d = d - n * d.dot(&n);
    (d.norm() > 1e-9).then(|| d.normalize())
}

/// The largest contiguous run (gaps up to `max_gap`) of `idx` along `line`.
fn largest_run(pts: &[(usize, [f64; 3])], idx: &[usize], line: &Line, max_gap: f64) -> Vec<usize> {
    let mut by_t: Vec<(f64, usize)> = idx.iter().map(|&k| (line.param(pts[k].1), k)).collect();
    by_t.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Vec<usize> = Vec::new();
    let mut cur: Vec<usize> = Vec::new();
    let mut prev = f64::NEG_INFINITY;
    for (t, k) in by_t {
        if t - prev > max_gap && !cur.is_empty() {
            if cur.len() > best.len() {
                best = std::mem::take(&mut cur);
            }
            cur.clear();
        }
        cur.push(k);
        prev = t;
    }
    if cur.len() > best.len() {
        best = cur;
    }
    best
}

/// A line fitted to `run` on the plane, and the members of `pool` within tolerance of it.
fn refit(
    nf: &NormalFrame,
    plane: &Plane,
    pts: &[(usize, [f64; 3])],
    run: &[usize],
    pool: &[usize],
    p: &OutlineParams,
) -> Option<(Line, Vec<usize>)> {
    let sel: Vec<[f64; 3]> = run.iter().map(|&k| pts[k].1).collect();
    let l = fit_line(&sel)?;
    let d = in_plane(plane, v(l.direction))?;
    let line = Line {
        point: l.point,
        direction: arr(d),
    };
    let inl = inliers(nf, p, pts, pool, &line);
    Some((line, largest_run(pts, &inl, &line, p.max_gap_m)))
}

/// The outline edge of `region` on `plane` nearest the pointed pixel `near_px`.
pub fn find_outline(
    nf: &NormalFrame,
    region: &Region,
    plane: &Plane,
    near_px: (i64, i64),
    p: &OutlineParams,
) -> Result<OutlineEdge, EdgeError> {
    let none = |found: usize| EdgeError::NoOutline {
        found,
        min: p.min_points,
        reach_mm: p.max_reach_m * 1000.0,
    };
    let near = on_plane(nf, plane, near_px.0 as f64, near_px.1 as f64).ok_or_else(|| none(0))?;
    let pts = samples(nf, region, plane, p);
    if pts.len() < p.min_points {
        return Err(none(pts.len()));
    }
    // Sequential RANSAC: the straight runs of the samples, largest first.
    let mut pool: Vec<usize> = (0..pts.len()).collect();
    let mut rng = crate::rng::Rng::new(&[pts.len() as u64, 0x0u64]);
    let mut runs: Vec<(Line, Vec<usize>)> = Vec::new();
    while pool.len() >= p.min_points && runs.len() < 12 {
        let mut best: Option<(Line, Vec<usize>)> = None;
        for _ in 0..400 {
            let a = pool[(rng.uniform() * pool.len() as f64) as usize % pool.len()];
            let b = pool[(rng.uniform() * pool.len() as f64) as usize % pool.len()];
            let (pa, pb) = (v(pts[a].1), v(pts[b].1));
            if (pb - pa).norm() < 0.01 {
                continue;
            }
            let Some(d) = in_plane(plane, pb - pa) else {
                continue;
            };
            let line = Line {
                point: arr(pa),
                direction: arr(d),
            };
            let inl = inliers(nf, p, &pts, &pool, &line);
            if best.as_ref().is_none_or(|b| inl.len() > b.1.len()) {
                best = Some((line, inl));
            }
        }
        let Some((line, inl)) = best else { break };
        let run = largest_run(&pts, &inl, &line, p.max_gap_m);
        if run.len() < p.min_points {
            break;
        }
        // Refit twice by total least squares on the run.
        let mut fitted = refit(nf, plane, &pts, &run, &pool, p);
        if let Some((_, r)) = &fitted {
            if r.len() >= p.min_points {
                fitted = refit(nf, plane, &pts, r, &pool, p).or(fitted);
            }
        }
        let (line, members) = fitted.unwrap_or((line, run));
        if members.len() < p.min_points {
            break;
        }
        let taken: std::collections::HashSet<usize> = inl.iter().chain(&members).copied().collect();
        pool.retain(|k| !taken.contains(k));
        runs.push((line, members));
    }
    // The run passing nearest the pointed spot (its segment, not its infinite line).
    let near_on = v(near) - v(plane.normal) * plane.dist(near);
    let seg_dist = |line: &Line, m: &[usize]| {
        let ts: Vec<f64> = m.iter().map(|&k| line.param(pts[k].1)).collect();
        let (t0, t1) = ts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        let t = line.param(arr(near_on)).clamp(t0, t1);
        (v(line.at(t)) - near_on).norm()
    };
    let (line, members) = runs
        .into_iter()
        .map(|(l, m)| (seg_dist(&l, &m), l, m))
        .filter(|(d, _, _)| *d <= p.max_reach_m)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, l, m)| (l, m))
        .ok_or_else(|| none(pts.len()))?;
    let ts: Vec<f64> = members.iter().map(|&k| line.param(pts[k].1)).collect();
    let (t0, t1) = ts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    let rms = (members
        .iter()
        .map(|&k| line.distance(pts[k].1).powi(2))
        .sum::<f64>()
        / members.len() as f64)
        .sqrt();
    // The boundary plane: contains the line and the face normal, facing out of the face.
    let n = v(plane.normal);
    let mut m = n.cross(&v(line.direction)).normalize();
    let (mut cx, mut cy, mut cz, mut c) = (0.0, 0.0, 0.0, 0usize);
    for (i, &b) in region.mask.iter().enumerate() {
        if b && nf.vertices[i][3] > 0.0 {
            let q = nf.vertices[i];
            cx += q[0] as f64;
            cy += q[1] as f64;
            cz += q[2] as f64;
            c += 1;
        }
    }
    let centroid = Vector3::new(cx, cy, cz) / c.max(1) as f64;
    if m.dot(&(centroid - v(line.point))) > 0.0 {
        m = -m;
    }
    let boundary = Plane {
        normal: arr(m),
        d: -m.dot(&v(line.point)),
    };
    Ok(OutlineEdge {
        plane: *plane,
        boundary,
        segment: super::line::ordered(&nf.k, line, t0, t1),
        points: members.iter().map(|&k| pts[k].1).collect(),
        rms_m: rms,
        candidates: pts.len(),
        pixels: members.iter().map(|&k| pts[k].0).collect(),
    })
}
