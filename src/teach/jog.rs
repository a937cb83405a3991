//! "Move robot": while the jog gesture is held, the hand's displacement from where it started
//! maps to a tool velocity (dead zone, gain, speed cap) and its in-image rotation to a rotation
//! rate; output as URScript `speedl` lines or JSON.

use crate::hand::gesture::Gesture;
use serde::Serialize;

/// The gesture that jogs while held (thumb and index out, like a trigger).
pub const JOG_GESTURE: Gesture = Gesture::Pistol;

/// Jog mapping settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct JogParams {
    /// Displacement below which nothing moves, metres.
    pub dead_zone_m: f64,
    /// Speed per metre of displacement beyond the dead zone, 1/s.
    pub gain: f64,
    /// Speed cap, m/s (250 mm/s: collaborative reduced speed).
    pub max_speed: f64,
    /// Rotation dead zone, radians, rate gain 1/s, and cap rad/s.
    pub dead_zone_rad: f64,
    pub rot_gain: f64,
    pub max_rot: f64,
    /// Tool acceleration for speedl, m/s².
    pub accel: f64,
}

impl Default for JogParams {
    fn default() -> Self {
        JogParams {
            dead_zone_m: 0.02,
            gain: 2.0,
            max_speed: 0.25,
            dead_zone_rad: 0.17,
            rot_gain: 1.0,
            max_rot: 0.5,
            accel: 0.5,
        }
    }
}

/// A tool velocity: linear (m/s) and angular (rad/s), robot base frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Twist {
    pub t_ms: f64,
    pub v: [f64; 3],
    pub w: [f64; 3],
}

/// Maps a displacement (metres, already in the robot frame) and an angle change about the
/// camera axis `axis` (robot frame) to a twist.
pub fn twist(p: &JogParams, t_ms: f64, disp: [f64; 3], dangle: f64, axis: [f64; 3]) -> Twist {
    let d = (disp[0] * disp[0] + disp[1] * disp[1] + disp[2] * disp[2]).sqrt();
    let v = if d <= p.dead_zone_m {
        [0.0; 3]
    } else {
        let s = ((d - p.dead_zone_m) * p.gain).min(p.max_speed);
        [disp[0] / d * s, disp[1] / d * s, disp[2] / d * s]
    };
    let a =
        (dangle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    let rate = if a.abs() <= p.dead_zone_rad {
        0.0
    } else {
        ((a.abs() - p.dead_zone_rad) * p.rot_gain).min(p.max_rot) * a.signum()
    };
    Twist {
        t_ms,
        v,
        w: [axis[0] * rate, axis[1] * rate, axis[2] * rate],
    }
}

/// Frames a `speedl` command lasts: the controller stops on its own when two frames pass
/// without a new command (a lost stream halts the robot within 67 ms at 30 frames/s).
pub const SPEEDL_FRAMES: f64 = 2.0;

/// The Kinect's frame time, seconds.
pub const FRAME_S: f64 = 1.0 / 30.0;

/// The URScript line for a twist: `speedl` lasting [`SPEEDL_FRAMES`] frames.
pub fn speedl(p: &JogParams, t: &Twist) -> String {
    format!(
        "speedl([{:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4}], a={:.2}, t={:.3})",
        t.v[0],
        t.v[1],
        t.v[2],
        t.w[0],
        t.w[1],
        t.w[2],
        p.accel,
        FRAME_S * SPEEDL_FRAMES
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_gain_and_cap() {
        let p = JogParams::default();
        assert_eq!(
            twist(&p, 0.0, [0.01, 0.0, 0.0], 0.0, [0.0, 0.0, 1.0]).v,
            [0.0; 3]
        );
        let t = twist(&p, 0.0, [0.07, 0.0, 0.0], 0.0, [0.0, 0.0, 1.0]);
        assert!((t.v[0] - 0.1).abs() < 1e-12);
        let t = twist(&p, 0.0, [0.0, -1.0, 0.0], 0.5, [0.0, 0.0, 1.0]);
        assert!((t.v[1] + 0.25).abs() < 1e-12, "capped at 250 mm/s");
        assert!((t.w[2] - 0.33).abs() < 1e-9);
        assert_eq!(twist(&p, 0.0, [0.0; 3], 0.1, [0.0, 0.0, 1.0]).w, [0.0; 3]);
        assert!(
            speedl(&p, &t).starts_with("speedl([0.0000, -0.2500, 0.0000, 0.0000, 0.0000, 0.3300]")
        );
    }
}
