//! The ends of the accurate variant's line: walk it while the observed surface lies on it,
//! then snap to the corner of a third face that closes the edge, or add the sub-pixel coverage
//! of the mixed pixel where the line runs off a silhouette.

use super::line::{arr, v};
use super::{EdgeParams, Line};
use crate::plane::{NormalFrame, Plane, Region};
use nalgebra::{Matrix3, Vector3};

/// The point where three planes meet; `None` when they do not meet in one point.
pub fn meet3(a: &Plane, b: &Plane, c: &Plane) -> Option<[f64; 3]> {
    let m = Matrix3::from_rows(&[
        v(a.normal).transpose(),
        v(b.normal).transpose(),
        v(c.normal).transpose(),
    ]);
    m.lu()
        .solve(&Vector3::new(-a.d, -b.d, -c.d))
        .filter(|x| x.iter().all(|c| c.is_finite()))
        .map(arr)
}

/// Where the observed surface stops lying on the line, walking from `t0` in direction `sign`:
/// the last line point whose nearest pixel's depth is within max(4 mm, 3σ) of it, plus half a
/// step; the walk ends after 2.5 pixels' worth of misses. `None` when the start is unsupported.
pub fn support_end(nf: &NormalFrame, l: &Line, t0: f64, sign: f64, hint: f64) -> Option<f64> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let step = 0.0005;
    let supported = |t: f64| -> bool {
        let q = l.at(t);
        let Some([u, v]) = nf.k.project(q) else {
            return false;
        };
        let (x, y) = (u.round() as i64, v.round() as i64);
        if x < 0 || y < 0 || x >= w || y >= h {
            return false;
        }
        let z = nf.depth_mm[(y * w + x) as usize] as f64 / 1000.0;
        let tol = (3.0 * crate::sensor::axial_sigma_mm(q[2], 0.0) / 1000.0).max(0.004);
        z > 0.0 && (z - q[2]).abs() <= tol
    };
    let px_m = l.at(t0)[2] / nf.k.fx;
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
pub fn silhouette_extension(nf: &NormalFrame, l: &Line, t_end: f64, sign: f64) -> Option<f64> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let e = l.at(t_end);
    let pe = nf.k.project(e)?;
    let p2 = nf.k.project(l.at(t_end + sign * 0.001))?;
    let px_per_m = ((p2[0] - pe[0]).powi(2) + (p2[1] - pe[1]).powi(2)).sqrt() / 0.001;
    if px_per_m < 1e-6 {
        return None;
    }
    let m_per_px = 1.0 / px_per_m;
    let sample = |k: f64| -> (f64, f64) {
        let q = l.at(t_end + sign * k * m_per_px);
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

/// Metres along `l` per pixel in the image near parameter `t`.
pub fn metres_per_pixel(nf: &NormalFrame, l: &Line, t: f64) -> Option<f64> {
    let a = nf.k.project(l.at(t))?;
    let b = nf.k.project(l.at(t + 0.001))?;
    let px = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt() / 0.001;
    (px > 1e-6).then(|| 1.0 / px)
}

/// One face's extent along the edge line: the parameters (along `l`) of its own points next to
/// the line — valid vertices within `tol` of the face's plane, between `r0` and `r1` metres from
/// the line into the face (along `into`, the unit in-plane direction away from the line) — as
/// the contiguous run of them around `t_mid` (gaps up to `gap` metres are bridged: holes and
/// shadows at a contact). Returns the extreme parameters of the run.
#[allow(clippy::too_many_arguments)]
pub fn face_extent(
    nf: &NormalFrame,
    plane: &Plane,
    l: &Line,
    into: [f64; 3],
    tol: f64,
    (r0, r1): (f64, f64),
    t_mid: f64,
    gap: f64,
) -> Option<(f64, f64)> {
    let (w, h) = (nf.k.width as usize, nf.k.height as usize);
    let (p0, d, s) = (v(l.point), v(l.direction), v(into));
    let mut ts: Vec<f64> = Vec::new();
    for (i, q) in nf.vertices.iter().enumerate() {
        if q[3] <= 0.0 {
            continue;
        }
        let x = super::line::vertex(*q);
        let rel = x - p0;
        let across = rel.dot(&s);
        if across < r0 || across > r1 {
            continue;
        }
        if plane.dist(arr(x)).abs() > tol {
            continue;
        }
        let _ = (i, w, h);
        ts.push(rel.dot(&d));
    }
    if ts.len() < 5 {
        return None;
    }
    ts.sort_by(|a, b| a.total_cmp(b));
    // The run around t_mid: from the point nearest to it, outward while the gaps stay small.
    let start = match ts.binary_search_by(|t| t.total_cmp(&t_mid)) {
        Ok(i) | Err(i) => i.min(ts.len() - 1),
    };
    let (mut lo, mut hi) = (start, start);
    while lo > 0 && ts[lo] - ts[lo - 1] <= gap {
        lo -= 1;
    }
    while hi + 1 < ts.len() && ts[hi + 1] - ts[hi] <= gap {
        hi += 1;
    }
    Some((ts[lo], ts[hi]))
}

/// The in-plane unit direction of `plane` perpendicular to `l` pointing toward `toward` (a point
/// of the face, e.g. its region's centroid).
pub fn into_face(plane: &Plane, l: &Line, toward: [f64; 3]) -> [f64; 3] {
    let s = v(l.direction).cross(&v(plane.normal)).normalize();
    let s = if (v(toward) - v(l.point)).dot(&s) < 0.0 {
        -s
    } else {
        s
    };
    arr(s)
}

/// The accurate variant's ends from the faces' own extent along the line: each face's points
/// next to the line ([`face_extent`]), 3 to 9 pixels (at least 1.2 to 3.7 cm) from it, beyond
/// the crease's mixed pixels, holes and rounded normals; the edge runs where both faces are,
/// the intersection of the two extents, and each end lies half a pixel beyond its last point
/// (the face ends somewhere in the next pixel). `None` when a face shows no points there.
#[allow(clippy::too_many_arguments)]
pub fn extent_ends(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    pa: &crate::plane::fit::FittedPlane,
    pb: &crate::plane::fit::FittedPlane,
    l: &Line,
    t_mid: f64,
) -> Option<(f64, f64)> {
    let z = l.at(t_mid)[2].max(0.1);
    let px = z / nf.k.fx;
    let r0 = (3.0 * px).max(0.012);
    let r1 = r0 + (6.0 * px).max(0.025);
    let gap = (4.0 * px).max(0.015);
    let mut ext = Vec::with_capacity(2);
    for (region, fp) in [(a, pa), (b, pb)] {
        let c = super::crease::centroid(nf, &region.mask)?;
        let into = into_face(&fp.plane, l, c);
        let tol = (3.0 * fp.rms_m).max(0.004);
        ext.push(face_extent(
            nf,
            &fp.plane,
            l,
            into,
            tol,
            (r0, r1),
            t_mid,
            gap,
        )?);
    }
    // Where both faces end together (a corner), the mean of the two ends; where one runs on
    // beyond the other by more than two pixels (a face against the bench), the shorter.
    let join = |a: f64, b: f64, shorter: f64| {
        if (a - b).abs() > 2.0 * px {
            shorter
        } else {
            0.5 * (a + b)
        }
    };
    let lo = join(ext[0].0, ext[1].0, ext[0].0.max(ext[1].0));
    let hi = join(ext[0].1, ext[1].1, ext[0].1.min(ext[1].1));
    if !(lo < hi) {
        return None;
    }
    // The face ends within the next pixel: where it runs off a silhouette and that pixel blends
    // the face with the background (a time-of-flight mixed pixel), the blend says how much of
    // it the face covers (at most 1.5 pixels in all); else half a pixel.
    let extend = |t: f64, sign: f64| {
        let m = metres_per_pixel(nf, l, t).unwrap_or(px);
        match silhouette_extension(nf, l, t, sign) {
            Some(e) if e > 0.0 => e.min(1.5 * m),
            _ => 0.5 * m,
        }
    };
    Some((lo - extend(lo, -1.0), hi + extend(hi, 1.0)))
}

/// Looks past an end of the edge for a third face meeting both planes (a box corner): grows it
/// from a pixel just beyond the end and, when it is a plane clearly unlike both, returns the
/// point where the three planes meet (if it is within 2.5 pixels of the walked end).
#[allow(clippy::too_many_arguments)]
pub fn third_plane_corner(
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
    let end = l.at(t_end);
    let end_px = nf.k.project(end)?;
    let beyond = nf.k.project(l.at(t_end + sign * 0.01))?;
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
    // Regions already grown and turned down: a seed inside one grows the same face again.
    let mut tried: Vec<Vec<bool>> = Vec::new();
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
            // Within 2 px of a region turned down (its rim's pixels are not in its mask).
            let near_tried = |m: &Vec<bool>| {
                (-2..=2i64).any(|dy| {
                    (-2..=2i64).any(|dx| {
                        let (xx, yy) = (x + dx, y + dy);
                        xx >= 0 && yy >= 0 && xx < w && yy < h && m[(yy * w + xx) as usize]
                    })
                })
            };
            if tried.iter().any(near_tried) {
                continue;
            }
            let Ok(r) = crate::plane::grow_parallel(nf, x, y, &gp, None) else {
                continue;
            };
            tried.push(r.mask.clone());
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
            let c = meet3(pa, pb, &fc.plane)?;
            // The walk ends within a pixel or two of the true end; a corner further off belongs
            // to some other face (a support block under the part, say).
            if (super::line::v(c) - super::line::v(end)).norm() <= 2.5 * m_per_px {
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
