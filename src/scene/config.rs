//! The scene file (`scenes/*.toml`): camera, sensor noise, materials, objects, operator timeline.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

fn d_fps() -> f64 {
    30.0
}
fn d_one() -> f64 {
    1.0
}

/// A whole scene file. World frame: z up, metres; the camera looks at the workpiece from the front.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    pub name: String,
    /// Default noise seed (`--seed` overrides).
    #[serde(default)]
    pub seed: u64,
    #[serde(default = "d_fps")]
    pub fps: f64,
    /// Length of the sequence in seconds (`--frames` overrides the frame count).
    pub duration_s: f64,
    pub camera: CameraConfig,
    #[serde(default)]
    pub noise: NoiseConfig,
    #[serde(default)]
    pub materials: BTreeMap<String, Material>,
    pub objects: Vec<ObjectConfig>,
    /// The faces taught in order, as `"object_name.face"`; they give truth planes and the true
    /// edge (the first two), and with more than two the true seam. From the third on, an entry
    /// `"a.face~a.other"` is face `a.face` confirmed again near its edge with `a.other` (a face
    /// out of view): an outline edge, whose truth is that edge.
    #[serde(default)]
    pub teach_faces: Vec<String>,
    /// How a seam's further edges pair its faces (with more than two teach faces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seam: Option<crate::seam::SeamMode>,
    #[serde(default)]
    pub operator: Option<OperatorConfig>,
}

/// Camera placement in the world; intrinsics default to the Kinect v2's.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    #[serde(default)]
    pub intrinsics: Option<crate::frame::Intrinsics>,
    /// Valid depth range in metres (Kinect v2: 0.5–4.5).
    #[serde(default = "d_range")]
    pub range_m: [f64; 2],
}
fn d_range() -> [f64; 2] {
    [0.5, 4.5]
}

/// Sensor noise common to every material.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseConfig {
    /// Scale on the axial σ model (1 = Fankhauser et al. 2015).
    #[serde(default = "d_one")]
    pub axial_scale: f64,
    /// Lateral jitter of each pixel's ray, σ in pixels.
    #[serde(default = "d_lat")]
    pub lateral_px: f64,
    /// Probability that a pixel on a depth discontinuity becomes a flying (mixed) pixel.
    #[serde(default = "d_fly")]
    pub flying_prob: f64,
    /// Depth jump between 4-neighbours that counts as a discontinuity, metres.
    #[serde(default = "d_jump")]
    pub flying_jump_m: f64,
    /// Skeleton jitter σ at the hands (m); other joints get half.
    #[serde(default = "d_jit")]
    pub hand_jitter_m: f64,
    /// Turns all noise off (exact geometry), for tests of the geometry itself.
    #[serde(default)]
    pub disabled: bool,
    /// How the sensor forms depth at silhouettes and contacts (see [`SensorModel`]).
    #[serde(default)]
    pub model: SensorModel,
    /// Tracking drops per joint per second (the joint turns `inferred` or `not_tracked`).
    #[serde(default)]
    pub joint_drop_rate: f64,
    /// Length of one tracking drop, seconds.
    #[serde(default = "d_drop_s")]
    pub joint_drop_s: f64,
    /// With [`SensorModel::ContactHoles`], how far from a face–table contact pixels are lost, m.
    #[serde(default = "d_hole")]
    pub contact_hole_m: f64,
}
fn d_drop_s() -> f64 {
    0.3
}
fn d_hole() -> f64 {
    0.015
}

/// How the simulated sensor forms depth where surfaces meet or overlap; the sources of each
/// model are in `scene::sensor`'s module doc.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorModel {
    /// Time of flight (Kinect v2): a pixel straddling a silhouette reports the blend of the
    /// surfaces it sees, weighted by the share of its footprint each covers.
    #[default]
    Footprint,
    /// Time of flight with flying pixels at a uniformly random depth between the two surfaces.
    RandomFlying,
    /// Time of flight after an edge-aware filter (libfreenect2's): flying pixels removed.
    FlyingRemoved,
    /// Time of flight with holes where a face meets the table (no return near the contact).
    ContactHoles,
    /// Structured light (Kinect v1 class): disparity noise and 1/8-pixel disparity
    /// quantisation, projector shadows beside silhouettes instead of mixed pixels, no multipath.
    StructuredLight,
}

