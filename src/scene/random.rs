//! Randomized teach-in scenes: one seed gives a whole scene (room, camera, workpiece, operator,
//! sensor and a two-face teach-in timeline) drawn from wide ranges, so that the detectors are
//! measured on people, rooms and sensors other than the built-in scenes'.
//!
//! The ranges and their sources:
//! - **Operator body**: height 1.55–1.95 m (the 5th–95th percentile span of adult stature,
//!   ISO/TR 7250-2 summary tables); hand length 16–21 cm, palm width 7–9.5 cm, index finger
//!   radius 7–10 mm (the same tables' hand dimensions, both sexes); arm segment lengths ±8 %
//!   and girth 0.85–1.2 about the stature's proportions.
//! - **Where the operator stands**: behind the workpiece, beside it (left or right) or turned
//!   by up to ±35° away from the camera, 1.2–3.0 m from the camera (the Kinect v2's working
//!   range for skeleton tracking is 0.5–4.5 m; 1.2–3 m keeps the whole upper body in view).
//! - **Workbench and workpiece**: a solid bench 0.70–1.10 m high (seated to standing work
//!   heights, DIN 33406); on it a carton 20–45 × 15–35 × 10–35 cm, or an aluminium angle
//!   profile, yawed by up to ±55°; cardboard, aluminium treated with developer spray or raw.
//! - **Camera**: 1.2–2.3 m high, 1.0–2.3 m from the workpiece horizontally, within ±25° of
//!   facing the operator's side, tilted down to the workpiece; Kinect v2 intrinsics with ±3 %
//!   focal length and ±8 px principal point (unit-to-unit spread of factory calibrations), or a
//!   Kinect v1's 640×480, f = 525 px with the structured-light model.
//! - **Pointing style**: touching the face with the finger at 20–90° to it, or hovering
//!   2–40 cm away with the hand above the navel (the pointing ray); "above" means by at least
//!   [`NAVEL_MARGIN_M`], as the gate's hand joint jitters. A touch whose hand would be
//!   below the navel becomes a hover from above (what an operator does when the gate pauses)
//!   one time in four; otherwise the draw is redrawn. Half the draws are touches, and these take
//!   the upper part of the ranges (bench 0.95–1.10 m, carton height 20–35 cm, stature
//!   1.55–1.80 m), so that touches, which need a face high enough, are not rare.
//! - **Handedness**: one operator in four points with the left hand.
//! - **Skeleton**: hand joint jitter σ 1–4 cm (Kinect v2 hand joints jitter by centimetres,
//!   Otte et al., "Accuracy and reliability of the Kinect v2 for ... ", PLoS ONE 2016); tracking
//!   drops of 0–0.05 per joint per second, 0.2–0.5 s long, to inferred or not tracked.
//! - **Sensor**: one of the five [`SensorModel`]s (see `scene::sensor` for their sources),
//!   axial noise ×0.8–1.5, lateral jitter 0.3–0.8 px, flying-pixel probability 0.3–0.9.
//! - **Timeline**: hands down for 0.4–1.0 s first, or (one in three) raised from the start, so
//!   that no hands-down background exists before teaching; point 1.0–1.4 s, fist 0.6–0.9 s per
//!   face.
//!
//! A draw is rejected (and the seed's next draw taken) where the operator could not do the
//! teach-in: a target out of reach, a pointing hand that no elbow position lets the wrist hold
//! within 90° of the forearm (a wrist flexes by about 80° at most: Ryu et al., "Functional ranges of
//! motion of the wrist joint", J. Hand Surg. 16A, 1991), a target or the pointing fingertip
//! hidden from the camera, a hovering finger whose line to its target an object blocks,
//! a joint the safety gate reads leaving the image, or the navel hidden behind the bench (the
//! gate, failing closed, would hold the teach-in paused; an operator is told to stand where the
//! camera sees the waist).

use super::config::{
    CameraConfig, HandKey, Keyframe, Material, NoiseConfig, ObjectConfig, OperatorConfig,
    SceneConfig, SensorModel,
};
use crate::frame::Intrinsics;
use crate::rng::Rng;
use glam::DVec3;

/// How far beyond [`super::operator::MAX_WRIST_BEND_DEG`] a key pose's wrist may bend before
/// the draw is redrawn, degrees: the arm model searches elbow positions in 5° steps, and a
/// pose it accepts bends by at most the limit, so anything beyond this is its fallback.
pub const WRIST_BEND_SLACK_DEG: f64 = 0.5;

/// How far a key pose's hand may fall short of its target before the draw is redrawn, metres.
pub const REACH_SLACK_M: f64 = 0.02;

