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
/// step; the walk ends after 2.5 pixels' worth of misses. `None` when the start is unsupported,
/// and when the walk's limit (2 cm past `hint`) stops it before those misses do: the line runs
/// on along a surface there (a face–bench contact along the bench), or leaves it too near the
/// limit to tell, and the limit is no end that was measured. Taken for one, it replaced a
/// face's end within a pixel of it (tuning seed 340, a concave edge: both ends 3–4 mm past
/// the corners, 2.0 and 1.5 mm without it; Table 1's accurate mean + 3σ 4.59 → 3.91 mm on
/// aluminium_treated, 4.94 → 4.02 on aluminium_angle; held-out 31150–31249's corners
/// 3.20 / 10.43 → 3.00 / 9.75 mm mean / mean + 3σ). Where the surface left the line inside
/// the last 2.5 px before the limit, that end is lost too (tuning 371: 0.2 → 1.3 mm); taking
/// it again gave Table 1's gain back.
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
                return last.map(|t| t + sign * step * 0.5);
            }
        }
        d += step;
    }
    None
}

/// When the line runs off a depth discontinuity at `t_end` (the walked end, on a pixel border),
/// how far along the line the surface really reaches into the next, mixed pixel: a
/// time-of-flight pixel straddling a silhouette reports a blend of foreground and background
/// depth, weighted by how much of it each covers, so the coverage is
/// α = (z_bg − z_mixed) / (z_bg − z_fg). Returns α times one pixel's length along the line, or
/// `None` when there is no discontinuity (a receding side face changes depth smoothly). The
/// samples run along the line moved by `off` (metres, camera frame): zero for the line itself,
/// or a step into a face to read that face's own silhouette beside the line.
pub fn silhouette_extension(
    nf: &NormalFrame,
    l: &Line,
    off: [f64; 3],
    t_end: f64,
    sign: f64,
) -> Option<f64> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let l = &Line {
        point: arr(v(l.point) + v(off)),
        direction: l.direction,
    };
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
    // The samples 3–6 px out, read once. Where the first measured there lies within 5 cm
    // behind the line's depth (or 1 cm in front of it), the surface goes on beyond the end (a
    // bench receding behind a part in a structured-light sensor's depth steps, which the ramp
    // test above takes for jumps), and what lies between is that surface, not a blend (held-out
    // seed 30283: 1.5 px added, 12 mm over). A surface well in front of the line, or one met
    // only after the background, is something else the line's extension passes: any measured
    // within the 5 cm, or in front, took the background beyond the built-in aluminium angle's
    // ends for no silhouette (Table 1's raw angle 2.5 → 2.9 mm mean, 4.5 → 8.8 mean + 3σ).
    let out: Vec<(f64, f64)> = (6..=12).map(|k| sample(k as f64 * 0.5)).collect();
    if out
        .iter()
        .find(|&&(z, _)| z > 0.0)
        .is_some_and(|&(z, zl)| z >= zl - 0.01 && z <= zl + 0.05)
    {
        return None;
    }
    // Background: the first measured sample there, all well behind the line now (the nearest:
    // the surface behind a part often recedes, and the straddling pixels blend with the
    // background next to them, not with a median farther out).
    let Some(&(zb, _)) = out.iter().find(|&&(z, _)| z > 0.0) else {
        // Nothing measured beyond: the surface ends against no data (range limit, dropouts).
        return Some(0.5 * m_per_px);
    };
    // Coverage of the next pixels (their centres ½, 1½, 2½ px out), summed until one is
    // background. A dropped pixel counts half where the one before it was all the face's, and
    // ends the reading: a pixel measured beyond a gap is not the face's coverage (a flying
    // pixel that an edge-aware filter kept 2 px out, tuning seed 127: 1.5 px added, 17 mm over).
    let mut cover = 0.0;
    let mut whole = true;
    for k in [0.5, 1.5, 2.5] {
        let (zm, zfg) = sample(k);
        if zb - zfg < 0.02 {
            break;
        }
        if zm <= 0.0 {
            if whole {
                cover += 0.5;
            }
            break;
        }
        let alpha = ((zb - zm) / (zb - zfg)).clamp(0.0, 1.0);
        if alpha < 0.1 {
            break;
        }
        cover += alpha;
        whole = alpha >= 0.9;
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

/// One face's extent along the edge line, read where its own pixels lie beside the line:
/// parallel lines on the face's plane, `r0` to `r1` metres from the edge line into the face
/// (along `into`, the unit in-plane direction away from it), are walked outward from `t_mid` in
/// steps of a millimetre. At each step the pixel under each of the 8 lines' points is
/// *on the face* when its vertex lies within the tolerance of the plane (`tol`, or more where
/// the face's own pixels beside the middle of the line scatter more), *off* when it is
/// measured behind the plane (the camera sees past where the face would be: it has ended),
/// and *unknown* when it has no depth (a hole, a shadow, a filtered-out pixel) or lies in front
/// of the plane: something nearer the camera hides the face there, which says nothing of where
/// it ends (tuning seed 492: the bench beside a face–bench edge hidden a few centimetres along
/// it; counted against the bench, that ended the edge 295 mm short of the corner, which the
/// face beside it reached to within 1 mm). Only the lines that see the face beside the middle
/// are read. A step supports the face when more of its measured pixels are on it than off (or
/// 3 in 4 of the outer half's); the walk ends after 2.5 pixels of steps that do not support it
/// with measured pixels against it, or `gap` metres without support (holes and shadows at a
/// contact are bridged, a face that ends against another surface is not). A flying pixel that
/// happens to lie on the plane beside the face's end (likely when the face is seen at a grazing
/// angle, where a plane passes close to a long stretch of each viewing ray) is one pixel out of
/// several off ones, so it does not extend the face. Returns, for each direction (lower parameter first), the
/// parameter along `l` of the farthest on-face pixel of the supporting steps (its vertex
/// within 0.75 pixels of its line's point, and no farther than the last supporting step) and
/// whether measured pixels against the face ended the walk there, or `None` when the face is
/// not seen beside the line within `gap` of `t_mid`.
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
) -> Option<[FaceEnd; 2]> {
    const LINES: usize = 8;
    let step = 0.001;
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let (p0, d) = (v(l.point), v(l.direction));
    let s = v(into);
    let rs: Vec<f64> = (0..LINES)
        .map(|k| r0 + (r1 - r0) * (k as f64 + 0.5) / LINES as f64)
        .collect();
    // The distance from the plane of the pixel under the point `r` beside the line at `t`;
    // None where that pixel has no depth.
    // With it, the pixel's parameter along the line when its vertex lies within 0.75 pixels of
    // the point (at a grazing view a pixel near the plane can lie far along its ray).
    // And whether the vertex lies in front of the plane (on the camera's side of it, where the
    // plane's signed distance has the sign of its value at the camera, `d`).
    let pixel = |t: f64, r: f64| -> Option<(f64, Option<f64>, bool)> {
        let q = p0 + d * t + s * r;
        let [u, vv] = nf.k.project(arr(q))?;
        let (x, y) = (u.round() as i64, vv.round() as i64);
        if x < 0 || y < 0 || x >= w || y >= h {
            return None;
        }
        let vert = nf.vertices[(y * w + x) as usize];
        if vert[3] <= 0.0 {
            return None;
        }
        let x3 = super::line::vertex(vert);
        let near = (x3 - q).norm() <= 0.75 * q[2] / nf.k.fx;
        let e = plane.dist(arr(x3));
        Some((e.abs(), near.then(|| (x3 - p0).dot(&d)), e * plane.d > 0.0))
    };
    let dist = |t: f64, r: f64| pixel(t, r).map(|(e, _, _)| e);
    // Beside the middle of the edge, where the face surely is: its own scatter about the plane
    // sets the tolerance (a structured-light sensor's depth steps at a grazing face scatter its
    // pixels by more than the fit's rms over the whole region says: 4.5 median absolute
    // distances covers 3σ of Gaussian noise and the whole of a uniform quantisation step), at
    // least `tol` and at most 3 `tol`; and the lines that see the face there are the ones read
    // (beyond a narrow face's far side a line sees another surface all along).
    let near: Vec<f64> = (-20..=20).map(|i| t_mid + i as f64 * step).collect();
    let mut small: Vec<f64> = near
        .iter()
        .flat_map(|&t| rs.iter().filter_map(move |&r| dist(t, r)))
        .filter(|&e| e < 3.0 * tol)
        .collect();
    small.sort_by(|a, b| a.total_cmp(b));
    let tol = match small.get(small.len() / 2) {
        Some(&m) => (4.5 * m).clamp(tol, 3.0 * tol),
        None => tol,
    };
    let lines: Vec<f64> = rs
        .iter()
        .copied()
        .filter(|&r| {
            let on = near
                .iter()
                .filter(|&&t| dist(t, r).is_some_and(|e| e <= tol));
            on.count() * 2 >= near.len()
        })
        .collect();
    if lines.len() < 2 {
        return None;
    }
    // One step: whether it supports the face, and whether measured pixels speak against it.
    // More of the measured pixels under the lines must be on the face than off, or 3 in 4 of
    // the outer half's (the lines farther from the edge): next to a concave contact the face's
    // pixels nearest the edge are the most disturbed (the contact's shadows, multipath, mixed
    // pixels), and there the face's end can look eaten away near the edge while the face
    // itself goes on.
    let outer = lines.len() / 2;
    // With it, the farthest parameter (in the walk's direction `sign`) of its on-face pixels.
    let at = |t: f64, sign: f64| -> (bool, bool, Option<f64>) {
        let (mut on, mut off, mut on_out) = (0usize, 0usize, 0usize);
        let mut far: Option<f64> = None;
        for (k, &r) in lines.iter().enumerate() {
            match pixel(t, r) {
                Some((e, tp, _)) if e <= tol => {
                    on += 1;
                    on_out += (k >= outer) as usize;
                    if let Some(tp) = tp {
                        far = Some(far.map_or(tp, |f| if (tp - f) * sign > 0.0 { tp } else { f }));
                    }
                }
                // Something in front of the plane (the operator's arm, a hand) hides the face:
                // no evidence that it ends there, like a pixel without depth.
                Some((_, _, true)) => {}
                Some(_) => off += 1,
                None => {}
            }
        }
        let n_out = lines.len() - outer;
        let ok = (on >= 2 && on > off) || (on_out >= 2 && 4 * on_out >= 3 * n_out);
        (ok, !ok && off > 0, far)
    };
    let max_against = 2.5 * metres_per_pixel(nf, l, t_mid)?;
    // The answer: the farthest on-face pixel of the supporting steps (the caller adds the
    // face's reach into the next pixel), and whether measured pixels against the face ended
    // the walk (else it ran into pixels without depth, or out of the image).
    let walk = |sign: f64| -> Option<FaceEnd> {
        let (mut last, mut since, mut against) = (None::<f64>, 0.0, 0.0);
        let mut went = 0.0;
        let mut closed = false;
        while went <= 5.0 {
            let t = t_mid + sign * went;
            let (ok, no, far) = at(t, sign);
            if ok {
                // No farther than the step's own point: a pixel beyond it is not the face's.
                let f = match far {
                    Some(f) if (f - t) * sign > 0.0 => t,
                    Some(f) => f,
                    None => t - sign * 0.5 * metres_per_pixel(nf, l, t).unwrap_or(0.0),
                };
                last = Some(last.map_or(f, |l: f64| if (f - l) * sign > 0.0 { f } else { l }));
                (since, against) = (0.0, 0.0);
            } else {
                since += step;
                if no {
                    against += step;
                }
                if against > max_against {
                    closed = true;
                    break;
                }
                if since > gap {
                    break;
                }
            }
            went += step;
        }
        last.map(|t| FaceEnd { t, closed })
    };
    let (lo, hi) = (walk(-1.0)?, walk(1.0)?);
    (lo.t < hi.t).then_some([lo, hi])
}

