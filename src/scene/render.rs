//! A renderable scene and its frame loop: the static shapes, the operator posed at the frame's time,
//! ray cast in bands with sensor noise and mixed pixels, then the skeleton and the truth.

use super::config::{Material, SceneConfig, SensorModel};
use super::geom::Shape;
use super::operator::{self, Side};
use super::raycast::{screen_rect, PixelCtx};
use super::SceneError;
use crate::frame::{Frame, Intrinsics};
use crate::io::session::TruthFrame;
use crate::rng::Rng;
use glam::{DMat3, DVec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a pixel's ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HitKind {
    Nothing,
    /// A static object (index into the scene's objects).
    Object(u16),
    /// Operator body (not hands).
    Body,
    /// A hand.
    Hand(Side),
}

pub(super) struct Prim {
    pub(super) shape: Shape,
    pub(super) material: usize,
    pub(super) kind: HitKind,
}

/// A named planar face of an object: rectangle corners (world, counter-clockwise seen from
/// outside) and outward normal.
#[derive(Clone, Debug)]
pub struct Face {
    pub corners: [DVec3; 4],
    pub normal: DVec3,
}

/// A renderable scene.
pub struct Scene {
    pub cfg: SceneConfig,
    /// The TOML text it was loaded from.
    pub source_toml: String,
    pub intrinsics: Intrinsics,
    pub path: PathBuf,
    /// World → camera rotation (rows: camera x, y, z axes in world) and camera centre.
    pub(super) rot: DMat3,
    pub(super) cam: DVec3,
    pub(super) materials: Vec<Material>,
    pub(super) statics: Vec<Prim>,
    /// Concave creases (camera frame) that multipath pulls.
    pub(super) creases: Vec<(DVec3, DVec3)>,
    pub(super) faces: BTreeMap<String, Face>,
    pub(super) seed: u64,
    // Reused per-frame buffers.
    pub(super) zbuf: Vec<f64>,
    pub(super) hit: Vec<(u32, HitKind)>,
}

/// One rendered frame with its truth and the clean (noise-free) depth for tests.
pub struct RenderedFrame {
    pub frame: Frame,
    pub truth: TruthFrame,
    /// Exact ray depth in metres before noise (0 = nothing hit), per pixel.
    pub clean_m: Vec<f32>,
    /// What each pixel's ray hit.
    pub kinds: Vec<HitKind>,
}

