//! A robot moves on what this program writes: the safety gate fails closed, uncalibrated paths
//! are labelled and never sent, no non-finite or out-of-workspace pose leaves the program, and
//! the files are written before anything is sent, with the send's real outcome reported.

use pointpath::cli::{self, ProgramCli, TeachCli};
use pointpath::frame::{Body, Frame, Joint, TrackingState};
use pointpath::hand::gesture::Gesture;
use pointpath::hand::{HandDetection, HandSource};
use pointpath::robot::writers::Format;
use pointpath::robot::Workspace;
use pointpath::teach::{Action, GateMode, StateMachine, TeachParams};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::Path;
use std::time::Duration;

fn body(hands_up: bool, states: &[(&str, TrackingState)]) -> Body {
    let mut j = BTreeMap::new();
    let hy = if hands_up { -0.05 } else { 0.3 };
    for (n, p) in [
        ("SpineBase", [0.0, 0.3, 2.0]),
        ("SpineMid", [0.0, 0.1, 2.0]),
        ("SpineShoulder", [0.0, -0.2, 2.0]),
        ("HandRight", [-0.2, hy, 1.8]),
        ("HandLeft", [0.2, hy, 1.8]),
    ] {
        let state = states
            .iter()
            .find(|s| s.0 == n)
            .map(|s| s.1)
            .unwrap_or(TrackingState::Tracked);
        j.insert(n.to_string(), Joint { p, state });
    }
    Body { id: 0, joints: j }
}

fn hand(g: Gesture) -> HandDetection {
    HandDetection::synthetic(HandSource::Right, Some(g), 200.0)
}

/// Feeds `n` frames of `bodies` (none when `None`) showing gesture `g`; returns the actions.
fn feed(sm: &mut StateMachine, i: &mut u32, n: usize, b: Option<&Body>, g: Gesture) -> Vec<Action> {
    let mut out = Vec::new();
    for _ in 0..n {
        let f = Frame {
            index: *i,
            t_ms: *i as f64 * 33.3,
            width: 4,
            height: 4,
            depth: vec![0; 16],
            bodies: b.into_iter().cloned().collect(),
        };
        out.extend(sm.step(&f, Some(&hand(g)), 512));
        *i += 1;
    }
    out
}

/// Point, then a fist: what would save a plane if input counted.
fn point_and_confirm(sm: &mut StateMachine, i: &mut u32, b: Option<&Body>) -> Vec<Action> {
    let mut a = feed(sm, i, 14, b, Gesture::Point);
    a.extend(feed(sm, i, 8, b, Gesture::Fist));
    a
}

#[test]
fn a_skeleton_without_spine_mid_pauses_like_a_dropped_hand() {
    // Before: with SpineMid not tracked the gate opened at 133 ms with both hands down and
    // read gestures.
    for lost in [
        TrackingState::NotTracked,
        // Inferred for longer than the grace.
        TrackingState::Inferred,
    ] {
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        let b = body(false, &[("SpineMid", lost)]);
        let a = point_and_confirm(&mut sm, &mut i, Some(&b));
        assert!(a.is_empty(), "{lost:?}: {a:?}");
        assert!(sm.paused);
        assert!(
            sm.pause_reason
                .as_deref()
                .unwrap_or("")
                .contains("SpineMid"),
            "{:?}",
            sm.pause_reason
        );
        assert!(!sm.events.iter().any(|e| e.kind == "gesture"));
        // With the hands up too, a lost joint keeps it paused.
        let b = body(true, &[("SpineMid", lost)]);
        assert!(point_and_confirm(&mut sm, &mut i, Some(&b)).is_empty());
        assert!(sm.paused);
    }
}

