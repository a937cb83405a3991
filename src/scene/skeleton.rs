//! The operator's skeleton as a Kinect v2 reports it: 25 joints in the camera frame with smooth
//! tracking jitter, `inferred` below the table top (hidden by it), `not_tracked` out of view;
//! and each hand's truth with whether its fingertip is visible.

use super::operator::OperatorPose;
use super::render::{HitKind, Scene};
use crate::frame::{Body, Joint, TrackingState};
use crate::io::session::TruthHand;
use crate::rng::Rng;
use glam::DVec3;
use std::collections::BTreeMap;

impl Scene {
    /// The body of frame `i` (time `t`) and the truth of each hand. Reads the z-buffer of the
    /// frame just ray cast for the fingertips' visibility.
    pub(super) fn skeleton_and_hands(
        &self,
        op: &OperatorPose,
        i: usize,
        t: f64,
    ) -> (Vec<Body>, Vec<TruthHand>) {
        let k = self.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let noise_on = !self.cfg.noise.disabled;
        let nc = &self.cfg.noise;
        let zmin = self.cfg.camera.range_m[0];
        let mut bodies = Vec::new();
        let mut hands = Vec::new();
        let mut joints = BTreeMap::new();
        for (ji, (name, pw)) in op.joints.iter().enumerate() {
            let pc = self.to_camera(*pw);
            let is_hand =
                name.starts_with("Hand") || name.starts_with("Thumb") || name.starts_with("Wrist");
            let sigma = if noise_on {
                nc.hand_jitter_m * if is_hand { 1.0 } else { 0.4 }
            } else {
                0.0
            };
            let jit = smooth_jitter(self.seed, ji as u64, t, i as u64) * sigma;
            let mut p = pc + jit;
            let drop = if noise_on {
                tracking_drop(self.seed, ji as u64, t, nc.joint_drop_rate, nc.joint_drop_s)
            } else {
                None
            };
            if drop == Some(TrackingState::Inferred) {
                // An inferred joint is the tracker's guess: centimetres further off.
                p += smooth_jitter(self.seed, ji as u64 + 100, t, i as u64) * 0.04;
            }
            let state = match k.project(p.to_array()) {
                Some([pu, pv])
                    if pu >= 0.0 && pv >= 0.0 && pu < w as f64 && pv < h as f64 && p.z > zmin =>
                {
                    // Hidden behind a static object (the table, the workpiece): the tracker
                    // only guesses it.
                    let idx = pv as usize * w + pu as usize;
                    let hidden = matches!(self.hit[idx].1, HitKind::Object(_))
                        && self.zbuf[idx] < pc.z - 0.05;
                    if hidden {
                        TrackingState::Inferred
                    } else {
                        TrackingState::Tracked
                    }
                }
                _ => TrackingState::NotTracked,
            };
            let state = match (state, drop) {
                (TrackingState::Tracked, Some(d)) => d,
                (s, _) => s,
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
            let mut th = self.truth_hand(hp, hm, op);
            let (pu, pv) = (th.tip_px[0].round(), th.tip_px[1].round());
            th.tip_visible = pu >= 0.0 && pv >= 0.0 && (pu as usize) < w && (pv as usize) < h && {
                let idx = pv as usize * w + pu as usize;
                matches!(self.hit[idx].1, HitKind::Hand(s) if s == hp.side)
                    && (self.zbuf[idx] - th.tip[2]).abs() < 0.03
            };
            let [cu, cv] = k
                .project(th.palm)
                .map(|p| [p[0].round(), p[1].round()])
                .unwrap_or([-1.0, -1.0]);
            th.hand_visible = cu >= 0.0 && cv >= 0.0 && (cu as usize) < w && (cv as usize) < h && {
                let idx = cv as usize * w + cu as usize;
                matches!(self.hit[idx].1, HitKind::Hand(s) if s == hp.side)
            };
            hands.push(th);
        }
        (bodies, hands)
    }
}

/// A tracking drop of joint `joint` at time `t`: time is cut into slots of `len` seconds, and a
/// slot drops with probability `rate · len` (at most 0.9), to `inferred` or, one time in three,
/// `not_tracked`. Stateless in time, like the jitter.
fn tracking_drop(seed: u64, joint: u64, t: f64, rate: f64, len: f64) -> Option<TrackingState> {
    if rate <= 0.0 || len <= 0.0 {
        return None;
    }
    let slot = (t / len).floor().max(0.0) as u64;
    let mut r = Rng::new(&[seed, joint, slot, 11]);
    if r.uniform() >= (rate * len).min(0.9) {
        return None;
    }
    Some(if r.uniform() < 1.0 / 3.0 {
        TrackingState::NotTracked
    } else {
        TrackingState::Inferred
    })
}

pub(super) fn round_mm(p: DVec3) -> [f64; 3] {
    [
        (p.x * 1e4).round() / 1e4,
        (p.y * 1e4).round() / 1e4,
        (p.z * 1e4).round() / 1e4,
    ]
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
