//! Planes from the normal frame: the paper's sequential region growing, the parallel
//! (label-propagation) variant's driver, and the least-squares plane fit.

pub mod fit;
pub mod seq;

pub use crate::normal_frame::NormalFrame;

/// Region-growing thresholds (the paper's §4.2; the values are ours, tuned on the scenes).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GrowParams {
    /// Side of the seed patch whose mean normal starts the region (the paper's 10×10).
    pub seed_patch: u32,
    /// Largest angle between a pixel's normal and the region's mean normal, degrees.
    pub max_angle_deg: f64,
    /// Largest distance of a pixel from the region's plane, metres.
    pub max_dist_m: f64,
    /// Fewest pixels a plane needs.
    pub min_pixels: usize,
    /// Most refit iterations of the parallel variant.
    pub max_iters: u32,
}

impl Default for GrowParams {
    fn default() -> Self {
        GrowParams {
            seed_patch: 10,
            max_angle_deg: 20.0,
            max_dist_m: 0.008,
            min_pixels: 200,
            max_iters: 6,
        }
    }
}

/// A plane `normal · p + d = 0`, unit normal facing the camera (d > 0 for a visible plane).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    pub normal: [f64; 3],
    pub d: f64,
}

impl Plane {
    /// Signed distance of `p` from the plane.
    pub fn dist(&self, p: [f64; 3]) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] + self.d
    }
    /// The plane through `c` with normal `n` (normalised, turned toward the camera).
    pub fn through(c: [f64; 3], n: [f64; 3]) -> Option<Plane> {
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !(l > 1e-12) {
            return None;
        }
        let mut n = [n[0] / l, n[1] / l, n[2] / l];
        let mut d = -(n[0] * c[0] + n[1] * c[1] + n[2] * c[2]);
        if d < 0.0 {
            n = [-n[0], -n[1], -n[2]];
            d = -d;
        }
        Some(Plane { normal: n, d })
    }
    /// Angle between two planes' normals, degrees (0–90, sign-free).
    pub fn angle_deg(&self, o: &Plane) -> f64 {
        let c = self
            .normal
            .iter()
            .zip(&o.normal)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            .abs()
            .min(1.0);
        c.acos().to_degrees()
    }
}

/// A grown region.
#[derive(Clone, Debug)]
pub struct Region {
    /// Membership per pixel.
    pub mask: Vec<bool>,
    /// Pixels in the region.
    pub pixels: usize,
    /// The plane the growing ended with (mean normal through the centroid).
    pub plane: Plane,
    /// Refit iterations used (parallel variant; 1 for the sequential one).
    pub iterations: u32,
    /// False when the parallel variant stopped at `max_iters` still changing.
    pub converged: bool,
}

/// Why a plane could not be found.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlaneError {
    #[error("seed ({u}, {v}) is outside the {w}×{h} image")]
    SeedOutside { u: i64, v: i64, w: u32, h: u32 },
    #[error("seed ({u}, {v}) is on an invalid pixel (no depth or no normal there)")]
    SeedInvalid { u: u32, v: u32 },
    #[error("seed patch around ({u}, {v}) has only {valid} valid normals of {total}")]
    SeedPatch {
        u: u32,
        v: u32,
        valid: usize,
        total: usize,
    },
    #[error(
        "region grown from ({u}, {v}) has {pixels} pixels, fewer than the {min} a plane needs"
    )]
    TooSmall {
        u: u32,
        v: u32,
        pixels: usize,
        min: usize,
    },
    #[error("plane fit failed: {0}")]
    Fit(String),
}

/// Mean normal and centroid of the valid pixels of the seed patch centred on (u, v).
pub fn seed_plane(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
) -> Result<(Plane, usize), PlaneError> {
    let (w, h) = (nf.k.width, nf.k.height);
    if u < 0 || v < 0 || u >= w as i64 || v >= h as i64 {
        return Err(PlaneError::SeedOutside { u, v, w, h });
    }
    let (u, v) = (u as u32, v as u32);
    let si = nf.idx(u, v);
    if !nf.has_normal(si) {
        return Err(PlaneError::SeedInvalid { u, v });
    }
    let half = p.seed_patch as i64 / 2;
    let (mut sn, mut sp, mut n, mut total) = ([0.0f64; 3], [0.0f64; 3], 0usize, 0usize);
    for y in v as i64 - half..v as i64 - half + p.seed_patch as i64 {
        for x in u as i64 - half..u as i64 - half + p.seed_patch as i64 {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            total += 1;
            let i = nf.idx(x as u32, y as u32);
            if nf.has_normal(i) {
                for k in 0..3 {
                    sn[k] += nf.normals[i][k] as f64;
                    sp[k] += nf.vertices[i][k] as f64;
                }
                n += 1;
            }
        }
    }
    if n * 2 < total {
        return Err(PlaneError::SeedPatch {
            u,
            v,
            valid: n,
            total,
        });
    }
    let c = [sp[0] / n as f64, sp[1] / n as f64, sp[2] / n as f64];
    let plane = Plane::through(c, sn).ok_or(PlaneError::SeedInvalid { u, v })?;
    Ok((plane, si))
}