#[test]
fn missing_joints_lost_hands_and_no_body_pause_while_running() {
    for (what, b) in [
        (
            "HandLeft not tracked",
            Some(body(true, &[("HandLeft", TrackingState::NotTracked)])),
        ),
        (
            "both spine ends lost",
            Some(body(
                true,
                &[
                    ("SpineBase", TrackingState::NotTracked),
                    ("SpineShoulder", TrackingState::NotTracked),
                ],
            )),
        ),
        ("no body", None),
    ] {
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        let up = body(true, &[]);
        feed(&mut sm, &mut i, 8, Some(&up), Gesture::Point);
        assert!(!sm.paused, "{what}: the gate opens with a good skeleton");
        let a = feed(&mut sm, &mut i, 1, b.as_ref(), Gesture::Point);
        assert!(sm.paused, "{what}: not paused");
        assert!(a.is_empty());
        assert_eq!(sm.events.last().unwrap().kind, "paused", "{what}");
        // And it stays closed: a fist now saves nothing.
        assert!(feed(&mut sm, &mut i, 8, b.as_ref(), Gesture::Fist).is_empty());
    }
    // One spine end is enough for the spine's direction.
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    let b = body(true, &[("SpineBase", TrackingState::NotTracked)]);
    let a = point_and_confirm(&mut sm, &mut i, Some(&b));
    assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
}

#[test]
fn briefly_inferred_joints_do_not_pause_but_long_ones_do() {
    let p = TeachParams::default();
    let mut sm = StateMachine::new(p);
    let mut i = 0;
    let up = body(true, &[]);
    feed(&mut sm, &mut i, 8, Some(&up), Gesture::Point);
    let inf = body(true, &[("HandRight", TrackingState::Inferred)]);
    feed(
        &mut sm,
        &mut i,
        p.inferred_grace,
        Some(&inf),
        Gesture::Point,
    );
    assert!(!sm.paused, "within the grace");
    feed(&mut sm, &mut i, 1, Some(&inf), Gesture::Point);
    assert!(sm.paused, "beyond the grace");
    assert!(sm.pause_reason.unwrap().contains("HandRight only inferred"));
}

/// The actions of: 14 frames pointing, `n` frames of `gap`, then 8 frames of a fist, all with
/// good joints except during the gap.
fn point_gap_confirm(gap: &Body, n: usize) -> (Vec<Action>, StateMachine) {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    let up = body(true, &[]);
    let mut a = feed(&mut sm, &mut i, 14, Some(&up), Gesture::Point);
    a.extend(feed(&mut sm, &mut i, n, Some(gap), Gesture::Point));
    a.extend(feed(&mut sm, &mut i, 14, Some(&up), Gesture::Fist));
    (a, sm)
}

#[test]
fn a_tracking_hiccup_keeps_the_pointing_but_a_dropped_hand_or_a_long_loss_does_not() {
    // Before: a pointing hand whose joint the tracker lost for a few frames paused the gate, and
    // the fist that followed confirmed nothing (held-out seed 10025 lost its second face so).
    let lost = body(true, &[("HandRight", TrackingState::NotTracked)]);
    let (a, sm) = point_gap_confirm(&lost, 8);
    assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
    let resumed = sm
        .events
        .iter()
        .find(|e| e.kind == "resumed" && e.t_ms > 400.0);
    assert_eq!(
        resumed.map(|e| e.detail["kept_pointing"].clone()),
        Some(serde_json::json!(true)),
        "the log says the pointing was kept"
    );
    // Nothing counted while paused: no plane was saved before the gate opened again.
    let saved = sm.events.iter().find(|e| e.kind == "plane_saved");
    assert!(saved.is_none_or(|s| s.t_ms > resumed.unwrap().t_ms));
    // The operator's own pause (hands below the navel) forgets the pointing.
    let (a, _) = point_gap_confirm(&body(false, &[]), 8);
    assert!(a.is_empty(), "a dropped hand: {a:?}");
    // So does a tracking loss longer than KEEP_POINTING_MS (40 frames: 1.3 s).
    let (a, _) = point_gap_confirm(&lost, 40);
    assert!(a.is_empty(), "a long loss: {a:?}");
}