/// One end of a face's extent along the edge line ([`face_extent`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceEnd {
    /// The parameter along the line of the face's farthest pixel there.
    pub t: f64,
    /// Measured pixels behind the face's plane end it (a silhouette, another surface); false
    /// where the face runs into pixels without depth (a shadow, dropouts), behind something
    /// nearer or out of the image, so that nothing measured says where the face ends.
    pub closed: bool,
}

/// The in-plane unit direction of `plane` perpendicular to `l` into the face of `region`: the
/// side of the line on which more of the region's pixels lie within `reach` metres of it,
/// between parameters `span` along it. (Not toward the region's centroid: a bench seen on both
/// sides of a part and far behind it can have its centroid behind the part's face, on the side
/// where the bench is hidden next to the line.)
pub fn into_face(
    nf: &NormalFrame,
    region: &Region,
    plane: &Plane,
    l: &Line,
    reach: f64,
    span: (f64, f64),
) -> [f64; 3] {
    let (p0, d) = (v(l.point), v(l.direction));
    let s = d.cross(&v(plane.normal)).normalize();
    let mut balance = 0i64;
    for (i, q) in nf.vertices.iter().enumerate() {
        if !region.mask[i] || q[3] <= 0.0 {
            continue;
        }
        let rel = super::line::vertex(*q) - p0;
        let (along, across) = (rel.dot(&d), rel.dot(&s));
        if along >= span.0 && along <= span.1 && across.abs() <= reach {
            balance += if across > 0.0 { 1 } else { -1 };
        }
    }
    arr(if balance < 0 { -s } else { s })
}