impl SensorModel {
    pub const ALL: [SensorModel; 5] = [
        SensorModel::Footprint,
        SensorModel::RandomFlying,
        SensorModel::FlyingRemoved,
        SensorModel::ContactHoles,
        SensorModel::StructuredLight,
    ];

    /// Lower-case name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            SensorModel::Footprint => "footprint",
            SensorModel::RandomFlying => "random_flying",
            SensorModel::FlyingRemoved => "flying_removed",
            SensorModel::ContactHoles => "contact_holes",
            SensorModel::StructuredLight => "structured_light",
        }
    }
}
fn d_lat() -> f64 {
    0.5
}
fn d_fly() -> f64 {
    0.6
}
fn d_jump() -> f64 {
    0.04
}
fn d_jit() -> f64 {
    0.025
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig {
            axial_scale: 1.0,
            lateral_px: d_lat(),
            flying_prob: d_fly(),
            flying_jump_m: d_jump(),
            hand_jitter_m: d_jit(),
            disabled: false,
            model: SensorModel::Footprint,
            joint_drop_rate: 0.0,
            joint_drop_s: d_drop_s(),
            contact_hole_m: d_hole(),
        }
    }
}

/// How a surface answers the time-of-flight sensor.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Multiplier on the axial σ model.
    #[serde(default = "d_one")]
    pub noise_scale: f64,
    /// Base probability of no measurement.
    #[serde(default)]
    pub dropout: f64,
    /// Extra dropout probability at grazing incidence, growing as sin⁴θ.
    #[serde(default)]
    pub dropout_grazing: f64,
    /// Dropout probability near specular (normal) incidence, below `specular_deg`.
    #[serde(default)]
    pub saturation: f64,
    #[serde(default = "d_spec")]
    pub specular_deg: f64,
    /// Probability of a large outlier.
    #[serde(default)]
    pub outlier_prob: f64,
    /// σ of the outliers, mm.
    #[serde(default)]
    pub outlier_mm: f64,
    /// Multipath: extra path length at a concave crease, mm, decaying with distance from it.
    #[serde(default)]
    pub multipath_mm: f64,
    /// Decay length of the multipath bias, metres.
    #[serde(default = "d_mpr")]
    pub multipath_range_m: f64,
}
fn d_spec() -> f64 {
    8.0
}
fn d_mpr() -> f64 {
    0.02
}

impl Material {
    /// The renderer's material presets by name: cardboard, aluminium treated with developer
    /// spray, raw aluminium, painted (the values of the shipped scenes; sources in
    /// `scene::random`'s module doc).
    pub fn presets() -> BTreeMap<String, Material> {
        let mut m = BTreeMap::new();
        m.insert("cardboard".to_string(), Material::matte());
        m.insert(
            "aluminium_treated".into(),
            Material {
                noise_scale: 1.2,
                dropout: 0.003,
                dropout_grazing: 0.08,
                outlier_prob: 0.0005,
                outlier_mm: 15.0,
                multipath_mm: 2.0,
                ..Material::matte()
            },
        );
        m.insert(
            "aluminium_raw".into(),
            Material {
                noise_scale: 1.6,
                dropout: 0.02,
                dropout_grazing: 0.25,
                saturation: 0.25,
                specular_deg: 8.0,
                outlier_prob: 0.01,
                outlier_mm: 40.0,
                multipath_mm: 6.0,
                multipath_range_m: 0.03,
            },
        );
        m.insert(
            "painted".into(),
            Material {
                dropout: 0.0005,
                dropout_grazing: 0.02,
                multipath_mm: 0.0,
                ..Material::matte()
            },
        );
        m
    }

    /// Cardboard-like Lambertian surface.
    pub fn matte() -> Self {
        Material {
            noise_scale: 1.0,
            dropout: 0.001,
            dropout_grazing: 0.05,
            saturation: 0.0,
            specular_deg: d_spec(),
            outlier_prob: 0.0,
            outlier_mm: 0.0,
            multipath_mm: 1.0,
            multipath_range_m: d_mpr(),
        }
    }
}