#[test]
fn a_hand_read_low_as_its_joint_comes_back_keeps_the_pointing_but_a_real_drop_does_not() {
    // Tuning seed 188: the hand joint returned from a loss and its first two unfiltered
    // readings were below the navel (the hand in truth raised); the pause they extended forgot
    // the pointing, and its confirming fist saved nothing.
    let run = |low: usize| {
        let mut sm = StateMachine::new(TeachParams::default());
        let mut i = 0;
        let (up, down) = (body(true, &[]), body(false, &[]));
        let lost = body(true, &[("HandRight", TrackingState::NotTracked)]);
        let mut a = feed(&mut sm, &mut i, 14, Some(&up), Gesture::Point);
        a.extend(feed(&mut sm, &mut i, 8, Some(&lost), Gesture::Point));
        a.extend(feed(&mut sm, &mut i, low, Some(&down), Gesture::Point));
        a.extend(feed(&mut sm, &mut i, 14, Some(&up), Gesture::Fist));
        a
    };
    let a = run(2);
    assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
    // Hands below the navel for as long as the gate's median takes to fill: the operator's
    // own pause, which forgets the pointing.
    let a = run(pointpath::teach::GATE_MEDIAN_FRAMES + 1);
    assert!(a.is_empty(), "a real drop: {a:?}");
}

#[test]
fn the_gate_ignores_a_one_frame_dip_of_a_jittering_hand_but_pauses_on_a_real_drop() {
    let mut sm = StateMachine::new(TeachParams::default());
    let mut i = 0;
    let (up, down) = (body(true, &[]), body(false, &[]));
    feed(&mut sm, &mut i, 10, Some(&up), Gesture::Point);
    assert!(!sm.paused);
    for _ in 0..3 {
        feed(&mut sm, &mut i, 1, Some(&down), Gesture::Point);
        feed(&mut sm, &mut i, 2, Some(&up), Gesture::Point);
        assert!(!sm.paused, "a single frame below the navel is jitter");
    }
    feed(&mut sm, &mut i, 3, Some(&up), Gesture::Point);
    feed(&mut sm, &mut i, 2, Some(&down), Gesture::Point);
    assert!(!sm.paused, "two frames: not yet");
    feed(&mut sm, &mut i, 1, Some(&down), Gesture::Point);
    assert!(
        sm.paused,
        "the third frame below the navel pauses (GATE_MEDIAN_FRAMES = 5)"
    );
}

#[test]
fn an_inferred_spine_end_does_not_tilt_the_gate_when_the_other_is_tracked() {
    // The spine is vertical (camera y down); SpineBase's inferred guess is 6 cm off sideways.
    let mut b = body(true, &[("SpineBase", TrackingState::Inferred)]);
    b.joints.get_mut("SpineBase").unwrap().p[0] = 0.06;
    let h = pointpath::teach::hand_heights(&b).unwrap();
    // Hands at y = -0.05, the navel at y = 0.1: 0.15 m above it along a vertical spine.
    assert!(
        (h[0] - 0.15).abs() < 1e-9 && (h[1] - 0.15).abs() < 1e-9,
        "{h:?}"
    );
    // Were the guess trusted, the spine would lean 6.8° and the hands' heights differ by 4.8 cm.
    b.joints.get_mut("SpineBase").unwrap().state = TrackingState::Tracked;
    let t = pointpath::teach::hand_heights(&b).unwrap();
    assert!((t[0] - t[1]).abs() > 0.04, "{t:?}");
}

#[test]
fn without_the_gate_every_event_says_so() {
    let mut sm = StateMachine::new(TeachParams {
        gate: GateMode::Off,
        ..Default::default()
    });
    let mut i = 0;
    let a = point_and_confirm(&mut sm, &mut i, None);
    assert!(matches!(a.as_slice(), [Action::SavePlane { .. }]), "{a:?}");
    assert!(!sm.events.is_empty());
    assert!(sm.events.iter().all(|e| e.gate == Some("off")));
    let v = serde_json::to_value(&sm.events[0]).unwrap();
    assert_eq!(v["gate"], "off");
    // With the gate, events carry no such mark.
    let mut sm = StateMachine::new(TeachParams::default());
    feed(&mut sm, &mut 0, 8, Some(&body(true, &[])), Gesture::Point);
    assert!(sm.events.iter().all(|e| e.gate.is_none()));
}

