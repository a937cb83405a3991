//! The scene file (`scenes/*.toml`): camera, sensor noise, materials, objects, operator timeline.

use serde::Deserialize;
use std::collections::BTreeMap;

fn d_fps() -> f64 {
    30.0
}
fn d_one() -> f64 {
    1.0
}

/// A whole scene file. World frame: z up, metres; the camera looks at the workpiece from the front.
#[derive(Clone, Debug, Deserialize)]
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
    /// The two faces taught, as `"object_name.face"`; they give truth planes and the true edge.
    #[serde(default)]
    pub teach_faces: Vec<String>,
    #[serde(default)]
    pub operator: Option<OperatorConfig>,
}

/// Camera placement in the world; intrinsics default to the Kinect v2's.
#[derive(Clone, Debug, Deserialize)]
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
#[derive(Clone, Debug, Deserialize)]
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
        }
    }
}

/// How a surface answers the time-of-flight sensor.
#[derive(Clone, Debug, Deserialize)]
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
#[derive(Clone, Debug, Deserialize)]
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
    /// The horizontal table top at `height`, infinite.
    Table {
        name: String,
        height: f64,
        material: String,
    },
    /// A vertical wall at world y = `y`, facing −y, infinite.
    Wall {
        name: String,
        y: f64,
        material: String,
    },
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
#[derive(Clone, Debug, Deserialize)]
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
    pub keys: Vec<Keyframe>,
}
fn d_face() -> f64 {
    -90.0
}
fn d_height() -> f64 {
    1.78
}

/// A timeline keyframe: where each hand is and what it shows from time `t` on. Positions
/// interpolate linearly to the next key; the gesture changes at the key.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    pub t: f64,
    /// Where the operator stands from this key on (world x, y); default: the operator's position.
    #[serde(default)]
    pub body: Option<[f64; 2]>,
    pub right: HandKey,
    pub left: HandKey,
}

/// One hand at a keyframe.
#[derive(Clone, Debug, Deserialize)]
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
