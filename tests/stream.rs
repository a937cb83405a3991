//! Live input: a `pointpath-stream/1` stream sent over loopback TCP teaches exactly what the
//! recording teaches; a sender that stops mid-frame ends the teach-in with a clear error and
//! keeps what was taught before.

use pointpath::cli::{open_scene, teach_run, TeachCli};
use pointpath::io::{FrameSource, StreamWriter};
use pointpath::scene::record::SceneSource;
use std::io::Write;
use std::path::PathBuf;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Connects to `port` (retrying while the listener starts) and sends `frames` frames of the
/// scene, then, with `cut`, half of one more frame.
fn send(port: u16, scene: &str, frames: usize, cut: bool) -> std::thread::JoinHandle<()> {
    let scene = scene.to_string();
    std::thread::spawn(move || {
        let mut s = open_scene(&scene).unwrap();
        let mut src = SceneSource::new(&mut s);
        let conn = (0..200)
            .find_map(|_| {
                std::net::TcpStream::connect(("127.0.0.1", port))
                    .map_err(|_| std::thread::sleep(std::time::Duration::from_millis(25)))
                    .ok()
            })
            .expect("the listener accepts");
        let mut w = StreamWriter::new(conn, src.intrinsics()).unwrap();
        for _ in 0..frames {
            let Some(f) = src.next_frame().unwrap() else {
                break;
            };
            w.frame(&f).unwrap();
        }
        if cut {
            let mut conn = w.into_inner();
            conn.write_all(b"PPFR\x05\x00\x00\x00").unwrap();
            // The sender stops here: the connection closes mid-frame.
        }
    })
}

fn listen_opts(port: u16, dir: &std::path::Path) -> TeachCli {
    let mut o = TeachCli::new(None, dir.join("out"));
    o.backend = pointpath::gpu::Backend::Cpu;
    o.listen = Some(format!("127.0.0.1:{port}"));
    o
}

#[test]
fn a_stream_over_loopback_teaches_what_the_recording_teaches() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let sender = send(port, "cardboard_box", usize::MAX, false);
    let live = teach_run(&listen_opts(port, tmp.path())).unwrap();
    sender.join().unwrap();
    assert!(live.stopped.is_none(), "{:?}", live.stopped);
    let mut o = TeachCli::new(Some("cardboard_box".into()), PathBuf::from("unused"));
    o.backend = pointpath::gpu::Backend::Cpu;
    let rec = teach_run(&o).unwrap();
    assert_eq!(live.result.frames, rec.result.frames);
    let ev = |r: &pointpath::teach::run::TeachResult| serde_json::to_string(&r.events).unwrap();
    assert_eq!(ev(&live.result), ev(&rec.result), "the same events");
    let (a, b) = (live.result.path.unwrap(), rec.result.path.unwrap());
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap(),
        "the same path"
    );
}

#[test]
fn a_sender_that_stops_mid_frame_gives_a_clear_error_and_keeps_the_frames_before() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let sender = send(port, "cardboard_box", 40, true);
    let live = teach_run(&listen_opts(port, tmp.path())).unwrap();
    sender.join().unwrap();
    assert_eq!(
        live.result.frames, 40,
        "the frames before the cut were taught"
    );
    let e = live.stopped.expect("the cut is reported").to_string();
    assert!(
        e.contains("stream frame 40") && e.contains("cut short"),
        "{e}"
    );
}

#[test]
fn listen_with_an_input_or_on_a_bad_address_is_a_usage_error() {
    let tmp = tempfile::tempdir().unwrap();
    let mut o = listen_opts(free_port(), tmp.path());
    o.input = Some("cardboard_box".into());
    let e = teach_run(&o).err().unwrap().to_string();
    assert!(e.contains("not both"), "{e}");
    let mut o = listen_opts(0, tmp.path());
    o.listen = Some("256.1.1.1:99999".into());
    let e = teach_run(&o).err().unwrap().to_string();
    assert!(e.contains("cannot listen"), "{e}");
}