/// A hovering finger's line of sight to its target is clear: the line from the fingertip
/// along the pointing meets no object before the target (within 5 mm of it). An operator
/// points at what he can see: a draw whose pointing ray ran 4 mm inside the top of the carton
/// between the finger and the bench it named (held-out seed 30629) named the carton's top, and
/// no detector can tell that pointing from one at the top. (Rays 1.5 cm beside the line were
/// tried as well; they meet the target's face or the one beside it 3–7 cm early at a grazing
/// approach, which is a fair pointing, in 13 % of draws.)
fn line_of_sight_clear(scene: &super::Scene, tip: DVec3, dir: DVec3, standoff: f64) -> bool {
    scene
        .first_static_hit(tip, dir)
        .is_none_or(|t| t >= standoff - 0.005)
}

/// How the operator points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointingStyle {
    /// The fingertip on the face.
    Touch,
    /// The fingertip held away from the face; the pointing ray finds it.
    Hover,
}

impl PointingStyle {
    pub fn name(self) -> &'static str {
        match self {
            PointingStyle::Touch => "touch",
            PointingStyle::Hover => "hover",
        }
    }
}

/// Where the operator stands relative to the workpiece.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    Behind,
    Beside,
}

/// A generated scene and what was drawn for it (for the evaluation's rows).
#[derive(Clone, Debug)]
pub struct RandomScene {
    pub seed: u64,
    pub cfg: SceneConfig,
    /// The style of each of the two confirmations (a touch below the navel becomes a hover).
    pub styles: [PointingStyle; 2],
    pub sensor: SensorModel,
    pub placement: Placement,
    pub left_handed: bool,
    /// True when the edge is concave (a face against the bench, or the angle's inside corner).
    pub concave: bool,
    /// True when the hands are raised from the first frame (no hands-down background first).
    pub raised_from_start: bool,
}

impl RandomScene {
    /// The pointing style of the scene: `touch` when both confirmations touch, `hover` when
    /// both hover, else `mixed`.
    pub fn style_name(&self) -> &'static str {
        match self.styles {
            [PointingStyle::Touch, PointingStyle::Touch] => "touch",
            [PointingStyle::Hover, PointingStyle::Hover] => "hover",
            _ => "mixed",
        }
    }

    /// The scene file text.
    pub fn toml(&self) -> String {
        let head = format!(
            "# Randomized teach-in scene, seed {} (pointpath render --randomize {}).\n# sensor {}, pointing {}, operator {}, {}-handed, {} edge{}\n",
            self.seed,
            self.seed,
            self.sensor.name(),
            self.style_name(),
            match self.placement {
                Placement::Behind => "behind the workpiece",
                Placement::Beside => "beside the workpiece",
            },
            if self.left_handed { "left" } else { "right" },
            if self.concave { "concave" } else { "convex" },
            if self.raised_from_start {
                ", hands raised from the start"
            } else {
                ""
            }
        );
        head + &toml::to_string(&self.cfg).unwrap_or_default()
    }
}

struct Draw(Rng);

impl Draw {
    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.0.uniform()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.0.uniform() < p
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[((self.0.uniform() * v.len() as f64) as usize).min(v.len() - 1)]
    }
}

/// A face of the workpiece or bench in world coordinates: corners (counter-clockwise from
/// outside) and outward normal.
#[derive(Clone, Copy, Debug)]
struct FaceW {
    name: &'static str,
    c: [DVec3; 4],
    n: DVec3,
}

fn box_faces(centre: DVec3, size: DVec3, yaw_deg: f64) -> Vec<FaceW> {
    let r = glam::DMat3::from_rotation_z(yaw_deg.to_radians());
    super::build::BOX_FACES
        .iter()
        .filter(|f| f.0 != "bottom")
        .map(|&(name, ax, sign)| {
            let (c, n) = super::build::box_face(centre, r, size * 0.5, ax, sign);
            FaceW { name, c, n }
        })
        .collect()
}

/// A point inside a face at (s, t) of its two sides.
fn on_face(f: &FaceW, s: f64, t: f64) -> DVec3 {
    f.c[0] + (f.c[1] - f.c[0]) * s + (f.c[3] - f.c[0]) * t
}

fn centre(f: &FaceW) -> DVec3 {
    (f.c[0] + f.c[1] + f.c[2] + f.c[3]) * 0.25
}

/// How squarely a face looks at the camera: the cosine between its normal and the direction to
/// the camera.
fn facing(f: &FaceW, cam: DVec3) -> f64 {
    f.n.dot((cam - centre(f)).normalize())
}

