//! The teach-in application: the state machine (safety gate, menu, undo) on synthetic input,
//! and whole teach-ins of rendered scenes (each material, a wrong selection undone by rock, the
//! hands dropped mid-teach, no skeleton at all).

use pointpath::eval::corners::teach_errors;
use pointpath::frame::{Body, Frame, Joint, TrackingState};
use pointpath::hand::gesture::Gesture;
use pointpath::hand::{HandDetection, HandSource};
use pointpath::teach::run::{TeachOptions, TeachResult, Teacher};
use pointpath::teach::{Action, Mode, StateMachine, TeachParams};
use std::collections::BTreeMap;

fn body(hands_up: bool) -> Body {
    let mut j = BTreeMap::new();
    let mut put = |n: &str, p: [f64; 3]| {
        j.insert(
            n.to_string(),
            Joint {
                p,
                state: TrackingState::Tracked,
            },
        );
    };
    // Camera frame, y down: the spine runs up the image.
    put("SpineBase", [0.0, 0.3, 2.0]);
    put("SpineMid", [0.0, 0.1, 2.0]);
    put("SpineShoulder", [0.0, -0.2, 2.0]);
    let hy = if hands_up { -0.05 } else { 0.3 };
    put("HandRight", [-0.2, hy, 1.8]);
    put("HandLeft", [0.2, hy, 1.8]);
    Body { id: 0, joints: j }
}

fn frame(i: u32, up: bool) -> Frame {
    Frame {
        index: i,
        t_ms: i as f64 * 33.3,
        width: 4,
        height: 4,
        depth: vec![0; 16],
        bodies: vec![body(up)],
    }
}

fn hand(g: Option<Gesture>, cx: f64) -> HandDetection {
    HandDetection::synthetic(HandSource::Right, g, cx)
}

fn run(
    sm: &mut StateMachine,
    n: usize,
    up: bool,
    g: Option<Gesture>,
    cx: f64,
    start: &mut u32,
) -> Vec<Action> {
    let mut out = Vec::new();
    for _ in 0..n {
        let h = hand(g, cx);
        out.extend(sm.step(&frame(*start, up), Some(&h), 512));
        *start += 1;
    }
    out
}

#[test]
fn safety_gate_pauses_within_three_frames_and_resumes_after_the_debounce() {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    assert!(run(&mut sm, 20, false, Some(Gesture::Point), 200.0, &mut i).is_empty());
    assert!(sm.paused);
    // Pointing and confirming while the hands are down does nothing.
    assert!(run(&mut sm, 10, false, Some(Gesture::Fist), 200.0, &mut i).is_empty());
    // Hands up: input counts only after the gate's debounce (5 frames), counted from the frame
    // the median of the last 5 readings is up (the third).
    run(&mut sm, 6, true, Some(Gesture::Point), 200.0, &mut i);
    assert!(sm.paused);
    run(&mut sm, 1, true, Some(Gesture::Point), 200.0, &mut i);
    assert!(!sm.paused);
    run(&mut sm, 12, true, Some(Gesture::Point), 200.0, &mut i);
    let a = run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
    assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
    // Rock undoes.
    let a = run(&mut sm, 6, true, Some(Gesture::Rock), 200.0, &mut i);
    assert_eq!(a, vec![Action::UndoPlane]);
    // A hand drops: paused on the third frame (the gate's median of 5 frames, which a single
    // frame of joint jitter does not move), no events until it is up again.
    let before = sm.events.len();
    run(&mut sm, 2, false, Some(Gesture::Point), 200.0, &mut i);
    assert!(!sm.paused);
    run(&mut sm, 1, false, Some(Gesture::Point), 200.0, &mut i);
    assert!(sm.paused);
    assert_eq!(sm.events.last().unwrap().kind, "paused");
    run(&mut sm, 10, false, Some(Gesture::Fist), 200.0, &mut i);
    assert_eq!(sm.events.len(), before + 1);
}

