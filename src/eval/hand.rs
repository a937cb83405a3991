//! `pointpath eval hand`: gesture confusion and accuracy, pointing-fingertip error beside the
//! skeleton's HandTip joint, false-tip rate and time per hand, on rendered sequences.

use crate::hand::gesture::{Debouncer, Gesture};
use crate::hand::{detect_learned, learn_background, HandParams, HandSource};
use crate::scene::Scene;
use serde::Serialize;

/// Results over all scenes.
#[derive(Clone, Debug, Default, Serialize)]
pub struct HandEval {
    /// Frames with the right hand raised (the ones judged).
    pub frames: usize,
    /// confusion[truth][detected]: gestures fist, point, pistol, rock, open, then "none".
    pub confusion: [[usize; 6]; 5],
    /// Debounced accuracy, allowing the debounce latency after each change of the truth.
    pub accuracy: f64,
    /// Per-frame accuracy of the raw (undebounced) gesture.
    pub raw_accuracy: f64,
    /// Pointing fingertip 3D error, mm: median and 95th percentile; same in pixels.
    pub tip_mm: [f64; 2],
    pub tip_px: [f64; 2],
    /// The skeleton's HandTipRight joint against the same truth.
    pub handtip_mm: [f64; 2],
    pub handtip_px: [f64; 2],
    /// Detected tips beyond the true finger count, over all detected tips.
    pub false_tip_rate: f64,
    /// Mean detection time per hand, ms.
    pub ms_per_hand: f64,
    /// Raised-hand frames showing `point` with the fingertip in view.
    pub pointing_frames: usize,
    /// Of those, the frames where a pointing fingertip was found (the error statistics are
    /// over these only; the misses are counted here).
    pub tips_found: usize,
    /// tips_found / pointing_frames.
    pub tip_detection_rate: f64,
    /// Each scene's debounced accuracy, in the order given.
    pub scenes: Vec<SceneAccuracy>,
}

/// One scene's share of the judged frames.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SceneAccuracy {
    /// The scene's name (a randomized one's names its seed).
    pub name: String,
    /// Judged frames (past the debounce latency after a change of gesture).
    pub judged: usize,
    /// Of those, the frames whose debounced gesture was the truth's.
    pub correct: usize,
    /// Judged frames whose truth was `point` / `fist`, and those read as the other one.
    pub point_as_fist: [usize; 2],
    pub fist_as_point: [usize; 2],
}

fn idx(g: Option<Gesture>) -> usize {
    match g {
        Some(g) => Gesture::ALL.iter().position(|&x| x == g).unwrap_or(5),
        None => 5,
    }
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Evaluates the right hand over every frame of each scene (or the first `max_frames`).
pub fn run(
    scenes: &[Scene],
    p: &HandParams,
    max_frames: Option<usize>,
    progress: &indicatif::ProgressBar,
) -> HandEval {
    let mut e = HandEval::default();
    let (mut ok, mut ok_raw, mut judged) = (0usize, 0usize, 0usize);
    let (mut tip_mm, mut tip_px, mut ht_mm, mut ht_px) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut extra, mut detected_tips) = (0usize, 0usize);
    let (mut t_total, mut hands) = (0.0f64, 0usize);
    for scene in scenes {
        let mut scene = clone_scene(scene);
        let k = scene.intrinsics;
        let n = max_frames.unwrap_or(usize::MAX).min(scene.frame_count());
        let mut deb = Debouncer::new(p.debounce);
        let mut last_change = 0usize;
        let mut prev_truth: Option<String> = None;
        // The hand judged: the one that points in the timeline (the right unless only the left
        // does). The background is learned as the teach loop learns it.
        let side = pointing_side(&scene);
        let source = if side == "left" {
            HandSource::Left
        } else {
            HandSource::Right
        };
        let mut bg = crate::background::Background::new(k, Default::default());
        let mut row = SceneAccuracy {
            name: scene.cfg.name.clone(),
            ..Default::default()
        };
        for i in 0..n {
            let rf = scene.render(i);
            let t0 = std::time::Instant::now();
            let dets = detect_learned(&rf.frame, &k, p, &bg);
            t_total += t0.elapsed().as_secs_f64() * 1000.0;
            learn_background(&mut bg, &rf.frame.depth, &dets, &k);
            hands += dets.len().max(1);
            progress.inc(1);
            let Some(th) = rf.truth.hands.iter().find(|h| h.side == side) else {
                continue;
            };
            let d = dets.iter().find(|d| d.source == source);
            let raw = d.and_then(|d| d.raw);
            let pubd = deb.push(raw);
            if prev_truth.as_deref() != Some(th.gesture.as_str()) {
                last_change = i;
                prev_truth = Some(th.gesture.clone());
            }
            // Only a raised hand counts, and only one the camera sees.
            if !th.raised || !th.hand_visible {
                continue;
            }
            let tg = Gesture::parse(&th.gesture).ok();
            e.frames += 1;
            e.confusion[idx(tg).min(4)][idx(pubd)] += 1;
            if raw == tg {
                ok_raw += 1;
            }
            if i >= last_change + p.debounce.saturating_sub(1) {
                judged += 1;
                row.judged += 1;
                if pubd == tg {
                    ok += 1;
                    row.correct += 1;
                }
                let (point, fist) = (Some(Gesture::Point), Some(Gesture::Fist));
                if tg == point {
                    row.point_as_fist[0] += 1;
                    row.point_as_fist[1] += (pubd == fist) as usize;
                } else if tg == fist {
                    row.fist_as_point[0] += 1;
                    row.fist_as_point[1] += (pubd == point) as usize;
                }
            }
            if let Some(d) = d {
                detected_tips += d.tips.len();
                extra += d.tips.len().saturating_sub(th.fingers as usize);
            }
            if tg == Some(Gesture::Point) && th.tip_visible {
                e.pointing_frames += 1;
                if let Some(t) = d.and_then(|d| d.pointing) {
                    e.tips_found += 1;
                    tip_mm.push(dist3(t.p, th.tip) * 1000.0);
                    if let Some(px) = k.project(t.p) {
                        tip_px.push(
                            ((px[0] - th.tip_px[0]).powi(2) + (px[1] - th.tip_px[1]).powi(2))
                                .sqrt(),
                        );
                    }
                }
                if let Some(j) = rf
                    .frame
                    .bodies
                    .first()
                    .and_then(|b| b.joints.get("HandTipRight"))
                {
                    ht_mm.push(dist3(j.p, th.tip) * 1000.0);
                    if let Some(px) = k.project(j.p) {
                        ht_px.push(
                            ((px[0] - th.tip_px[0]).powi(2) + (px[1] - th.tip_px[1]).powi(2))
                                .sqrt(),
                        );
                    }
                }
            }
        }
        e.scenes.push(row);
    }
    e.accuracy = ok as f64 / judged.max(1) as f64;
    e.raw_accuracy = ok_raw as f64 / e.frames.max(1) as f64;
    e.tip_mm = [pct(&mut tip_mm, 0.5), pct(&mut tip_mm, 0.95)];
    e.tip_px = [pct(&mut tip_px, 0.5), pct(&mut tip_px, 0.95)];
    e.handtip_mm = [pct(&mut ht_mm, 0.5), pct(&mut ht_mm, 0.95)];
    e.handtip_px = [pct(&mut ht_px, 0.5), pct(&mut ht_px, 0.95)];
    e.false_tip_rate = extra as f64 / detected_tips.max(1) as f64;
    e.ms_per_hand = t_total / hands.max(1) as f64;
    e.tip_detection_rate = e.tips_found as f64 / e.pointing_frames.max(1) as f64;
    e
}