fn identity_calib(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("calib.json");
    std::fs::write(&p, r#"{"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}"#).unwrap();
    p
}

fn teach_opts(dir: &Path) -> TeachCli {
    let mut o = TeachCli::new(None, dir.join("out"));
    o.backend = pointpath::gpu::Backend::Cpu;
    o
}

#[test]
fn an_uncalibrated_teach_in_says_camera_frame_everywhere_and_is_never_sent() {
    let tmp = tempfile::tempdir().unwrap();
    let mut o = teach_opts(tmp.path());
    o.json = Some(tmp.path().join("t.json"));
    let r = cli::teach(&o).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert!(r.text.contains("NOT CALIBRATED"), "{}", r.text);
    assert!(!r.text.contains("robot frame:"), "{}", r.text);
    let out = tmp.path().join("out");
    let pj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("path.json")).unwrap()).unwrap();
    assert_eq!(pj["frame"], "camera");
    assert_eq!(pj["calibrated"], false);
    for f in ["path.script", "path.src", "path.mod"] {
        let t = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(t.contains("camera frame, NOT CALIBRATED"), "{f}: {t}");
        assert!(
            !t.contains("(base frame") && !t.contains("robot base frame"),
            "{f}"
        );
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("t.json")).unwrap()).unwrap();
    assert_eq!(doc["path"]["frame"], "camera");
    // --send-ur without --calib is refused before anything runs or is written.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    l.set_nonblocking(true).unwrap();
    let mut o = teach_opts(tmp.path());
    o.out = tmp.path().join("out2");
    o.send_ur = Some(l.local_addr().unwrap().to_string());
    let e = cli::teach(&o).unwrap_err().to_string();
    assert!(e.contains("--send-ur needs --calib"), "{e}");
    assert!(!tmp.path().join("out2").exists());
    assert!(l.accept().is_err(), "nothing connected to the robot");
}

fn fake_controller(greet_only: bool) -> (String, std::thread::JoinHandle<Vec<u8>>) {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap().to_string();
    let h = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let state = [0u8, 0, 0, 6, 16, 0];
        s.write_all(&state).unwrap();
        if greet_only {
            // Greets, then says nothing more (a stuck controller).
            let mut got = Vec::new();
            let _ = s.read_to_end(&mut got);
            return got;
        }
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while !got.ends_with(b"end\n") {
            match s.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => got.extend_from_slice(&buf[..n]),
            }
        }
        let _ = s.write_all(&state);
        got
    });
    (addr, h)
}

#[test]
fn files_are_written_first_and_the_send_is_reported_apart() {
    let tmp = tempfile::tempdir().unwrap();
    // A controller that greets and then never answers: the send fails, the files stay.
    let (addr, h) = fake_controller(true);
    let mut o = teach_opts(tmp.path());
    o.calib = Some(identity_calib(tmp.path()));
    o.send_ur = Some(addr);
    let r = cli::teach(&o).unwrap();
    let f = r.failure.expect("the send failed").to_string();
    assert!(
        f.contains("may not have received it") && f.contains("files are written"),
        "{f}"
    );
    for name in pointpath::teach::output::PATH_FILES {
        assert!(tmp.path().join("out").join(name).exists(), "{name}");
    }
    let script = std::fs::read_to_string(tmp.path().join("out/path.script")).unwrap();
    assert!(script.contains("(robot base frame"));
    drop(h);
    // A live controller: the program arrives, byte for byte.
    let (addr, h) = fake_controller(false);
    o.out = tmp.path().join("out3");
    o.send_ur = Some(addr);
    let r = cli::teach(&o).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert!(r.text.contains("sent the URScript program"), "{}", r.text);
    let got = h.join().unwrap();
    assert_eq!(
        got,
        std::fs::read(tmp.path().join("out3/path.script")).unwrap()
    );
}

