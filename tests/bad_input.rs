//! Bad input gives a clear error naming the file and the problem, never a panic or a half output.

use pointpath::cli::{self, RenderOptions};
use pointpath::frame::{Frame, Intrinsics};
use pointpath::io::{png, Input, InputOptions, Session, SessionWriter};
use std::path::Path;

fn small() -> Intrinsics {
    Intrinsics {
        width: 16,
        height: 12,
        ..Intrinsics::KINECT_V2
    }
}

fn write_session(dir: &Path, frames: usize) {
    let k = small();
    let mut w = SessionWriter::create(dir, "kinect-v2", k).unwrap();
    for i in 0..frames {
        w.write_frame(&Frame {
            index: i as u32,
            t_ms: i as f64,
            width: 16,
            height: 12,
            depth: vec![1000; 192],
            bodies: vec![],
        })
        .unwrap();
    }
    w.finish().unwrap();
}

fn err_of<T, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn corrupt_and_truncated_png() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("bad.png");
    std::fs::write(&p, b"this is not a png").unwrap();
    let e = err_of(png::read_depth(&p, 1.0));
    assert!(e.contains("bad.png") && e.contains("PNG"), "{e}");
    let good = png::encode_depth(64, 64, &vec![1234u16; 4096]).unwrap();
    std::fs::write(&p, &good[..good.len() / 2]).unwrap();
    let e = err_of(png::read_depth(&p, 1.0));
    assert!(e.contains("bad.png"), "{e}");
}

#[test]
fn truncated_session_json() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session(&dir, 2);
    let j = dir.join("session.json");
    let text = std::fs::read_to_string(&j).unwrap();
    std::fs::write(&j, &text[..text.len() / 2]).unwrap();
    let e = err_of(Session::open(&dir));
    assert!(
        e.contains("session.json") && e.contains("not a valid session.json"),
        "{e}"
    );
}

#[test]
fn frame_of_the_wrong_size_and_missing_frame_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session(&dir, 2);
    png::write_depth(&dir.join("depth/000001.png"), 8, 8, &[5; 64]).unwrap();
    let s = Session::open(&dir).unwrap();
    let e = err_of(s.load(1));
    assert!(
        e.contains("000001.png") && e.contains("8×8") && e.contains("16×12"),
        "{e}"
    );
    std::fs::remove_file(dir.join("depth/000000.png")).unwrap();
    let e = err_of(s.load(0));
    assert!(e.contains("000000.png"), "{e}");
    // The writer refuses a frame of another size.
    let mut w = SessionWriter::create(&tmp.path().join("t"), "x", small()).unwrap();
    let f = Frame {
        index: 0,
        t_ms: 0.0,
        width: 4,
        height: 4,
        depth: vec![0; 16],
        bodies: vec![],
    };
    assert!(err_of(w.write_frame(&f)).contains("4×4"));
}

#[test]
fn unknown_joint_name() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session(&dir, 1);
    let j = dir.join("session.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    v["frames"][0]["bodies"] = serde_json::json!([{"id": 0, "joints": {"HandRigth": {"p": [0, 0, 1], "state": "tracked"}}}]);
    std::fs::write(&j, v.to_string()).unwrap();
    let e = err_of(Session::open(&dir));
    assert!(e.contains("HandRigth") && e.contains("session.json"), "{e}");
}

#[test]
fn pcd_with_unsupported_field_and_truncated_pcd() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("c.pcd");
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z w\nSIZE 4 4 4 3\nTYPE F F F X\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n1 2 3 4\n").unwrap();
    let e = err_of(pointpath::io::pcd::read(&p));
    assert!(
        e.contains("c.pcd") && e.contains("unsupported PCD field") && e.contains("'w'"),
        "{e}"
    );
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z\nSIZE 2 4 4\nTYPE I F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n").unwrap();
    assert!(err_of(pointpath::io::pcd::read(&p)).contains("coordinate 'x'"));
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA binary\n\x01\x02").unwrap();
    assert!(err_of(pointpath::io::pcd::read(&p)).contains("binary data is 2 bytes"));
    let mut bytes = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA binary_compressed\n".to_vec();
    bytes.extend_from_slice(&[2, 0, 0, 0, 48, 0, 0, 0, 0xff, 0xff]);
    std::fs::write(&p, bytes).unwrap();
    assert!(err_of(pointpath::io::pcd::read(&p)).contains("compressed"));
}

