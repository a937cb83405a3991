//! Ray–primitive intersection for the depth renderer: planes, oriented boxes, capsules, spheres,
//! ellipsoids. Rays start at the camera centre; `t` is the optical-axis depth when `dir.z == 1`.

use glam::{DMat3, DVec3};

/// A hit: ray parameter and unit surface normal (facing the ray's origin side).
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f64,
    pub normal: DVec3,
}

/// Shapes the renderer knows, all in the camera frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Infinite plane `n·p + d = 0`.
    Plane { n: DVec3, d: f64 },
    /// Oriented box: centre, rotation (columns = local axes), half extents.
    Box { c: DVec3, r: DMat3, h: DVec3 },
    /// Capsule between `a` and `b` with radius `r`.
    Capsule { a: DVec3, b: DVec3, r: f64 },
    /// Sphere.
    Sphere { c: DVec3, r: f64 },
    /// Ellipsoid: centre, rotation (columns = local axes), semi-axes.
    Ellipsoid { c: DVec3, r: DMat3, s: DVec3 },
}

fn face_origin(n: DVec3, dir: DVec3) -> DVec3 {
    if n.dot(dir) > 0.0 {
        -n
    } else {
        n
    }
}

impl Shape {
    /// Nearest intersection of the ray `o + t·dir` with `t > tmin`.
    pub fn intersect(&self, o: DVec3, dir: DVec3, tmin: f64) -> Option<Hit> {
        match *self {
            Shape::Plane { n, d } => {
                let den = n.dot(dir);
                if den.abs() < 1e-12 {
                    return None;
                }
                let t = -(n.dot(o) + d) / den;
                (t > tmin).then(|| Hit {
                    t,
                    normal: face_origin(n, dir),
                })
            }
            Shape::Box { c, r, h } => {
                let lo = r.transpose() * (o - c);
                let ld = r.transpose() * dir;
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                let mut axis0 = 0usize;
                let mut axis1 = 0usize;
                for k in 0..3 {
                    if ld[k].abs() < 1e-15 {
                        if lo[k].abs() > h[k] {
                            return None;
                        }
                        continue;
                    }
                    let inv = 1.0 / ld[k];
                    let (mut a, mut b) = ((-h[k] - lo[k]) * inv, (h[k] - lo[k]) * inv);
                    if a > b {
                        std::mem::swap(&mut a, &mut b);
                    }
                    if a > t0 {
                        t0 = a;
                        axis0 = k;
                    }
                    if b < t1 {
                        t1 = b;
                        axis1 = k;
                    }
                }
                if t0 > t1 {
                    return None;
                }
                let (t, k) = if t0 > tmin {
                    (t0, axis0)
                } else if t1 > tmin {
                    (t1, axis1)
                } else {
                    return None;
                };
                let n = r.col(k);
                Some(Hit {
                    t,
                    normal: face_origin(n, dir),
                })
            }
            Shape::Sphere { c, r } => sphere_hit(o - c, dir, r, tmin).map(|(t, p)| Hit {
                t,
                normal: p.normalize(),
            }),
            Shape::Ellipsoid { c, r, s } => {
                let lo = (r.transpose() * (o - c)) / s;
                let ld = (r.transpose() * dir) / s;
                let (t, p) = sphere_hit(lo, ld, 1.0, tmin)?;
                let n = r * (p / s);
                Some(Hit {
                    t,
                    normal: face_origin(n.normalize(), dir),
                })
            }
            Shape::Capsule { a, b, r } => capsule_hit(o, dir, a, b, r, tmin),
        }
    }

    /// A bounding sphere (centre, radius); `None` for unbounded shapes.
    pub fn bounds(&self) -> Option<(DVec3, f64)> {
        match *self {
            Shape::Plane { .. } => None,
            Shape::Box { c, h, .. } => Some((c, h.length())),
            Shape::Capsule { a, b, r } => Some(((a + b) * 0.5, (b - a).length() * 0.5 + r)),
            Shape::Sphere { c, r } => Some((c, r)),
            Shape::Ellipsoid { c, s, .. } => Some((c, s.max_element())),
        }
    }
}