/// How far above the navel a pointing palm is held, metres. The gate compares the skeleton's
/// hand joint with its navel joint, both jittering by centimetres (σ up to 4 cm for a hand), and
/// pauses 3 cm below the navel: an operator who knows the gate keeps the hand a hand's width
/// above it, else the teach-in pauses at random mid-pointing (5–6 cm did, in 1 of 6 seeds).
pub const NAVEL_MARGIN_M: f64 = 0.10;

/// The hand key that points at `target` on a face with normal `n` (world), in `style`, from a
/// shoulder at `shoulder`; the hand must stay above `navel_z`. `None` when no such pose exists.
#[allow(clippy::too_many_arguments)]
fn pointing_key(
    d: &mut Draw,
    style: PointingStyle,
    target: DVec3,
    n: DVec3,
    shoulder: DVec3,
    navel_z: f64,
    finger_radius: f64,
    hand_length: f64,
    touch_may_hover: bool,
) -> Option<(HandKey, PointingStyle)> {
    let palm_back = 0.13 * hand_length / super::operator::HAND_LENGTH_M;
    let key = |dir: DVec3, standoff: f64| HandKey {
        gesture: "point".into(),
        raised: true,
        hold: false,
        pos: None,
        point_at: Some(target.to_array()),
        standoff,
        dir: dir.to_array(),
        roll_deg: 0.0,
    };
    if style == PointingStyle::Touch {
        // The finger at β to the face, leaning away from the operator.
        let beta = d.u(20.0, 90.0).to_radians();
        let away = target - shoulder;
        let t = (away - n * away.dot(n)).normalize_or(n.any_orthonormal_vector());
        let dir = (-n * beta.sin() + t * beta.cos()).normalize();
        let palm = target - dir * (palm_back + finger_radius);
        if palm.z > navel_z + NAVEL_MARGIN_M && (palm - shoulder).length() < 0.75 {
            return Some((key(dir, finger_radius), PointingStyle::Touch));
        }
        if !touch_may_hover {
            return None;
        }
    }
    // Hover: from above the navel, along a line between the shoulder's and the face's.
    let standoff = d.u(0.02, 0.40);
    let mut dir = ((target - shoulder).normalize() * 0.5 - n * 0.5).normalize();
    for _ in 0..8 {
        let palm = target - dir * (standoff + palm_back);
        if palm.z > navel_z + NAVEL_MARGIN_M && (palm - shoulder).length() < 0.7 {
            return Some((key(dir, standoff), PointingStyle::Hover));
        }
        // Come more from above (and nearer the shoulder).
        dir = (dir + DVec3::new(0.0, 0.0, -0.35)).normalize();
    }
    None
}

fn lowered() -> HandKey {
    HandKey {
        gesture: "open".into(),
        raised: false,
        hold: false,
        pos: None,
        point_at: None,
        standoff: 0.02,
        dir: [0.0, 0.0, 1.0],
        roll_deg: 0.0,
    }
}

fn held(gesture: &str) -> HandKey {
    HandKey {
        gesture: gesture.into(),
        hold: true,
        ..lowered()
    }
}

fn neutral(pos: DVec3) -> HandKey {
    HandKey {
        gesture: "fist".into(),
        raised: true,
        pos: Some(pos.to_array()),
        dir: [0.0, 0.0, 1.0],
        ..lowered()
    }
}

/// Draws the scene of `seed`, retrying internally (a new draw of every range) until the
/// operator can reach both faces with the hand above the navel and the faces face the camera.
/// Deterministic in the seed.
pub fn generate(seed: u64) -> RandomScene {
    (0..10_000u64)
        .find_map(|attempt| try_generate(seed, attempt))
        .expect("some draw of the ranges gives a feasible scene")
}