#[test]
fn failed_render_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nduration_s = 1.0\n[camera]\nposition = [0,0,1]\nlook_at = [0,1,1]\n[[objects]]\nkind = \"box\"\nname = \"b\"\nsize = [0.1, 0.1, 0.1]\nposition = [0, 1, 1]\nmaterial = \"nonexistent\"\n").unwrap();
    let e = err_of(cli::open_scene(bad.to_str().unwrap()));
    assert!(e.contains("bad.toml") && e.contains("nonexistent"), "{e}");
    std::fs::write(
        &bad,
        "name = \"x\"\nduration_s = 1.0\n[camera]\nposition = [0,0,1]\n",
    )
    .unwrap();
    assert!(err_of(cli::open_scene(bad.to_str().unwrap())).contains("look_at"));
    // An output path that is a non-session folder is refused before anything is written.
    let out = tmp.path().join("notes");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    let mut s = cli::open_scene("cardboard_box").unwrap();
    let e = err_of(cli::render(
        &mut s,
        &out,
        &RenderOptions {
            frames: Some(1),
            ..Default::default()
        },
        false,
    ));
    assert!(e.contains("refusing to overwrite"), "{e}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    // A writer dropped before finish (an error on the way) leaves no partial directory.
    let dir = tmp.path().join("half");
    {
        let mut w = SessionWriter::create(&dir, "x", small()).unwrap();
        w.write_frame(&Frame {
            index: 0,
            t_ms: 0.0,
            width: 16,
            height: 12,
            depth: vec![1; 192],
            bodies: vec![],
        })
        .unwrap();
    }
    assert!(!dir.exists());
    assert_eq!(
        std::fs::read_dir(tmp.path())
            .unwrap()
            .filter(|e| e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("partial"))
            .count(),
        0
    );
}

#[test]
fn unsupported_inputs_and_missing_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path().join("x.txt");
    std::fs::write(&t, "hello").unwrap();
    assert!(err_of(Input::open(&t, InputOptions::default())).contains("unsupported input"));
    assert!(err_of(Input::open(
        &tmp.path().join("nope.png"),
        InputOptions::default()
    ))
    .contains("nope.png"));
    let e = err_of(Input::open(tmp.path(), InputOptions::default()));
    assert!(e.contains("no session.json"), "{e}");
    let p = tmp.path().join("d.png");
    png::write_depth(&p, 4, 4, &[0; 16]).unwrap();
    let i = Input::open(&p, InputOptions::default()).unwrap();
    assert!(err_of(i.require_intrinsics()).contains("--intrinsics"));
    // A bad depth unit is refused.
    assert!(err_of(png::read_depth(&p, -1.0)).contains("depth unit"));
}

