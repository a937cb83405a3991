//! Ray casting a frame: screen rectangles per shape, one band of rows per core, the sensor
//! noise per pixel, and the 3×3 sub-ray footprint of a mixed pixel at a silhouette.

use super::config::Material;
use super::config::SensorModel;
use super::geom::Shape;
use super::noise;
use super::render::{HitKind, Prim};
use super::sensor::{self, seg_dist};
use crate::frame::Intrinsics;
use crate::rng::Rng;
use glam::DVec3;

/// Screen rectangle (u0, v0, u1, v1) a shape can cover; `None` when it is behind the camera.
pub(super) fn screen_rect(
    shape: &Shape,
    k: &Intrinsics,
    margin: f64,
) -> Option<(usize, usize, usize, usize)> {
    let (w, h) = (k.width as usize, k.height as usize);
    // Rectangle of a sphere's projection (conservative), or None when it reaches behind the camera.
    let sphere = |c: DVec3, r: f64| -> Option<[f64; 4]> {
        let zmin = c.z - r;
        if zmin <= 0.05 {
            return None;
        }
        let ru = r * k.fx / zmin + margin;
        let rv = r * k.fy / zmin + margin;
        let (u, v) = (k.fx * c.x / c.z + k.cx, k.fy * c.y / c.z + k.cy);
        Some([u - ru, v - rv, u + ru, v + rv])
    };
    let rect = match *shape {
        // A capsule lies inside the hull of its two end spheres: a much tighter box for limbs.
        Shape::Capsule { a, b, r } => match (sphere(a, r), sphere(b, r)) {
            (Some(p), Some(q)) => Some([
                p[0].min(q[0]),
                p[1].min(q[1]),
                p[2].max(q[2]),
                p[3].max(q[3]),
            ]),
            _ => None,
        },
        _ => shape.bounds().and_then(|(c, r)| sphere(c, r)),
    };
    match (rect, shape.bounds()) {
        (Some([a, b, c, d]), _) => {
            let cl = |x: f64, m: usize| (x.max(0.0) as usize).min(m);
            Some((
                cl(a.floor(), w),
                cl(b.floor(), h),
                cl(c.ceil(), w),
                cl(d.ceil(), h),
            ))
        }
        (None, Some((c, r))) if c.z + r <= 0.05 => None,
        _ => Some((0, 0, w, h)),
    }
}

/// Everything one band of rows needs to ray cast and add noise.
pub(super) struct PixelCtx<'a> {
    pub(super) k: Intrinsics,
    pub(super) lat: f64,
    pub(super) noise_on: bool,
    pub(super) prims: &'a [&'a Prim],
    pub(super) rects: &'a [Option<(usize, usize, usize, usize)>],
    pub(super) materials: &'a [Material],
    pub(super) skin: &'a Material,
    pub(super) creases: &'a [(DVec3, DVec3)],
    pub(super) axial_scale: f64,
    pub(super) model: SensorModel,
    pub(super) key: u64,
}

