//! The operator: torso, head, arms and an articulated hand per arm (palm + five fingers with
//! phalanges) posed by gesture, with the 25 Kinect v2 skeleton joints.

use super::config::{HandKey, OperatorConfig};
use super::geom::Shape;
use crate::hand::gesture::Gesture;
use glam::{DMat3, DVec3};

/// Left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    pub(crate) fn suffix(self) -> &'static str {
        match self {
            Side::Left => "Left",
            Side::Right => "Right",
        }
    }
}

/// A hand's size relative to the model's adult hand (19 cm long, 8.4 cm palm width, 9 mm index
/// finger radius): lengths along the fingers, widths across the palm, finger radii.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandDims {
    pub length: f64,
    pub width: f64,
    pub radius: f64,
}

impl HandDims {
    /// The model's own hand.
    pub const DEFAULT: HandDims = HandDims {
        length: 1.0,
        width: 1.0,
        radius: 1.0,
    };

    /// From measurements in metres: hand length (wrist crease to the middle fingertip), palm
    /// width and index finger radius.
    pub fn from_metres(hand_length: f64, palm_width: f64, finger_radius: f64) -> HandDims {
        HandDims {
            length: hand_length / HAND_LENGTH_M,
            width: palm_width / PALM_WIDTH_M,
            radius: finger_radius / FINGER_RADIUS_M,
        }
    }
}

/// The model hand's length, palm width and index finger radius, metres.
pub const HAND_LENGTH_M: f64 = 0.19;
pub const PALM_WIDTH_M: f64 = 0.084;
pub const FINGER_RADIUS_M: f64 = 0.009;

/// A hand's pose: palm centre, finger direction `f`, palm normal `n` (out of the palm), thumb
/// side `s`, gesture and size. World frame.
#[derive(Clone, Copy, Debug)]
pub struct HandPose {
    pub side: Side,
    pub palm: DVec3,
    pub f: DVec3,
    pub n: DVec3,
    pub s: DVec3,
    pub gesture: Gesture,
    pub dims: HandDims,
}

/// A built hand: its shapes and key points, world frame.
#[derive(Clone, Debug)]
pub struct HandModel {
    pub shapes: Vec<Shape>,
    /// The fingertip that counts (index when extended, else the most extended finger, else the
    /// knuckles' front for a fist): the centre of the finger's end cap.
    pub tip: DVec3,
    /// Radius of that end cap (the renderer moves the tip this far toward the camera, onto the
    /// visible surface).
    pub tip_radius: f64,
    pub thumb_tip: DVec3,
    pub hand_tip: DVec3,
    pub wrist: DVec3,
    pub hand_joint: DVec3,
}

// Phalanx lengths (m) and radii: thumb, index, middle, ring, little (adult hand, about 19 cm long).
const LEN: [[f64; 3]; 5] = [
    [0.038, 0.031, 0.0],
    [0.042, 0.025, 0.020],
    [0.047, 0.028, 0.021],
    [0.044, 0.027, 0.020],
    [0.034, 0.020, 0.018],
];
const RAD: [[f64; 3]; 5] = [
    [0.0105, 0.0095, 0.0],
    [0.0090, 0.0083, 0.0077],
    [0.0092, 0.0085, 0.0078],
    [0.0088, 0.0082, 0.0075],
    [0.0080, 0.0074, 0.0068],
];
const BASE_S: [f64; 5] = [0.034, 0.027, 0.009, -0.009, -0.026];
const PALM_SEMI: [f64; 3] = [0.050, 0.042, 0.014];

/// The largest angle between the forearm and the hand that the arm's pose accepts before it
/// turns the elbow about the shoulder–wrist line, degrees (a wrist flexes by 80–90°).
pub const MAX_WRIST_BEND_DEG: f64 = 90.0;

