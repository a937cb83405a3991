//! Round trips through every file format: session, PCD (three encodings), depth PNG.

use pointpath::frame::{Body, Frame, Intrinsics, Joint, TrackingState};
use pointpath::io::pcd::{self, Cloud, Encoding};
use pointpath::io::{png, Input, InputOptions, Session, SessionWriter};
use pointpath::rng::Rng;
use std::collections::BTreeMap;

fn random_frame(k: &Intrinsics, seed: u64, index: u32) -> Frame {
    let mut r = Rng::new(&[seed]);
    let depth = (0..k.len())
        .map(|_| {
            if r.uniform() < 0.1 {
                0
            } else {
                500 + (r.uniform() * 4000.0) as u16
            }
        })
        .collect();
    let mut joints = BTreeMap::new();
    joints.insert(
        "HandRight".to_string(),
        Joint {
            p: [0.12, -0.05, 0.95],
            state: TrackingState::Tracked,
        },
    );
    joints.insert(
        "SpineMid".to_string(),
        Joint {
            p: [0.0, 0.1, 1.5],
            state: TrackingState::Inferred,
        },
    );
    Frame {
        index,
        t_ms: index as f64 * 33.333,
        width: k.width,
        height: k.height,
        depth,
        bodies: vec![Body { id: 3, joints }],
    }
}

#[test]
fn session_write_then_read_is_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let k = Intrinsics {
        width: 64,
        height: 48,
        ..Intrinsics::KINECT_V2
    };
    let frames: Vec<Frame> = (0..3).map(|i| random_frame(&k, i as u64, i)).collect();
    let dir = tmp.path().join("s");
    let mut w = SessionWriter::create(&dir, "kinect-v2", k).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    w.finish().unwrap();
    let s = Session::open(&dir).unwrap();
    assert_eq!(s.doc.intrinsics, k);
    assert_eq!(s.len(), 3);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(&s.load(i).unwrap(), f);
    }
    // The written JSON keeps DESIGN.md's keys.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("session.json")).unwrap()).unwrap();
    assert_eq!(v["format"], "pointpath-session/1");
    assert_eq!(v["frames"][0]["depth"], "depth/000000.png");
    assert_eq!(
        v["frames"][1]["bodies"][0]["joints"]["HandRight"]["state"],
        "tracked"
    );
    assert_eq!(v["intrinsics"]["fx"], 365.456);
}

#[test]
fn depth_png_round_trip_and_units() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("d.png");
    let depth: Vec<u16> = (0..40 * 30).map(|i| (i * 53 % 65535) as u16).collect();
    png::write_depth(&p, 40, 30, &depth).unwrap();
    let img = png::read_depth(&p, 1.0).unwrap();
    assert_eq!((img.width, img.height), (40, 30));
    assert_eq!(img.depth, depth);
    // TUM: 5000 units per metre.
    png::write_depth(&p, 2, 1, &[5000, 7]).unwrap();
    assert_eq!(
        png::read_depth(&p, png::TUM_UNIT_MM).unwrap().depth,
        vec![1000, 1]
    );
}

#[test]
fn pcd_round_trip_in_all_three_encodings() {
    let tmp = tempfile::tempdir().unwrap();
    let k = Intrinsics {
        width: 32,
        height: 24,
        fx: 30.0,
        fy: 31.0,
        cx: 15.5,
        cy: 11.0,
    };
    let mut r = Rng::new(&[9]);
    let points: Vec<[f32; 3]> = (0..k.len())
        .map(|i| {
            if i % 7 == 3 {
                return [f32::NAN; 3];
            }
            let z = 0.6 + r.uniform() * 2.0;
            let p = k.deproject((i % 32) as f64, (i / 32) as f64, z);
            [p[0] as f32, p[1] as f32, p[2] as f32]
        })
        .collect();
    let cloud = Cloud {
        width: 32,
        height: 24,
        points,
    };
    for enc in [
        Encoding::Ascii,
        Encoding::Binary,
        Encoding::BinaryCompressed,
    ] {
        let p = tmp.path().join(format!("{enc:?}.pcd"));
        pcd::write(&p, &cloud, enc).unwrap();
        let back = pcd::read(&p).unwrap();
        assert_eq!((back.width, back.height), (32, 24));
        for (a, b) in cloud.points.iter().zip(&back.points) {
            for c in 0..3 {
                assert!(
                    a[c].to_bits() == b[c].to_bits() || (a[c].is_nan() && b[c].is_nan()),
                    "{enc:?}: {a:?} vs {b:?}"
                );
            }
        }
        // Opened as an input, the intrinsics are recovered from the organized points.
        let input = Input::open(&p, InputOptions::default()).unwrap();
        let ki = input.intrinsics.unwrap();
        assert!(
            (ki.fx - 30.0).abs() < 1e-3 && (ki.cy - 11.0).abs() < 1e-3,
            "{ki:?}"
        );
        assert_eq!(input.load(0).unwrap().depth, cloud.depth_mm());
    }
}