/// The side whose hand points somewhere in the scene's timeline: "right" unless only the left
/// one does.
fn pointing_side(s: &Scene) -> &'static str {
    let any = |side: &str| {
        (0..s.frame_count()).step_by(5).any(|i| {
            s.render_truth_only(i)
                .hands
                .iter()
                .any(|h| h.side == side && h.gesture == "point")
        })
    };
    if !any("right") && any("left") {
        "left"
    } else {
        "right"
    }
}

fn clone_scene(s: &Scene) -> Scene {
    let mut c = Scene::from_toml(&s.source_toml, &s.path).expect("a loaded scene reloads");
    c.set_seed(s.seed());
    c
}

use crate::frame::dist3;

/// The report as text.
pub fn report(e: &HandEval) -> String {
    let names = ["fist", "point", "pistol", "rock", "open", "none"];
    let mut s = format!(
        "gesture confusion (rows: truth, columns: debounced output), {} raised-hand frames\n{:>8}",
        e.frames, ""
    );
    for n in names {
        s += &format!("{n:>8}");
    }
    s += "\n";
    for (r, row) in e.confusion.iter().enumerate() {
        s += &format!("{:>8}", names[r]);
        for c in row {
            s += &format!("{c:>8}");
        }
        s += "\n";
    }
    s += &format!(
        "\ngesture accuracy, debounced: {:.1} % (raw per frame {:.1} %; the debounced figure leaves\n\
         out the debounce latency after each change of gesture, which the matrix counts)\n\
         pointing fingertip found in {} of {} pointing frames ({:.1} %); over those:\n\
         pointing fingertip 3D error: median {:.1} mm, p95 {:.1} mm ({:.1} / {:.1} px)\n\
         skeleton HandTip joint:      median {:.1} mm, p95 {:.1} mm ({:.1} / {:.1} px)\n\
         false-tip rate: {:.1} %   detection time: {:.3} ms per hand\n",
        100.0 * e.accuracy,
        100.0 * e.raw_accuracy,
        e.tips_found,
        e.pointing_frames,
        100.0 * e.tip_detection_rate,
        e.tip_mm[0],
        e.tip_mm[1],
        e.tip_px[0],
        e.tip_px[1],
        e.handtip_mm[0],
        e.handtip_mm[1],
        e.handtip_px[0],
        e.handtip_px[1],
        100.0 * e.false_tip_rate,
        e.ms_per_hand
    );
    if e.scenes.len() > 1 {
        let mut worst: Vec<&SceneAccuracy> = e.scenes.iter().filter(|r| r.judged > 0).collect();
        worst.sort_by(|a, b| {
            let acc = |r: &SceneAccuracy| r.correct as f64 / r.judged as f64;
            acc(a).total_cmp(&acc(b))
        });
        s += "\nthe scenes read worst (debounced accuracy; point read as fist, fist read as point):\n";
        for r in worst.iter().take(5) {
            s += &format!(
                "  {:<24} {:5.1} % of {:>4} frames; point → fist {} of {}, fist → point {} of {}\n",
                r.name,
                100.0 * r.correct as f64 / r.judged as f64,
                r.judged,
                r.point_as_fist[1],
                r.point_as_fist[0],
                r.fist_as_point[1],
                r.fist_as_point[0]
            );
        }
    }
    s
}