/// One static object.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum ObjectConfig {
    /// A carton: `size` (x, y, z) metres, resting at `position` (centre of its bottom face), yawed.
    Box {
        name: String,
        size: [f64; 3],
        position: [f64; 3],
        #[serde(default)]
        yaw_deg: f64,
        material: String,
    },
    /// An angle profile: a flange lying flat (width `flange` along local y) and a web standing
    /// at its back edge (height `web`), both `thickness` thick, `length` along local x.
    Angle {
        name: String,
        length: f64,
        flange: f64,
        web: f64,
        thickness: f64,
        position: [f64; 3],
        #[serde(default)]
        yaw_deg: f64,
        material: String,
    },
    /// A horizontal table top at `height`: infinite, or with `size` (x, y metres) a solid bench
    /// from the floor up, centred at `position` (world x, y), yawed by `yaw_deg`.
    Table {
        name: String,
        height: f64,
        material: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        size: Option<[f64; 2]>,
        #[serde(default)]
        position: [f64; 2],
        #[serde(default)]
        yaw_deg: f64,
    },
    /// A vertical wall at world y = `y`, facing −y, infinite.
    Wall {
        name: String,
        y: f64,
        material: String,
    },
}

impl SceneConfig {
    /// The scene with every workpiece object (not the table or wall) in the preset material
    /// `name` (see [`Material::presets`]), its name suffixed with it.
    pub fn with_workpiece_material(mut self, name: &str) -> Result<SceneConfig, String> {
        let presets = Material::presets();
        let m = presets.get(name).ok_or_else(|| {
            format!(
                "no material preset '{name}' (presets: {})",
                presets.keys().cloned().collect::<Vec<_>>().join(", ")
            )
        })?;
        self.materials.insert(name.to_string(), m.clone());
        for o in &mut self.objects {
            if let ObjectConfig::Box { material, .. } | ObjectConfig::Angle { material, .. } = o {
                *material = name.to_string();
            }
        }
        self.name = format!("{}/{name}", self.name);
        Ok(self)
    }
}

impl ObjectConfig {
    pub fn name(&self) -> &str {
        match self {
            ObjectConfig::Box { name, .. }
            | ObjectConfig::Angle { name, .. }
            | ObjectConfig::Table { name, .. }
            | ObjectConfig::Wall { name, .. } => name,
        }
    }
    pub fn material(&self) -> &str {
        match self {
            ObjectConfig::Box { material, .. }
            | ObjectConfig::Angle { material, .. }
            | ObjectConfig::Table { material, .. }
            | ObjectConfig::Wall { material, .. } => material,
        }
    }
}

/// The operator standing behind the workpiece, facing the camera.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorConfig {
    /// World (x, y) of the feet.
    pub position: [f64; 2],
    /// Direction the operator faces, degrees about world z (−90 = toward −y).
    #[serde(default = "d_face")]
    pub facing_deg: f64,
    /// Body height, metres.
    #[serde(default = "d_height")]
    pub height: f64,
    /// Hand length (wrist crease to the middle fingertip), metres.
    #[serde(default = "d_hand_length")]
    pub hand_length: f64,
    /// Palm width across the knuckles, metres.
    #[serde(default = "d_palm_width")]
    pub palm_width: f64,
    /// Index finger radius at its base, metres.
    #[serde(default = "d_finger_radius")]
    pub finger_radius: f64,
    /// Upper arm and forearm lengths relative to the height's usual proportions.
    #[serde(default = "d_one")]
    pub arm_scale: f64,
    /// Torso and limb girth relative to the model's.
    #[serde(default = "d_one")]
    pub girth: f64,
    pub keys: Vec<Keyframe>,
}
fn d_hand_length() -> f64 {
    super::operator::HAND_LENGTH_M
}
fn d_palm_width() -> f64 {
    super::operator::PALM_WIDTH_M
}
fn d_finger_radius() -> f64 {
    super::operator::FINGER_RADIUS_M
}
fn d_face() -> f64 {
    -90.0
}
fn d_height() -> f64 {
    1.78
}

/// A timeline keyframe: where each hand is and what it shows from time `t` on. Positions
/// interpolate linearly to the next key; the gesture changes at the key.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    pub t: f64,
    /// Where the operator stands from this key on (world x, y); default: the operator's position.
    #[serde(default)]
    pub body: Option<[f64; 2]>,
    /// Which way the operator faces from this key on (degrees from world +x, counter-clockwise),
    /// turning between keys along the shorter way; default: the operator's `facing_deg`.
    #[serde(default)]
    pub facing_deg: Option<f64>,
    pub right: HandKey,
    pub left: HandKey,
}