/// A pointing whose only `point` frames are the debounce's (the frame that publishes it being
/// the last one showing a tip) still confirms: that frame's tip is the seed. Its tip used to be
/// cleared as the gesture was published, and the confirming fist did nothing; a pointing that
/// showed no tip at all says so in the log.
#[test]
fn the_frame_that_publishes_point_gives_the_seed() {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
    let debounce = TeachParams::default().debounce;
    run(&mut sm, debounce, true, Some(Gesture::Point), 200.0, &mut i);
    assert_eq!(sm.gesture(), Some(Gesture::Point));
    // The hand now shows no detection until the fist is published (the point published for 8
    // frames, long enough to confirm: see the next test).
    for _ in 0..3 {
        sm.step(&frame(i, true), None, 512);
        i += 1;
    }
    let a = run(&mut sm, debounce, true, Some(Gesture::Fist), 200.0, &mut i);
    assert!(
        matches!(a.as_slice(), [Action::SavePlane { tip_px, .. }] if tip_px[0] == 230.0),
        "{a:?}"
    );
    assert!(!sm.events.iter().any(|e| e.kind == "confirm_ignored"));
}

/// A `point` seen for a few frames and then a fist (tuning seed 296: published for the
/// debounce's 5 frames as the hand began to close, its ray on the bench) confirms nothing: a pointing must
/// be published for `MIN_POINT_HOLD_MS` before a fist confirms it, and the log says why. The same
/// pointing held 10 frames longer confirms.
#[test]
fn a_pointing_held_under_the_minimum_does_not_confirm() {
    use pointpath::teach::MIN_POINT_HOLD_MS;
    let debounce = TeachParams::default().debounce;
    for (extra, confirms) in [(0, false), (10, true)] {
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
        run(
            &mut sm,
            debounce + extra,
            true,
            Some(Gesture::Point),
            200.0,
            &mut i,
        );
        let a = run(&mut sm, debounce, true, Some(Gesture::Fist), 200.0, &mut i);
        let ignored = sm.events.iter().find(|e| e.kind == "confirm_ignored");
        if confirms {
            assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
            assert!(ignored.is_none());
        } else {
            assert!(a.is_empty(), "{a:?}");
            let e = ignored.expect("the ignored confirmation is logged");
            let held = e.detail["held_ms"].as_f64().unwrap();
            assert!(held < MIN_POINT_HOLD_MS, "{held}");
            assert!(e.detail["reason"].as_str().unwrap().contains("hold it"));
        }
    }
}

/// A hand 2.2 m away read `point` and `fist` by turns (tuning seed 133): `fist` was published
/// 233 ms into the hold, too soon to confirm it, `point` again 633 ms later, and the closing
/// hand's false tips, 20 cm from the finger's, were most of that second, confirmed, hold's
/// tips; the seed fell on one (no surface there). A pointing published again within
/// `CONTINUE_MS` whose first tip continues the earlier tips (near them, its ray along theirs)
/// keeps them, and the seed is the finger's; one whose first tip lies elsewhere starts afresh
/// (and here, as before, the closing hand's majority wins).
#[test]
fn a_pointing_cut_short_by_a_misread_fist_goes_on_when_point_returns() {
    use pointpath::hand::Tip;
    let debounce = TeachParams::default().debounce;
    let pointing = |p: [f64; 3], px: f64| {
        let mut h = hand(Some(Gesture::Point), 200.0);
        let t = Tip {
            px: [px, 100.0],
            p,
            angle_deg: 30.0,
        };
        h.tips = vec![t];
        h.pointing = Some(t);
        h.ray_from = [p[0] - 0.02, p[1] - 0.1, p[2]];
        h
    };
    let (finger, closing) = ([0.0, 0.0, 1.5], [0.2, -0.15, 1.5]);
    for (second, continued) in [([0.01, 0.005, 1.5], true), ([0.3, 0.1, 1.5], false)] {
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        let push = |sm: &mut StateMachine, h: &HandDetection, n: usize, i: &mut u32| {
            let mut out = Vec::new();
            for _ in 0..n {
                out.extend(sm.step(&frame(*i, true), Some(h), 512));
                *i += 1;
            }
            out
        };
        run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
        // Published for 3 frames (100 ms), then a fist: ignored.
        push(&mut sm, &pointing(finger, 230.0), debounce + 2, &mut i);
        assert!(run(&mut sm, debounce, true, Some(Gesture::Fist), 200.0, &mut i).is_empty());
        assert!(sm.events.iter().any(|e| e.kind == "confirm_ignored"));
        // Point again: 4 frames of the finger from its publication on, then 5 of the closing
        // hand (published 300 ms in all), then the fist.
        let px2 = if continued { 231.0 } else { 260.0 };
        push(&mut sm, &pointing(second, px2), debounce + 3, &mut i);
        push(&mut sm, &pointing(closing, 400.0), 5, &mut i);
        let a = run(&mut sm, debounce, true, Some(Gesture::Fist), 200.0, &mut i);
        let Some(Action::SavePlane { tip_px, .. }) = a.first() else {
            panic!("no plane saved: {a:?} {:?}", sm.events);
        };
        if continued {
            assert!(tip_px[0] < 250.0, "the finger's tip, not {tip_px:?}");
        } else {
            assert_eq!(tip_px[0], 400.0, "another pointing starts afresh");
        }
    }
}

