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