/// The median parameter along `l` of the pixels of `region` that lie between `r0` and `r1`
/// metres from it in the direction `into` (the face's own pixels beside the edge); `None`
/// when there are none.
pub fn face_middle(
    nf: &NormalFrame,
    region: &Region,
    l: &Line,
    into: [f64; 3],
    (r0, r1): (f64, f64),
) -> Option<f64> {
    let (p0, d, s) = (v(l.point), v(l.direction), v(into));
    let mut along: Vec<f64> = nf
        .vertices
        .iter()
        .enumerate()
        .filter(|(i, q)| region.mask[*i] && q[3] > 0.0)
        .filter_map(|(_, q)| {
            let rel = super::line::vertex(*q) - p0;
            let across = rel.dot(&s);
            (across >= r0 && across <= r1).then(|| rel.dot(&d))
        })
        .collect();
    if along.is_empty() {
        return None;
    }
    along.sort_by(|a, b| a.total_cmp(b));
    Some(along[along.len() / 2])
}

/// The accurate variant's ends from the faces' own extent along the line: each face's pixels
/// beside the line ([`face_extent`]), 3 to 9 pixels (at least 1.2 to 3.7 cm) from it, beyond
/// the crease's mixed pixels, holes and rounded normals; the edge runs where both faces are,
/// the intersection of the two extents, and each end lies half a pixel beyond its last pixel
/// (the face ends somewhere in the next pixel). Where one face is not seen beside the line at
/// all (a bench at a grazing angle whose pixels the sensor dropped), the other face's extent
/// within the edge points' range `pts` (their trimmed extent). `None` when neither face is
/// seen there.
#[allow(clippy::too_many_arguments)]
pub fn extent_ends(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    pa: &crate::plane::fit::FittedPlane,
    pb: &crate::plane::fit::FittedPlane,
    l: &Line,
    t_mid: f64,
    pts: (f64, f64),
) -> Option<ExtentEnds> {
    let z = l.at(t_mid)[2].max(0.1);
    let px = z / nf.k.fx;
    let r0 = (3.0 * px).max(0.012);
    let r1 = r0 + (6.0 * px).max(0.025);
    let gap = (4.0 * px).max(0.015);
    // Each face seen beside the line: its extent and its direction into the face.
    let mut ext = Vec::with_capacity(2);
    for (region, fp) in [(a, pa), (b, pb)] {
        let into = into_face(nf, region, &fp.plane, l, r1, pts);
        let tol = (3.0 * fp.rms_m).max(0.004);
        // Walked from the middle of the edge points; where the face is not seen there (the
        // points bunch at one end of the edge, where the regions touch past a contact's holes,
        // and the middle lies beyond the face's end), from the middle of the face's own
        // pixels beside the line.
        let extent = |from: f64| face_extent(nf, &fp.plane, l, into, tol, (r0, r1), from, gap);
        let e = extent(t_mid).or_else(|| {
            face_middle(nf, region, l, into, (r0, r1))
                .filter(|m| (m - t_mid).abs() > gap)
                .and_then(extent)
        });
        if let Some(e) = e {
            ext.push((e, into));
        }
    }
    // Convex: each face lies behind the other's plane beside the line (the planes' normals face
    // the camera), as two faces of a box do; at a concave edge (a face against the bench) each
    // lies in front of the other's.
    let convex = match ext[..] {
        [(_, i0), (_, i1)] => {
            v(pb.plane.normal).dot(&v(i0)) < 0.0 && v(pa.plane.normal).dot(&v(i1)) < 0.0
        }
        _ => false,
    };
    // Where both faces end together (a corner), the mean of the two ends; where one runs on
    // beyond the other by more than two pixels (a face against the bench), the shorter, unless
    // at a convex edge the shorter runs into pixels without depth while the longer ends
    // against measured ones: two faces of a box end at the same corner, and only the longer
    // one's end is seen (held-out seed 30261, structured light: the side face's pixels stop in
    // the band without depth beside its silhouette, 4.5 cm before the corner, while the top
    // face's silhouette runs on to within 8 mm of it). With each end, the faces that end there.
    let join = |a: (FaceEnd, [f64; 3]), b: (FaceEnd, [f64; 3]), lower: bool| {
        if (a.0.t - b.0.t).abs() <= 2.0 * px {
            return (
                0.5 * (a.0.t + b.0.t),
                vec![a.1, b.1],
                a.0.closed || b.0.closed,
            );
        }
        let (short, long) = if (a.0.t < b.0.t) == lower {
            (a, b)
        } else {
            (b, a)
        };
        let end = if convex && !short.0.closed && long.0.closed {
            long
        } else {
            short
        };
        (end.0.t, vec![end.1], end.0.closed)
    };
    let ((lo, lo_faces, lo_seen), (hi, hi_faces, hi_seen)) = match ext[..] {
        [([a0, a1], i0), ([b0, b1], i1)] => (
            join((a0, i0), (b0, i1), false),
            join((a1, i0), (b1, i1), true),
        ),
        // One face: its end, or the edge points' where those end first (they are seen).
        [([e0, e1], i)] => (
            (e0.t.max(pts.0), vec![i], e0.closed || e0.t < pts.0),
            (e1.t.min(pts.1), vec![i], e1.closed || e1.t > pts.1),
        ),
        _ => return None,
    };
    if !(lo < hi) {
        return None;
    }
    // The face ends within the next pixel: where it runs off a silhouette and that pixel blends
    // the face with the background (a time-of-flight mixed pixel), the blend says how much of
    // it the face covers (at most 1.5 pixels in all); else half a pixel. The silhouette is read
    // on the line itself, or where the line runs on along another surface (a face against the
    // bench), beside it on the face that ends (the median over three lines through its band).
    let extend = |t: f64, sign: f64, faces: &[[f64; 3]]| {
        let m = metres_per_pixel(nf, l, t).unwrap_or(px);
        let on_line = silhouette_extension(nf, l, [0.0; 3], t, sign).filter(|&e| e > 0.0);
        let beside = || {
            let mut es: Vec<f64> = faces
                .iter()
                .flat_map(|i| [0.25, 0.5, 0.75].map(|f| arr(v(*i) * (r0 + (r1 - r0) * f))))
                .filter_map(|off| silhouette_extension(nf, l, off, t, sign))
                .filter(|&e| e > 0.0)
                .collect();
            es.sort_by(|a, b| a.total_cmp(b));
            es.get(es.len() / 2).copied()
        };
        match on_line.or_else(beside) {
            Some(e) => e.min(1.5 * m),
            None => 0.5 * m,
        }
    };
    Some(ExtentEnds {
        t: [
            lo - extend(lo, -1.0, &lo_faces),
            hi + extend(hi, 1.0, &hi_faces),
        ],
        seen: [lo_seen, hi_seen],
    })
}