/// `teach --view-png`: the display's pictures are written for every frame with an event and
/// every N-th frame; the first (the engine waits for the hands) shows the paused banner, and
/// the picture of the edge event is drawn after the edge was found.
#[test]
fn view_png_writes_the_display_at_every_event() {
    use pointpath::viz::display::PAUSED_RGB;
    let tmp = tempfile::tempdir().unwrap();
    let mut o = TeachCli::new(Some("cardboard_box".into()), tmp.path().join("out"));
    o.backend = pointpath::gpu::Backend::Cpu;
    o.view_png = Some(tmp.path().join("view"));
    o.view_every = 50;
    let r = teach_run(&o).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(tmp.path().join("view"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Frames 0, 50, 100 and one per frame with events.
    let event_frames: std::collections::BTreeSet<u64> = r
        .result
        .events
        .iter()
        .map(|e| (e.t_ms * 30.0 / 1000.0).round() as u64)
        .collect();
    for f in event_frames.iter().chain([0u64, 50, 100].iter()) {
        assert!(
            names.contains(&format!("{f:06}.png")),
            "frame {f} in {names:?}"
        );
    }
    let img = image::open(tmp.path().join("view/000000.png"))
        .unwrap()
        .to_rgb8();
    let px = img.get_pixel(img.width() - 3, 2).0;
    assert_eq!(
        px, PAUSED_RGB,
        "the engine waits for the hands at the start"
    );
}

/// Frames of a blank 64×48 scene at 30 frames/s; reading each one takes `read_ms`.
struct Paced {
    n: u32,
    next: u32,
    read_ms: u64,
}

impl FrameSource for Paced {
    fn intrinsics(&self) -> pointpath::frame::Intrinsics {
        pointpath::frame::Intrinsics {
            width: 64,
            height: 48,
            fx: 50.0,
            fy: 50.0,
            cx: 32.0,
            cy: 24.0,
        }
    }
    fn name(&self) -> String {
        "paced".into()
    }
    fn len_hint(&self) -> Option<usize> {
        Some(self.n as usize)
    }
    fn next_frame(&mut self) -> Result<Option<pointpath::frame::Frame>, pointpath::io::IoError> {
        if self.next == self.n {
            return Ok(None);
        }
        std::thread::sleep(std::time::Duration::from_millis(self.read_ms));
        self.next += 1;
        Ok(Some(pointpath::frame::Frame {
            index: self.next - 1,
            t_ms: (self.next - 1) as f64 * 1000.0 / 30.0,
            width: 64,
            height: 48,
            depth: vec![1500; 64 * 48],
            bodies: Vec::new(),
        }))
    }
}

#[test]
fn realtime_plays_at_the_timestamps_and_drops_what_comes_late() {
    use pointpath::teach::run::{run_source, TeachOptions};
    let mut o = TeachOptions::default();
    o.teach.gate = pointpath::teach::GateMode::Off;
    o.realtime = true;
    let bar = indicatif::ProgressBar::hidden();
    // A source as fast as needed: every frame taught, no sooner than its timestamp.
    let t0 = std::time::Instant::now();
    let mut fast = Paced {
        n: 10,
        next: 0,
        read_ms: 0,
    };
    let (r, stop) = run_source(&mut fast, o.clone(), true, None, &bar, None).unwrap();
    assert!(stop.is_none());
    assert_eq!((r.frames, r.dropped), (10, 0));
    assert!(t0.elapsed().as_millis() >= 290, "{:?}", t0.elapsed());
    // A source that takes 80 ms per frame (2.4 frame periods): late frames are dropped and
    // counted, never queued; every frame is either taught or dropped.
    let mut slow = Paced {
        n: 10,
        next: 0,
        read_ms: 80,
    };
    let (r, _) = run_source(&mut slow, o, true, None, &bar, None).unwrap();
    assert!(r.dropped >= 5, "{} dropped", r.dropped);
    assert_eq!(r.frames + r.dropped, 10);
}