impl Scene {
    /// Loads a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = crate::limits::read_text(path).map_err(|e| SceneError::Read {
            path: path.into(),
            source: e,
        })?;
        Scene::from_toml(&text, path)
    }

    /// Loads a built-in scene by name (see [`super::BUILTIN`]).
    pub fn builtin(name: &str) -> Result<Scene, SceneError> {
        let (_, text) = super::BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| SceneError::Invalid {
                path: name.into(),
                msg: "no built-in scene of that name".into(),
            })?;
        Scene::from_toml(text, Path::new(&format!("scenes/{name}.toml")))
    }

    /// The noise seed in use.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Replaces the noise seed.
    pub fn set_seed(&mut self, seed: u64) {
        self.seed = seed;
    }

    /// Turns all noise off (exact geometry) or on.
    pub fn set_noise_disabled(&mut self, disabled: bool) {
        self.cfg.noise.disabled = disabled;
    }

    /// Number of frames in the sequence.
    pub fn frame_count(&self) -> usize {
        (self.cfg.duration_s * self.cfg.fps).round().max(1.0) as usize
    }

    /// World point to camera frame.
    pub fn to_camera(&self, p: DVec3) -> DVec3 {
        self.rot * (p - self.cam)
    }

    /// The distance along the ray from `o` along unit `dir` (world frame) to the first static
    /// object it meets (the operator is not static), `None` when it meets none.
    pub fn first_static_hit(&self, o: DVec3, dir: DVec3) -> Option<f64> {
        let (oc, dc) = (self.to_camera(o), self.rot * dir);
        self.statics
            .iter()
            .filter_map(|p| p.shape.intersect(oc, dc, 1e-6).map(|h| h.t))
            .min_by(f64::total_cmp)
    }

    /// Renders frame `i` (0-based). Deterministic in (scene, seed, i).
    pub fn render(&mut self, i: usize) -> RenderedFrame {
        let k = self.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let t = i as f64 / self.cfg.fps;
        let noise_on = !self.cfg.noise.disabled;
        let op = self
            .cfg
            .operator
            .as_ref()
            .map(|o| operator::pose(o, t, self.cam));
        let mut prims: Vec<&Prim> = self.statics.iter().collect();
        let mut dynamic: Vec<Prim> = Vec::new();
        if let Some(op) = &op {
            let skin = self.materials.len(); // past the scene's materials: skin, matte
            for (si, s) in op.shapes.iter().enumerate() {
                let kind = if (op.right_hand_range.0..op.right_hand_range.1).contains(&si) {
                    HitKind::Hand(Side::Right)
                } else if (op.left_hand_range.0..op.left_hand_range.1).contains(&si) {
                    HitKind::Hand(Side::Left)
                } else {
                    HitKind::Body
                };
                dynamic.push(Prim {
                    shape: self.shape_to_cam(s),
                    material: skin,
                    kind,
                });
            }
        }
        prims.extend(dynamic.iter());
        // Front to back, unbounded planes last, so the z-buffer test skips most hidden shapes.
        let near = |p: &Prim| {
            p.shape
                .bounds()
                .map(|(c, r)| c.z - r)
                .unwrap_or(f64::INFINITY)
        };
        prims.sort_by(|a, b| near(a).total_cmp(&near(b)));
        let lat = if noise_on {
            self.cfg.noise.lateral_px
        } else {
            0.0
        };
        let margin = 3.0 + 4.0 * lat;
        let rects: Vec<Option<(usize, usize, usize, usize)>> = prims
            .iter()
            .map(|p| screen_rect(&p.shape, &k, margin))
            .collect();
        let skin = Material::matte();
        let ctx = PixelCtx {
            k,
            lat,
            noise_on,
            prims: &prims,
            rects: &rects,
            materials: &self.materials,
            skin: &skin,
            creases: &self.creases,
            axial_scale: self.cfg.noise.axial_scale,
            model: self.cfg.noise.model,
            key: crate::rng::hash(&[self.seed, i as u64]),
        };
        // Ray cast and per-pixel noise in bands of rows, one band per core.
        let mut depth_m = vec![0.0f64; w * h];
        let mut clean_m = vec![0.0f32; w * h];
        let mut kinds = vec![HitKind::Nothing; w * h];
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .clamp(1, 8);
        let band = h.div_ceil(threads);
        std::thread::scope(|sc| {
            let chunks = depth_m
                .chunks_mut(band * w)
                .zip(clean_m.chunks_mut(band * w))
                .zip(kinds.chunks_mut(band * w))
                .zip(
                    self.zbuf
                        .chunks_mut(band * w)
                        .zip(self.hit.chunks_mut(band * w)),
                );
            for (bi, (((dm, cm), kd), (zb, hb))) in chunks.enumerate() {
                let ctx = &ctx;
                sc.spawn(move || ctx.band(bi * band, dm, cm, kd, zb, hb));
            }
        });
        // Flying (mixed) pixels: a pixel on a depth discontinuity sees both surfaces and reports
        // their blend, weighted by how much of its footprint each covers (3×3 sub-rays), or a
        // random depth between them, by the sensor model.
        let nc = &self.cfg.noise;
        let model = nc.model;
        if noise_on && nc.flying_prob > 0.0 && super::sensor::is_tof(model) {
            let jump = nc.flying_jump_m as f32;
            let src = depth_m.clone();
            let (src, clean) = (&src, &clean_m);
            // In bands of rows, one per core (the sub-rays are the costly part).
            std::thread::scope(|sc| {
                for (bi, rows) in depth_m.chunks_mut(band * w).enumerate() {
                    let ctx = &ctx;
                    sc.spawn(move || {
                        for (r, row) in rows.chunks_mut(w).enumerate() {
                            let v = bi * band + r;
                            if v == 0 || v + 1 >= h {
                                continue;
                            }
                            for u in 1..w.saturating_sub(1) {
                                let idx = v * w + u;
                                let z = clean[idx];
                                if z == 0.0 || src[idx] == 0.0 {
                                    continue;
                                }
                                let nbs = [idx - 1, idx + 1, idx - w, idx + w];
                                let edge = nbs
                                    .iter()
                                    .any(|&nb| clean[nb] > 0.0 && (clean[nb] - z).abs() > jump);
                                let mut rng = Rng::keyed(ctx.key, idx as u64, 3);
                                if !edge || rng.uniform() >= nc.flying_prob {
                                    continue;
                                }
                                let blended = if model == SensorModel::RandomFlying {
                                    let far = nbs
                                        .iter()
                                        .map(|&nb| clean[nb])
                                        .filter(|&c| c > 0.0)
                                        .fold(z, f32::max);
                                    let near = nbs
                                        .iter()
                                        .map(|&nb| clean[nb])
                                        .filter(|&c| c > 0.0)
                                        .fold(z, f32::min);
                                    Some(super::sensor::random_flying(
                                        near as f64,
                                        far as f64,
                                        &mut rng,
                                    ))
                                } else {
                                    ctx.footprint_depth(u, v)
                                };
                                if let Some(zc) = blended {
                                    // Keep the pixel's own noise on the blended depth.
                                    row[u] = src[idx] + (zc - z as f64);
                                }
                            }
                        }
                    });
                }
            });
        }
        if noise_on {
            match model {
                SensorModel::FlyingRemoved => super::sensor::edge_aware_filter(&mut depth_m, w, h),
                SensorModel::ContactHoles => super::sensor::contact_holes(
                    &mut depth_m,
                    &clean_m,
                    &k,
                    &self.creases,
                    nc.contact_hole_m,
                    ctx.key,
                ),
                SensorModel::StructuredLight => {
                    super::sensor::projector_shadows(&mut depth_m, &clean_m, &k)
                }
                SensorModel::Footprint | SensorModel::RandomFlying => {}
            }
        }
        let [zmin, zmax] = self.cfg.camera.range_m;
        let depth: Vec<u16> = depth_m
            .iter()
            .map(|&z| {
                if z >= zmin && z <= zmax {
                    (z * 1000.0).round() as u16
                } else {
                    0
                }
            })
            .collect();
        // Skeleton and truth.
        let (bodies, hands) = match &op {
            Some(op) => self.skeleton_and_hands(op, i, t),
            None => (Vec::new(), Vec::new()),
        };
        RenderedFrame {
            frame: Frame {
                index: i as u32,
                t_ms: (t * 1000.0 * 1000.0).round() / 1000.0,
                width: k.width,
                height: k.height,
                depth,
                bodies,
            },
            truth: TruthFrame {
                index: i as u32,
                hands,
            },
            clean_m,
            kinds,
        }
    }

    fn shape_to_cam(&self, s: &Shape) -> Shape {
        let r = self.rot;
        let p = |x: DVec3| self.to_camera(x);
        match *s {
            Shape::Plane { n, d } => {
                let nc = r * n;
                let pt = p(-n * d);
                Shape::Plane {
                    n: nc,
                    d: -nc.dot(pt),
                }
            }
            Shape::Box { c, r: m, h } => Shape::Box {
                c: p(c),
                r: r * m,
                h,
            },
            Shape::Capsule { a, b, r: rad } => Shape::Capsule {
                a: p(a),
                b: p(b),
                r: rad,
            },
            Shape::Sphere { c, r: rad } => Shape::Sphere { c: p(c), r: rad },
            Shape::Ellipsoid { c, r: m, s } => Shape::Ellipsoid {
                c: p(c),
                r: r * m,
                s,
            },
        }
    }
}