impl PixelCtx<'_> {
    /// Pixel `idx`'s lateral ray jitter (pixels), the same for its ray and its footprint.
    pub(super) fn jitter(&self, idx: usize) -> (f64, f64) {
        if self.lat > 0.0 {
            let (a, b) = Rng::keyed(self.key, idx as u64, 1).normal_pair();
            (a * self.lat, b * self.lat)
        } else {
            (0.0, 0.0)
        }
    }

    /// The mean depth over a 3×3 grid of sub-rays across pixel (u, v)'s footprint (centred on
    /// its laterally jittered ray), of those that hit something: what a time-of-flight pixel
    /// straddling a silhouette reports, the surfaces weighted by the share each covers.
    pub(super) fn footprint_depth(&self, u: usize, v: usize) -> Option<f64> {
        let k = &self.k;
        let (du, dv) = self.jitter(v * k.width as usize + u);
        let (mut sum, mut n) = (0.0, 0usize);
        for sy in 0..3 {
            for sx in 0..3 {
                let ox = (sx as f64 + 0.5) / 3.0 - 0.5;
                let oy = (sy as f64 + 0.5) / 3.0 - 0.5;
                let ray = DVec3::new(
                    (u as f64 + du + ox - k.cx) / k.fx,
                    (v as f64 + dv + oy - k.cy) / k.fy,
                    1.0,
                );
                let mut best = f64::INFINITY;
                for (pi, prim) in self.prims.iter().enumerate() {
                    let Some((u0, v0, u1, v1)) = self.rects[pi] else {
                        continue;
                    };
                    if u < u0 || u >= u1 || v < v0 || v >= v1 {
                        continue;
                    }
                    if let Some(hit) = prim.shape.intersect(DVec3::ZERO, ray, 0.05) {
                        best = best.min(hit.t);
                    }
                }
                if best.is_finite() {
                    sum += best;
                    n += 1;
                }
            }
        }
        (n > 0).then(|| sum / n as f64)
    }

    /// Ray casts rows `v0..` (as many as the slices hold) and writes noisy depth (m), exact depth
    /// and hit kinds. `zb`/`hb` are scratch z-buffer and hit slices of the same rows.
    pub(super) fn band(
        &self,
        v0: usize,
        dm: &mut [f64],
        cm: &mut [f32],
        kd: &mut [HitKind],
        zb: &mut [f64],
        hb: &mut [(u32, HitKind)],
    ) {
        let k = &self.k;
        let w = k.width as usize;
        let rows = dm.len() / w;
        let mut rays = vec![DVec3::Z; rows * w];
        for r in 0..rows {
            for u in 0..w {
                let idx = (v0 + r) * w + u;
                let (du, dv) = self.jitter(idx);
                rays[r * w + u] = DVec3::new(
                    (u as f64 + du - k.cx) / k.fx,
                    ((v0 + r) as f64 + dv - k.cy) / k.fy,
                    1.0,
                );
            }
        }
        zb.iter_mut().for_each(|z| *z = f64::INFINITY);
        hb.iter_mut()
            .for_each(|x| *x = (u32::MAX, HitKind::Nothing));
        let mut normals = vec![DVec3::ZERO; rows * w];
        for (pi, prim) in self.prims.iter().enumerate() {
            let Some((u0, pv0, u1, pv1)) = self.rects[pi] else {
                continue;
            };
            // Nearest depth the shape can have: pixels already nearer skip the test.
            let near = prim
                .shape
                .bounds()
                .map(|(c, r)| c.z - r)
                .unwrap_or(f64::NEG_INFINITY);
            let (r0, r1) = (pv0.max(v0) - v0, pv1.min(v0 + rows).saturating_sub(v0));
            for r in r0..r1.max(r0) {
                for u in u0..u1 {
                    let li = r * w + u;
                    if zb[li] < near {
                        continue;
                    }
                    if let Some(hit) = prim.shape.intersect(DVec3::ZERO, rays[li], 0.05) {
                        if hit.t < zb[li] {
                            zb[li] = hit.t;
                            hb[li] = (pi as u32, prim.kind);
                            normals[li] = hit.normal;
                        }
                    }
                }
            }
        }
        for li in 0..rows * w {
            let (pi, kind) = hb[li];
            if pi == u32::MAX {
                continue;
            }
            let z = zb[li];
            cm[li] = z as f32;
            kd[li] = kind;
            if !self.noise_on {
                dm[li] = z;
                continue;
            }
            let prim = self.prims[pi as usize];
            let d = rays[li];
            let cos = normals[li].dot(-d.normalize()).abs().clamp(0.0, 1.0);
            let theta = cos.acos();
            let mat = self.materials.get(prim.material).unwrap_or(self.skin);
            let idx = v0 * w + li;
            let mut r = Rng::keyed(self.key, idx as u64, 2);
            if r.uniform() < noise::dropout_prob(mat, theta, cos) {
                continue;
            }
            if !sensor::is_tof(self.model) {
                // Structured light: disparity noise and quantisation, no multipath.
                dm[li] = sensor::structured_light(z, &mut r);
                continue;
            }
            let mut mm = z * 1000.0
                + noise::axial_sigma_mm(z, theta) * self.axial_scale * mat.noise_scale * r.normal();
            if matches!(kind, HitKind::Object(_))
                && !self.creases.is_empty()
                && mat.multipath_mm > 0.0
            {
                let p = d * z;
                let dist = self
                    .creases
                    .iter()
                    .map(|&(a, b)| seg_dist(p, a, b))
                    .fold(f64::INFINITY, f64::min);
                mm += noise::multipath_mm(mat, dist);
            }
            if mat.outlier_prob > 0.0 && r.uniform() < mat.outlier_prob {
                mm += r.normal() * mat.outlier_mm;
            }
            dm[li] = mm / 1000.0;
        }
    }
}
