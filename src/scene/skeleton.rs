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
            // Whether the tracker sees the joint is a matter of where the body part is, not of
            // its noisy estimate: a hand held 6 px inside the image with 4 cm of jitter (15 px
            // at 1 m) would otherwise leave the view and come back several times a second
            // (tuning seeds 445 and 476: a hand `not tracked` six times in 6 s, and the gate
            // paused each time), which the randomizer's check of the gate's joints, made on the
            // true pose with a 6 px margin, had promised would not happen.
            let state = match in_image(&k, pc.to_array()) {
                Some([pu, pv]) if pc.z > zmin => {
                    // Hidden behind a static object (the table, the workpiece): the tracker
                    // only guesses it. Read at the estimate's pixel, as it always was, where
                    // that lies in the image (at the true pixel, a touching hand's joint read
                    // hidden behind the part through a structured-light teach-in, fixed-seed
                    // test 53, and the gate never opened); at the true one where it strays out.
                    let [eu, ev] = in_image(&k, p.to_array()).unwrap_or([pu, pv]);
                    let idx = ev as usize * w + eu as usize;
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

/// The pixel of camera-frame point `p` where it lies in the image.
fn in_image(k: &crate::frame::Intrinsics, p: [f64; 3]) -> Option<[f64; 2]> {
    k.project(p)
        .filter(|&[u, v]| u >= 0.0 && v >= 0.0 && u < k.width as f64 && v < k.height as f64)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Randomized seed 476 holds the free (left) hand 5–25 px inside the image's right border
    /// (u 486–510 of 512) through the teach-in. With its jitter raised to 10 cm (about 37 px at
    /// 1 m) and no tracking drops, the estimate strays out of the image in some frames: a joint
    /// whose true position is in view must still read `tracked` there (it read `not_tracked`,
    /// and the gate paused, whenever the estimate strayed), and one out of view `not_tracked`.
    #[test]
    fn a_joint_in_view_stays_tracked_where_its_jittered_estimate_leaves_the_image() {
        let mut cfg = crate::scene::random::generate(476).cfg;
        cfg.noise.hand_jitter_m = 0.10;
        cfg.noise.joint_drop_rate = 0.0;
        let mut scene = Scene::from_config(cfg, std::path::Path::new("random_476")).unwrap();
        let k = scene.intrinsics;
        let inside = |p: [f64; 3]| in_image(&k, p).is_some();
        let op = scene.cfg.operator.clone().unwrap();
        let (mut strayed, mut judged) = (0, 0);
        for i in (0..scene.frame_count()).step_by(2) {
            let rf = scene.render(i);
            let t = i as f64 / scene.cfg.fps;
            let pose = super::super::operator::pose(&op, t, scene.cam);
            let truth = pose
                .joints
                .iter()
                .find(|(n, _)| *n == "HandLeft")
                .map(|(_, p)| scene.to_camera(*p).to_array())
                .unwrap();
            let j = &rf.frame.bodies[0].joints["HandLeft"];
            if !inside(truth) {
                assert_eq!(j.state, TrackingState::NotTracked, "frame {i}: out of view");
                continue;
            }
            judged += 1;
            strayed += !inside(j.p) as usize;
            assert_ne!(
                j.state,
                TrackingState::NotTracked,
                "frame {i}: the true joint {truth:?} is in view, its estimate {:?}",
                j.p
            );
        }
        assert!(
            strayed >= 3 && judged > 50,
            "the estimate strayed out of the image in {strayed} of {judged} frames"
        );
    }
}
