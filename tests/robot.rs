//! Robot output: golden files for the four writers on a hand-worked fillet, unit and angle
//! conventions, JSON parse-back, calibration (file forms, Kabsch on noisy pairs, degenerate
//! pairs), and the UR secondary-interface sender against local listeners.

mod common;
use common::golden;

use nalgebra::{Rotation3, Vector3};
use pointpath::rng::Rng;
use pointpath::robot::calib::{read_pairs, solve, CalibError};
use pointpath::robot::pose::{fillet_path, Path, PathFrame, Pose};
use pointpath::robot::send::{send_ur, SendError};
use pointpath::robot::writers::{self, Format};
use pointpath::robot::Transform;
use std::io::{Read, Write};
use std::net::TcpListener;
use std::time::{Duration, Instant};

const S: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Floor z = 0 (normal +z) meets a wall x = 0.4 facing the robot (normal −x); the edge runs from
/// y = −0.1 to y = 0.2. Worked by hand: tool z = (s, 0, −s) (forward and down into the corner),
/// x = (0, 1, 0), y = z × x = (s, 0, s); KUKA A, B, C = 90°, 0°, 135°; approach = start − 5 cm·z.
fn hand_worked() -> Path {
    fillet_path(
        PathFrame::RobotBase,
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [0.4, -0.1, 0.0],
        [0.4, 0.2, 0.0],
        0.05,
        0.05,
        0.25,
    )
    .unwrap()
}

#[test]
fn hand_worked_pose_conventions() {
    let p = hand_worked();
    let r = p.start.rotation().to_rotation_matrix();
    let m = r.matrix();
    for (c, want) in [(0, [0.0, 1.0, 0.0]), (1, [S, 0.0, S]), (2, [S, 0.0, -S])] {
        for k in 0..3 {
            assert!(
                (m[(k, c)] - want[k]).abs() < 1e-12,
                "column {c}: {:?}",
                m.column(c)
            );
        }
    }
    let abc = p.start.kuka_abc_deg();
    assert!(
        (abc[0] - 90.0).abs() < 1e-9 && abc[1].abs() < 1e-9 && (abc[2] - 135.0).abs() < 1e-9,
        "{abc:?}"
    );
    let a = p.approach.position;
    assert!(
        (a[0] - (0.4 - 0.05 * S)).abs() < 1e-12
            && (a[1] + 0.1).abs() < 1e-12
            && (a[2] - 0.05 * S).abs() < 1e-12
    );
    // UR's rotation vector rebuilds the same rotation.
    let rv = p.start.rotvec();
    let back = Rotation3::new(Vector3::from(rv));
    assert!((back.matrix() - m).norm() < 1e-12);
}

#[test]
fn writers_match_their_golden_files() {
    let p = hand_worked();
    golden("fillet.script", &writers::urscript(&p));
    golden("fillet.src", &writers::krl(&p));
    golden("fillet.mod", &writers::rapid(&p));
    golden(
        "fillet.json",
        &writers::json(&p, serde_json::json!({"camera": {"note": "test"}})),
    );
    // Units in the texts: KRL and RAPID in mm, RAPID's quaternion w first.
    let krl = writers::krl(&p);
    assert!(
        krl.contains("LIN {X 400.00, Y -100.00, Z 0.00, A 90.000, B 0.000, C 135.000}"),
        "{krl}"
    );
    let q = p.start.quaternion;
    assert!(writers::rapid(&p).contains(&format!(
        "[[400.00,-100.00,0.00],[{:.6},{:.6},{:.6},{:.6}]",
        q[3], q[0], q[1], q[2]
    )));
    assert!(writers::urscript(&p).contains("movel(p[0.40000, 0.20000, 0.00000,"));
}

#[test]
fn json_parses_back_to_the_same_poses() {
    let p = hand_worked();
    let text = writers::write(Format::Json, &p, serde_json::json!({}));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (key, pose) in [
        ("approach", p.approach),
        ("start", p.start),
        ("end", p.end),
        ("retreat", p.retreat),
    ] {
        let back: Pose = serde_json::from_value(v[key].clone()).unwrap();
        assert_eq!(back, pose, "{key}");
    }
    assert_eq!(v["speed"], 0.05);
    assert_eq!(v["frame"], "robot_base");
}

#[test]
fn calibration_recovers_a_known_transform_from_noisy_pairs() {
    let r = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let t = Vector3::new(0.5, -0.2, 1.1);
    let mut rng = Rng::new(&[42]);
    let (mut cam, mut base) = (Vec::new(), Vec::new());
    for _ in 0..12 {
        let c = Vector3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            1.0 + rng.uniform(),
        );
        let b = r * c + t + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.001;
        cam.push([c.x, c.y, c.z]);
        base.push([b.x, b.y, b.z]);
    }
    let (tr, rms) = solve(&cam, &base).unwrap();
    assert!((tr.r - r.matrix()).norm() < 0.01, "rotation off");
    assert!(
        (tr.t - t).norm() < 0.005,
        "translation off by {}",
        (tr.t - t).norm()
    );
    assert!(rms > 0.0005 && rms < 0.003, "residual {rms}");
    // Round trip through the CSV reader and the calibration file.
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("pairs.csv");
    let mut text = String::from("cam_x,cam_y,cam_z,base_x,base_y,base_z\n");
    for (c, b) in cam.iter().zip(&base) {
        text += &format!("{},{},{},{},{},{}\n", c[0], c[1], c[2], b[0], b[1], b[2]);
    }
    std::fs::write(&csv, text).unwrap();
    let (c2, b2) = read_pairs(&csv).unwrap();
    assert_eq!((c2.len(), b2.len()), (12, 12));
    let f = tmp.path().join("calib.json");
    std::fs::write(&f, tr.to_json()).unwrap();
    let loaded = Transform::load(&f).unwrap();
    assert!((loaded.r - tr.r).norm() < 1e-12 && (loaded.t - tr.t).norm() < 1e-12);
}

