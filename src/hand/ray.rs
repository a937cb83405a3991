//! The pointing ray: along the pointing finger's axis (else from the palm centre) through the
//! fingertip to the surface it meets.

use crate::frame::{Frame, Intrinsics};

/// Marches the ray from `from` through the fingertip beyond the tip until it meets the depth surface (a pixel
/// behind the hand band whose depth the ray reaches); the pixel there.
pub(super) fn pointed_surface(
    frame: &Frame,
    k: &Intrinsics,
    from: [f64; 3],
    tip: [f64; 3],
    behind_hand: f64,
) -> Option<[f64; 2]> {
    let d = [tip[0] - from[0], tip[1] - from[1], tip[2] - from[2]];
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

/// Pixels within this 3D distance of the fingertip make the finger's axis, metres: an index
/// finger is 6–9 cm long, and a fist's curled fingers start 7–9 cm from the extended tip.
pub const FINGER_AXIS_M: f64 = 0.055;

/// The pointing finger's axis (unit, toward the tip) from the 3D points of the hand's pixels
/// within [`FINGER_AXIS_M`] of the tip. A time-of-flight camera's flying pixels along a thin
/// finger's silhouette lie behind it along the viewing rays, and the back of the hand or a
/// curled finger's knuckle beside its base can lie that near the tip too: one principal
/// direction of all the points leans toward them (tuning seed 154, random flying pixels at
/// 1.5 m: the fitted axes 19° off, toward the viewing ray). So the finger is the line with the
/// most points within [`FINGER_TRIM_M`] of it (RANSAC over pairs of points at least 2 cm
/// apart), and its axis their principal direction. It counts when those points are many
/// enough (12) and elongated (the principal spread at least 2.5 times the next), and either
/// all the points are elongated so too or the line holds half of them (a strip through a fist's
/// ball holds a tenth), and when it lies within 40° of the palm → tip direction. The palm centre
/// lies 2–3 cm beside the index finger's base, so the palm → tip ray is off the finger's
/// direction by 10–15° (12° median on randomized scenes).
pub fn finger_axis(points: &[[f64; 3]], tip: [f64; 3], palm: [f64; 3]) -> Option<[f64; 3]> {
    let t = nalgebra::Vector3::from(tip);
    let near: Vec<nalgebra::Vector3<f64>> = points
        .iter()
        .map(|p| nalgebra::Vector3::from(*p) - t)
        .filter(|d| d.norm() <= FINGER_AXIS_M)
        .collect();
    let n = near.len();
    if n < 12 {
        return None;
    }
    let elongated = |l1: f64, l2: f64| l1 > 0.0 && l1 >= 2.5 * l2.max(0.0);
    let (_, _, l1, l2) = principal(near.iter())?;
    let all_elongated = elongated(l1, l2);
    let on =
        |o: &nalgebra::Vector3<f64>, u: &nalgebra::Vector3<f64>, p: &nalgebra::Vector3<f64>| {
            let r = p - o;
            (r - u * r.dot(u)).norm() <= FINGER_TRIM_M
        };
    // At most about 40 × 40 pairs: every `stride`-th point.
    let stride = n.div_ceil(40).max(1);
    let mut best: Option<(usize, usize, usize)> = None;
    for i in (0..n).step_by(stride) {
        for j in ((i + 1)..n).step_by(stride) {
            let d = near[j] - near[i];
            let len = d.norm();
            if len < 0.02 {
                continue;
            }
            let u = d / len;
            let count = near.iter().filter(|p| on(&near[i], &u, p)).count();
            if best.is_none_or(|(c, _, _)| count > c) {
                best = Some((count, i, j));
            }
        }
    }
    let (count, i, j) = best?;
    let u = (near[j] - near[i]).normalize();
    let inliers: Vec<&nalgebra::Vector3<f64>> =
        near.iter().filter(|p| on(&near[i], &u, p)).collect();
    let (_, mut a, k1, k2) = principal(inliers.into_iter())?;
    if count < 12 || !elongated(k1, k2) || !(all_elongated || 2 * count >= n) {
        return None;
    }
    let to_tip = t - nalgebra::Vector3::from(palm);
    if a.dot(&to_tip) < 0.0 {
        a = -a;
    }
    let cos = a.dot(&to_tip) / to_tip.norm().max(1e-9);
    (cos >= 40f64.to_radians().cos() && a.iter().all(|v| v.is_finite())).then(|| [a[0], a[1], a[2]])
}

/// Points within this of a finger's line are its own, metres: a finger's visible surface lies
/// within its radius (7–10 mm) of the axis through it, and its depth noise at 2 m adds about
/// 5 mm (3σ of Kinect v2's axial noise there).
pub const FINGER_TRIM_M: f64 = 0.015;

/// The centroid, the principal direction (unit) and the two largest variances of `pts`.
fn principal<'a>(
    pts: impl Iterator<Item = &'a nalgebra::Vector3<f64>>,
) -> Option<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>, f64, f64)> {
    let (mut n, mut sum, mut m2) = (
        0usize,
        nalgebra::Vector3::zeros(),
        nalgebra::Matrix3::zeros(),
    );
    for d in pts {
        n += 1;
        sum += d;
        m2 += d * d.transpose();
    }
    if n == 0 {
        return None;
    }
    let c = sum / n as f64;
    let cov = m2 / n as f64 - c * c.transpose();
    let e = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let a = e.eigenvectors.column(order[0]).into_owned();
    Some((c, a, e.eigenvalues[order[0]], e.eigenvalues[order[1]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a finger (a 16 mm thick rod, 9 cm long, along a known direction, with 3 mm of
    /// noise) beside a palm centre 2.5 cm off the finger's line: the axis is the rod's to within
    /// 5° (about 2° of standard error from ~120 points on the 5.5 cm nearest the tip), where the palm → tip direction is 13° off; a round blob (a fist) gives no axis.
    #[test]
    fn the_finger_axis_follows_the_finger_not_the_palm() {
        let mut rng = crate::rng::Rng::new(&[7]);
        let dir = nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize();
        let side = dir.cross(&nalgebra::Vector3::z()).normalize();
        let up = dir.cross(&side);
        let tip = nalgebra::Vector3::new(0.1, 0.05, 1.2);
        let mut pts = Vec::new();
        for _ in 0..200 {
            let t = rng.uniform() * 0.09;
            let a = rng.uniform() * std::f64::consts::TAU;
            let n = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.003;
            let p = tip - dir * t + (side * a.cos() + up * a.sin()) * 0.008 + n;
            pts.push([p.x, p.y, p.z]);
        }
        let palm = tip - dir * 0.11 + side * 0.025;
        let palm = [palm.x, palm.y, palm.z];
        let t = [tip.x, tip.y, tip.z];
        let a = finger_axis(&pts, t, palm).expect("a rod has an axis");
        let angle = |v: nalgebra::Vector3<f64>| {
            v.normalize().dot(&dir).clamp(-1.0, 1.0).acos().to_degrees()
        };
        let got = angle(nalgebra::Vector3::from(a));
        let from_palm = angle(tip - nalgebra::Vector3::from(palm));
        assert!(got < 5.0, "axis {got:.1}° off the finger");
        assert!(
            from_palm > 10.0,
            "the palm ray is only {from_palm:.1}° off: the test measures nothing"
        );
        // A fist: points on a 4 cm ball around the tip.
        let ball: Vec<[f64; 3]> = (0..200)
            .map(|_| {
                let v = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal())
                    .normalize()
                    * 0.04;
                [t[0] + v.x, t[1] + v.y, t[2] + v.z]
            })
            .collect();
        assert_eq!(finger_axis(&ball, t, palm), None, "a ball has no axis");
        assert_eq!(finger_axis(&pts[..8], t, palm), None, "too few points");
    }

    /// A thin finger at 1.5 m (8 mm radius, 7 cm long, pointing away from the camera, 2 mm of
    /// noise, the half of its surface facing the camera seen) with a curled finger's knuckle
    /// beside its base (6 points 2.5 cm to the side, within FINGER_AXIS_M of the tip). The
    /// RANSAC line keeps the knuckle out: within 8.5° of the finger, where one principal
    /// direction of all the points (the fit before) is more than 12° off (16°). On randomized
    /// hover teach-ins (seeds 40–79, 29 scenes, 1821 pointing frames) the RANSAC fit took the
    /// frames' ray error from 4.1° to 3.4° (mean of the scenes' medians; p90 13.0° → 9.6°) and
    /// left 67 frames without an axis instead of 120.
    #[test]
    fn a_knuckle_beside_a_thin_fingers_base_does_not_tilt_its_axis() {
        let mut rng = crate::rng::Rng::new(&[8]);
        let dir = nalgebra::Vector3::new(0.55, 0.25, 0.57).normalize();
        let side = dir.cross(&nalgebra::Vector3::z()).normalize();
        let up = dir.cross(&side);
        let tip = nalgebra::Vector3::new(-0.28, 0.06, 1.55);
        let noise = |rng: &mut crate::rng::Rng, s: f64| {
            nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * s
        };
        let mut pts = Vec::new();
        // The camera sees the half of the finger's surface that faces it.
        while pts.len() < 60 {
            let t = rng.uniform() * 0.07;
            let a = rng.uniform() * std::f64::consts::TAU;
            let out = side * a.cos() + up * a.sin();
            let p = tip - dir * t + out * 0.008 + noise(&mut rng, 0.002);
            if out.dot(&p) < 0.0 {
                pts.push(p);
            }
        }
        for _ in 0..6 {
            pts.push(tip - dir * 0.045 + side * 0.025 + noise(&mut rng, 0.005));
        }
        let pts: Vec<[f64; 3]> = pts.iter().map(|p| [p.x, p.y, p.z]).collect();
        let palm = tip - dir * 0.1 + side * 0.02;
        let (t, palm) = ([tip.x, tip.y, tip.z], [palm.x, palm.y, palm.z]);
        let angle = |v: nalgebra::Vector3<f64>| {
            v.normalize().dot(&dir).clamp(-1.0, 1.0).acos().to_degrees()
        };
        let a = finger_axis(&pts, t, palm).expect("the finger has an axis");
        let got = angle(nalgebra::Vector3::from(a));
        let near: Vec<nalgebra::Vector3<f64>> = pts
            .iter()
            .map(|p| nalgebra::Vector3::from(*p) - tip)
            .filter(|d| d.norm() <= FINGER_AXIS_M)
            .collect();
        let (_, first, _, _) = principal(near.iter()).unwrap();
        let first = if first.dot(&dir) < 0.0 { -first } else { first };
        let before = angle(first);
        assert!(got < 8.5, "axis {got:.1}° off the finger");
        assert!(
            before > 12.0,
            "the untrimmed fit is only {before:.1}° off: the test measures nothing"
        );
    }
}
