//! The paper's sequential region growing (§4.2): from the seed patch's mean normal and plane,
//! 4-neighbours join while their normal is within θ of the region's running mean normal and their
//! distance to the running plane is below d; rejected neighbours become edge points.

use super::{seed_plane_by, GrowParams, NormalFrame, Plane, PlaneError, Region, SeedRule};
use std::collections::VecDeque;

const UNSEEN: u8 = 0;
const IN: u8 = 1;
const EDGE: u8 = 2;

/// Grows a region from seed pixel (u, v).
///
/// # Errors
/// Seed outside the image or on an invalid pixel, a seed patch with too few normals, a region
/// below `min_pixels`.
pub fn grow(nf: &NormalFrame, u: i64, v: i64, p: &GrowParams) -> Result<Region, PlaneError> {
    grow_by(nf, u, v, p, SeedRule::Mean)
}

/// [`grow`] from the first plane that `rule` gives.
pub fn grow_by(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
    rule: SeedRule,
) -> Result<Region, PlaneError> {
    let (plane0, si) = seed_plane_by(nf, u, v, p, rule)?;
    let (w, h) = (nf.k.width as usize, nf.k.height as usize);
    let cos_max = p.max_angle_deg.to_radians().cos();
    let mut state = vec![UNSEEN; w * h];
    let mut queue = VecDeque::new();
    // Running sums: the mean normal and the plane through the centroid follow every addition.
    let (mut sn, mut sp, mut count) = ([0.0f64; 3], [0.0f64; 3], 0usize);
    let mut plane = plane0;
    let accepts = |i: usize, plane: &Plane, mean_n: [f64; 3]| -> bool {
        if !nf.has_normal(i) {
            return false;
        }
        let n = nf.normals[i];
        let cos = n[0] as f64 * mean_n[0] + n[1] as f64 * mean_n[1] + n[2] as f64 * mean_n[2];
        let q = nf.vertices[i];
        cos >= cos_max && plane.dist([q[0] as f64, q[1] as f64, q[2] as f64]).abs() <= p.max_dist_m
    };
    let mut add = |i: usize, state: &mut Vec<u8>, queue: &mut VecDeque<usize>| {
        state[i] = IN;
        queue.push_back(i);
        for k in 0..3 {
            sn[k] += nf.normals[i][k] as f64;
            sp[k] += nf.vertices[i][k] as f64;
        }
        count += 1;
        let c = [
            sp[0] / count as f64,
            sp[1] / count as f64,
            sp[2] / count as f64,
        ];
        Plane::through(c, sn)
    };
    if !accepts(si, &plane, plane.normal) {
        // The seed has a normal (the seed plane checked), but the first plane lies off it:
        // nothing grows, as in the parallel variant.
        return Err(PlaneError::TooSmall {
            u: u as u32,
            v: v as u32,
            pixels: 0,
            min: p.min_pixels,
        });
    }
    if let Some(pl) = add(si, &mut state, &mut queue) {
        plane = pl;
    }
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % w, i / w);
        let nbs = [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ];
        for j in nbs.into_iter().flatten() {
            if state[j] != UNSEEN {
                continue;
            }
            if accepts(j, &plane, plane.normal) {
                if let Some(pl) = add(j, &mut state, &mut queue) {
                    plane = pl;
                }
            } else {
                state[j] = EDGE;
            }
        }
    }
    if count < p.min_pixels {
        return Err(PlaneError::TooSmall {
            u: u as u32,
            v: v as u32,
            pixels: count,
            min: p.min_pixels,
        });
    }
    Ok(Region {
        mask: state.iter().map(|&s| s == IN).collect(),
        pixels: count,
        plane,
        iterations: 1,
        converged: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    /// A literal normal frame: the left half a plane facing the camera at 1 m, the right half a
    /// plane tilted 45° about the vertical axis, meeting it along column `split`.
    fn two_planes(w: u32, h: u32, split: u32) -> NormalFrame {
        let k = Intrinsics::centred(w, h, 100.0);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let mut nf = NormalFrame {
            k,
            depth_mm: vec![0.0; k.len()],
            vertices: vec![[0.0; 4]; k.len()],
            normals: vec![[0.0; 4]; k.len()],
        };
        let xs = (split as f64 - k.cx) / k.fx; // x/z of the crease
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                let a = (u as f64 - k.cx) / k.fx;
                let b = (v as f64 - k.cy) / k.fy;
                // Right plane through the crease point (xs, ·, 1) with normal (s, 0, -s):
                // z = 1 + (x - xs) → z = (1 - xs) / (1 - a).
                let (z, n) = if u < split {
                    (1.0, [0.0, 0.0, -1.0])
                } else {
                    ((1.0 - xs) / (1.0 - a), [s, 0.0, -s])
                };
                nf.depth_mm[i] = (z * 1000.0) as f32;
                nf.vertices[i] = [(a * z) as f32, (b * z) as f32, z as f32, 1.0];
                nf.normals[i] = [n[0], n[1], n[2], 1.0];
            }
        }
        nf
    }

    #[test]
    fn grows_exactly_the_left_plane_and_marks_the_crease_as_edge() {
        let nf = two_planes(40, 30, 25);
        let p = GrowParams {
            min_pixels: 10,
            ..Default::default()
        };
        let r = grow(&nf, 10, 15, &p).unwrap();
        assert_eq!(r.pixels, 25 * 30);
        for v in 0..30 {
            for u in 0..40 {
                assert_eq!(r.mask[(v * 40 + u) as usize], u < 25, "({u},{v})");
            }
        }
        let border = crate::plane::outer_boundary(&r.mask, 40, 30);
        assert_eq!(border.len(), 30, "one rejected pixel per row at column 25");
        assert!(border.iter().all(|&i| i % 40 == 25));
        assert!((r.plane.normal[2] + 1.0).abs() < 1e-9 && (r.plane.d - 1.0).abs() < 1e-6);
        let r2 = grow(&nf, 32, 15, &p).unwrap();
        assert_eq!(r2.pixels, 15 * 30);
        assert!((r.plane.angle_deg(&r2.plane) - 45.0).abs() < 1e-3);
    }

    #[test]
    fn invalid_seeds_are_errors() {
        let mut nf = two_planes(40, 30, 25);
        let p = GrowParams {
            min_pixels: 10,
            ..Default::default()
        };
        assert!(matches!(
            grow(&nf, -1, 3, &p),
            Err(PlaneError::SeedOutside { .. })
        ));
        assert!(matches!(
            grow(&nf, 40, 3, &p),
            Err(PlaneError::SeedOutside { .. })
        ));
        nf.normals[(15 * 40 + 10) as usize] = [0.0; 4];
        assert!(matches!(
            grow(&nf, 10, 15, &p),
            Err(PlaneError::SeedInvalid { u: 10, v: 15 })
        ));
        for n in nf.normals.iter_mut().take(40 * 12) {
            *n = [0.0; 4];
        }
        assert!(matches!(
            grow(&nf, 3, 6, &p),
            Err(PlaneError::SeedInvalid { .. }) | Err(PlaneError::SeedPatch { .. })
        ));
        let big = GrowParams {
            min_pixels: 100_000,
            ..p
        };
        assert!(matches!(
            grow(&nf, 10, 20, &big),
            Err(PlaneError::TooSmall { .. })
        ));
    }
}