/// One hand at a keyframe.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HandKey {
    /// `fist`, `point`, `pistol`, `rock` or `open`.
    pub gesture: String,
    /// False: the arm hangs down beside the body (below the navel) and `pos`/`point_at` are ignored.
    #[serde(default = "d_true")]
    pub raised: bool,
    /// Keep the previous key's hand position and direction; only the gesture changes.
    #[serde(default)]
    pub hold: bool,
    /// Palm centre, world.
    #[serde(default)]
    pub pos: Option<[f64; 3]>,
    /// World point the extended fingertip is placed at, `standoff` metres back along `dir`.
    #[serde(default)]
    pub point_at: Option<[f64; 3]>,
    #[serde(default = "d_standoff")]
    pub standoff: f64,
    /// Direction the fingers point, world (normalised).
    #[serde(default = "d_dir")]
    pub dir: [f64; 3],
    /// Rotation of the palm about `dir`, degrees (0: palm faces the camera).
    #[serde(default)]
    pub roll_deg: f64,
}
fn d_true() -> bool {
    true
}
fn d_standoff() -> f64 {
    0.02
}
fn d_dir() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// Checks one number against its allowed range; the message names the key.
fn num(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{key} = {v} is not a finite number"));
    }
    if v < lo || v > hi {
        return Err(format!(
            "{key} = {v} is outside the allowed range {lo} to {hi}"
        ));
    }
    Ok(())
}

fn vec3(key: &str, v: &[f64; 3], lim: f64) -> Result<(), String> {
    for (c, x) in ["x", "y", "z"].iter().zip(v) {
        num(&format!("{key}.{c}"), *x, -lim, lim)?;
    }
    Ok(())
}

/// Largest coordinate a scene may use, metres.
const WORLD_M: f64 = 1000.0;