/// Builds the hand's shapes (palm ellipsoid, one capsule per phalanx).
pub fn build_hand(p: &HandPose) -> HandModel {
    let ext = p.gesture.extended();
    let open = p.gesture == Gesture::Open;
    let (ls, ws, rs) = (p.dims.length, p.dims.width, p.dims.radius);
    let len = |k: usize, j: usize| LEN[k][j] * ls;
    let rad = |k: usize, j: usize| RAD[k][j] * rs;
    let base_s = |k: usize| BASE_S[k] * ws;
    let semi = [PALM_SEMI[0] * ls, PALM_SEMI[1] * ws, PALM_SEMI[2] * rs];
    let mut shapes = Vec::with_capacity(16);
    shapes.push(Shape::Ellipsoid {
        c: p.palm,
        r: DMat3::from_cols(p.f, p.s, p.n),
        s: DVec3::from(semi),
    });
    let mut tips = [DVec3::ZERO; 5];
    let mut tip_len = [0.0f64; 5];
    for k in 1..5 {
        let spread: f64 = if open {
            [0.0, 0.14, 0.0, -0.14, -0.28][k]
        } else {
            0.0
        };
        let d0 = p.f * spread.cos() + p.s * spread.sin();
        let joints: [f64; 3] = if ext[k] {
            [0.0, 0.04, 0.03]
        } else {
            [1.45, 1.65, 1.0]
        };
        let mut pos = p.palm + p.f * (0.040 * ls) + p.s * base_s(k);
        let mut phi = 0.0;
        let mut last_dir = d0;
        for j in 0..3 {
            phi += joints[j];
            let dir = d0 * phi.cos() + p.n * phi.sin();
            let end = pos + dir * len(k, j);
            shapes.push(Shape::Capsule {
                a: pos,
                b: end,
                r: rad(k, j),
            });
            pos = end;
            last_dir = dir;
        }
        tips[k] = pos;
        let _ = last_dir;
        tip_len[k] = (tips[k] - p.palm).dot(p.f);
    }
    // Thumb: two phalanges from the palm's thumb side.
    let tb = p.palm - p.f * (0.020 * ls) + p.s * base_s(0);
    let dirs = if ext[0] {
        let d = if p.gesture == Gesture::Pistol {
            p.f * 0.25 + p.s * 0.97
        } else {
            p.f * 0.6 + p.s * 0.8
        };
        let d = d.normalize();
        [d, d]
    } else {
        [
            (p.f * 0.7 + p.s * 0.2 + p.n * 0.6).normalize(),
            (p.f * 0.3 - p.s * 0.8 + p.n * 0.5).normalize(),
        ]
    };
    let mut pos = tb;
    for j in 0..2 {
        let end = pos + dirs[j] * len(0, j);
        shapes.push(Shape::Capsule {
            a: pos,
            b: end,
            r: rad(0, j),
        });
        pos = end;
    }
    tips[0] = pos;
    let knuckles = p.palm + p.f * (semi[0] + 0.012 * rs);
    let (tip, tip_radius) = if ext[1] {
        (tips[1], rad(1, 2))
    } else if let Some(k) = (0..5)
        .filter(|&k| ext[k])
        .max_by(|&a, &b| tip_len[a].total_cmp(&tip_len[b]))
    {
        (tips[k], rad(k, if k == 0 { 1 } else { 2 }))
    } else {
        (knuckles, 0.0)
    };
    let hand_tip = if ext[2] { tips[2] } else { knuckles };
    HandModel {
        shapes,
        tip,
        tip_radius,
        thumb_tip: tips[0],
        hand_tip,
        wrist: p.palm - p.f * (0.055 * ls),
        hand_joint: p.palm - p.f * (0.01 * ls),
    }
}