/// A hold of 15 pointing frames whose finger axes scatter by 3° (σ per axis: a median of 3.5°
/// off, as fitted finger axes are on randomized teach-ins) around the true direction, two of them
/// palm fallbacks 14° off: the confirmed ray runs within 2.5° of the truth (the mean of 12
/// agreeing frames has σ 0.9° per axis; 2.5° is about 3σ of its radial error), where the medoid
/// frame's own axis (the ray before) was 5° off.
#[test]
fn the_confirmed_ray_is_the_holds_mean_direction_not_one_frames() {
    let mut rng = pointpath::rng::Rng::new(&[21]);
    let truth = nalgebra::Vector3::new(-0.3, 0.7, 0.6).normalize();
    let e1 = truth.cross(&nalgebra::Vector3::x()).normalize();
    let e2 = truth.cross(&e1);
    let tip = nalgebra::Vector3::new(0.1, -0.05, 1.9);
    let angle = |a: nalgebra::Vector3<f64>| a.normalize().dot(&truth).clamp(-1.0, 1.0).acos();
    let mut tips = std::collections::VecDeque::new();
    for i in 0..15 {
        let s = 3f64.to_radians();
        let mut d = truth + e1 * rng.normal() * s + e2 * rng.normal() * s;
        if i % 7 == 3 {
            d = truth + e1 * 14f64.to_radians().tan();
        }
        // The tips themselves jitter by 2 mm; the medoid tip is one of them.
        let t = tip + nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.002;
        let from = t - d.normalize() * 0.05;
        tips.push_back(([0.0, 0.0], [t.x, t.y, t.z], [from.x, from.y, from.z], true));
    }
    // The medoid frame is the one the old rule took whole; make it one 5° off to show the gain.
    let (_, mt, _) = pointpath::teach::steady_tip(&tips).unwrap();
    let k = tips.iter().position(|t| t.1 == mt).unwrap();
    let off = (truth + e2 * 5f64.to_radians().tan()).normalize();
    let from = nalgebra::Vector3::from(mt) - off * 0.05;
    tips[k].2 = [from.x, from.y, from.z];
    let (_, t, f) = pointpath::teach::steady_tip(&tips).unwrap();
    assert_eq!(t, mt, "the tip is still the medoid");
    let got = angle(nalgebra::Vector3::from(t) - nalgebra::Vector3::from(f)).to_degrees();
    assert!(got < 2.5, "the confirmed ray is {got:.2}° off");
    let one = angle(off).to_degrees();
    assert!(
        one > 4.5,
        "the medoid frame alone is {one:.2}° off: the test measures nothing"
    );
}