impl Scene {
    /// How far the operator's arms fall short of the timeline's hand targets, metres (the
    /// largest over every keyframe; 0 when every target is reachable).
    /// The first time (seconds, sampled every `step_s`) at which one of `joints` projects
    /// outside the image with a `margin_px` border, or lies nearer than the range: a tracker
    /// loses a joint out of view, and the safety gate then holds the teach-in paused.
    pub fn joint_out_of_view(&self, joints: &[&str], step_s: f64, margin_px: f64) -> Option<f64> {
        let op = self.cfg.operator.as_ref()?;
        let k = self.intrinsics;
        let n = (self.cfg.duration_s / step_s.max(1e-3)).ceil() as usize;
        (0..=n).map(|i| i as f64 * step_s).find(|&t| {
            let pose = operator::pose(op, t, self.cam);
            pose.joints
                .iter()
                .filter(|(name, _)| joints.contains(name))
                .any(|(_, pw)| {
                    let c = self.to_camera(*pw);
                    match k.project(c.to_array()) {
                        Some([u, v]) => {
                            c.z <= self.cfg.camera.range_m[0]
                                || u < margin_px
                                || v < margin_px
                                || u > k.width as f64 - 1.0 - margin_px
                                || v > k.height as f64 - 1.0 - margin_px
                        }
                        None => true,
                    }
                })
        })
    }

    /// The largest wrist bend of the operator's key poses, degrees (0 without an operator).
    pub fn max_wrist_bend_deg(&self) -> f64 {
        self.key_pose_maxima().1
    }

    /// What no operator could do in the key poses: a hand target more than
    /// [`super::random::REACH_SLACK_M`] out of reach (the arm model stops the hand short of
    /// it), or a pointing hand that bends the wrist by more than
    /// [`super::operator::MAX_WRIST_BEND_DEG`] (plus [`super::random::WRIST_BEND_SLACK_DEG`]),
    /// which the renderer draws anyway. One line each; none for a feasible scene. The
    /// randomizer redraws such a draw; `pointpath render` warns of a scene file's.
    pub fn pose_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let (short, bend) = self.key_pose_maxima();
        if short > super::random::REACH_SLACK_M {
            out.push(format!(
                "a hand target lies {:.0} cm beyond the operator's reach: the hand is drawn short of it",
                short * 100.0
            ));
        }
        if bend > super::operator::MAX_WRIST_BEND_DEG + super::random::WRIST_BEND_SLACK_DEG {
            out.push(format!(
                "a key pose bends the operator's wrist by {bend:.0}° (a wrist holds {:.0}° at most): the hand is drawn bent that far anyway; point it away from the shoulder",
                super::operator::MAX_WRIST_BEND_DEG
            ));
        }
        out
    }

    /// The largest reach shortfall (m) and wrist bend (degrees) over the operator's poses at
    /// its keys, each key posed once ((0, 0) without an operator).
    fn key_pose_maxima(&self) -> (f64, f64) {
        let Some(op) = &self.cfg.operator else {
            return (0.0, 0.0);
        };
        op.keys
            .iter()
            .map(|k| operator::pose(op, k.t, self.cam))
            .fold((0.0f64, 0.0f64), |(s, b), p| {
                (s.max(p.reach_shortfall), b.max(p.wrist_bend_deg))
            })
    }
}