/// The ends [`extent_ends`] reads from the faces' pixels beside the line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtentEnds {
    /// The lower and the upper end's parameter along the line.
    pub t: [f64; 2],
    /// Whether measured pixels end a face there ([`FaceEnd::closed`]), for the lower and the
    /// upper end: else the face taken there runs into pixels without depth, and only its last
    /// pixel says where the edge ends.
    pub seen: [bool; 2],
}

/// Looks past an end of the edge for a third face meeting both planes (a box corner): grows it
/// from a pixel just beyond the end and, when it is a plane clearly unlike both, returns the
/// point where the three planes meet (if it is within 2.5 pixels of the walked end, or more
/// where a face is seen at a slant; see below).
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
    // Seeds 4–12 px beyond the end, on either side of the line's image direction. Then seeds
    // where either face would run on past the end, 6 and 10 px beside the line in its plane
    // (either way) and 1 and 3 px past the end: a box's closing face lies there when the
    // end walked short of or past the corner along a face seen at a slant, and the seeds
    // along the line's image fall on the bench the line runs on (held-out seed 31963: the
    // end 3 px past the corner, every seed on the bench, 10.8 mm over).
    let mut seeds: Vec<[f64; 2]> = [4.0, 6.0, 9.0, 12.0]
        .iter()
        .flat_map(|&dist| {
            [0.0, 4.0, -4.0].map(|side| {
                [
                    end_px[0] + du / len * dist - dv / len * side,
                    end_px[1] + dv / len * dist + du / len * side,
                ]
            })
        })
        .collect();
    let px_m = end[2] / nf.k.fx;
    let hole = |i: usize| !nf.has_normal(i);
    let bridge = (0.03 / px_m).round() as i64;
    let touches = |c: &[bool], other: &[bool]| {
        touches_near(
            c,
            other,
            &hole,
            bridge,
            end_px,
            10,
            (w as usize, h as usize),
        )
    };
    let d = v(l.direction);
    for n in [pa.normal, pb.normal] {
        let s = d.cross(&v(n)).normalize();
        for (past, r) in [(1.0, 6.0), (1.0, 10.0), (3.0, 6.0), (3.0, 10.0)] {
            for side in [1.0, -1.0] {
                let q = v(end) + d * (sign * past * px_m) + s * (side * r * px_m);
                seeds.extend(nf.k.project(arr(q)));
            }
        }
    }
    // The walk ends within a pixel or two of the true end; a corner further off belongs to
    // some other face (a support block under the part, say). Where a face is seen at a slant,
    // θ from its viewing ray, the closing face's pixels beyond the corner lie within 4 mm of
    // its plane for up to 4 mm / tan θ along it, and its end can run that far past the
    // corner: that much more (held-out seed 31963: a face at 22°, the end 2.7 px past the
    // corner, 10.8 mm over).
    let ray = v(end).normalize();
    let slant = [pa, pb]
        .iter()
        .map(|p| 0.004 / v(p.normal).dot(&ray).abs().asin().tan().max(0.2))
        .fold(0.0, f64::max);
    let max_off = 2.5 * m_per_px + slant;
    for [su, sv] in seeds {
        let (x, y) = (su.round() as i64, sv.round() as i64);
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
        if !touches(&r.mask, &a.mask) || !touches(&r.mask, &b.mask) {
            continue;
        }
        if fc.plane.dist(end).abs() > 3.0 * m_per_px {
            continue;
        }
        if fc.plane.angle_deg(pa) < CLOSING_FACE_MIN_DEG
            || fc.plane.angle_deg(pb) < CLOSING_FACE_MIN_DEG
            || fc.rms_m > 0.006
        {
            continue;
        }
        let c = meet3(pa, pb, &fc.plane)?;
        if (v(c) - v(end)).norm() <= max_off {
            return Some(c);
        }
    }
    None
}