impl SceneConfig {
    /// Checks every number of the scene against its allowed range (finite, and within what the
    /// renderer models), naming the key of the first one that is not.
    pub fn validate(&self) -> Result<(), String> {
        num("fps", self.fps, 1.0, crate::limits::MAX_FPS)?;
        num(
            "duration_s",
            self.duration_s,
            1e-3,
            crate::limits::MAX_DURATION_S,
        )?;
        let frames = self.duration_s * self.fps;
        if frames > crate::limits::MAX_FRAMES as f64 {
            return Err(format!(
                "duration_s × fps = {frames:.0} frames, more than the {} allowed",
                crate::limits::MAX_FRAMES
            ));
        }
        let c = &self.camera;
        vec3("camera.position", &c.position, WORLD_M)?;
        vec3("camera.look_at", &c.look_at, WORLD_M)?;
        num("camera.range_m[0]", c.range_m[0], 0.0, 100.0)?;
        num("camera.range_m[1]", c.range_m[1], 0.0, 100.0)?;
        if c.range_m[0] >= c.range_m[1] {
            return Err(format!(
                "camera.range_m = {:?}: the near limit must be below the far one",
                c.range_m
            ));
        }
        if let Some(k) = &c.intrinsics {
            k.validate()
                .map_err(|m| format!("camera.intrinsics: {m}"))?;
        }
        let n = &self.noise;
        num("noise.axial_scale", n.axial_scale, 0.0, 100.0)?;
        num("noise.lateral_px", n.lateral_px, 0.0, 10.0)?;
        num("noise.flying_prob", n.flying_prob, 0.0, 1.0)?;
        num("noise.flying_jump_m", n.flying_jump_m, 1e-4, 10.0)?;
        num("noise.hand_jitter_m", n.hand_jitter_m, 0.0, 1.0)?;
        num("noise.joint_drop_rate", n.joint_drop_rate, 0.0, 10.0)?;
        num("noise.joint_drop_s", n.joint_drop_s, 0.01, 60.0)?;
        num("noise.contact_hole_m", n.contact_hole_m, 0.0, 0.2)?;
        for (name, m) in &self.materials {
            let k = |f: &str| format!("materials.{name}.{f}");
            num(&k("noise_scale"), m.noise_scale, 0.0, 100.0)?;
            num(&k("dropout"), m.dropout, 0.0, 1.0)?;
            num(&k("dropout_grazing"), m.dropout_grazing, 0.0, 1.0)?;
            num(&k("saturation"), m.saturation, 0.0, 1.0)?;
            num(&k("specular_deg"), m.specular_deg, 0.0, 90.0)?;
            num(&k("outlier_prob"), m.outlier_prob, 0.0, 1.0)?;
            num(&k("outlier_mm"), m.outlier_mm, 0.0, 10_000.0)?;
            num(&k("multipath_mm"), m.multipath_mm, 0.0, 1000.0)?;
            num(&k("multipath_range_m"), m.multipath_range_m, 1e-4, 10.0)?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            let k = |f: &str| format!("objects[{i}] ('{}').{f}", o.name());
            match o {
                ObjectConfig::Box {
                    size,
                    position,
                    yaw_deg,
                    ..
                } => {
                    vec3(&k("size"), size, 100.0)?;
                    vec3(&k("position"), position, WORLD_M)?;
                    num(&k("yaw_deg"), *yaw_deg, -3600.0, 3600.0)?;
                }
                ObjectConfig::Angle {
                    length,
                    flange,
                    web,
                    thickness,
                    position,
                    yaw_deg,
                    ..
                } => {
                    num(&k("length"), *length, 0.0, 100.0)?;
                    num(&k("flange"), *flange, 0.0, 100.0)?;
                    num(&k("web"), *web, 0.0, 100.0)?;
                    num(&k("thickness"), *thickness, 0.0, 100.0)?;
                    vec3(&k("position"), position, WORLD_M)?;
                    num(&k("yaw_deg"), *yaw_deg, -3600.0, 3600.0)?;
                }
                ObjectConfig::Table { height, .. } => {
                    num(&k("height"), *height, -WORLD_M, WORLD_M)?
                }
                ObjectConfig::Wall { y, .. } => num(&k("y"), *y, -WORLD_M, WORLD_M)?,
            }
        }
        if let Some(op) = &self.operator {
            num("operator.position.x", op.position[0], -WORLD_M, WORLD_M)?;
            num("operator.position.y", op.position[1], -WORLD_M, WORLD_M)?;
            num("operator.facing_deg", op.facing_deg, -3600.0, 3600.0)?;
            num("operator.height", op.height, 0.5, 2.5)?;
            num("operator.hand_length", op.hand_length, 0.10, 0.30)?;
            num("operator.palm_width", op.palm_width, 0.04, 0.15)?;
            num("operator.finger_radius", op.finger_radius, 0.003, 0.02)?;
            num("operator.arm_scale", op.arm_scale, 0.7, 1.4)?;
            num("operator.girth", op.girth, 0.5, 2.0)?;
            if op.keys.len() > crate::limits::MAX_FRAMES {
                return Err(format!(
                    "operator.keys: {} keyframes is too many",
                    op.keys.len()
                ));
            }
            for (i, key) in op.keys.iter().enumerate() {
                let kk = |f: &str| format!("operator.keys[{i}].{f}");
                num(&kk("t"), key.t, 0.0, crate::limits::MAX_DURATION_S)?;
                if let Some(b) = key.body {
                    num(&kk("body.x"), b[0], -WORLD_M, WORLD_M)?;
                    num(&kk("body.y"), b[1], -WORLD_M, WORLD_M)?;
                }
                if let Some(f) = key.facing_deg {
                    num(&kk("facing_deg"), f, -360.0, 360.0)?;
                }
                for (side, h) in [("right", &key.right), ("left", &key.left)] {
                    let hk = |f: &str| kk(&format!("{side}.{f}"));
                    if let Some(p) = &h.pos {
                        vec3(&hk("pos"), p, WORLD_M)?;
                    }
                    if let Some(p) = &h.point_at {
                        vec3(&hk("point_at"), p, WORLD_M)?;
                    }
                    num(&hk("standoff"), h.standoff, 0.0, 2.0)?;
                    vec3(&hk("dir"), &h.dir, 1e6)?;
                    num(&hk("roll_deg"), h.roll_deg, -3600.0, 3600.0)?;
                }
            }
        }
        Ok(())
    }
}