/// The parallel (label-propagation) variant: candidates by the current plane's criteria, the
/// connected component holding the seed, refit, repeat until the region stops changing. Runs on
/// the GPU when `gpu` is given, else on the CPU reference; both compute the same fixed point.
pub fn grow_parallel(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
    gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<Region, PlaneError> {
    use crate::params::{GrowState, GrowUniform, NO_LABEL};
    let (plane0, si) = seed_plane(nf, u, v, p)?;
    let uni = GrowUniform {
        width: nf.k.width,
        height: nf.k.height,
        seed: si as u32,
        max_iters: p.max_iters.clamp(1, 16),
        cos_max: p.max_angle_deg.to_radians().cos() as f32,
        max_dist: p.max_dist_m as f32,
        ..Default::default()
    };
    let n0 = plane0.normal;
    let init = GrowState {
        plane: [n0[0] as f32, n0[1] as f32, n0[2] as f32, plane0.d as f32],
        ..Default::default()
    };
    // The seed's component of the final labels.
    let region = |labels: &[u32]| -> Vec<bool> {
        let root = crate::cpu::grow::seed_root(&uni, labels);
        labels
            .iter()
            .map(|&l| root != NO_LABEL && l == root)
            .collect()
    };
    let (mask, st) = match gpu {
        Some(g) => {
            let (l, s) = g
                .grow(&uni, init)
                .map_err(|e| PlaneError::Fit(e.to_string()))?;
            (region(l), s)
        }
        None => {
            let (l, s) = crate::cpu::grow::grow(&uni, nf, init);
            (region(&l), s)
        }
    };
    let pixels = mask.iter().filter(|&&m| m).count();
    let (uu, vv) = (u as u32, v as u32);
    if pixels < p.min_pixels {
        return Err(PlaneError::TooSmall {
            u: uu,
            v: vv,
            pixels,
            min: p.min_pixels,
        });
    }
    let it = st.iter.max(1);
    let converged = it < uni.max_iters
        || (it >= 2
            && crate::cpu::grow::stable(
                st.counts[(it - 2) as usize],
                st.counts[(it - 1) as usize],
            ));
    let pl = st.plane;
    Ok(Region {
        mask,
        pixels,
        plane: Plane {
            normal: [pl[0] as f64, pl[1] as f64, pl[2] as f64],
            d: pl[3] as f64,
        },
        iterations: it,
        converged,
    })
}

/// Pixels outside `mask` with a 4-neighbour inside it: the region's rejected border (where the
/// sequential grower turned pixels away, the paper's edge points).
pub fn outer_boundary(mask: &[bool], w: usize, h: usize) -> Vec<usize> {
    // Only rows holding region pixels (and the one above and below) can hold its border.
    let Some(first) = mask.iter().position(|&m| m) else {
        return Vec::new();
    };
    let last = mask.iter().rposition(|&m| m).unwrap_or(first);
    let y0 = (first / w).saturating_sub(1);
    let y1 = (last / w + 2).min(h);
    (y0 * w..y1 * w)
        .filter(|&i| {
            !mask[i] && {
                let (x, y) = (i % w, i / w);
                (x > 0 && mask[i - 1])
                    || (x + 1 < w && mask[i + 1])
                    || (y > 0 && mask[i - w])
                    || (y + 1 < h && mask[i + w])
            }
        })
        .collect()
}

/// Which region grower to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Grower {
    /// The paper's sequential region growing with a running mean normal (CPU).
    Sequential,
    /// Candidate mask + connected component + refit, iterated (GPU or its CPU reference).
    Parallel,
}

/// Grows one region with the chosen grower; a region that comes out too small (noisy surfaces
/// such as specular metal stop it early) is retried once with the angle and distance thresholds
/// multiplied by `relax`.
pub fn grow_with_retry(
    nf: &NormalFrame,
    (u, v): (i64, i64),
    grower: Grower,
    gp: &GrowParams,
    relax: f64,
    mut gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<Region, PlaneError> {
    let mut grow = |gp: &GrowParams| match grower {
        Grower::Sequential => seq::grow(nf, u, v, gp),
        Grower::Parallel => grow_parallel(nf, u, v, gp, gpu.as_deref_mut()),
    };
    match grow(gp) {
        Err(PlaneError::TooSmall { .. }) => grow(&GrowParams {
            max_angle_deg: gp.max_angle_deg * relax,
            max_dist_m: gp.max_dist_m * relax,
            ..*gp
        }),
        other => other,
    }
}