#[test]
fn degenerate_and_bad_calibrations_are_rejected() {
    let line: Vec<[f64; 3]> = (0..6).map(|i| [i as f64 * 0.1, 0.0, 1.0]).collect();
    assert!(matches!(solve(&line, &line), Err(CalibError::Degenerate)));
    assert!(matches!(
        solve(&line[..3], &line[..3]),
        Err(CalibError::TooFew(3))
    ));
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("c.toml");
    std::fs::write(
        &f,
        "translation = [0.1, 0.2, 0.3]\nquaternion = [0.0, 0.0, 0.7071068, 0.7071068]\n",
    )
    .unwrap();
    let t = Transform::load(&f).unwrap();
    let p = t.apply([1.0, 0.0, 0.0]);
    assert!(
        (p[0] - 0.1).abs() < 1e-6 && (p[1] - 1.2).abs() < 1e-6 && (p[2] - 0.3).abs() < 1e-6,
        "{p:?}"
    );
    let bad = tmp.path().join("bad.json");
    std::fs::write(&bad, r#"{"matrix": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}"#).unwrap();
    let e = Transform::load(&bad).unwrap_err().to_string();
    assert!(
        e.contains("bad.json") && e.contains("not a rotation"),
        "{e}"
    );
    std::fs::write(&bad, r#"{"matrix": [1,0,0]}"#).unwrap();
    assert!(Transform::load(&bad)
        .unwrap_err()
        .to_string()
        .contains("16"));
}

/// A state packet as a UR controller streams them: length (BE u32, header included) and type.
const STATE: [u8; 9] = [0, 0, 0, 9, 16, 1, 2, 3, 4];

#[test]
fn ur_socket_delivers_exactly_the_program_bytes() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let prog = writers::urscript(&hand_worked());
    let n = prog.len();
    let server = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        // A controller greets with a state packet and keeps streaming state.
        s.write_all(&STATE).unwrap();
        let mut got = vec![0u8; n];
        s.read_exact(&mut got).unwrap();
        s.write_all(&STATE).unwrap();
        let mut rest = Vec::new();
        s.read_to_end(&mut rest).unwrap();
        got.extend(rest);
        got
    });
    let d = send_ur(&addr.to_string(), &prog, Duration::from_secs(3)).unwrap();
    assert_eq!(d.bytes, prog.len());
    assert_eq!(d.state_after, STATE.len());
    assert_eq!(server.join().unwrap(), prog.as_bytes());
}

#[test]
fn a_peer_that_greets_and_closes_without_reading_is_no_success() {
    // Before: "sent 483 bytes". Now the program counts as delivered only when the controller
    // goes on talking after it.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        s.write_all(&STATE).unwrap();
        drop(s);
    });
    let prog = writers::urscript(&hand_worked());
    let e = send_ur(&addr.to_string(), &prog, Duration::from_secs(2)).unwrap_err();
    server.join().unwrap();
    assert!(
        matches!(e, SendError::Unconfirmed { .. } | SendError::Write { .. }),
        "{e}"
    );
    assert!(!e.to_string().contains("sent"), "{e}");
}

#[test]
fn a_peer_that_closes_at_once_is_reported_as_closed_not_slow() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let server = std::thread::spawn(move || drop(l.accept().unwrap()));
    let t0 = Instant::now();
    let e = send_ur(&addr.to_string(), "def x():\nend\n", Duration::from_secs(3)).unwrap_err();
    server.join().unwrap();
    assert!(matches!(e, SendError::Closed { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("closed the connection") && !msg.contains("within"),
        "{msg}"
    );
    assert!(t0.elapsed() < Duration::from_secs(2));
}

#[test]
fn closed_port_and_silent_peer_fail_clearly_within_the_timeout() {
    // A port nothing listens on: bind, note it, close.
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let t0 = Instant::now();
    let e = send_ur(
        &format!("127.0.0.1:{port}"),
        "def x():\nend\n",
        Duration::from_secs(1),
    )
    .unwrap_err();
    assert!(matches!(e, SendError::Connect { .. }), "{e}");
    assert!(e.to_string().contains("cannot connect"));
    assert!(t0.elapsed() < Duration::from_secs(2));
    // A peer that accepts and says nothing.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let keep = std::thread::spawn(move || {
        let (s, _) = l.accept().unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        drop(s);
    });
    let t0 = Instant::now();
    let e = send_ur(
        &addr.to_string(),
        "def x():\nend\n",
        Duration::from_millis(500),
    )
    .unwrap_err();
    assert!(matches!(e, SendError::Silent { .. }), "{e}");
    assert!(
        t0.elapsed() < Duration::from_millis(1400),
        "took {:?}",
        t0.elapsed()
    );
    keep.join().unwrap();
    assert!(matches!(
        send_ur(
            "not a host name at all:99999",
            "",
            Duration::from_millis(100)
        ),
        Err(SendError::Address(_))
    ));
}