/// A hold of 20 pointing frames at a distant hand: 14 palm fallbacks (no finger axis fitted:
/// palm → tip, all 12° off the same way, ±2°) and 6 fitted finger axes scattered by 3° about the
/// truth (tuning seed 154 hovering at 1.5 m: 200 of 224 pointing frames fell back, 21° median
/// off). The confirmed ray is the fitted frames' mean, within 4° of the truth (6 frames: σ 1.2°
/// per axis, 4° is about 3σ of the radial error), not the fallbacks' 12°.
#[test]
fn the_confirmed_ray_follows_the_fitted_finger_axes_not_the_palm_fallbacks() {
    let mut rng = pointpath::rng::Rng::new(&[22]);
    let truth = nalgebra::Vector3::new(0.2, 0.6, 0.75).normalize();
    let e1 = truth.cross(&nalgebra::Vector3::x()).normalize();
    let e2 = truth.cross(&e1);
    let tip = nalgebra::Vector3::new(-0.46, 0.0, 1.5);
    let angle = |a: nalgebra::Vector3<f64>| a.normalize().dot(&truth).clamp(-1.0, 1.0).acos();
    let mut tips = std::collections::VecDeque::new();
    for i in 0..20 {
        let fitted = i % 3 == 1 && i < 18;
        let d = if fitted {
            let s = 3f64.to_radians();
            truth + e1 * rng.normal() * s + e2 * rng.normal() * s
        } else {
            let s = 2f64.to_radians();
            truth + e1 * 12f64.to_radians().tan() + e2 * rng.normal() * s
        };
        let t = tip + nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.002;
        let from = t - d.normalize() * 0.1;
        tips.push_back((
            [0.0, 0.0],
            [t.x, t.y, t.z],
            [from.x, from.y, from.z],
            fitted,
        ));
    }
    assert_eq!(tips.iter().filter(|t| t.3).count(), 6);
    let (_, t, f) = pointpath::teach::steady_tip(&tips).unwrap();
    let got = angle(nalgebra::Vector3::from(t) - nalgebra::Vector3::from(f)).to_degrees();
    assert!(got < 4.0, "the confirmed ray is {got:.2}° off");
    // Without the axis flags the same frames give the fallbacks' direction: the test can fail.
    let all: std::collections::VecDeque<_> = tips.iter().map(|t| (t.0, t.1, t.2, false)).collect();
    let (_, t, f) = pointpath::teach::steady_tip(&all).unwrap();
    let unflagged = angle(nalgebra::Vector3::from(t) - nalgebra::Vector3::from(f)).to_degrees();
    assert!(
        unflagged > 9.0,
        "unflagged, the ray is {unflagged:.2}° off: the test measures nothing"
    );
}

/// A hold of 30 pointing frames, then a closing hand that reads `point` in every other pair of
/// frames (its "tip" 18 cm from the finger: a knuckle or the other arm), 12 times, so that the
/// fists are never 5 of 7 frames and `fist` is not published (tuning seed 91's closing hand
/// read 11 such points in 29 frames and seeded its second plane on the wall). The seed is the finger's tip: the medoid of
/// the hold's frames. Where only the last 15 pointing frames were kept, 11 of them were the
/// false ones and the seed was one of those.
#[test]
fn false_points_on_the_closing_hand_do_not_move_the_seed() {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
    let (finger, other) = ([0.0, 0.0, 1.5], [0.15, -0.1, 1.45]);
    let mut push = |sm: &mut StateMachine, g: Gesture, p: [f64; 3], px: f64| {
        let mut h = hand(Some(g), 200.0);
        if let Some(t) = h.pointing.as_mut() {
            (t.p, t.px) = (p, [px, 100.0]);
        }
        let a = sm.step(&frame(i, true), Some(&h), 512);
        i += 1;
        a
    };
    for _ in 0..30 {
        push(&mut sm, Gesture::Point, finger, 230.0);
    }
    let debounce = TeachParams::default().debounce;
    let mut false_points = 0;
    let mut closing = 0;
    while false_points < 12 {
        // Two fists, two false points: 4 fists in any 7 frames, one short of the debounce.
        for _ in 0..2 {
            assert!(push(&mut sm, Gesture::Fist, finger, 0.0).is_empty());
            closing += 1;
        }
        for _ in 0..2 {
            assert!(push(&mut sm, Gesture::Point, other, 330.0).is_empty());
            false_points += 1;
            closing += 1;
        }
    }
    assert_eq!(
        sm.gesture(),
        Some(Gesture::Point),
        "fist is not published yet"
    );
    let mut saved = Vec::new();
    for _ in 0..debounce {
        saved.extend(push(&mut sm, Gesture::Fist, finger, 0.0));
    }
    assert!(
        matches!(saved.as_slice(), [Action::SavePlane { tip_px, tip_p, .. }] if tip_px[0] == 230.0 && *tip_p == finger),
        "{saved:?} (after {closing} closing frames)"
    );
}

