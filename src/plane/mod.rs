//! Planes from the normal frame: the paper's sequential region growing, the parallel
//! (label-propagation) variant's driver, and the least-squares plane fit.

pub mod fit;
pub mod layers;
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
    /// The plane the growing ended with (mean normal through the centroid); for a region cut
    /// to the seed's layer ([`layers`]), the layer's least-squares fit.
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

/// How the seed patch gives the region's first plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedRule {
    /// The paper's: the mean normal of the patch's valid pixels through their centroid.
    Mean,
    /// The plane most of the patch agrees with (see [`seed_plane_by`]); the fallback where the
    /// mean grows nothing.
    Consensus,
}

/// Mean normal and centroid of the valid pixels of the seed patch centred on (u, v).
pub fn seed_plane(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
) -> Result<(Plane, usize), PlaneError> {
    seed_plane_by(nf, u, v, p, SeedRule::Mean)
}

/// The seed's first plane by `rule`, and the seed's pixel index.
///
/// [`SeedRule::Mean`] is the paper's mean over the patch. At a silhouette the patch also holds
/// pixels of the surface behind, and a time-of-flight sensor's flying pixels between the two,
/// each with a normal of its own; their mean, pulled by vertices metres away, can lie off every
/// pixel of the face, and then nothing grows from it (randomized tuning teach-ins did that).
/// [`SeedRule::Consensus`] is the exhaustive RANSAC of the (at most 100-pixel) patch: of the
/// planes through each valid patch pixel with its own normal that pass within `max_dist_m` of
/// the seed pixel's vertex, the one the most patch pixels agree with by the grower's own test
/// (normal within `max_angle_deg`, distance within `max_dist_m`); the mean of the agreeing
/// pixels' raw normals through their centroid is the plane. Where no plane has half of the
/// patch's valid pixels (a noisy surface, not two surfaces) it is the mean over the whole patch.
pub fn seed_plane_by(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
    rule: SeedRule,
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
    let mut total = 0usize;
    let mut patch: Vec<usize> = Vec::with_capacity((p.seed_patch * p.seed_patch) as usize);
    for y in v as i64 - half..v as i64 - half + p.seed_patch as i64 {
        for x in u as i64 - half..u as i64 - half + p.seed_patch as i64 {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            total += 1;
            let i = nf.idx(x as u32, y as u32);
            if nf.has_normal(i) {
                patch.push(i);
            }
        }
    }
    if patch.len() * 2 < total {
        return Err(PlaneError::SeedPatch {
            u,
            v,
            valid: patch.len(),
            total,
        });
    }
    let f64s = |a: [f32; 4]| [a[0] as f64, a[1] as f64, a[2] as f64];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a: [f64; 3]| {
        let l = dot(a, a).sqrt().max(1e-12);
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let cos_max = p.max_angle_deg.to_radians().cos();
    // Patch pixel q agrees with the plane of pixel j (its unit normal through its vertex).
    let agrees = |j: usize, q: usize| {
        let (n, c) = (unit(f64s(nf.normals[j])), f64s(nf.vertices[j]));
        let (qn, qv) = (unit(f64s(nf.normals[q])), f64s(nf.vertices[q]));
        dot(qn, n) >= cos_max
            && dot(n, [qv[0] - c[0], qv[1] - c[1], qv[2] - c[2]]).abs() <= p.max_dist_m
    };
    let consensus = match rule {
        SeedRule::Mean => None,
        SeedRule::Consensus => {
            let seed = f64s(nf.vertices[si]);
            let mut best: Option<(usize, usize)> = None;
            for &j in &patch {
                let (n, c) = (unit(f64s(nf.normals[j])), f64s(nf.vertices[j]));
                // The seed's vertex lies on the plane (its own normal may be a noise spike).
                if dot(n, [seed[0] - c[0], seed[1] - c[1], seed[2] - c[2]]).abs() > p.max_dist_m {
                    continue;
                }
                let votes = patch.iter().filter(|&&q| agrees(j, q)).count();
                if best.is_none_or(|(_, b)| votes > b) {
                    best = Some((j, votes));
                }
            }
            best.filter(|&(_, votes)| 2 * votes >= patch.len())
        }
    };
    let (mut sn, mut sp, mut n) = ([0.0f64; 3], [0.0f64; 3], 0usize);
    for &i in patch
        .iter()
        .filter(|&&q| consensus.is_none_or(|(j, _)| agrees(j, q)))
    {
        for k in 0..3 {
            sn[k] += nf.normals[i][k] as f64;
            sp[k] += nf.vertices[i][k] as f64;
        }
        n += 1;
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
    grow_parallel_by(nf, u, v, p, gpu, SeedRule::Mean)
}

/// [`grow_parallel`] from the first plane that `rule` gives.
pub fn grow_parallel_by(
    nf: &NormalFrame,
    u: i64,
    v: i64,
    p: &GrowParams,
    gpu: Option<&mut crate::gpu::grow::GpuGrower>,
    rule: SeedRule,
) -> Result<Region, PlaneError> {
    use crate::params::{GrowState, GrowUniform, NO_LABEL};
    let (plane0, si) = seed_plane_by(nf, u, v, p, rule)?;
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
/// multiplied by `relax`. Where that is too small as well, the seed's first plane is taken by
/// consensus ([`SeedRule::Consensus`]) at the given thresholds, then at the relaxed ones: the
/// paper's mean of a patch that a silhouette cuts can lie off every pixel of the face and grow
/// nothing, and a face whose normals scatter beyond the angle (structured light at 2–2.5 m)
/// leaves the pixels within it too sparse to connect. The consensus only runs where the mean
/// has failed, so every region the mean grows stays as it was.
pub fn grow_with_retry(
    nf: &NormalFrame,
    (u, v): (i64, i64),
    grower: Grower,
    gp: &GrowParams,
    relax: f64,
    mut gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<Region, PlaneError> {
    let mut grow = |gp: &GrowParams, rule: SeedRule| match grower {
        Grower::Sequential => seq::grow_by(nf, u, v, gp, rule),
        Grower::Parallel => grow_parallel_by(nf, u, v, gp, gpu.as_deref_mut(), rule),
    };
    let relaxed = GrowParams {
        max_angle_deg: gp.max_angle_deg * relax,
        max_dist_m: gp.max_dist_m * relax,
        ..*gp
    };
    let region = match grow(gp, SeedRule::Mean) {
        Err(PlaneError::TooSmall { .. }) => match grow(&relaxed, SeedRule::Mean) {
            Err(first @ PlaneError::TooSmall { .. }) => grow(gp, SeedRule::Consensus)
                .or_else(|_| grow(&relaxed, SeedRule::Consensus))
                .map_err(|_| first),
            other => other,
        },
        other => other,
    }?;
    Ok(layers::seed_layer(nf, region, (u, v), gp.min_pixels))
}
