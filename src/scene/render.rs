//! Scene: objects and operator turned into camera-frame shapes and ray cast into depth frames.

use super::config::{Material, ObjectConfig, SceneConfig};
use super::geom::Shape;
use super::noise;
use super::operator::{self, Side};
use super::SceneError;
use crate::frame::{Body, Frame, Intrinsics, Joint, TrackingState};
use crate::io::session::{Truth, TruthFrame, TruthHand, TruthPlane};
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

struct Prim {
    shape: Shape,
    material: usize,
    kind: HitKind,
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
    rot: DMat3,
    cam: DVec3,
    materials: Vec<Material>,
    statics: Vec<Prim>,
    /// Concave creases (camera frame) that multipath pulls.
    creases: Vec<(DVec3, DVec3)>,
    faces: BTreeMap<String, Face>,
    seed: u64,
    // Reused per-frame buffers.
    zbuf: Vec<f64>,
    hit: Vec<(u32, HitKind)>,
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

fn yaw(deg: f64) -> DMat3 {
    DMat3::from_rotation_z(deg.to_radians())
}

fn box_faces(c: DVec3, r: DMat3, h: DVec3) -> Vec<(&'static str, Face)> {
    let mut out = Vec::new();
    let names = [
        ("right", 0, 1.0),
        ("left", 0, -1.0),
        ("back", 1, 1.0),
        ("front", 1, -1.0),
        ("top", 2, 1.0),
        ("bottom", 2, -1.0),
    ];
    for (name, ax, sign) in names {
        let n = r.col(ax) * sign;
        let (a1, a2) = ((ax + 1) % 3, (ax + 2) % 3);
        let fc = c + n * h[ax];
        let u = r.col(a1) * h[a1];
        let v = r.col(a2) * h[a2];
        let mut corners = [fc - u - v, fc + u - v, fc + u + v, fc - u + v];
        if (corners[1] - corners[0])
            .cross(corners[2] - corners[1])
            .dot(n)
            < 0.0
        {
            corners.swap(1, 3);
        }
        out.push((name, Face { corners, normal: n }));
    }
    out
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

    /// Parses and checks a scene from TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let cfg: SceneConfig = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.into(),
            msg: e.to_string(),
        })?;
        let invalid = |msg: String| SceneError::Invalid {
            path: path.into(),
            msg,
        };
        cfg.validate().map_err(invalid)?;
        let intrinsics = cfg.camera.intrinsics.unwrap_or(Intrinsics::KINECT_V2);
        let cam = DVec3::from(cfg.camera.position);
        let zc = (DVec3::from(cfg.camera.look_at) - cam)
            .try_normalize()
            .ok_or_else(|| invalid("camera look_at equals its position".into()))?;
        let xc = zc
            .cross(DVec3::Z)
            .try_normalize()
            .ok_or_else(|| invalid("camera looks straight up or down".into()))?;
        let yc = zc.cross(xc);
        let rot = DMat3::from_cols(xc, yc, zc).transpose();
        let mut materials = Vec::new();
        let mut mat_index = BTreeMap::new();
        for (name, m) in &cfg.materials {
            mat_index.insert(name.clone(), materials.len());
            materials.push(m.clone());
        }
        let mut statics = Vec::new();
        let mut faces = BTreeMap::new();
        let mut creases_w: Vec<(DVec3, DVec3)> = Vec::new();
        let table_h = cfg.objects.iter().find_map(|o| match o {
            ObjectConfig::Table { height, .. } => Some(*height),
            _ => None,
        });
        let to_cam = |p: DVec3| rot * (p - cam);
        for (oi, obj) in cfg.objects.iter().enumerate() {
            let mat = match mat_index.get(obj.material()) {
                Some(&m) => m,
                None if obj.material() == "matte" => {
                    materials.push(Material::matte());
                    mat_index.insert("matte".into(), materials.len() - 1);
                    materials.len() - 1
                }
                None => {
                    return Err(invalid(format!(
                        "object '{}' uses undefined material '{}'",
                        obj.name(),
                        obj.material()
                    )))
                }
            };
            let kind = HitKind::Object(oi as u16);
            let mut boxes: Vec<(DVec3, DMat3, DVec3)> = Vec::new();
            match obj {
                ObjectConfig::Box {
                    size,
                    position,
                    yaw_deg,
                    name,
                    ..
                } => {
                    let r = yaw(*yaw_deg);
                    let h = DVec3::from(*size) * 0.5;
                    if h.min_element() <= 0.0 {
                        return Err(invalid(format!("box '{name}' has a non-positive size")));
                    }
                    let c = DVec3::from(*position) + DVec3::Z * h.z;
                    boxes.push((c, r, h));
                    for (fname, f) in box_faces(c, r, h) {
                        faces.insert(format!("{name}.{fname}"), f);
                    }
                    if table_h.is_some_and(|t| (position[2] - t).abs() < 1e-3) {
                        let f = &faces[&format!("{name}.bottom")];
                        for k in 0..4 {
                            creases_w.push((f.corners[k], f.corners[(k + 1) % 4]));
                        }
                    }
                }
                ObjectConfig::Angle {
                    name,
                    length,
                    flange,
                    web,
                    thickness,
                    position,
                    yaw_deg,
                    ..
                } => {
                    let r = yaw(*yaw_deg);
                    let p0 = DVec3::from(*position);
                    let (l, fw, wh, t) = (*length, *flange, *web, *thickness);
                    if l <= 0.0 || fw <= t || wh <= t || t <= 0.0 {
                        return Err(invalid(format!(
                            "angle '{name}' needs length > 0 and flange, web > thickness > 0"
                        )));
                    }
                    // Local frame: x along the length, y from the open front (−) to the web (+), z up.
                    let flange_c = p0 + r * DVec3::new(0.0, 0.0, t * 0.5);
                    let flange_h = DVec3::new(l * 0.5, fw * 0.5, t * 0.5);
                    let web_c = p0 + r * DVec3::new(0.0, fw * 0.5 - t * 0.5, t + (wh - t) * 0.5);
                    let web_h = DVec3::new(l * 0.5, t * 0.5, (wh - t) * 0.5);
                    boxes.push((flange_c, r, flange_h));
                    boxes.push((web_c, r, web_h));
                    let x = r.col(0) * (l * 0.5);
                    let y_in = r * DVec3::new(0.0, fw * 0.5 - t, 0.0);
                    let crease_a = p0 + y_in + DVec3::Z * t;
                    let front = p0 - r * DVec3::new(0.0, fw * 0.5, 0.0) + DVec3::Z * t;
                    let top = crease_a + DVec3::Z * (wh - t);
                    let ccw = |c: [DVec3; 4], n: DVec3| {
                        let mut c = c;
                        if (c[1] - c[0]).cross(c[2] - c[1]).dot(n) < 0.0 {
                            c.swap(1, 3);
                        }
                        Face {
                            corners: c,
                            normal: n,
                        }
                    };
                    faces.insert(
                        format!("{name}.flange_top"),
                        ccw([front - x, front + x, crease_a + x, crease_a - x], DVec3::Z),
                    );
                    let nweb = -r.col(1);
                    faces.insert(
                        format!("{name}.web_front"),
                        ccw([crease_a - x, crease_a + x, top + x, top - x], nweb),
                    );
                    creases_w.push((crease_a - x, crease_a + x));
                }
                ObjectConfig::Table { height, .. } => {
                    statics.push(Prim {
                        shape: Shape::Plane {
                            n: rot * DVec3::Z,
                            d: 0.0,
                        },
                        material: mat,
                        kind,
                    });
                    let n = rot * DVec3::Z;
                    let p = to_cam(DVec3::new(0.0, 0.0, *height));
                    statics.last_mut().expect("pushed").shape = Shape::Plane { n, d: -n.dot(p) };
                }
                ObjectConfig::Wall { y, .. } => {
                    let n = rot * DVec3::NEG_Y;
                    let p = to_cam(DVec3::new(0.0, *y, 0.0));
                    statics.push(Prim {
                        shape: Shape::Plane { n, d: -n.dot(p) },
                        material: mat,
                        kind,
                    });
                }
            }
            for (c, r, h) in boxes {
                statics.push(Prim {
                    shape: Shape::Box {
                        c: to_cam(c),
                        r: rot * r,
                        h,
                    },
                    material: mat,
                    kind,
                });
            }
        }
        if let Some(op) = &cfg.operator {
            operator::validate(op, cam).map_err(|m| invalid(format!("operator: {m}")))?;
        }
        if !cfg.teach_faces.is_empty() {
            if cfg.teach_faces.len() != 2 {
                return Err(invalid("teach_faces must name exactly two faces".into()));
            }
            for f in &cfg.teach_faces {
                if !faces.contains_key(f) {
                    return Err(invalid(format!(
                        "teach face '{f}' does not exist (faces: {})",
                        faces.keys().cloned().collect::<Vec<_>>().join(", ")
                    )));
                }
            }
        }
        let creases = creases_w
            .iter()
            .map(|&(a, b)| (to_cam(a), to_cam(b)))
            .collect();
        let n = intrinsics.len();
        let seed = cfg.seed;
        Ok(Scene {
            cfg,
            source_toml: text.to_string(),
            intrinsics,
            path: path.into(),
            rot,
            cam,
            materials,
            statics,
            creases,
            faces,
            seed,
            zbuf: vec![0.0; n],
            hit: vec![(u32::MAX, HitKind::Nothing); n],
        })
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

    /// A named face's plane in the camera frame (`normal·p + d = 0`, normal out of the object).
    pub fn face_plane(&self, name: &str) -> Option<TruthPlane> {
        let f = self.faces.get(name)?;
        let n = self.rot * f.normal;
        let p = self.to_camera(f.corners[0]);
        Some(TruthPlane {
            normal: n.to_array(),
            d: -n.dot(p),
            name: name.into(),
        })
    }

    /// The names of every face (for error messages and tools).
    pub fn face_names(&self) -> Vec<String> {
        self.faces.keys().cloned().collect()
    }

    /// The true edge between the two taught faces: the planes' intersection line clipped to both
    /// face rectangles; start is the end further left in the image.
    pub fn true_edge(&self) -> Option<([f64; 3], [f64; 3])> {
        let [a, b] = [self.cfg.teach_faces.first()?, self.cfg.teach_faces.get(1)?];
        let (fa, fb) = (self.faces.get(a)?, self.faces.get(b)?);
        let dir = fa.normal.cross(fb.normal);
        if dir.length() < 1e-6 {
            return None;
        }
        let dir = dir.normalize();
        // A point on both planes: solve in the span of the normals.
        let (na, nb) = (fa.normal, fb.normal);
        let (da, db) = (na.dot(fa.corners[0]), nb.dot(fb.corners[0]));
        let nn = na.dot(nb);
        let det = 1.0 - nn * nn;
        let p0 = na * ((da - db * nn) / det) + nb * ((db - da * nn) / det);
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for f in [fa, fb] {
            for k in 0..4 {
                let (c0, c1) = (f.corners[k], f.corners[(k + 1) % 4]);
                // Inside when (n × (c1 − c0)) · (p − c0) ≥ 0, linear in t. Face edges parallel to
                // the line (the shared edge itself) only need the line not to lie outside them.
                let e = f.normal.cross(c1 - c0);
                let (g0, g1) = (e.dot(p0 - c0), e.dot(dir));
                if g1.abs() < 1e-9 * e.length() {
                    if g0 < -1e-7 * e.length() {
                        return None;
                    }
                    continue;
                }
                let t = -g0 / g1;
                if g1 > 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !(t0 < t1) || !t0.is_finite() || !t1.is_finite() {
            return None;
        }
        let (s, e) = (self.to_camera(p0 + dir * t0), self.to_camera(p0 + dir * t1));
        let us = self
            .intrinsics
            .project(s.to_array())
            .map(|p| p[0])
            .unwrap_or(0.0);
        let ue = self
            .intrinsics
            .project(e.to_array())
            .map(|p| p[0])
            .unwrap_or(0.0);
        Some(if us <= ue {
            (s.to_array(), e.to_array())
        } else {
            (e.to_array(), s.to_array())
        })
    }

    /// Truth without frames: the taught planes and the true edge end points.
    pub fn truth_header(&self) -> Truth {
        let planes = self
            .cfg
            .teach_faces
            .iter()
            .filter_map(|f| self.face_plane(f))
            .collect();
        let (start, end) = self.true_edge().unwrap_or(([0.0; 3], [0.0; 3]));
        Truth {
            planes,
            start,
            end,
            frames: Vec::new(),
        }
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
        // their blend, weighted by how much of its footprint each covers (3×3 sub-rays).
        let nc = &self.cfg.noise;
        if noise_on && nc.flying_prob > 0.0 {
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
                                let edge = [idx - 1, idx + 1, idx - w, idx + w]
                                    .iter()
                                    .any(|&nb| clean[nb] > 0.0 && (clean[nb] - z).abs() > jump);
                                if !edge
                                    || Rng::keyed(ctx.key, idx as u64, 3).uniform()
                                        >= nc.flying_prob
                                {
                                    continue;
                                }
                                if let Some(zc) = ctx.footprint_depth(u, v) {
                                    // Keep the pixel's own noise on the blended depth.
                                    row[u] = src[idx] + (zc - z as f64);
                                }
                            }
                        }
                    });
                }
            });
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
        let mut bodies = Vec::new();
        let mut hands = Vec::new();
        if let Some(op) = &op {
            let table_h = self.cfg.objects.iter().find_map(|o| match o {
                ObjectConfig::Table { height, .. } => Some(*height),
                _ => None,
            });
            let mut joints = BTreeMap::new();
            for (ji, (name, pw)) in op.joints.iter().enumerate() {
                let pc = self.to_camera(*pw);
                let is_hand = name.starts_with("Hand")
                    || name.starts_with("Thumb")
                    || name.starts_with("Wrist");
                let sigma = if noise_on {
                    nc.hand_jitter_m * if is_hand { 1.0 } else { 0.4 }
                } else {
                    0.0
                };
                let jit = smooth_jitter(self.seed, ji as u64, t, i as u64) * sigma;
                let p = pc + jit;
                let state = match k.project(p.to_array()) {
                    Some([pu, pv])
                        if pu >= 0.0
                            && pv >= 0.0
                            && pu < w as f64
                            && pv < h as f64
                            && p.z > zmin =>
                    {
                        if table_h.is_some_and(|th| pw.z < th - 0.02) {
                            TrackingState::Inferred
                        } else {
                            TrackingState::Tracked
                        }
                    }
                    _ => TrackingState::NotTracked,
                };
                joints.insert(
                    name.to_string(),
                    Joint {
                        p: round_mm(p),
                        state,
                    },
                );
            }
            bodies.push(Body { id: 0, joints });
            for (hp, hm) in &op.hands {
                let mut th = self.truth_hand(hp, hm, &op);
                let (pu, pv) = (th.tip_px[0].round(), th.tip_px[1].round());
                th.tip_visible =
                    pu >= 0.0 && pv >= 0.0 && (pu as usize) < w && (pv as usize) < h && {
                        let idx = pv as usize * w + pu as usize;
                        matches!(self.hit[idx].1, HitKind::Hand(s) if s == hp.side)
                            && (self.zbuf[idx] - th.tip[2]).abs() < 0.03
                    };
                hands.push(th);
            }
        }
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

    /// The truth of frame `i` alone (hand poses, fingertips, gestures), without ray casting
    /// (`tip_visible` is false: nothing was rendered to see it).
    pub fn render_truth_only(&self, i: usize) -> TruthFrame {
        let t = i as f64 / self.cfg.fps;
        let hands = match self
            .cfg
            .operator
            .as_ref()
            .map(|o| operator::pose(o, t, self.cam))
        {
            Some(op) => op
                .hands
                .iter()
                .map(|(hp, hm)| self.truth_hand(hp, hm, &op))
                .collect(),
            None => Vec::new(),
        };
        TruthFrame {
            index: i as u32,
            hands,
        }
    }

    /// A hand's truth: the fingertip on the visible surface of its end cap (moved toward the
    /// camera by the cap radius), its pixel, gesture and whether it is above the navel.
    fn truth_hand(
        &self,
        hp: &operator::HandPose,
        hm: &operator::HandModel,
        op: &operator::OperatorPose,
    ) -> TruthHand {
        let spine_mid_z = op
            .joints
            .iter()
            .find(|(n, _)| *n == "SpineMid")
            .map(|j| j.1.z)
            .unwrap_or(0.0);
        let cap = self.to_camera(hm.tip);
        let tip_c = cap - cap.normalize() * hm.tip_radius;
        TruthHand {
            side: hp.side.name().into(),
            tip_px: self
                .intrinsics
                .project(tip_c.to_array())
                .unwrap_or([-1.0, -1.0]),
            tip: tip_c.to_array(),
            gesture: hp.gesture.name().into(),
            fingers: hp.gesture.fingers(),
            palm: self.to_camera(hp.palm).to_array(),
            raised: hp.palm.z > spine_mid_z,
            tip_visible: false,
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

/// Screen rectangle (u0, v0, u1, v1) a shape can cover; `None` when it is behind the camera.
fn screen_rect(shape: &Shape, k: &Intrinsics, margin: f64) -> Option<(usize, usize, usize, usize)> {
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
struct PixelCtx<'a> {
    k: Intrinsics,
    lat: f64,
    noise_on: bool,
    prims: &'a [&'a Prim],
    rects: &'a [Option<(usize, usize, usize, usize)>],
    materials: &'a [Material],
    skin: &'a Material,
    creases: &'a [(DVec3, DVec3)],
    axial_scale: f64,
    key: u64,
}

impl PixelCtx<'_> {
    /// Pixel `idx`'s lateral ray jitter (pixels), the same for its ray and its footprint.
    fn jitter(&self, idx: usize) -> (f64, f64) {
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
    fn footprint_depth(&self, u: usize, v: usize) -> Option<f64> {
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
    fn band(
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

fn round_mm(p: DVec3) -> [f64; 3] {
    [
        (p.x * 1e4).round() / 1e4,
        (p.y * 1e4).round() / 1e4,
        (p.z * 1e4).round() / 1e4,
    ]
}

fn seg_dist(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// Skeleton tracking jitter with unit σ per axis: three sinusoids of random frequency and phase
/// (slow wobble, as Kinect joint estimates drift) plus a white part, stateless in time.
fn smooth_jitter(seed: u64, joint: u64, t: f64, frame: u64) -> DVec3 {
    let mut out = DVec3::ZERO;
    for axis in 0..3 {
        let mut r = Rng::new(&[seed, joint, axis, 4]);
        let mut s = 0.0;
        for f in [0.4, 1.1, 2.7] {
            let freq = f * (0.7 + 0.6 * r.uniform());
            let ph = r.uniform() * std::f64::consts::TAU;
            s += (std::f64::consts::TAU * freq * t + ph).sin();
        }
        // Three unit sinusoids have variance 1.5; scale the smooth part to variance 0.8.
        let smooth = s * (0.8f64 / 1.5).sqrt();
        let mut wr = Rng::new(&[seed, joint, axis, frame, 5]);
        out[axis as usize] = smooth + wr.normal() * 0.2f64.sqrt();
    }
    out
}
