//! Lines in 3D: where two planes meet, the total-least-squares line through points, points and
//! parameters along a line, and a segment ordered left to right in the image.

use super::{Line, Segment};
use crate::frame::Intrinsics;
use crate::plane::Plane;
use nalgebra::{Matrix3, Vector3};

/// A point as a nalgebra vector (the perception side's math type).
pub fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// A nalgebra vector as a point.
pub fn arr(a: Vector3<f64>) -> [f64; 3] {
    [a.x, a.y, a.z]
}

/// A vertex of the normal frame (x, y, z, validity) as a point.
pub fn vertex(q: [f32; 4]) -> Vector3<f64> {
    Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64)
}

impl Line {
    /// The point at parameter `t` (metres along the unit direction from `point`).
    pub fn at(&self, t: f64) -> [f64; 3] {
        arr(v(self.point) + v(self.direction) * t)
    }

    /// The parameter of `p`'s projection onto the line.
    pub fn param(&self, p: [f64; 3]) -> f64 {
        (v(p) - v(self.point)).dot(&v(self.direction))
    }

    /// Distance of `p` from the line.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let d = v(p) - v(self.point);
        (d - v(self.direction) * d.dot(&v(self.direction))).norm()
    }
}

/// The line where two planes meet, through the point of it nearest to `near`.
pub fn intersect(a: &Plane, b: &Plane, near: [f64; 3]) -> Option<Line> {
    let d = v(a.normal).cross(&v(b.normal));
    if d.dot(&d) < 1e-12 {
        return None;
    }
    let d = d.normalize();
    // Solve n_a·x = −d_a, n_b·x = −d_b, d·x = d·near.
    let m = Matrix3::from_rows(&[
        v(a.normal).transpose(),
        v(b.normal).transpose(),
        d.transpose(),
    ]);
    let x = m.lu().solve(&Vector3::new(-a.d, -b.d, d.dot(&v(near))))?;
    Some(Line {
        point: arr(x),
        direction: arr(d),
    })
}

/// Total-least-squares line through points: centroid and principal direction.
pub fn fit_line(pts: &[[f64; 3]]) -> Option<Line> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let c = pts.iter().fold(Vector3::zeros(), |s, p| s + v(*p) / n);
    let mut s = Matrix3::zeros();
    for p in pts {
        let d = v(*p) - c;
        s += d * d.transpose();
    }
    let svd = s.svd(false, true);
    let vt = svd.v_t?;
    let k = (0..3).max_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))?;
    Some(Line {
        point: arr(c),
        direction: arr(Vector3::new(vt[(k, 0)], vt[(k, 1)], vt[(k, 2)]).normalize()),
    })
}

/// The `q` quantile of sorted values, interpolating linearly.
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The segment of `line` between parameters `t0` and `t1`, ordered so that `start` is the end
/// further left in the image, with the direction turned to run from start to end.
pub(crate) fn ordered(k: &Intrinsics, line: Line, t0: f64, t1: f64) -> Segment {
    let (a, b) = (line.at(t0), line.at(t1));
    let ua = k.project(a).map(|p| p[0]).unwrap_or(0.0);
    let ub = k.project(b).map(|p| p[0]).unwrap_or(0.0);
    let (start, end) = if ua <= ub { (a, b) } else { (b, a) };
    let dir = (v(end) - v(start)).normalize();
    Segment {
        line: Line {
            point: line.point,
            direction: if dir.dot(&v(line.direction)) < 0.0 {
                arr(-v(line.direction))
            } else {
                line.direction
            },
        },
        start,
        end,
    }
}

/// Distance from `p` to the segment `a–b`.
pub fn to_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let (p, a, b) = (v(p), v(a), v(b));
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}