#[test]
fn a_read_error_after_the_path_keeps_the_files_and_sends_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let sess = tmp.path().join("s");
    let mut scene = cli::open_scene("cardboard_box").unwrap();
    cli::render(&mut scene, &sess, &Default::default(), false).unwrap();
    // The path exists from frame 115 on; frame 140 is truncated.
    let f = sess.join("depth/000140.png");
    let b = std::fs::read(&f).unwrap();
    std::fs::write(&f, &b[..b.len() / 3]).unwrap();
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    l.set_nonblocking(true).unwrap();
    let mut o = teach_opts(tmp.path());
    o.input = Some(sess.display().to_string());
    o.calib = Some(identity_calib(tmp.path()));
    o.send_ur = Some(l.local_addr().unwrap().to_string());
    let r = cli::teach(&o).unwrap();
    let f = r.failure.expect("the read error is a failure").to_string();
    assert!(f.contains("000140.png") && f.contains("kept"), "{f}");
    assert!(tmp.path().join("out/path.script").exists());
    assert!(r.text.contains("not sent"), "{}", r.text);
    assert!(l.accept().is_err(), "nothing was sent");
}

fn edge_json(
    dir: &Path,
    n1: [f64; 3],
    n2: [f64; 3],
    start: [f64; 3],
    end: [f64; 3],
) -> std::path::PathBuf {
    let p = dir.join("edge.json");
    let v = serde_json::json!({"planes": [{"normal": n1, "d": 1.0}, {"normal": n2, "d": 1.0}], "start": start, "end": end});
    std::fs::write(&p, v.to_string()).unwrap();
    p
}

fn program_opts(edge: &Path, out: &Path) -> ProgramCli {
    ProgramCli {
        edge: edge.to_path_buf(),
        calib: None,
        format: Format::Urscript,
        offset: 0.05,
        speed: 0.05,
        out: Some(out.to_path_buf()),
        send_ur: None,
        workspace: Workspace::default(),
    }
}

#[test]
fn no_nan_far_or_degenerate_pose_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p.script");
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let (up, side) = ([0.0, -s, -s], [s, 0.0, -s]);
    let t5 = 5f64.to_radians();
    for (what, n1, n2, start, want) in [
        (
            "a zero normal",
            [0.0; 3],
            side,
            [0.0, 0.0, 1.0],
            "not a finite unit vector",
        ),
        ("start = 1e300", up, side, [1e300, 0.0, 1.0], "within 100 m"),
        (
            "a point outside the workspace",
            up,
            side,
            [2.5, 0.0, 1.0],
            "outside the workspace",
        ),
        (
            "planes 5° apart",
            [0.0, 0.0, -1.0],
            [t5.sin(), 0.0, -t5.cos()],
            [0.0, 0.0, 1.0],
            "at least 10°",
        ),
    ] {
        let e = edge_json(tmp.path(), n1, n2, start, [0.1, 0.0, 1.0]);
        let err = cli::program(&program_opts(&e, &out))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(want) && err.contains("edge.json"),
            "{what}: {err}"
        );
        assert!(!out.exists(), "{what}: a program was written");
    }
    // A good edge writes, in the camera frame without a calibration, and says so.
    let e = edge_json(tmp.path(), up, side, [0.0, 0.0, 1.0], [0.1, 0.0, 1.0]);
    let r = cli::program(&program_opts(&e, &out)).unwrap();
    assert!(r.text.contains("not calibrated"), "{}", r.text);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("NOT CALIBRATED"));
    // A wider workspace admits the far point.
    let e = edge_json(tmp.path(), up, side, [2.5, 0.0, 1.0], [2.4, 0.0, 1.0]);
    let mut o = program_opts(&e, &out);
    o.workspace = Workspace::parse("5").unwrap();
    assert!(cli::program(&o).is_ok());
    // Sending needs a calibration.
    let mut o = program_opts(&e, &out);
    o.send_ur = Some("127.0.0.1:9".into());
    assert!(cli::program(&o)
        .unwrap_err()
        .to_string()
        .contains("--send-ur needs --calib"));
}