/// Ray (o, d) against a sphere at the origin; returns t and the local hit point.
fn sphere_hit(o: DVec3, d: DVec3, r: f64, tmin: f64) -> Option<(f64, DVec3)> {
    let a = d.dot(d);
    let b = o.dot(d);
    let c = o.dot(o) - r * r;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t0 = (-b - sq) / a;
    let t = if t0 > tmin { t0 } else { (-b + sq) / a };
    (t > tmin).then(|| (t, o + d * t))
}

/// Ray against a capsule (after Íñigo Quílez's capsule intersector).
fn capsule_hit(o: DVec3, d: DVec3, pa: DVec3, pb: DVec3, r: f64, tmin: f64) -> Option<Hit> {
    let dl = d.length();
    let rd = d / dl;
    let ba = pb - pa;
    let oa = o - pa;
    let baba = ba.dot(ba);
    let bard = ba.dot(rd);
    let baoa = ba.dot(oa);
    let rdoa = rd.dot(oa);
    let oaoa = oa.dot(oa);
    let a = baba - bard * bard;
    let b = baba * rdoa - baoa * bard;
    let c = baba * oaoa - baoa * baoa - r * r * baba;
    let h = b * b - a * c;
    if h < 0.0 {
        return None;
    }
    let mut best: Option<f64> = None;
    if a.abs() > 1e-14 {
        let t = (-b - h.sqrt()) / a;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba && t > tmin * dl {
            best = Some(t);
        }
    }
    if best.is_none() {
        for cap in [pa, pb] {
            if let Some((t, _)) = sphere_hit(o - cap, rd, r, tmin * dl) {
                if best.is_none_or(|bt| t < bt) {
                    best = Some(t);
                }
            }
        }
    }
    let t = best?;
    let p = o + rd * t;
    let y = ((p - pa).dot(ba) / baba).clamp(0.0, 1.0);
    let n = (p - (pa + ba * y)).normalize();
    Some(Hit {
        t: t / dl,
        normal: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_box_capsule_sphere_hits() {
        let o = DVec3::ZERO;
        let d = DVec3::new(0.0, 0.0, 1.0);
        let p = Shape::Plane {
            n: DVec3::new(0.0, 0.0, -1.0),
            d: 2.0,
        };
        assert!((p.intersect(o, d, 0.0).unwrap().t - 2.0).abs() < 1e-12);
        let b = Shape::Box {
            c: DVec3::new(0.0, 0.0, 1.0),
            r: DMat3::IDENTITY,
            h: DVec3::splat(0.1),
        };
        let h = b.intersect(o, d, 0.0).unwrap();
        assert!((h.t - 0.9).abs() < 1e-12 && h.normal.z < -0.99);
        let c = Shape::Capsule {
            a: DVec3::new(-1.0, 0.0, 1.0),
            b: DVec3::new(1.0, 0.0, 1.0),
            r: 0.05,
        };
        assert!((c.intersect(o, d, 0.0).unwrap().t - 0.95).abs() < 1e-9);
        // End cap: axis along z, ray hits the near cap sphere.
        let c2 = Shape::Capsule {
            a: DVec3::new(0.0, 0.0, 1.0),
            b: DVec3::new(0.0, 0.0, 2.0),
            r: 0.05,
        };
        assert!((c2.intersect(o, d, 0.0).unwrap().t - 0.95).abs() < 1e-9);
        let s = Shape::Sphere {
            c: DVec3::new(0.0, 0.0, 3.0),
            r: 0.5,
        };
        assert!((s.intersect(o, d * 2.0, 0.0).unwrap().t - 1.25).abs() < 1e-12);
        let e = Shape::Ellipsoid {
            c: DVec3::new(0.0, 0.0, 3.0),
            r: DMat3::IDENTITY,
            s: DVec3::new(1.0, 1.0, 0.25),
        };
        assert!((e.intersect(o, d, 0.0).unwrap().t - 2.75).abs() < 1e-12);
        assert!(s.intersect(o, DVec3::new(1.0, 0.0, 0.0), 0.0).is_none());
    }
}