/// The built-in scene's TOML with one line replaced (or a key added after `[table]`-like
/// anchors), for validation tests.
fn scene_with(from: &str, to: &str) -> String {
    let text = pointpath::scene::BUILTIN
        .iter()
        .find(|b| b.0 == "cardboard_box")
        .unwrap()
        .1;
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

#[test]
fn non_finite_and_out_of_range_scene_numbers_name_the_key() {
    for (from, to, key) in [
        ("duration_s = 5.0", "duration_s = 1e9", "duration_s"),
        ("duration_s = 5.0", "duration_s = nan", "duration_s"),
        (
            "size = [0.40, 0.30, 0.25]",
            "size = [nan, 0.30, 0.25]",
            "size.x",
        ),
        (
            "size = [0.40, 0.30, 0.25]",
            "size = [0.4, inf, 0.25]",
            "size.y",
        ),
        (
            "position = [0.0, 0.05, 0.95]",
            "position = [0.0, nan, 0.95]",
            "position.y",
        ),
        ("height = 0.95", "height = inf", "height"),
        (
            "position = [0.5, 0.2]",
            "position = [nan, 0.2]",
            "operator.position.x",
        ),
        ("height = 1.78", "height = -inf", "operator.height"),
        ("noise_scale = 1.0", "noise_scale = nan", "noise_scale"),
        ("dropout = 0.001", "dropout = 7.5", "dropout"),
        (
            "position = [0.0, -1.2, 2.15]",
            "position = [0.0, -1.2, inf]",
            "camera.position.z",
        ),
    ] {
        let toml = scene_with(from, to);
        let e = err_of(pointpath::scene::Scene::from_toml(
            &toml,
            Path::new("x.toml"),
        ));
        assert!(e.contains("x.toml") && e.contains(key), "{to}: {e}");
    }
    // A point_at with a NaN (inside an inline table of the timeline).
    let text = pointpath::scene::BUILTIN
        .iter()
        .find(|b| b.0 == "cardboard_box")
        .unwrap()
        .1;
    let i = text
        .find("point_at = [")
        .expect("the scene points somewhere");
    let mut bad = text.to_string();
    bad.replace_range(
        i + "point_at = [".len()..i + "point_at = [".len() + 1,
        "nan, ",
    );
    let e = err_of(pointpath::scene::Scene::from_toml(
        &bad,
        Path::new("x.toml"),
    ));
    assert!(e.contains("point_at"), "{e}");
}

#[test]
fn absurd_sizes_are_refused_before_anything_is_allocated() {
    let t0 = std::time::Instant::now();
    // A 16384² camera in a scene (before: 10 GB with --frames 1).
    let toml = scene_with(
        "look_at = [0.05, 0.1, 1.0]",
        "look_at = [0.05, 0.1, 1.0]\nintrinsics = { width = 16384, height = 16384, fx = 500.0, fy = 500.0, cx = 8000.0, cy = 8000.0 }",
    );
    let e = err_of(pointpath::scene::Scene::from_toml(
        &toml,
        Path::new("big.toml"),
    ));
    assert!(e.contains("16384×16384") && e.contains("4096"), "{e}");
    // A session.json claiming 16384² over small PNGs (before: 6 GB for 10 s).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session(&dir, 2);
    let j = dir.join("session.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    v["intrinsics"]["width"] = 16384.into();
    v["intrinsics"]["height"] = 16384.into();
    std::fs::write(&j, v.to_string()).unwrap();
    assert!(err_of(Session::open(&dir)).contains("4096"));
    // The same session claiming 32×24 over 16×12 PNGs: refused at open, from the first header.
    v["intrinsics"]["width"] = 32.into();
    v["intrinsics"]["height"] = 24.into();
    std::fs::write(&j, v.to_string()).unwrap();
    let e = err_of(Session::open(&dir));
    assert!(e.contains("16×12") && e.contains("32×24"), "{e}");
    // A 266-byte PCD header claiming 8192² (before: 772 MB allocated).
    let p = tmp.path().join("big.pcd");
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 8192\nHEIGHT 8192\nPOINTS 67108864\nDATA ascii\n0 0 0\n").unwrap();
    assert!(err_of(pointpath::io::pcd::read(&p)).contains("4096"));
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4000\nHEIGHT 4000\nPOINTS 16000000\nDATA ascii\n0 0 0\n").unwrap();
    assert!(err_of(pointpath::io::pcd::read(&p)).contains("too short"));
    // A PNG whose header claims 20000×20000.
    let mut png_bytes = png::encode_depth(4, 4, &[1; 16]).unwrap();
    png_bytes[16..20].copy_from_slice(&20000u32.to_be_bytes());
    png_bytes[20..24].copy_from_slice(&20000u32.to_be_bytes());
    let e = err_of(png::decode_depth(Path::new("huge.png"), &png_bytes, 1.0));
    assert!(e.contains("huge.png"), "{e}");
    assert!(t0.elapsed() < std::time::Duration::from_secs(5));
}

#[test]
fn absurd_pcd_counts_and_widths_are_errors_not_panics() {
    // Before: a COUNT that wraps the stride panicked in all three encodings, and WIDTH 2⁶³+1
    // with HEIGHT 2 read as a 1×2 image.
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("c.pcd");
    for enc in ["ascii", "binary", "binary_compressed"] {
        for count in ["18446744073709551615", "4611686018427387904", "9999999999"] {
            let text = format!("VERSION 0.7\nFIELDS x y z w\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 {count}\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA {enc}\n0 0 0 0\n");
            std::fs::write(&p, text).unwrap();
            let e = err_of(pointpath::io::pcd::read(&p));
            assert!(e.contains("c.pcd"), "{enc} {count}: {e}");
        }
    }
    std::fs::write(&p, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 9223372036854775809\nHEIGHT 2\nPOINTS 2\nDATA ascii\n0 0 1\n0 0 1\n").unwrap();
    let e = err_of(pointpath::io::pcd::read(&p));
    assert!(e.contains("9223372036854775809"), "{e}");
}

#[test]
fn a_session_with_no_frames_is_an_error_and_teach_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session(&dir, 1);
    let j = dir.join("session.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    v["frames"] = serde_json::json!([]);
    std::fs::write(&j, v.to_string()).unwrap();
    assert!(err_of(Session::open(&dir)).contains("no frames"));
    let mut o = cli::TeachCli::new(Some(dir.display().to_string()), tmp.path().join("out"));
    o.backend = pointpath::gpu::Backend::Cpu;
    let e = err_of(cli::teach(&o));
    assert!(e.contains("no frames"), "{e}");
    assert!(!tmp.path().join("out").exists());
}

/// Every entry of `dir` (hidden ones too), for "nothing left behind" checks.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn failing_commands_leave_no_partial_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // `hand` on a session with a missing frame: no overlays (before: the frames up to the gap).
    let dir = t.join("s");
    write_session(&dir, 3);
    std::fs::remove_file(dir.join("depth/000002.png")).unwrap();
    let mut sink = Vec::new();
    let e = err_of(cli::hand(
        &dir,
        InputOptions::default(),
        Some(&t.join("h.json")),
        Some(&t.join("ov")),
        None,
        false,
        false,
        false,
        &mut sink,
    ));
    assert!(e.contains("000002.png"), "{e}");
    assert_eq!(entries(t), vec!["s".to_string()], "hand left something");
    // `teach --json nodir/x`: refused before the run, no path.* (before: path.* were written).
    let mut o = cli::TeachCli::new(None, t.join("out"));
    o.backend = pointpath::gpu::Backend::Cpu;
    o.json = Some(t.join("nodir/x.json"));
    let e = err_of(cli::teach(&o));
    assert!(e.contains("nodir") && e.contains("does not exist"), "{e}");
    assert_eq!(entries(t), vec!["s".to_string()]);
    // `edge` with an unwritable --json: no overlay either.
    let sess = t.join("e");
    let mut sc = cli::open_scene("cardboard_box").unwrap();
    cli::render(
        &mut sc,
        &sess,
        &RenderOptions {
            frames: Some(5),
            ..Default::default()
        },
        false,
    )
    .unwrap();
    let e = err_of(cli::edge(
        &sess,
        InputOptions::default(),
        [(259, 179), (270, 207)],
        pointpath::edge::Method::Accurate,
        pointpath::plane::Grower::Parallel,
        pointpath::gpu::Backend::Cpu,
        Some(&t.join("nodir/e.json")),
        Some(&t.join("ov.png")),
        None,
    ));
    assert!(e.contains("does not exist"), "{e}");
    assert_eq!(entries(t), vec!["e".to_string(), "s".to_string()]);
    // The same edge with good outputs writes both.
    cli::edge(
        &sess,
        InputOptions::default(),
        [(259, 179), (270, 207)],
        pointpath::edge::Method::Accurate,
        pointpath::plane::Grower::Parallel,
        pointpath::gpu::Backend::Cpu,
        Some(&t.join("e.json")),
        Some(&t.join("ov.png")),
        None,
    )
    .unwrap();
    assert!(t.join("e.json").exists() && t.join("ov.png").exists());
    // An existing file as an output folder: a clear message.
    std::fs::write(t.join("file"), "x").unwrap();
    let mut o = cli::TeachCli::new(None, t.join("file"));
    o.backend = pointpath::gpu::Backend::Cpu;
    let e = err_of(cli::teach(&o));
    assert!(e.contains("is a file, not a folder"), "{e}");
}

#[test]
fn hand_streams_valid_json() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let mut sc = cli::open_scene("gestures").unwrap();
    cli::render(
        &mut sc,
        &dir,
        &RenderOptions {
            frames: Some(40),
            ..Default::default()
        },
        false,
    )
    .unwrap();
    let mut sink = Vec::new();
    let j = tmp.path().join("h.json");
    cli::hand(
        &dir,
        InputOptions::default(),
        Some(&j),
        None,
        None,
        false,
        false,
        false,
        &mut sink,
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 40);
    assert!(frames
        .iter()
        .any(|f| !f["hands"].as_array().unwrap().is_empty()));
    assert!(v["params"]["roi_m"].is_number());
    // Without --json the summary lines go to the sink as the frames are done.
    let mut sink = Vec::new();
    cli::hand(
        &dir,
        InputOptions::default(),
        None,
        None,
        None,
        false,
        false,
        false,
        &mut sink,
    )
    .unwrap();
    assert_eq!(
        String::from_utf8(sink).unwrap().matches("frame ").count() >= 40,
        true
    );
}

#[test]
fn teach_takes_any_input_info_reads_or_says_what_it_needs() {
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/real/pcl_box_on_carpet");
    let png = std::fs::read_dir(&real)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().contains("depth"))
        .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    for input in [&real, &png] {
        let mut o = cli::TeachCli::new(Some(input.display().to_string()), tmp.path().join("o"));
        o.backend = pointpath::gpu::Backend::Cpu;
        // Before: "Is a directory" / "stream did not contain valid UTF-8".
        let e = err_of(cli::teach(&o));
        assert!(e.contains("--no-skeleton"), "{e}");
        o.no_skeleton = true;
        let e = err_of(cli::teach(&o));
        assert!(e.contains("--intrinsics"), "{e}");
        o.input_opts.intrinsics = Some([525.0, 525.0, 319.5, 239.5]);
        let r = cli::teach(&o).unwrap();
        assert!(r.text.contains("safety gate: OFF"), "{}", r.text);
        assert!(r
            .failure
            .unwrap()
            .to_string()
            .contains("no path was taught"));
    }
}