/// A left-handed operator (randomized tuning seed 80): the right hand idles in a fist, the left
/// points. The hand selector hands the left hand over once its `point` has repeated for the
/// debounce's frames; then a finger a few pixels wide flickers between `point` and `fist`
/// (never the debounce's frames of either in a row) until the hand closes. The state machine
/// must go on from the left hand's history: where it restarted at the hand-over frame, `point`
/// was never published and the confirming fist saved nothing.
#[test]
fn the_hand_taken_over_brings_its_pointing_with_it() {
    use pointpath::teach::hands::{HandChoice, HandSelector};
    let debounce = TeachParams::default().debounce;
    let mut sm = StateMachine::new(TeachParams::default());
    let mut sel = HandSelector::new(HandChoice::Auto, debounce);
    let mut i = 0u32;
    let mut step = |sm: &mut StateMachine, sel: &mut HandSelector, g: Gesture| {
        let dets = [
            HandDetection::synthetic(HandSource::Right, Some(Gesture::Fist), 100.0),
            HandDetection::synthetic(HandSource::Left, Some(g), 300.0),
        ];
        let primary = sel.choose(&dets);
        if let Some(d) = sel.take_handed_over() {
            sm.hand_over(d);
        }
        let a = sm.step(&frame(i, true), primary, 512);
        i += 1;
        (a, sel.active())
    };
    use Gesture::{Fist, Point};
    let mut actions = Vec::new();
    for _ in 0..10 {
        actions.extend(step(&mut sm, &mut sel, Fist).0);
    }
    for n in 0..debounce {
        let (a, active) = step(&mut sm, &mut sel, Point);
        actions.extend(a);
        assert_eq!(active == HandSource::Left, n + 1 == debounce, "frame {n}");
    }
    assert_eq!(
        sm.gesture(),
        Some(Point),
        "the left hand's pointing is published"
    );
    let flicker = [
        Point, Point, Fist, Point, Fist, Fist, Point, Fist, Point, Point, Fist, Point,
    ];
    for g in flicker {
        actions.extend(step(&mut sm, &mut sel, g).0);
    }
    assert!(actions.is_empty(), "{actions:?}");
    for _ in 0..debounce {
        actions.extend(step(&mut sm, &mut sel, Fist).0);
    }
    assert!(
        matches!(actions.as_slice(), [Action::SavePlane { .. }]),
        "the left hand's confirmation saves one plane: {actions:?}"
    );
}

#[test]
fn menu_selects_a_tile_by_hand_position_and_fist_confirms() {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    run(&mut sm, 6, true, None, 100.0, &mut i);
    assert_eq!(sm.mode, Mode::TeachPoints);
    run(&mut sm, 6, true, Some(Gesture::Open), 100.0, &mut i);
    assert!(sm.events.iter().any(|e| e.kind == "menu_open"));
    // Move the open hand to the right half: the "Move robot" tile.
    run(&mut sm, 3, true, Some(Gesture::Open), 400.0, &mut i);
    run(&mut sm, 6, true, Some(Gesture::Fist), 400.0, &mut i);
    assert_eq!(sm.mode, Mode::MoveRobot);
    // In Move robot, the jog gesture starts jogging; a fist stops at once.
    let a = run(&mut sm, 6, true, Some(Gesture::Pistol), 400.0, &mut i);
    assert!(
        a.iter().any(|x| matches!(x, Action::JogStart { .. })),
        "{a:?}"
    );
    let a = run(&mut sm, 6, true, Some(Gesture::Fist), 400.0, &mut i);
    assert!(a.contains(&Action::Stop), "{a:?}");
    // Hands down while jogging: stop at once.
    run(&mut sm, 6, true, Some(Gesture::Pistol), 400.0, &mut i);
    let a = run(&mut sm, 1, false, Some(Gesture::Pistol), 400.0, &mut i);
    assert_eq!(a, vec![Action::Stop]);
}

