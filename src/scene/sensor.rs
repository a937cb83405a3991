//! The simulated sensor variants ([`SensorModel`]): what each does to depth where surfaces meet,
//! and where its numbers come from.
//!
//! - **Footprint** (time of flight, Kinect v2): a pixel straddling a silhouette integrates the
//!   light returned by every surface in its footprint, so it reports a blend weighted by the
//!   share each covers (Lefloch et al., "Technical foundation and calibration methods for
//!   time-of-flight cameras", LNCS 8200, 2013, §3 "mixed pixels"). 3×3 sub-rays per pixel.
//! - **RandomFlying**: flying pixels at a uniformly random depth between the nearer and the
//!   farther surface, as simpler simulators (and the independent renderer of the teach-in the
//!   project was handed, which is not in this repository) model them.
//! - **FlyingRemoved**: libfreenect2's edge-aware filter (`filterPixelStage2` of its CPU depth
//!   processor) zeroes a pixel whose depth is far from both the nearest and the farthest depth
//!   of its 3×3 neighbourhood: the flying pixels vanish, leaving a one-pixel gap at silhouettes.
//!   Thresholds here: 30 mm from each, 60 mm from the farther.
//! - **ContactHoles**: no return within `contact_hole_m` (default 15 mm, 85 % of pixels) of a
//!   face–table contact, as multipath rejection and low signal leave at inside corners
//!   (Fankhauser et al., ICAR 2015, §IV-D, and the holes at the contacts of
//!   `tests/data/real/mosd_boxes_learn`).
//! - **StructuredLight** (Kinect v1 class): depth from disparity d = f·b / z with f·b =
//!   580 px × 0.075 m, Gaussian disparity noise σ_d = 0.07 px and quantisation to 1/8 px
//!   (Khoshelham and Elberink, "Accuracy and resolution of Kinect depth data", Sensors 12, 2012:
//!   σ_z grows with z², about 1.6 mm at 1 m and 4 cm at 5 m; depth steps z²/(8 f b)); no mixed
//!   pixels and no multipath, but a projector shadow beside each silhouette, f_x·b·(1/z_near −
//!   1/z_far) pixels wide on the side away from the projector.

use super::config::SensorModel;
use crate::frame::Intrinsics;
use crate::rng::Rng;
use glam::DVec3;

/// Kinect v1 baseline × focal length, metres × pixels (Khoshelham and Elberink 2012).
pub const KINECT_V1_FB: f64 = 580.0 * 0.075;
/// Kinect v1 projector–camera baseline, metres.
pub const KINECT_V1_BASELINE: f64 = 0.075;
/// σ of the disparity, pixels.
pub const DISPARITY_SIGMA_PX: f64 = 0.07;
/// Disparity steps per pixel.
pub const DISPARITY_STEPS: f64 = 8.0;

/// A structured-light depth sample (metres) of true depth `z`: disparity noise, then
/// quantisation of the disparity.
pub fn structured_light(z: f64, r: &mut Rng) -> f64 {
    let d = KINECT_V1_FB / z + DISPARITY_SIGMA_PX * r.normal();
    let dq = (d * DISPARITY_STEPS).round() / DISPARITY_STEPS;
    if dq <= 0.0 {
        0.0
    } else {
        KINECT_V1_FB / dq
    }
}

/// The depth a flying pixel reports between `near` and `far` (metres), for the models that
/// draw it at random.
pub fn random_flying(near: f64, far: f64, r: &mut Rng) -> f64 {
    near + (far - near) * r.uniform()
}

/// libfreenect2's edge-aware filter on depth in metres (0 = none), in place.
pub fn edge_aware_filter(depth: &mut [f64], w: usize, h: usize) {
    let src = depth.to_vec();
    for v in 1..h.saturating_sub(1) {
        for u in 1..w.saturating_sub(1) {
            let i = v * w + u;
            let d = src[i];
            if d <= 0.0 {
                continue;
            }
            let (mut lo, mut hi) = (d, d);
            for dv in [-1i64, 0, 1] {
                for du in [-1i64, 0, 1] {
                    let j = ((v as i64 + dv) as usize) * w + (u as i64 + du) as usize;
                    if src[j] > 0.0 {
                        lo = lo.min(src[j]);
                        hi = hi.max(src[j]);
                    }
                }
            }
            if d - lo > 0.03 && hi - d > 0.03 && (hi - d).max(d - lo) > 0.06 {
                depth[i] = 0.0;
            }
        }
    }
}

/// Holes at face–table contacts: pixels whose true surface point lies within `r` metres of a
/// contact segment (camera frame) lose their depth with probability 0.85.
pub fn contact_holes(
    depth: &mut [f64],
    clean: &[f32],
    k: &Intrinsics,
    creases: &[(DVec3, DVec3)],
    r: f64,
    key: u64,
) {
    if creases.is_empty() || r <= 0.0 {
        return;
    }
    let w = k.width as usize;
    for (i, d) in depth.iter_mut().enumerate() {
        let z = clean[i] as f64;
        if z <= 0.0 || *d == 0.0 {
            continue;
        }
        let p = DVec3::from(k.deproject((i % w) as f64, (i / w) as f64, z));
        let near = creases.iter().any(|&(a, b)| seg_dist(p, a, b) < r);
        if near && Rng::keyed(key, i as u64, 7).uniform() < 0.85 {
            *d = 0.0;
        }
    }
}

/// Projector shadows: beside each depth drop (nearer surface at u, farther at u + 1), the
/// farther surface is unlit for f_x·b·(1/z_near − 1/z_far) pixels.
pub fn projector_shadows(depth: &mut [f64], clean: &[f32], k: &Intrinsics) {
    let (w, h) = (k.width as usize, k.height as usize);
    for v in 0..h {
        let row = v * w;
        let mut u = 0;
        while u + 1 < w {
            let (zn, zf) = (clean[row + u] as f64, clean[row + u + 1] as f64);
            if zn > 0.0 && zf > zn + 0.02 {
                let width = (k.fx * KINECT_V1_BASELINE * (1.0 / zn - 1.0 / zf)).round() as usize;
                for s in 1..=width.min(w - u - 1) {
                    depth[row + u + s] = 0.0;
                }
                u += width.max(1);
            } else {
                u += 1;
            }
        }
    }
}

/// Distance of `p` from the segment `a`–`b`.
pub fn seg_dist(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    crate::frame::segment_distance(p.into(), a.into(), b.into())
}

/// True for the time-of-flight models (mixed pixels and multipath apply).
pub fn is_tof(m: SensorModel) -> bool {
    m != SensorModel::StructuredLight
}
