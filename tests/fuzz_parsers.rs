//! Every parser against arbitrary and mutated input: 10 000 cases each, and not one may panic
//! (debug assertions and overflow checks are on in the test profile). Half of each parser's cases
//! are arbitrary bytes, half a valid file with bytes flipped, truncated, or a number replaced by
//! an extreme value (NaN, infinities, 2⁶⁴ − 1, negatives), which reaches deep into the checks.

use pointpath::frame::{Frame, Intrinsics};
use proptest::prelude::*;
use std::path::Path;

const CASES: u32 = 10_000;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..ProptestConfig::default()
    }
}

/// Extreme values spliced into text formats in place of a number.
const NASTY: [&str; 14] = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "-1e309",
    "1e300",
    "-1",
    "0",
    "18446744073709551615",
    "9223372036854775809",
    "4294967296",
    "-0.0",
    "1e-320",
];

/// One mutation of a valid file.
#[derive(Clone, Debug)]
enum Mutation {
    /// Overwrite byte `at` (modulo the length) with `b`.
    Flip(usize, u8),
    /// Keep only the first `keep` bytes (modulo the length + 1).
    Truncate(usize),
    /// Replace the n-th number in the text with an extreme value.
    Number(usize, usize),
    /// Insert a byte.
    Insert(usize, u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Mutation::Flip(a, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 0..NASTY.len()).prop_map(|(a, b)| Mutation::Number(a, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Mutation::Insert(a, b)),
    ]
}

/// Byte ranges of the numbers in `b` (digits with signs, dots and exponents).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len() && (b[e].is_ascii_digit() || matches!(b[e], b'.' | b'e' | b'E')) {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(seed: &[u8], ms: &[Mutation]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for m in ms {
        match *m {
            Mutation::Flip(a, b) if !v.is_empty() => {
                let n = v.len();
                v[a % n] = b;
            }
            Mutation::Truncate(k) => v.truncate(k % (v.len() + 1)),
            Mutation::Number(a, which) => {
                let nums = numbers(&v);
                if !nums.is_empty() {
                    let (s, e) = nums[a % nums.len()];
                    v.splice(s..e, NASTY[which].bytes());
                }
            }
            Mutation::Insert(a, b) => {
                let n = v.len();
                v.insert(a % (n + 1), b);
            }
            _ => {}
        }
    }
    v
}

/// Arbitrary bytes, or a mutated copy of `seed`.
fn input(seed: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..512),
        proptest::collection::vec(mutation(), 1..4).prop_map(move |ms| apply(&seed, &ms)),
    ]
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn small_k() -> Intrinsics {
    Intrinsics {
        width: 16,
        height: 12,
        ..Intrinsics::KINECT_V2
    }
}

fn stream_seed() -> Vec<u8> {
    let k = small_k();
    let mut w = pointpath::io::StreamWriter::new(Vec::new(), k).unwrap();
    let mut f = Frame {
        index: 0,
        t_ms: 0.0,
        width: 16,
        height: 12,
        depth: (0..16 * 12).map(|i| 800 + i as u16).collect(),
        bodies: Vec::new(),
    };
    w.frame(&f).unwrap();
    f.index = 1;
    f.t_ms = 33.3;
    f.bodies = serde_json::from_str(
        r#"[{"id": 1, "joints": {"HandRight": {"p": [0.1, 0.0, 1.2], "state": "tracked"}}}]"#,
    )
    .unwrap();
    w.frame(&f).unwrap();
    w.into_inner()
}

fn png_seed() -> Vec<u8> {
    let d: Vec<u16> = (0..16 * 12).map(|i| 800 + i as u16).collect();
    pointpath::io::png::encode_depth(16, 12, &d).unwrap()
}

fn pcd_seed(enc: pointpath::io::pcd::Encoding) -> Vec<u8> {
    use pointpath::io::pcd::{write, Cloud};
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("s.pcd");
    let points = (0..12)
        .map(|i| [i as f32 * 0.01, 0.02, 1.0 + i as f32 * 0.001])
        .collect();
    write(
        &p,
        &Cloud {
            width: 4,
            height: 3,
            points,
        },
        enc,
    )
    .unwrap();
    std::fs::read(p).unwrap()
}

fn session_seed() -> Vec<u8> {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let mut w = pointpath::io::SessionWriter::create(&dir, "kinect-v2", small_k()).unwrap();
    let mut s = pointpath::cli::open_scene("cardboard_box").unwrap();
    let bodies = s.render(60).frame.bodies;
    w.write_frame(&Frame {
        index: 0,
        t_ms: 0.0,
        width: 16,
        height: 12,
        depth: vec![1000; 192],
        bodies,
    })
    .unwrap();
    w.finish().unwrap();
    std::fs::read(dir.join("session.json")).unwrap()
}

fn scene_seed() -> Vec<u8> {
    pointpath::scene::BUILTIN
        .iter()
        .find(|b| b.0 == "cardboard_box")
        .unwrap()
        .1
        .as_bytes()
        .to_vec()
}