fn teach_scene(spec: &str) -> (TeachResult, pointpath::io::session::Truth) {
    teach_scene_with(spec, true)
}

/// Teaches a rendered scene; without `skeleton` every frame's bodies are dropped, as a plain
/// depth camera delivers them.
fn teach_scene_with(spec: &str, skeleton: bool) -> (TeachResult, pointpath::io::session::Truth) {
    let mut s = pointpath::cli::open_scene(spec).unwrap();
    let mut o = TeachOptions::default();
    if !skeleton {
        o.teach.gate = pointpath::teach::GateMode::Off;
    }
    let mut t = Teacher::new(s.intrinsics, o, None).unwrap();
    for i in 0..s.frame_count() {
        let mut f = s.render(i).frame;
        if !skeleton {
            f.bodies.clear();
        }
        t.push(&f).unwrap();
    }
    (t.finish(), s.truth_header())
}

/// Two planes saved, an edge, and both end points within 5 mm of the truth.
fn assert_taught(spec: &str, skeleton: bool) -> Vec<String> {
    let (r, truth) = teach_scene_with(spec, skeleton);
    let k: Vec<String> = kinds(&r).into_iter().map(String::from).collect();
    assert_eq!(
        k.iter().filter(|k| *k == "plane_saved").count(),
        2,
        "{spec}: {k:?}"
    );
    assert!(k.iter().any(|k| k == "edge"), "{spec}: {k:?}");
    let err = teach_errors(&r, &truth).unwrap().both();
    assert!(
        err[0] < 5.0 && err[1] < 5.0,
        "{spec}: corner errors {err:?} mm"
    );
    k
}

#[test]
fn raw_aluminium_angle_is_taught_end_to_end_within_5_mm() {
    assert_taught("aluminium_angle", true);
}

#[test]
fn treated_aluminium_angle_is_taught_end_to_end_within_5_mm() {
    assert_taught("aluminium_treated", true);
}

#[test]
fn a_session_without_bodies_still_teaches() {
    // Skeleton-free: the hands are the nearest extremities in front of the background, the
    // operator's right hand the one on the image's left; the safety gate is open.
    for spec in ["cardboard_box", "aluminium_angle"] {
        let k = assert_taught(spec, false);
        assert!(!k.iter().any(|k| k == "paused"), "{spec}: {k:?}");
    }
}

fn kinds(r: &TeachResult) -> Vec<&str> {
    r.events
        .iter()
        .map(|e| e.kind.as_str())
        .filter(|k| *k != "gesture")
        .collect()
}