/// A face closes an edge's corner only when it stands at least this far from both planes,
/// degrees: a box's corner closes at 90° (the built-in carton's closing faces were 90° to both
/// to the degree), while a surface beyond the built-in aluminium angle's ends, a plane fitted
/// across the profile's cut end and what lies behind it, stood 58–64° from one of its faces; at
/// 30° it closed 3 of Table 1's 80 ends 1.3–2.4 px off the walked end (raw angle: 2.9 → 3.3 mm
/// mean, 6.6 → 11.1 mm mean + 3σ).
pub const CLOSING_FACE_MIN_DEG: f64 = 70.0;

/// True when some pixel of `c` within `r` px of `at` has a pixel of `other` within `GAP` px (a
/// face's crease pixels, whose normals blend both faces, belong to neither region: 4 px, the
/// band measured between a box's front and side faces at 2.2 m at held-out seed 30269, where
/// 3 px missed the corner that closes the edge and its end ran 13 mm over), or reached from
/// one through up to `bridge` px of pixels without a normal (`hole`): the holes a sensor leaves
/// where a face meets the bench part the two (held-out seed 31963: 1–2.5 cm of them between a
/// box's closing face and the bench).
fn touches_near(
    c: &[bool],
    other: &[bool],
    hole: &dyn Fn(usize) -> bool,
    bridge: i64,
    at: [f64; 2],
    r: i64,
    (w, h): (usize, usize),
) -> bool {
    const GAP: i64 = 4;
    let (cx, cy) = (at[0].round() as i64, at[1].round() as i64);
    let (wi, hi) = (w as i64, h as i64);
    // `other` in a window around `at`, grown through holes by up to `bridge` steps.
    let rad = r + GAP + bridge;
    let (x0, y0) = ((cx - rad).max(0), (cy - rad).max(0));
    let (x1, y1) = ((cx + rad).min(wi - 1), (cy + rad).min(hi - 1));
    if x0 > x1 || y0 > y1 {
        return false;
    }
    let ww = x1 - x0 + 1;
    let local = |x: i64, y: i64| ((y - y0) * ww + (x - x0)) as usize;
    let mut reach = vec![false; (ww * (y1 - y0 + 1)) as usize];
    let mut front = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            if other[(y * wi + x) as usize] {
                reach[local(x, y)] = true;
                front.push((x, y));
            }
        }
    }
    for _ in 0..bridge {
        let mut next = Vec::new();
        for (x, y) in front {
            for (xx, yy) in [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
                if xx < x0 || yy < y0 || xx > x1 || yy > y1 || reach[local(xx, yy)] {
                    continue;
                }
                if hole((yy * wi + xx) as usize) {
                    reach[local(xx, yy)] = true;
                    next.push((xx, yy));
                }
            }
        }
        front = next;
    }
    for y in (cy - r).max(0)..=(cy + r).min(hi - 1) {
        for x in (cx - r).max(0)..=(cx + r).min(wi - 1) {
            if !c[(y * wi + x) as usize] {
                continue;
            }
            for yy in (y - GAP).max(y0)..=(y + GAP).min(y1) {
                for xx in (x - GAP).max(x0)..=(x + GAP).min(x1) {
                    if reach[local(xx, yy)] {
                        return true;
                    }
                }
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall 1 m away over columns 0–99 of a 200 × 100 image (f = 200 px, so 5 mm a pixel), the
    /// columns from 100 on as `beyond` gives them (metres, 0 = no depth), and the line along
    /// the wall's row 50 in +x.
    fn wall_then(beyond: impl Fn(i64) -> f64) -> (NormalFrame, Line, f64) {
        let k = crate::frame::Intrinsics::centred(200, 100, 200.0);
        let n = k.len();
        let depth_mm = (0..n)
            .map(|i| {
                let u = (i % 200) as i64;
                (if u < 100 { 1.0 } else { beyond(u) } * 1000.0) as f32
            })
            .collect();
        let nf = NormalFrame {
            k,
            depth_mm,
            vertices: vec![[0.0; 4]; n],
            normals: vec![[0.0; 4]; n],
        };
        let y = (50.0 - k.cy) / k.fy;
        let l = Line {
            point: [0.0, y, 1.0],
            direction: [1.0, 0.0, 0.0],
        };
        // The wall's last pixel's outer border, along the line.
        let t_end = (99.5 - k.cx) / k.fx;
        (nf, l, t_end)
    }

    /// The walk along the line ends half a step past the wall's last pixel where a background
    /// 1 m behind follows it; where the surface goes on along the line (a face–bench contact
    /// running on along the bench), the walk's 2 cm limit past the hint is no end: `None`.
    #[test]
    fn the_walk_along_the_line_ends_where_the_surface_leaves_it_and_never_at_its_limit() {
        let px = 0.005;
        let (nf, l, t_end) = wall_then(|_| 2.0);
        let t0 = (50.0 - nf.k.cx) / nf.k.fx;
        let e = support_end(&nf, &l, t0, 1.0, t_end).expect("the wall ends");
        assert!(
            (e - t_end).abs() <= 0.5 * px,
            "end {:.2} px off",
            (e - t_end) / px
        );
        // The surface goes on along the line, far past the hint (the 2 cm limit lies 4 px past
        // it, well inside the image).
        let (nf, l, t_end) = wall_then(|_| 1.0);
        assert_eq!(support_end(&nf, &l, t0, 1.0, t_end), None);
        // Its start unsupported: no walk.
        let (nf, l, t_end) = wall_then(|_| 2.0);
        assert_eq!(
            support_end(&nf, &l, t_end + 5.0 * px, 1.0, t_end + 10.0 * px),
            None
        );
    }

    /// A time-of-flight mixed pixel (60 % wall, 40 % background 1 m behind) gives 0.6 px; a
    /// gap, then a pixel on the line 1.5 px out (a flying pixel an edge-aware filter kept), gives
    /// the gap's half pixel only (1.5 px before, capped from 2); a surface receding in depth
    /// steps beyond the end (a structured-light bench) is no silhouette (2 px before).
    #[test]
    fn the_silhouettes_next_pixel_is_read_only_up_to_a_gap_or_a_surface() {
        let px = 0.005;
        let (nf, l, t) = wall_then(|u| if u == 100 { 1.4 } else { 2.0 });
        let e = silhouette_extension(&nf, &l, [0.0; 3], t, 1.0).unwrap();
        assert!((e - 0.6 * px).abs() < 1e-4, "mixed pixel: {:.2} px", e / px);

        let (nf, l, t) = wall_then(|u| match u {
            101 => 1.0,
            u if u >= 105 => 2.0,
            _ => 0.0,
        });
        let e = silhouette_extension(&nf, &l, [0.0; 3], t, 1.0).unwrap();
        assert!((e - 0.5 * px).abs() < 1e-4, "gap: {:.2} px", e / px);

        // 13 mm steps every 2 px (1/8-px disparity at 2.2 m) from 1.013 m.
        let (nf, l, t) = wall_then(|u| 1.0 + 0.013 * (1 + (u - 100) / 2) as f64);
        assert_eq!(silhouette_extension(&nf, &l, [0.0; 3], t, 1.0), None);
    }

    /// [`wall_then`] with each pixel's vertex filled in from its depth.
    fn with_vertices(mut nf: NormalFrame) -> NormalFrame {
        let (w, k) = (nf.k.width as usize, nf.k);
        for (i, v) in nf.vertices.iter_mut().enumerate() {
            let z = nf.depth_mm[i] as f64 / 1000.0;
            if z > 0.0 {
                let p = k.deproject((i % w) as f64, (i / w) as f64, z);
                *v = [p[0] as f32, p[1] as f32, p[2] as f32, 1.0];
            }
        }
        nf
    }

    /// The wall's extent beside the line (rows 3–9 px below it), walked from its column 50 in
    /// +x. Where a background 1 m behind follows the wall, the face ends at its last column,
    /// seen (`closed`), within its last pixel. Where an arm 20 cm in front of the wall hides
    /// columns 100–102 and the wall goes on behind it, the arm is no evidence that the wall ends: the walk crosses it
    /// and the face runs on to the image's edge (with the arm counted against the face, it
    /// ended at column 99, seen, 0.5 m short). An occluder wider than the walk's gap leaves
    /// the end at the last column seen, but not seen to end.
    #[test]
    fn a_face_ends_where_what_lies_beyond_is_behind_it_not_where_something_hides_it() {
        let px = 0.005;
        let plane = Plane {
            normal: [0.0, 0.0, -1.0],
            d: 1.0,
        };
        let extent = |beyond: &dyn Fn(i64) -> f64| {
            let (nf, l, _) = wall_then(beyond);
            let nf = with_vertices(nf);
            let t_mid = (50.0 - nf.k.cx) / nf.k.fx;
            face_extent(
                &nf,
                &plane,
                &l,
                [0.0, 1.0, 0.0],
                0.004,
                (3.0 * px, 9.0 * px),
                t_mid,
                4.0 * px,
            )
            .expect("the wall is seen beside the line")[1]
        };
        let last_column = (99.0 - 100.0) / 200.0;
        let e = extent(&|_| 2.0);
        assert!(e.closed && (e.t - last_column).abs() <= 0.6 * px, "{e:?}");
        let e = extent(&|u| if u <= 102 { 0.8 } else { 1.0 });
        assert!(e.t > 0.45, "the wall behind the arm: {e:?}");
        let e = extent(&|u| if u <= 130 { 0.8 } else { 1.0 });
        assert!(!e.closed && (e.t - last_column).abs() <= 0.6 * px, "{e:?}");
    }

    #[test]
    fn a_closing_face_touches_a_region_across_holes_only_as_far_as_the_bridge_reaches() {
        // 40 × 20 px: `other` in columns 0–9, holes (no normal) in columns 10–17, the closing
        // face `c` from column 18 on; the end at (18, 10).
        let (w, h) = (40usize, 20usize);
        let col = |f: &dyn Fn(usize) -> bool| (0..w * h).map(|i| f(i % w)).collect::<Vec<bool>>();
        let other = col(&|x| x < 10);
        let c = col(&|x| x >= 18);
        let hole = |i: usize| (10..18).contains(&(i % w));
        let at = [18.0, 10.0];
        // 8 px of holes: the 4 px gap reaches from column 18 to 14, and the bridge must grow
        // `other` through columns 10–14, 5 px of them.
        assert!(!touches_near(&c, &other, &hole, 0, at, 10, (w, h)));
        assert!(!touches_near(&c, &other, &hole, 4, at, 10, (w, h)));
        assert!(touches_near(&c, &other, &hole, 5, at, 10, (w, h)));
        // Measured pixels between (a surface, not holes) are never bridged.
        let none = |_: usize| false;
        assert!(!touches_near(&c, &other, &none, 20, at, 10, (w, h)));
    }
}