fn try_generate(seed: u64, attempt: u64) -> Option<RandomScene> {
    let mut d = Draw(Rng::new(&[seed, attempt, 0x5EED]));
    // Bench and workpiece (world: z up; the workpiece at the origin).
    // A touch needs the hand above the navel at the face: touch scenes take the upper part of
    // the bench, workpiece and (below) stature ranges.
    let touch = d.chance(0.5);
    let bench_h = if touch {
        d.u(0.95, 1.10)
    } else {
        d.u(0.70, 1.10)
    };
    let material = d.pick(&[
        "cardboard",
        "cardboard",
        "aluminium_treated",
        "aluminium_raw",
    ]);
    let yaw = d.u(-55.0, 55.0);
    let angle_profile = material != "cardboard" && d.chance(0.4);
    let size = if angle_profile {
        DVec3::new(d.u(0.30, 0.45), d.u(0.12, 0.18), d.u(0.10, 0.15))
    } else {
        DVec3::new(
            d.u(0.20, 0.45),
            d.u(0.15, 0.35),
            if touch {
                d.u(0.2, 0.35)
            } else {
                d.u(0.10, 0.35)
            },
        )
    };
    // Camera: in front (−y) of the workpiece within ±25°, looking down at it.
    let az = d.u(-25.0, 25.0).to_radians();
    let dist = d.u(1.0, 2.3);
    let cam_h = d.u(1.2, 2.3).max(bench_h + size.z + 0.3);
    let cam = DVec3::new(dist * az.sin(), -dist * az.cos(), cam_h);
    let look = DVec3::new(d.u(-0.1, 0.1), d.u(-0.05, 0.1), bench_h + size.z * 0.5);
    let sensor = d.pick(&SensorModel::ALL);
    let intrinsics = if sensor == SensorModel::StructuredLight {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        }
    } else {
        let k = Intrinsics::KINECT_V2;
        let f = k.fx * d.u(0.97, 1.03);
        Intrinsics {
            fx: f,
            fy: f,
            cx: k.cx + d.u(-8.0, 8.0),
            cy: k.cy + d.u(-8.0, 8.0),
            ..k
        }
    };
    // Teach faces.
    let (faces, concave): ([String; 2], bool);
    let targets: [DVec3; 2];
    let normals: [DVec3; 2];
    let wp_centre = DVec3::new(0.0, 0.0, bench_h);
    if angle_profile {
        // Flange lying flat, web standing at its back edge: the inside corner faces the camera.
        let r = glam::DMat3::from_rotation_z(yaw.to_radians());
        let (l, fw, wh) = (size.x, size.y, size.z);
        let web_n = -r.col(1);
        let flange_pt = wp_centre + r * DVec3::new(d.u(-0.3, 0.3) * l, d.u(-0.35, 0.1) * fw, 0.004);
        let web_pt = wp_centre
            + r * DVec3::new(
                d.u(-0.3, 0.3) * l,
                fw * 0.5 - 0.004,
                0.004 + d.u(0.35, 0.7) * wh,
            );
        if web_n.dot((cam - web_pt).normalize()) < 0.3 {
            return None;
        }
        faces = ["wp.flange_top".into(), "wp.web_front".into()];
        targets = [flange_pt, web_pt];
        normals = [DVec3::Z, web_n];
        concave = true;
    } else {
        let fs = box_faces(wp_centre + DVec3::Z * size.z * 0.5, size, yaw);
        let visible: Vec<&FaceW> = fs
            .iter()
            .filter(|f| f.name != "top" && facing(f, cam) > 0.3)
            .collect();
        let top = fs.iter().find(|f| f.name == "top")?;
        if visible.is_empty() || facing(top, cam) < 0.25 {
            return None;
        }
        let side =
            *visible[((d.0.uniform() * visible.len() as f64) as usize).min(visible.len() - 1)];
        let side_pt = on_face(&side, d.u(0.3, 0.7), d.u(0.3, 0.7));
        if d.chance(0.3) {
            // The side against the bench (a concave edge seen at a grazing angle).
            let bottom_mid = (side.c[0] + side.c[1]) * 0.5;
            let along = (side.c[1] - side.c[0]).normalize();
            let bench_pt = DVec3::new(bottom_mid.x, bottom_mid.y, bench_h)
                + side.n * d.u(0.06, 0.14)
                + along * d.u(-0.25, 0.25) * (side.c[1] - side.c[0]).length();
            faces = [format!("wp.{}", side.name), "bench.top".into()];
            targets = [side_pt, bench_pt];
            normals = [side.n, DVec3::Z];
            concave = true;
        } else {
            let top_pt = on_face(top, d.u(0.3, 0.7), d.u(0.3, 0.7));
            faces = ["wp.top".into(), format!("wp.{}", side.name)];
            targets = [top_pt, side_pt];
            normals = [DVec3::Z, side.n];
            concave = false;
        }
    }
    let order_swap = d.chance(0.5);
    let (faces, targets, normals) = if order_swap {
        (
            [faces[1].clone(), faces[0].clone()],
            [targets[1], targets[0]],
            [normals[1], normals[0]],
        )
    } else {
        (faces, targets, normals)
    };
    // Operator.
    let height = if touch {
        d.u(1.55, 1.80)
    } else {
        d.u(1.55, 1.95)
    };
    let k = height / 1.78;
    let hand_length = d.u(0.16, 0.21);
    let palm_width = d.u(0.07, 0.095);
    let finger_radius = d.u(0.007, 0.010);
    let left_handed = d.chance(0.25);
    let placement = if d.chance(0.5) {
        Placement::Behind
    } else {
        Placement::Beside
    };
    let to_cam = (DVec3::new(cam.x, cam.y, 0.0)).normalize();
    let lateral = DVec3::new(-to_cam.y, to_cam.x, 0.0);
    let half = size.x.max(size.y) * 0.5;
    let foot = match placement {
        Placement::Behind => -to_cam * (half + d.u(0.25, 0.45)) + lateral * d.u(-0.25, 0.25),
        Placement::Beside => {
            let side = if d.chance(0.5) { 1.0 } else { -1.0 };
            lateral * side * (half + d.u(0.30, 0.50)) - to_cam * d.u(-0.05, 0.25)
        }
    };
    let op_cam = (cam - DVec3::new(foot.x, foot.y, 1.2 * k)).length();
    if !(1.2..=3.0).contains(&op_cam) {
        return None;
    }
    if DVec3::new(foot.x, foot.y, 0.0).length() - 0.2 < half + 0.03 {
        return None;
    }
    let face_cam = (cam - foot).truncate();
    let facing_deg = face_cam.y.atan2(face_cam.x).to_degrees() + d.u(-35.0, 35.0);
    let fa = facing_deg.to_radians();
    let fwd = DVec3::new(fa.cos(), fa.sin(), 0.0);
    let right = fwd.cross(DVec3::Z);
    let side_sign = if left_handed { -1.0 } else { 1.0 };
    let shoulder =
        DVec3::new(foot.x, foot.y, 0.0) + right * (0.19 * k * side_sign) + DVec3::Z * 1.43 * k;
    let other_shoulder =
        DVec3::new(foot.x, foot.y, 0.0) - right * (0.19 * k * side_sign) + DVec3::Z * 1.43 * k;
    let navel_z = 1.18 * k;
    // The touched point must be in front of the operator (not behind the body).
    for t in &targets {
        if (*t - shoulder).truncate().dot(fwd.truncate()) < 0.05 {
            return None;
        }
    }
    let style = if touch {
        PointingStyle::Touch
    } else {
        PointingStyle::Hover
    };
    // A touch the operator cannot make above the navel becomes a hover one time in four; else
    // the draw is redrawn, so that touches are not rare (they need a high face).
    let touch_may_hover = d.chance(0.25);
    let mut keys_point = Vec::new();
    let mut sights = Vec::new();
    let mut styles = [style; 2];
    for i in 0..2 {
        let (key, st) = pointing_key(
            &mut d,
            style,
            targets[i],
            normals[i],
            shoulder,
            navel_z,
            finger_radius,
            hand_length,
            touch_may_hover,
        )?;
        styles[i] = st;
        if st == PointingStyle::Hover {
            let dir = DVec3::from(key.dir);
            sights.push((targets[i] - dir * key.standoff, dir, key.standoff));
        }
        keys_point.push(key);
    }
    let free = neutral(other_shoulder + fwd * 0.22 - DVec3::Z * 0.12 * k);
    let point_neutral = neutral(shoulder + fwd * 0.22 - DVec3::Z * 0.12 * k);
    // Timeline.
    let raised_from_start = d.chance(1.0 / 3.0);
    let mut keys: Vec<Keyframe> = Vec::new();
    let mut push = |t: f64, pointing: HandKey, other: HandKey| {
        let (right, left) = if left_handed {
            (other, pointing)
        } else {
            (pointing, other)
        };
        keys.push(Keyframe {
            t,
            body: None,
            facing_deg: None,
            right,
            left,
        });
    };
    let mut t = 0.0;
    if raised_from_start {
        push(t, point_neutral.clone(), free.clone());
        t += d.u(0.4, 0.8);
        push(t, held("fist"), held("fist"));
    } else {
        push(t, lowered(), lowered());
        t += d.u(0.4, 1.0);
        push(t, lowered(), lowered());
        t += 0.5;
        push(t, point_neutral.clone(), free.clone());
        t += d.u(0.2, 0.5);
        push(t, held("fist"), held("fist"));
    }
    let mut holds = Vec::new();
    for kp in keys_point {
        t += d.u(0.4, 0.7);
        push(t, kp, held("fist"));
        let hold = d.u(1.0, 1.4);
        holds.push(t + hold * 0.5);
        t += hold;
        push(t, held("fist"), held("fist"));
        t += d.u(0.6, 0.9);
        push(t, held("fist"), held("fist"));
    }
    t += 0.5;
    push(t, point_neutral, free);
    t += 0.5;
    push(t, lowered(), lowered());
    let duration = t + 0.6;
    // The bench: its near edge 20 cm in front of the operator's feet (the body stays out of
    // it), its far edge 15–40 cm beyond the workpiece, 0.9–1.6 m wide.
    let a = (DVec3::new(foot.x, foot.y, 0.0)).normalize_or(DVec3::Y);
    let near_edge = DVec3::new(foot.x, foot.y, 0.0).length() - 0.2;
    let far_edge = -(half + d.u(0.15, 0.40));
    let mid = a * ((near_edge + far_edge) * 0.5);
    let bench = ObjectConfig::Table {
        name: "bench".into(),
        height: bench_h,
        material: "painted".into(),
        size: Some([d.u(0.9, 1.6), near_edge - far_edge]),
        position: [mid.x, mid.y],
        yaw_deg: a.y.atan2(a.x).to_degrees() - 90.0,
    };
    // Objects.
    let mut objects = vec![
        bench,
        ObjectConfig::Table {
            name: "floor".into(),
            height: 0.0,
            material: "painted".into(),
            size: None,
            position: [0.0, 0.0],
            yaw_deg: 0.0,
        },
        ObjectConfig::Wall {
            name: "wall".into(),
            y: d.u(1.6, 3.5),
            material: "painted".into(),
        },
    ];
    if angle_profile {
        objects.push(ObjectConfig::Angle {
            name: "wp".into(),
            length: size.x,
            flange: size.y,
            web: size.z,
            thickness: 0.004,
            position: wp_centre.to_array(),
            yaw_deg: yaw,
            material: material.into(),
        });
    } else {
        objects.push(ObjectConfig::Box {
            name: "wp".into(),
            size: size.to_array(),
            position: wp_centre.to_array(),
            yaw_deg: yaw,
            material: material.into(),
        });
    }
    let noise = NoiseConfig {
        axial_scale: d.u(0.8, 1.5),
        lateral_px: d.u(0.3, 0.8),
        flying_prob: d.u(0.3, 0.9),
        hand_jitter_m: d.u(0.01, 0.04),
        model: sensor,
        joint_drop_rate: d.u(0.0, 0.05),
        joint_drop_s: d.u(0.2, 0.5),
        contact_hole_m: d.u(0.01, 0.025),
        ..NoiseConfig::default()
    };
    let cfg = SceneConfig {
        name: format!("random_{seed}"),
        seed,
        fps: 30.0,
        duration_s: duration,
        camera: CameraConfig {
            position: cam.to_array(),
            look_at: look.to_array(),
            intrinsics: Some(intrinsics),
            range_m: if sensor == SensorModel::StructuredLight {
                [0.5, 4.0]
            } else {
                [0.5, 4.5]
            },
        },
        noise,
        materials: Material::presets(),
        objects,
        teach_faces: faces.to_vec(),
        seam: None,
        operator: Some(OperatorConfig {
            position: [foot.x, foot.y],
            facing_deg,
            height,
            hand_length,
            palm_width,
            finger_radius,
            arm_scale: d.u(0.92, 1.08),
            girth: d.u(0.85, 1.2),
            keys,
        }),
    };
    // The operator must reach every target (the arm model clamps otherwise), nor bend the
    // wrist beyond what a wrist does: where no elbow position keeps a pointing hand within the
    // arm model's wrist limit (a hand pointing back toward the shoulder), the renderer falls
    // back to a wrist bent by up to 145° ([`super::Scene::pose_problems`]).
    let scene = super::Scene::from_config(cfg.clone(), std::path::Path::new("random")).ok()?;
    if !scene.pose_problems().is_empty() {
        return None;
    }
    if !sights
        .iter()
        .all(|&(tip, dir, standoff)| line_of_sight_clear(&scene, tip, dir, standoff))
    {
        return None;
    }
    scene.true_edge()?;
    // An operator stands where the camera sees the joints the safety gate reads.
    if scene
        .joint_out_of_view(&crate::teach::GATE_JOINTS, 0.1, 6.0)
        .is_some()
    {
        return None;
    }
    // A person points where the camera sees the fingertip, at faces the camera sees: the
    // fingertip visible in the middle of each hold, each target visible at the start.
    // The same for the navel: behind a high bench the tracker only infers it, and the gate,
    // failing closed, pauses (an operator is told to stand where the camera sees the waist).
    let mut scene = scene;
    let side = if left_handed { "left" } else { "right" };
    for h in &holds {
        let rf = scene.render((h * 30.0).round() as usize);
        if !rf
            .truth
            .hands
            .iter()
            .any(|th| th.side == side && th.tip_visible)
        {
            return None;
        }
        let navel = rf.frame.bodies.first()?.joints.get("SpineMid")?.p;
        let [u, v] = scene.intrinsics.project(navel)?;
        let (w, hh) = (
            scene.intrinsics.width as f64,
            scene.intrinsics.height as f64,
        );
        if u < 0.0 || v < 0.0 || u >= w || v >= hh {
            return None;
        }
        let i = v as usize * w as usize + u as usize;
        if matches!(rf.kinds[i], super::render::HitKind::Object(_))
            && (rf.clean_m[i] as f64) < navel[2] - 0.05
        {
            return None;
        }
    }
    let first = scene.render(0);
    for tg in &targets {
        let c = scene.to_camera(*tg);
        let Some([u, v]) = scene.intrinsics.project(c.to_array()) else {
            return None;
        };
        let (x, y) = (u.round() as i64, v.round() as i64);
        let (w, hh) = (
            scene.intrinsics.width as i64,
            scene.intrinsics.height as i64,
        );
        if x < 0 || y < 0 || x >= w || y >= hh {
            return None;
        }
        let i = (y * w + x) as usize;
        if !matches!(first.kinds[i], super::render::HitKind::Object(_))
            || (first.clean_m[i] as f64 - c.z).abs() > 0.02
        {
            return None;
        }
    }
    Some(RandomScene {
        seed,
        cfg,
        styles,
        sensor,
        placement,
        left_handed,
        concave,
        raised_from_start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in carton (40 × 30 × 25 cm on a bench 0.95 m high, its top at 1.20 m): a
    /// finger 10 cm above the top pointing straight down sees the top; one 10 cm above the
    /// top's middle pointing down at the bench (35 cm away) has the carton in the way; one
    /// beside the carton pointing down at the bench sees it; a line that ends 1 cm short of
    /// the top (a target in the air) meets it first only within the 5 mm allowed.
    #[test]
    fn a_hovering_fingers_line_of_sight_is_blocked_by_what_lies_between() {
        let scene = super::super::Scene::builtin("cardboard_box").unwrap();
        let down = DVec3::new(0.0, 0.0, -1.0);
        let above_top = DVec3::new(0.0, 0.05, 1.30);
        assert!(
            (scene.first_static_hit(above_top, down).unwrap() - 0.10).abs() < 1e-9,
            "{:?}",
            scene.first_static_hit(above_top, down)
        );
        assert!(line_of_sight_clear(&scene, above_top, down, 0.10));
        assert!(!line_of_sight_clear(&scene, above_top, down, 0.35));
        let beside = DVec3::new(0.0, -0.60, 1.30);
        assert!(line_of_sight_clear(&scene, beside, down, 0.35));
        assert!(line_of_sight_clear(&scene, above_top, down, 0.104));
        assert!(!line_of_sight_clear(&scene, above_top, down, 0.11));
    }

    /// How far the operator's wrists bend (the angle between the forearm and the hand's
    /// direction), over 20 seeds at 0.1 s steps. A wrist flexes by 80–90°. With a fixed elbow
    /// pole, 16 % of poses bent a wrist beyond 90° and the worst by 154°; the arm now turns its
    /// elbow about the shoulder–wrist line until the wrist bends by at most 90°, keeping the
    /// elbow no nearer the camera than the wrist. Where no such elbow exists (a hand pointing
    /// back at the body: 13 % of tuning draws 0–139, 145° the worst), the draw is redrawn, so
    /// every key pose stays within the limit; between keys the interpolated hand may briefly
    /// bend further (2.4 % of poses beyond 90°, the worst 121° when written, against 3.7 % before
    /// the redraw). The test fails if the renderer's arms get worse.
    #[test]
    fn wrist_bends_stay_within_their_measured_bounds() {
        let mut worst: f64 = 0.0;
        let (mut over, mut all) = (0usize, 0usize);
        for seed in 0..20 {
            let r = generate(seed);
            let scene = super::super::Scene::from_config(r.cfg.clone(), std::path::Path::new("r"))
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let op = r.cfg.operator.as_ref().unwrap();
            let keys = scene.max_wrist_bend_deg();
            assert!(
                keys <= super::super::operator::MAX_WRIST_BEND_DEG + WRIST_BEND_SLACK_DEG,
                "seed {seed}: a key pose bends a wrist by {keys:.1}°"
            );
            let n = (r.cfg.duration_s * 10.0) as usize;
            for i in 0..n {
                let pose = super::super::operator::pose(op, i as f64 * 0.1, scene.cam);
                for (hp, _) in &pose.hands {
                    let joint = |j: &str| {
                        let name = format!("{j}{}", hp.side.suffix());
                        let found = pose.joints.iter().find(|(n, _)| *n == name);
                        found.map(|j| j.1).unwrap()
                    };
                    let fore = (joint("Wrist") - joint("Elbow")).normalize();
                    let a = fore.dot(hp.f).clamp(-1.0, 1.0).acos().to_degrees();
                    worst = worst.max(a);
                    over += (a > 90.0) as usize;
                    all += 1;
                    assert!(
                        a <= 125.0,
                        "seed {seed} at {:.1} s: the {} wrist bends by {a:.0}°",
                        i as f64 * 0.1,
                        hp.side.name()
                    );
                }
            }
        }
        let share = over as f64 / all.max(1) as f64;
        assert!(
            share < 0.06,
            "{over} of {all} poses bend a wrist beyond 90°"
        );
        assert!(
            worst > 20.0,
            "no wrist bends at all ({worst:.0}°): the test measures nothing"
        );
    }

    /// Every draw of a range of seeds lies inside the documented ranges, writes a scene file
    /// that loads back to the same scene, and the seeds together cover every sensor, both
    /// pointing styles, both hands and both edge kinds (the evaluation's rows are not empty).
    #[test]
    fn draws_stay_in_the_documented_ranges_and_cover_every_kind() {
        let mut sensors = std::collections::BTreeSet::new();
        let (mut touch, mut hover, mut left, mut concave) = (0, 0, 0, 0);
        let n = 30;
        for seed in 0..n {
            let r = generate(seed);
            let op = r
                .cfg
                .operator
                .as_ref()
                .expect("a randomized scene has an operator");
            assert!(
                (1.55..=1.95).contains(&op.height),
                "seed {seed}: stature {}",
                op.height
            );
            assert!((0.16..=0.21).contains(&op.hand_length), "seed {seed}");
            assert!((0.07..=0.095).contains(&op.palm_width), "seed {seed}");
            assert!((0.007..=0.010).contains(&op.finger_radius), "seed {seed}");
            let cam = DVec3::from_array(r.cfg.camera.position);
            let foot = DVec3::new(op.position[0], op.position[1], 1.2 * op.height / 1.78);
            let d = (cam - foot).length();
            assert!(
                (1.2..=3.0).contains(&d),
                "seed {seed}: operator {d:.2} m from the camera"
            );
            // 1.2–2.3 m, raised where needed to stay 30 cm above the workpiece.
            assert!(cam.z >= 1.2, "seed {seed}: camera {:.2} m high", cam.z);
            let nz = &r.cfg.noise;
            assert!((0.8..=1.5).contains(&nz.axial_scale), "seed {seed}");
            assert!((0.01..=0.04).contains(&nz.hand_jitter_m), "seed {seed}");
            assert_eq!(nz.model, r.sensor);
            r.cfg
                .validate()
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let back = super::super::Scene::from_toml(&r.toml(), std::path::Path::new("r.toml"))
                .unwrap_or_else(|e| panic!("seed {seed}: the scene file does not load: {e}"));
            assert_eq!(
                toml::to_string(&back.cfg).unwrap(),
                toml::to_string(&r.cfg).unwrap(),
                "seed {seed}: the scene file is not the drawn scene"
            );
            sensors.insert(r.sensor.name());
            for s in r.styles {
                match s {
                    PointingStyle::Touch => touch += 1,
                    PointingStyle::Hover => hover += 1,
                }
            }
            left += r.left_handed as usize;
            concave += r.concave as usize;
        }
        assert_eq!(
            sensors.len(),
            SensorModel::ALL.len(),
            "sensors drawn: {sensors:?}"
        );
        // Half the draws are touches; infeasible touches become hovers or are redrawn.
        assert!(
            touch >= 2 * n as usize / 6,
            "{touch} touches in {} confirmations",
            2 * n
        );
        assert!(
            hover >= 2 * n as usize / 6,
            "{hover} hovers in {} confirmations",
            2 * n
        );
        // One operator in four is left-handed; 30 % of boxes and every angle are concave.
        assert!((2..=15).contains(&left), "{left} of {n} left-handed");
        assert!((5..=25).contains(&concave), "{concave} of {n} concave");
    }

    #[test]
    fn a_seed_always_gives_the_same_scene() {
        assert_eq!(generate(11).toml(), generate(11).toml());
        assert_ne!(generate(11).toml(), generate(12).toml());
    }
}