#[test]
fn calibration_files_say_what_is_wrong_and_where() {
    use pointpath::robot::calib::{parse_pairs, read_pairs};
    let e = err_of(parse_pairs("p.csv", "1,2,3,4,5,NaN\n"));
    assert!(
        e.contains("p.csv") && e.contains("line 1") && e.contains("not a finite number"),
        "{e}"
    );
    assert!(!e.contains("got 6"), "{e}");
    // A comment before the header is fine (before: the header was only skipped on line 1).
    let (a, _) = parse_pairs(
        "p.csv",
        "# pairs\ncam_x,cam_y,cam_z,base_x,base_y,base_z\n0,0,1,1,0,0\n",
    )
    .unwrap();
    assert_eq!(a.len(), 1);
    assert!(err_of(parse_pairs("p.csv", "0,0,1\n")).contains("6 comma-separated"));
    // Too few pairs: the message names the file.
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("pairs.csv");
    std::fs::write(&f, "0,0,1,1,0,0\n0,1,1,1,1,0\n").unwrap();
    assert!(read_pairs(&f).is_ok());
    let e = err_of(cli::calibrate(&f, None));
    assert!(e.contains("pairs.csv") && e.contains("at least 4"), "{e}");
    // A quaternion with an infinity.
    let c = tmp.path().join("c.json");
    std::fs::write(
        &c,
        r#"{"translation": [0, 0, 0], "quaternion": [0, 0, 1e309, 1]}"#,
    )
    .unwrap();
    assert!(pointpath::robot::Transform::load(&c).is_err());
}

fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_pointpath"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn negative_numbers_get_range_messages_not_option_hints() {
    let tmp = tempfile::tempdir().unwrap();
    let png_dir = Path::new("tests/data/real/pcl_box_on_carpet");
    let o = bin()
        .args([
            "edge",
            &png_dir.display().to_string(),
            "--intrinsics",
            "525,525,319.5,239.5",
        ])
        .args(["--seed", "-5,-5", "--seed", "455,300", "--backend", "cpu"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("outside the 640×480 image") && err.contains("pcl_box_on_carpet"),
        "{err}"
    );
    let o = bin()
        .args([
            "info",
            &png_dir.display().to_string(),
            "--intrinsics",
            "-525,525,319.5,239.5",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("focal lengths must be positive") || err.contains("fx"),
        "{err}"
    );
    let e = tmp.path().join("e.json");
    std::fs::write(&e, r#"{"planes":[{"normal":[0,0,-1],"d":1},{"normal":[1,0,0],"d":1}],"start":[0,0,1],"end":[0.1,0,1]}"#).unwrap();
    let o = bin()
        .args(["program", &e.display().to_string(), "--offset", "-1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--offset -1 m") && err.contains("0 to 1 m"),
        "{err}"
    );
}

#[test]
fn a_headless_machine_prints_no_error_lines_for_window_system_probing() {
    let o = bin()
        .args(["info", "tests/data/real/pcl_box_on_carpet"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = bin()
        .args(["gpu-info"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.lines().any(|l| l.starts_with("error:")), "{err}");
}

#[test]
fn an_interrupted_render_cleans_up() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let child = bin()
        .args(["render", "gestures", "--out", &out.display().to_string()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the staging folder exists, then interrupt.
    let t0 = std::time::Instant::now();
    while entries(tmp.path()).is_empty() && t0.elapsed() < std::time::Duration::from_secs(30) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let st = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    assert!(
        entries(tmp.path()).is_empty(),
        "left {:?}",
        entries(tmp.path())
    );
}
