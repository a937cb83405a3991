//! At a concave crease (an inside corner) a time-of-flight camera's light bounces between the
//! faces (multipath) and measures both too far away near the crease, which tilts both planes and
//! moves their intersection away from the camera. The planes are refitted without that band.

use super::line::{arr, intersect, v, vertex};
use super::EdgeParams;
use crate::plane::fit::{fit, FittedPlane};
use crate::plane::{NormalFrame, Region};
use nalgebra::Vector3;

/// Centroid of the valid vertices of `mask`.
pub fn centroid(nf: &NormalFrame, mask: &[bool]) -> Option<[f64; 3]> {
    let (mut c, mut n) = (Vector3::zeros(), 0usize);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        if nf.vertices[i][3] > 0.0 {
            c += vertex(nf.vertices[i]);
            n += 1;
        }
    }
    (n > 0).then(|| arr(c / n as f64))
}

/// At a concave crease (each face in front of the other's plane, as seen from the camera), the
/// planes refitted without the points within `crease_exclusion_m` of their intersection line;
/// `None` at a convex edge, or when too few points would remain.
pub fn refit(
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
    let l = intersect(&fa.plane, &fb.plane, arr((v(ca) + v(cb)) / 2.0))?;
    let r2 = p.crease_exclusion_m.powi(2);
    let away = |m: &[bool]| -> Vec<bool> {
        m.iter()
            .enumerate()
            .map(|(i, &on)| {
                on && {
                    let c = (vertex(nf.vertices[i]) - v(l.point)).cross(&v(l.direction));
                    c.dot(&c) > r2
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