fn edge_seed() -> Vec<u8> {
    br#"{"planes": [{"normal": [0.0, -0.7071, -0.7071], "d": 0.9, "pixels": 100, "rms_m": 0.001},
    {"normal": [0.7071, 0.0, -0.7071], "d": 1.0}], "angle_deg": 90.0, "edge_points": 50,
    "method": "accurate", "line": {"point": [0.0, 0.0, 1.0], "direction": [1.0, 0.0, 0.0]},
    "start": [-0.1, 0.0, 1.0], "end": [0.1, 0.0, 1.0]}"#
        .to_vec()
}

fn calib_seed() -> Vec<u8> {
    b"# pairs\ncam_x,cam_y,cam_z,base_x,base_y,base_z\n0,0,1,0.5,0,0\n0.1,0,1,0.6,0,0\n0,0.1,1.2,0.5,0.1,0.2\n0.2,0.1,1.1,0.7,0.1,0.1\n"
        .to_vec()
}

fn calib_json_seed() -> Vec<u8> {
    br#"{"matrix": [1,0,0,0.1, 0,1,0,0.2, 0,0,1,0.3, 0,0,0,1]}"#.to_vec()
}

fn reference_seed() -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/real/mosd_boxes_learn/reference.json"),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn depth_png_never_panics(b in input(png_seed())) {
        let _ = pointpath::io::png::decode_depth(Path::new("f.png"), &b, 1.0);
        let _ = pointpath::io::png::decode_depth(Path::new("f.png"), &b, 0.125);
    }

    #[test]
    fn pcd_ascii_never_panics(b in input(pcd_seed(pointpath::io::pcd::Encoding::Ascii))) {
        let _ = pointpath::io::pcd::parse(Path::new("f.pcd"), &b);
    }

    #[test]
    fn pcd_binary_never_panics(b in input(pcd_seed(pointpath::io::pcd::Encoding::Binary))) {
        let _ = pointpath::io::pcd::parse(Path::new("f.pcd"), &b);
    }

    #[test]
    fn pcd_binary_compressed_never_panics(
        b in input(pcd_seed(pointpath::io::pcd::Encoding::BinaryCompressed))
    ) {
        let _ = pointpath::io::pcd::parse(Path::new("f.pcd"), &b);
    }

    #[test]
    fn session_json_never_panics(b in input(session_seed())) {
        if let Ok(s) = pointpath::io::Session::parse(Path::new("s"), &text(&b)) {
            // What parses is usable: intrinsics valid, at least one frame.
            prop_assert!(s.doc.intrinsics.validate().is_ok());
            prop_assert!(!s.doc.frames.is_empty());
        }
    }

    #[test]
    fn scene_toml_never_panics(b in input(scene_seed())) {
        if let Ok(s) = pointpath::scene::Scene::from_toml(&text(&b), Path::new("s.toml")) {
            prop_assert!(s.cfg.validate().is_ok());
            prop_assert!(s.frame_count() <= pointpath::limits::MAX_FRAMES);
        }
    }

    #[test]
    fn edge_json_never_panics(b in input(edge_seed())) {
        if let Ok(e) = pointpath::edge::json::EdgeJson::parse(Path::new("e.json"), &text(&b)) {
            prop_assert!(e.start.iter().chain(&e.end).all(|v| v.is_finite()));
            // Whatever parses either gives a finite path or a clear error.
            if let Ok(p) = pointpath::robot::pose::edge_path(e.normals(), e.start, e.end, None, 0.05, 0.05) {
                prop_assert!(p.start.position.iter().chain(&p.start.quaternion).all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn calibration_csv_never_panics(b in input(calib_seed())) {
        if let Ok((a, c)) = pointpath::robot::calib::parse_pairs("p.csv", &text(&b)) {
            prop_assert!(a.iter().chain(&c).flatten().all(|v| v.is_finite()));
            let _ = pointpath::robot::calib::solve(&a, &c);
        }
    }

    #[test]
    fn calibration_file_never_panics(b in input(calib_json_seed())) {
        let t = text(&b);
        for toml in [false, true] {
            if let Ok(tr) = pointpath::robot::Transform::parse("c", &t, toml) {
                prop_assert!(tr.r.iter().chain(tr.t.iter()).all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn edge_reference_json_never_panics(b in input(reference_seed())) {
        let _ = pointpath::eval::edges::Reference::parse(Path::new("r.json"), &text(&b));
    }

    #[test]
    fn live_stream_never_panics(b in input(stream_seed())) {
        use pointpath::io::FrameSource;
        if let Ok(mut s) = pointpath::io::StreamSource::new(&b[..], "stream") {
            for _ in 0..4 {
                match s.next_frame() {
                    Ok(Some(f)) => prop_assert_eq!(f.depth.len(), s.intrinsics().len()),
                    _ => break,
                }
            }
        }
    }
}