/// The posed operator at one instant: shapes, joints, hands.
#[derive(Clone, Debug)]
pub struct OperatorPose {
    pub shapes: Vec<Shape>,
    /// Index where the right hand's shapes start in `shapes`, and where the left's start.
    pub right_hand_range: (usize, usize),
    pub left_hand_range: (usize, usize),
    pub joints: Vec<(&'static str, DVec3)>,
    pub hands: [(HandPose, HandModel); 2],
    /// How far a hand target was out of the arm's reach (m), 0 when reachable.
    pub reach_shortfall: f64,
    /// The larger of the two hands' wrist bends (forearm to hand direction), degrees: above
    /// [`MAX_WRIST_BEND_DEG`] where no elbow position gives a wrist that bends so little.
    pub wrist_bend_deg: f64,
}

#[derive(Clone, Copy)]
struct Body {
    right: DVec3,
    fwd: DVec3,
    up: DVec3,
    k: f64,
    base: DVec3,
    /// Upper arm and forearm lengths relative to the body's proportions.
    arm: f64,
    /// Torso and limb girth relative to the model's.
    girth: f64,
    hand: HandDims,
}

impl Body {
    fn new(cfg: &OperatorConfig) -> Body {
        let a = cfg.facing_deg.to_radians();
        let fwd = DVec3::new(a.cos(), a.sin(), 0.0);
        let up = DVec3::Z;
        Body {
            right: fwd.cross(up),
            fwd,
            up,
            k: cfg.height / 1.78,
            base: DVec3::new(cfg.position[0], cfg.position[1], 0.0),
            arm: cfg.arm_scale,
            girth: cfg.girth,
            hand: HandDims::from_metres(cfg.hand_length, cfg.palm_width, cfg.finger_radius),
        }
    }
    /// The body standing at `pos` facing `facing` (radians) where given, else as configured.
    fn moved(&self, pos: Option<[f64; 2]>, facing: Option<f64>) -> Body {
        let mut b = Body { ..*self };
        if let Some(p) = pos {
            b.base = DVec3::new(p[0], p[1], 0.0);
        }
        if let Some(a) = facing {
            b.fwd = DVec3::new(a.cos(), a.sin(), 0.0);
            b.right = b.fwd.cross(b.up);
        }
        b
    }
    fn at(&self, x: f64, y: f64, z: f64) -> DVec3 {
        self.base + self.right * x * self.k + self.fwd * y * self.k + self.up * z * self.k
    }
    fn shoulder(&self, side: Side) -> DVec3 {
        self.at(if side == Side::Right { 0.19 } else { -0.19 }, 0.0, 1.43)
    }
}

fn hand_frame(side: Side, f: DVec3, palm: DVec3, cam: DVec3, roll: f64) -> (DVec3, DVec3) {
    let to_cam = (cam - palm).normalize_or(DVec3::NEG_Y);
    let mut n = to_cam - f * f.dot(to_cam);
    if n.length() < 1e-6 {
        n = DVec3::Z - f * f.z;
    }
    let n0 = n.normalize();
    let b = f.cross(n0);
    let n = n0 * roll.cos() + b * roll.sin();
    let s = if side == Side::Right {
        f.cross(n)
    } else {
        n.cross(f)
    };
    (n, s)
}

struct KeyPose {
    palm: DVec3,
    f: DVec3,
    roll: f64,
    gesture: Gesture,
}

fn key_pose(
    body: &Body,
    side: Side,
    keys: &[super::config::Keyframe],
    idx: usize,
    cam: DVec3,
) -> Result<KeyPose, String> {
    let key: &HandKey = if side == Side::Right {
        &keys[idx].right
    } else {
        &keys[idx].left
    };
    let gesture = Gesture::parse(&key.gesture)?;
    if key.hold {
        if idx == 0 {
            return Err("'hold' needs a previous keyframe".into());
        }
        let prev = key_pose(body, side, keys, idx - 1, cam)?;
        return Ok(KeyPose { gesture, ..prev });
    }
    let body = &body.moved(keys[idx].body, keys[idx].facing_deg.map(f64::to_radians));
    if !key.raised {
        let palm = body.shoulder(side) - body.up * 0.58 * body.k + body.fwd * 0.06;
        return Ok(KeyPose {
            palm,
            f: -body.up,
            roll: 0.0,
            gesture,
        });
    }
    let f = DVec3::from(key.dir)
        .try_normalize()
        .ok_or("hand 'dir' is a zero vector")?;
    let roll = key.roll_deg.to_radians();
    let palm = match (key.pos, key.point_at) {
        (Some(p), None) => DVec3::from(p),
        (None, Some(target)) => {
            let target = DVec3::from(target) - f * key.standoff;
            let mut palm = target - f * (0.13 * body.hand.length);
            for _ in 0..3 {
                let (n, s) = hand_frame(side, f, palm, cam, roll);
                let m = build_hand(&HandPose {
                    side,
                    palm,
                    f,
                    n,
                    s,
                    gesture,
                    dims: body.hand,
                });
                palm += target - m.tip;
            }
            palm
        }
        _ => return Err("a raised hand needs exactly one of 'pos' and 'point_at'".into()),
    };
    Ok(KeyPose {
        palm,
        f,
        roll,
        gesture,
    })
}

/// Checks a timeline for errors before rendering (unknown gestures, missing positions, order).
pub fn validate(cfg: &OperatorConfig, cam: DVec3) -> Result<(), String> {
    if cfg.keys.is_empty() {
        return Err("operator has no keyframes".into());
    }
    let body = Body::new(cfg);
    for (i, k) in cfg.keys.iter().enumerate() {
        if i > 0 && k.t < cfg.keys[i - 1].t {
            return Err(format!(
                "keyframe {i} at t={} comes before the previous one",
                k.t
            ));
        }
        key_pose(&body, Side::Right, &cfg.keys, i, cam)
            .map_err(|e| format!("keyframe {i}, right hand: {e}"))?;
        key_pose(&body, Side::Left, &cfg.keys, i, cam)
            .map_err(|e| format!("keyframe {i}, left hand: {e}"))?;
    }
    Ok(())
}

fn two_bone(s: DVec3, w: DVec3, l1: f64, l2: f64, pole: DVec3) -> (DVec3, DVec3, f64) {
    let dv = w - s;
    let d0 = dv.length();
    let d = d0.clamp(0.12, l1 + l2 - 1e-3);
    let u = dv.normalize_or(DVec3::NEG_Z);
    let w2 = s + u * d;
    let a = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
    let h = (l1 * l1 - a * a).max(0.0).sqrt();
    let v = (pole - u * u.dot(pole)).normalize_or(DVec3::NEG_Z);
    (s + u * a + v * h, w2, (d0 - d).max(0.0))
}

/// The arm whose elbow is nearest the preferred `pole` on the circle the elbow can take about the
/// shoulder–wrist line, among those that bend the wrist by at most [`MAX_WRIST_BEND_DEG`] and
/// keep the elbow no nearer the camera (at `cam`) than the wrist; where none does (a hand
/// pointing back at the body), the preferred pole's arm ([`OperatorPose::wrist_bend_deg`] says
/// so; the randomizer redraws such a pose). A plain two-bone arm with a fixed pole
/// bends a raised hand pointing down, or a hand pointing across the body, by up to 150°, which
/// no wrist does; an elbow turned toward the camera would stand in front of the hand.
fn plausible_arm(
    (sh, wrist, cam): (DVec3, DVec3, DVec3),
    (upper, fore): (f64, f64),
    pole: DVec3,
    bend: impl Fn((DVec3, DVec3, f64)) -> f64,
) -> (DVec3, DVec3, f64) {
    let first = two_bone(sh, wrist, upper, fore, pole);
    if bend(first) <= MAX_WRIST_BEND_DEG.to_radians() {
        return first;
    }
    let behind = |arm: &(DVec3, DVec3, f64)| (arm.0 - cam).length() >= (arm.1 - cam).length();
    let u = (wrist - sh).normalize_or(DVec3::NEG_Z);
    let v0 = (pole - u * u.dot(pole)).normalize_or(u.any_orthonormal_vector());
    let v1 = u.cross(v0);
    // The elbow turned by ±5°, ±10°, … from the preferred pole.
    for step in 1..=36 {
        for sign in [1.0, -1.0] {
            let a = (sign * step as f64 * 5.0).to_radians();
            let arm = two_bone(sh, wrist, upper, fore, v0 * a.cos() + v1 * a.sin());
            if bend(arm) <= MAX_WRIST_BEND_DEG.to_radians() && behind(&arm) {
                return arm;
            }
        }
    }
    first
}

/// Poses the operator at time `t` (seconds). `cam` is the camera position (world), used to turn
/// the palms toward it. Call [`validate`] first; here key errors fall back to a lowered hand.
pub fn pose(cfg: &OperatorConfig, t: f64, cam: DVec3) -> OperatorPose {
    let keys = &cfg.keys;
    let i = keys.iter().rposition(|k| k.t <= t).unwrap_or(0);
    let j = (i + 1).min(keys.len() - 1);
    let w = if j > i && keys[j].t > keys[i].t {
        ((t - keys[i].t) / (keys[j].t - keys[i].t)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let w = if t < keys[0].t { 0.0 } else { w };
    let body0 = Body::new(cfg);
    let pa = body0.moved(keys[i].body, None).base;
    let pb = body0.moved(keys[j].body, None).base;
    // The facing turns the shorter way between the keys.
    let fa = keys[i].facing_deg.unwrap_or(cfg.facing_deg);
    let fb = keys[j].facing_deg.unwrap_or(cfg.facing_deg);
    let turn = (fb - fa + 540.0).rem_euclid(360.0) - 180.0;
    let mut body = body0.moved(None, Some((fa + turn * w).to_radians()));
    body.base = pa.lerp(pb, w);
    let mut shapes = Vec::with_capacity(64);
    // Torso, shoulders, neck, head.
    let b = &body;
    let k = b.k;
    let g = b.girth;
    for x in [-0.06, 0.06] {
        shapes.push(Shape::Capsule {
            a: b.at(x * g, 0.0, 1.02),
            b: b.at(x * g, 0.0, 1.36),
            r: 0.12 * k * g,
        });
    }
    shapes.push(Shape::Capsule {
        a: b.shoulder(Side::Left),
        b: b.shoulder(Side::Right),
        r: 0.06 * k,
    });
    shapes.push(Shape::Capsule {
        a: b.at(0.0, 0.0, 1.45),
        b: b.at(0.0, 0.0, 1.55),
        r: 0.05 * k,
    });
    shapes.push(Shape::Ellipsoid {
        c: b.at(0.0, 0.0, 1.66),
        r: DMat3::from_cols(b.right, b.fwd, b.up),
        s: DVec3::new(0.08, 0.095, 0.115) * k,
    });
    for x in [-0.09, 0.09] {
        shapes.push(Shape::Capsule {
            a: b.at(x, 0.0, 0.95),
            b: b.at(x, 0.0, 0.52),
            r: 0.075 * k * g,
        });
        shapes.push(Shape::Capsule {
            a: b.at(x, 0.0, 0.52),
            b: b.at(x, 0.0, 0.09),
            r: 0.055 * k * g,
        });
    }
    let mut joints: Vec<(&'static str, DVec3)> = vec![
        ("SpineBase", b.at(0.0, 0.0, 0.98)),
        ("SpineMid", b.at(0.0, 0.0, 1.18)),
        ("SpineShoulder", b.at(0.0, 0.0, 1.45)),
        ("Neck", b.at(0.0, 0.0, 1.52)),
        ("Head", b.at(0.0, 0.0, 1.66)),
        ("HipLeft", b.at(-0.09, 0.0, 0.95)),
        ("KneeLeft", b.at(-0.09, 0.0, 0.52)),
        ("AnkleLeft", b.at(-0.09, 0.0, 0.09)),
        ("FootLeft", b.at(-0.09, 0.1, 0.03)),
        ("HipRight", b.at(0.09, 0.0, 0.95)),
        ("KneeRight", b.at(0.09, 0.0, 0.52)),
        ("AnkleRight", b.at(0.09, 0.0, 0.09)),
        ("FootRight", b.at(0.09, 0.1, 0.03)),
    ];
    let mut hands = Vec::with_capacity(2);
    let mut ranges = [(0, 0); 2];
    let mut shortfall: f64 = 0.0;
    let mut wrist_bend: f64 = 0.0;
    for (hi, side) in [Side::Right, Side::Left].into_iter().enumerate() {
        let lowered = |g: Gesture| KeyPose {
            palm: b.shoulder(side) - b.up * 0.58 * k + b.fwd * 0.06,
            f: -b.up,
            roll: 0.0,
            gesture: g,
        };
        let ka = key_pose(&body0, side, keys, i, cam).unwrap_or_else(|_| lowered(Gesture::Open));
        let kb = key_pose(&body0, side, keys, j, cam).unwrap_or_else(|_| lowered(Gesture::Open));
        let mut palm = ka.palm.lerp(kb.palm, w);
        let f = ka.f.lerp(kb.f, w).normalize_or(-b.up);
        let roll = ka.roll + (kb.roll - ka.roll) * w;
        let (n, s) = hand_frame(side, f, palm, cam, roll);
        let sh = b.shoulder(side);
        let side_sign = if side == Side::Right { 1.0 } else { -1.0 };
        let wrist = palm - f * (0.055 * b.hand.length);
        // Elbow bend: behind the hand's pointing direction (a natural wrist, the forearm roughly
        // along the hand), except for a hanging arm, whose elbow points down and out.
        let pole = if f.dot(b.up) < -0.7 {
            -b.up + b.right * side_sign * 0.6 - b.fwd * 0.2
        } else {
            -f - b.up * 0.5 + b.right * side_sign * 0.3
        };
        let (upper, fore) = (0.30 * k * b.arm, 0.27 * k * b.arm);
        let bend = |(elbow, wrist2, _): (DVec3, DVec3, f64)| {
            (wrist2 - elbow)
                .normalize_or_zero()
                .dot(f)
                .clamp(-1.0, 1.0)
                .acos()
        };
        let arm = plausible_arm((sh, wrist, cam), (upper, fore), pole, bend);
        wrist_bend = wrist_bend.max(bend(arm).to_degrees());
        let (elbow, wrist2, short) = arm;
        shortfall = shortfall.max(short);
        palm += wrist2 - wrist;
        let hp = HandPose {
            side,
            palm,
            f,
            n,
            s,
            gesture: ka.gesture,
            dims: b.hand,
        };
        let hm = build_hand(&hp);
        shapes.push(Shape::Capsule {
            a: sh,
            b: elbow,
            r: 0.045 * k * g,
        });
        shapes.push(Shape::Capsule {
            a: elbow,
            b: hm.wrist,
            r: 0.035 * k * g,
        });
        let start = shapes.len();
        shapes.extend(hm.shapes.iter().cloned());
        ranges[hi] = (start, shapes.len());
        let sfx = side.suffix();
        let name = |base: &str| -> &'static str {
            crate::frame::JOINT_NAMES
                .iter()
                .copied()
                .find(|n| *n == format!("{base}{sfx}"))
                .unwrap_or("SpineMid")
        };
        joints.push((name("Shoulder"), sh));
        joints.push((name("Elbow"), elbow));
        joints.push((name("Wrist"), hm.wrist));
        joints.push((name("Hand"), hm.hand_joint));
        joints.push((name("HandTip"), hm.hand_tip));
        joints.push((name("Thumb"), hm.thumb_tip));
        hands.push((hp, hm));
    }
    let left = hands.pop().expect("two hands");
    let right = hands.pop().expect("two hands");
    OperatorPose {
        shapes,
        right_hand_range: ranges[0],
        left_hand_range: ranges[1],
        joints,
        hands: [right, left],
        reach_shortfall: shortfall,
        wrist_bend_deg: wrist_bend,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(p: &OperatorPose, name: &str) -> DVec3 {
        p.joints.iter().find(|(n, _)| *n == name).unwrap().1
    }

    #[test]
    fn the_operator_walks_and_turns_between_keys_the_shorter_way() {
        // From (0, 0) facing 170° to (1, 0) facing -170°: halfway it stands at (0.5, 0) facing
        // 180° (a 20° turn through 180°, not 340° through 0°).
        let cfg: OperatorConfig = toml::from_str(
            r#"
            position = [0.0, 0.0]
            facing_deg = 0.0
            [[keys]]
            t = 0.0
            body = [0.0, 0.0]
            facing_deg = 170.0
            right = { gesture = "open", raised = false }
            left = { gesture = "open", raised = false }
            [[keys]]
            t = 1.0
            body = [1.0, 0.0]
            facing_deg = -170.0
            right = { gesture = "open", raised = false }
            left = { gesture = "open", raised = false }
            "#,
        )
        .unwrap();
        let cam = DVec3::new(0.0, -3.0, 1.5);
        let facing = |t: f64| {
            let p = pose(&cfg, t, cam);
            // The body's right is its facing turned clockwise by 90°: right = (f.y, -f.x).
            let r = (joint(&p, "ShoulderRight") - joint(&p, "ShoulderLeft")).normalize();
            let base = joint(&p, "SpineBase");
            (r.x.atan2(-r.y).to_degrees(), base)
        };
        let (f0, b0) = facing(0.0);
        let (fm, bm) = facing(0.5);
        let (f1, b1) = facing(1.0);
        let wrap = |a: f64| (a + 540.0).rem_euclid(360.0) - 180.0;
        assert!(wrap(f0 - 170.0).abs() < 1e-6, "{f0}");
        assert!(wrap(fm - 180.0).abs() < 1e-6, "{fm}");
        assert!(wrap(f1 + 170.0).abs() < 1e-6, "{f1}");
        assert!(b0.x.abs() < 1e-9 && (bm.x - 0.5).abs() < 1e-9 && (b1.x - 1.0).abs() < 1e-9);
    }
}