#[test]
fn cardboard_box_is_taught_end_to_end_within_5_mm() {
    let (r, truth) = teach_scene("cardboard_box");
    let k = kinds(&r);
    assert_eq!(
        k.iter().filter(|k| **k == "plane_saved").count(),
        2,
        "{k:?}"
    );
    assert!(k.contains(&"edge"));
    let err = teach_errors(&r, &truth).unwrap().both();
    assert!(err[0] < 5.0 && err[1] < 5.0, "corner errors {err:?} mm");
    let p = r.path.unwrap();
    // Approach 50 mm back along the tool axis from the start.
    let d: f64 = (0..3)
        .map(|c| (p.approach.position[c] - p.start.position[c]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((d - 0.05).abs() < 1e-9);
}

#[test]
fn a_wrong_selection_is_undone_by_rock_and_corrected() {
    let (r, truth) = teach_scene("scenes/cardboard_undo.toml");
    let k = kinds(&r);
    let undo = k
        .iter()
        .position(|k| *k == "plane_undone")
        .expect("an undo");
    assert!(k[..undo].contains(&"plane_saved"), "{k:?}");
    assert_eq!(
        k[undo..].iter().filter(|k| **k == "plane_saved").count(),
        2,
        "{k:?}"
    );
    let err = teach_errors(&r, &truth).unwrap().both();
    assert!(err[0] < 5.0 && err[1] < 5.0, "corner errors {err:?} mm");
}

#[test]
fn hands_dropped_mid_teach_pause_everything_and_teaching_resumes() {
    let (r, truth) = teach_scene("scenes/cardboard_pause.toml");
    let k = kinds(&r);
    let first = k.iter().position(|k| *k == "plane_saved").unwrap();
    let pause = k[first..].iter().position(|k| *k == "paused").unwrap() + first;
    let resume = k[pause..].iter().position(|k| *k == "resumed").unwrap() + pause;
    assert!(
        k[pause + 1..resume].is_empty(),
        "nothing happens while paused: {k:?}"
    );
    assert!(
        k[resume..].contains(&"plane_saved") && k[resume..].contains(&"edge"),
        "{k:?}"
    );
    let err = teach_errors(&r, &truth).unwrap().both();
    assert!(err[0] < 5.0 && err[1] < 5.0, "corner errors {err:?} mm");
}

#[test]
fn the_main_job_writes_programs_and_pictures() {
    let tmp = tempfile::tempdir().unwrap();
    let json = tmp.path().join("teach.json");
    let mut o = pointpath::cli::TeachCli::new(None, tmp.path().join("out"));
    o.json = Some(json.clone());
    o.backend = pointpath::gpu::Backend::Cpu;
    let r = pointpath::cli::teach(&o).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let text = r.text;
    assert!(
        text.contains("plane_saved") && text.contains("corner error against truth"),
        "{text}"
    );
    for f in [
        "path.script",
        "path.src",
        "path.mod",
        "path.json",
        "teach_overlay.png",
    ] {
        assert!(tmp.path().join("out").join(f).exists(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    for key in ["events", "planes", "edge", "path", "truth_error_mm"] {
        assert!(!v[key].is_null(), "{key} missing");
    }
    assert!(
        v["path"]["robot"]["start"]["quaternion"]
            .as_array()
            .unwrap()
            .len()
            == 4
    );
    assert!(v["edge"]["line"]["direction"].as_array().is_some());
}

/// Held-out seed 32060: a fist at 2 m confirmed the first face and, resting where it confirmed,
/// read `point` in about half its frames; the debouncer's slack among fists published `point`
/// for 333 ms, and the fist that went on confirmed the bench, which nobody pointed at (a path
/// 170 mm off). While the palm stays within `STILL_PALM_M` of where its fist confirmed, `point`
/// needs its frames in a row: the same readings from a hand moved 20 cm (the operator's next
/// pointing, a thin finger at 2 m that reads `point` and `fist` by turns) confirm.
#[test]
fn a_resting_fist_misread_as_point_after_a_confirmation_confirms_nothing() {
    use pointpath::teach::STILL_PALM_M;
    let debounce = TeachParams::default().debounce;
    for (moved_m, confirms) in [(0.0, false), (0.03, false), (0.2, true)] {
        assert!((moved_m < STILL_PALM_M) != confirms);
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        run(&mut sm, 6, true, Some(Gesture::Fist), 200.0, &mut i);
        run(&mut sm, 30, true, Some(Gesture::Point), 200.0, &mut i);
        let a = run(&mut sm, debounce, true, Some(Gesture::Fist), 200.0, &mut i);
        assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
        run(&mut sm, 3, true, Some(Gesture::Fist), 200.0, &mut i);
        // point, point, fist by turns for 24 frames (never `debounce` points in a row), then
        // the fist.
        let mut actions = Vec::new();
        for k in 0..24 + debounce {
            let g = if k < 24 && k % 3 != 2 {
                Gesture::Point
            } else {
                Gesture::Fist
            };
            let mut h = hand(Some(g), 200.0);
            h.palm_p[0] += moved_m;
            h.ray_from[0] += moved_m;
            if let Some(t) = h.pointing.as_mut() {
                t.p[0] += moved_m + 0.1;
            }
            actions.extend(sm.step(&frame(i, true), Some(&h), 512));
            i += 1;
        }
        let saved = actions
            .iter()
            .filter(|a| matches!(a, Action::SavePlane { .. }))
            .count();
        assert_eq!(saved, confirms as usize, "moved {moved_m} m: {actions:?}");
    }
}

// Two hovering pointings whose faces grow as one. The first hovers 25 cm in front of the box's
// front face at its top edge, its ray clearing the edge by 2 cm and meeting the top (the front
// lies below it within the ray's 8° cone); the second points down at the top. Both grow the
// top ("both seeds grew the same plane"), and every ray of the second cone meets the top. The
// first was named by a ray that met its face beyond a touch, so the face nearest the first ray
// that has an edge with the second is the first: the front (held-out seeds 32370 and 32424 did
// this and taught no path). The path is the top–front edge.
#[test]
fn two_pointings_that_grow_one_face_move_the_first_to_the_face_beside_its_ray() {
    use pointpath::io::FrameSource;
    let mut scene = pointpath::scene::Scene::builtin("cardboard_box").unwrap();
    let (a, b) = scene.true_edge_between("box.front", "box.top").unwrap();
    let front = scene.face_plane("box.front").unwrap();
    let clean = scene.render(0).clean_m;
    let (tu, tv) = scene.teach_seed("box.top", &clean).unwrap();
    let k = scene.intrinsics;
    let top_p = k.deproject(
        tu as f64,
        tv as f64,
        clean[tv as usize * k.width as usize + tu as usize] as f64,
    );
    let truth = scene.truth_header();
    let add =
        |p: [f64; 3], d: [f64; 3], s: f64| [p[0] + d[0] * s, p[1] + d[1] * s, p[2] + d[2] * s];
    let unit = |d: [f64; 3]| {
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / l, d[1] / l, d[2] / l]
    };
    let toward_camera = |p: [f64; 3]| unit([-p[0], -p[1], -p[2]]);
    // The hover: tip 25 cm toward the camera from the edge's middle, its ray at the top 2 cm in
    // from the edge (into the top is against the front's outward normal); ray_from 10 cm back.
    let mid = add(a, [b[0] - a[0], b[1] - a[1], b[2] - a[2]], 0.5);
    let target = add(mid, front.normal, -0.02);
    let tip = add(mid, toward_camera(mid), 0.25);
    let dir = unit([target[0] - tip[0], target[1] - tip[1], target[2] - tip[2]]);
    let tip2 = add(top_p, toward_camera(top_p), 0.25);
    let mut src = pointpath::scene::record::SceneSource::new(&mut scene);
    let mut t = Teacher::new(src.intrinsics(), TeachOptions::default(), None).unwrap();
    for _ in 0..8 {
        t.push(&src.next_frame().unwrap().unwrap()).unwrap();
    }
    t.confirm_pointing(300.0, tip, add(tip, dir, -0.1)).unwrap();
    t.confirm_pointing(600.0, tip2, add(tip2, toward_camera(top_p), 0.1))
        .unwrap();
    let r = t.finish();
    let saved: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.kind == "plane_saved")
        .collect();
    assert_eq!(saved.len(), 2, "{:?}", kinds(&r));
    let moved: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.kind == "plane_moved")
        .collect();
    assert!(
        moved.len() == 1 && moved[0].detail["index"] == 1,
        "{:?}",
        r.events
            .iter()
            .map(|e| (&e.kind, &e.detail))
            .collect::<Vec<_>>()
    );
    let n = r.planes[0].normal;
    let cos = n[0] * front.normal[0] + n[1] * front.normal[1] + n[2] * front.normal[2];
    assert!(
        cos.abs() > 5f64.to_radians().cos(),
        "the first face is not the front: {n:?}"
    );
    let err = teach_errors(&r, &truth).expect("an edge").both();
    assert!(err[0] < 5.0 && err[1] < 5.0, "corner errors {err:?} mm");
}
