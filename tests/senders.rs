//! The camera senders under examples/senders, without a camera: the shared module's unit tests,
//! every sender's `--replay SESSION` giving exactly the session's frames as
//! `pointpath-stream/1`, and one of them over loopback into `teach --listen` teaching what
//! `teach` teaches on the recording. Needs python3 (the test script installs it when missing).

use pointpath::cli::{teach_run, RenderOptions, TeachCli};
use pointpath::io::{FrameSource, Input, InputOptions, InputSource, StreamSource};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const SENDERS: [&str; 3] = ["azure_kinect.py", "realsense.py", "kinect_v2.py"];

fn senders_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/senders")
}

fn python() -> Command {
    let mut c = Command::new("python3");
    c.current_dir(senders_dir());
    c
}

fn session(dir: &Path, frames: usize) -> PathBuf {
    let out = dir.join(format!("session{frames}"));
    let mut s = pointpath::cli::open_scene("cardboard_box").unwrap();
    pointpath::cli::render(
        &mut s,
        &out,
        &RenderOptions {
            frames: Some(frames),
            ..Default::default()
        },
        false,
    )
    .unwrap();
    out
}

/// The frames of a session as the engine reads them.
fn recorded(s: &Path) -> Vec<pointpath::frame::Frame> {
    let mut src = InputSource::new(Input::open(s, InputOptions::default()).unwrap()).unwrap();
    std::iter::from_fn(|| src.next_frame().unwrap()).collect()
}

/// Runs `script --replay session --to -` and reads its standard output as a stream.
fn replayed(script: &str, s: &Path, pure_png: bool) -> Vec<pointpath::frame::Frame> {
    let mut c = python();
    c.arg(script).arg("--replay").arg(s).args(["--to", "-"]);
    if pure_png {
        c.env("POINTPATH_STREAM_PURE_PNG", "1");
    }
    let out = c.stderr(Stdio::piped()).output().expect("python3 runs");
    assert!(
        out.status.success(),
        "{script}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut src = StreamSource::new(std::io::Cursor::new(out.stdout), script).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        frames.push(f);
    }
    frames
}

fn assert_same(a: &[pointpath::frame::Frame], b: &[pointpath::frame::Frame], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: frame count");
    for (x, y) in a.iter().zip(b) {
        assert_eq!((x.index, x.t_ms), (y.index, y.t_ms), "{what}");
        assert!(
            x.depth == y.depth,
            "{what}: frame {} depth differs",
            x.index
        );
        // JSON written by Python and read back: the same numbers to the last digit.
        assert_eq!(x.bodies, y.bodies, "{what}: frame {} bodies", x.index);
    }
}

#[test]
fn the_shared_sending_module_passes_its_unit_tests() {
    let out = python()
        .args(["-m", "unittest", "-v", "test_pointpath_stream"])
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("Ran 5 tests"), "{text}");
}

#[test]
fn every_sender_replays_a_session_frame_for_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let s = session(tmp.path(), 12);
    let want = recorded(&s);
    assert!(want.iter().all(|f| !f.bodies.is_empty()));
    for script in SENDERS {
        assert_same(&replayed(script, &s, false), &want, script);
    }
    // The standard-library PNG decoder (no Pillow) gives the same depth.
    let s3 = session(tmp.path(), 3);
    assert_same(
        &replayed("realsense.py", &s3, true),
        &recorded(&s3),
        "pure PNG",
    );
}

#[test]
fn a_sender_without_its_camera_library_says_what_to_install() {
    for script in SENDERS {
        // -S: no site-packages, so no camera library even where one is installed.
        let out = python()
            .arg("-S")
            .arg(script)
            .args(["--to", "-", "--seconds", "1"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{script}: {err}");
        assert!(err.contains("error:"), "{script}: {err}");
        assert!(
            out.stdout.is_empty(),
            "{script}: wrote a stream without a camera"
        );
    }
}

#[test]
fn a_replayed_session_over_loopback_teaches_what_the_recording_teaches() {
    let tmp = tempfile::tempdir().unwrap();
    let s = session(tmp.path(), 150);
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut sender = python()
        .arg("realsense.py")
        .arg("--replay")
        .arg(&s)
        .args(["--to", &format!("127.0.0.1:{port}")])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut live = TeachCli::new(None, tmp.path().join("live"));
    live.backend = pointpath::gpu::Backend::Cpu;
    live.listen = Some(format!("127.0.0.1:{port}"));
    let got = teach_run(&live).unwrap();
    assert!(sender.wait().unwrap().success());
    let mut rec = TeachCli::new(Some(s.display().to_string()), tmp.path().join("rec"));
    rec.backend = pointpath::gpu::Backend::Cpu;
    let want = teach_run(&rec).unwrap();
    assert!(got.stopped.is_none());
    assert_eq!(got.result.frames, 150);
    let ev = |r: &pointpath::teach::run::TeachResult| serde_json::to_string(&r.events).unwrap();
    assert_eq!(ev(&got.result), ev(&want.result));
    let (a, b) = (got.result.path.unwrap(), want.result.path.unwrap());
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}
