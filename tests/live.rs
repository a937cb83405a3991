//! The live display link and live reading: a deliberately slow display never slows the loop;
//! the display's keys pause, undo and quit; a live reader that the loop cannot keep up with
//! drops the oldest frames and counts them, and a lossless one loses nothing.

use pointpath::cli::open_scene;
use pointpath::frame::Frame;
use pointpath::io::{Buffered, FrameSource, ReadAhead};
use pointpath::scene::record::SceneSource;
use pointpath::teach::run::{run_source, TeachOptions, Teacher};
use pointpath::viz::live::{channel, spawn_sink, Command};
use std::time::Duration;

fn frames(scene: &str) -> Buffered {
    let mut s = open_scene(scene).unwrap();
    Buffered::read_all(
        &mut SceneSource::new(&mut s),
        &indicatif::ProgressBar::hidden(),
    )
    .unwrap()
}

fn kinds(r: &pointpath::teach::run::TeachResult) -> Vec<String> {
    r.events.iter().map(|e| e.kind.clone()).collect()
}

#[test]
fn a_slow_display_drops_pictures_but_the_loop_processes_every_frame() {
    let bar = indicatif::ProgressBar::hidden();
    let mut plain = frames("cardboard_box");
    let n = plain.len_hint().unwrap();
    let (want, _) =
        run_source(&mut plain, TeachOptions::default(), false, None, &bar, None).unwrap();
    // A display that needs 150 ms per picture (4.5 frame periods).
    let (link, sink) = spawn_sink(Duration::from_millis(150));
    let mut src = frames("cardboard_box");
    let (r, stop) = run_source(
        &mut src,
        TeachOptions::default(),
        false,
        None,
        &bar,
        Some(link),
    )
    .unwrap();
    assert!(stop.is_none());
    let shown = sink.join().unwrap();
    let (sent, dropped) = r.display.unwrap();
    assert_eq!(r.frames, n, "every frame processed");
    assert_eq!(sent + dropped, n, "every frame offered once");
    assert!(dropped > 0 && shown < n, "{shown} shown, {dropped} dropped");
    assert_eq!(shown, sent);
    // What was taught does not depend on the display.
    assert_eq!(kinds(&r), kinds(&want));
    assert_eq!(r.path.is_some(), want.path.is_some());
    assert!(r.path.is_some());
}

/// Pushes frames until `stop` says so; returns how many were pushed.
fn push_until(t: &mut Teacher, src: &mut Buffered, stop: impl Fn(&Teacher) -> bool) -> usize {
    let mut n = 0;
    while let Some(f) = src.next_frame().unwrap() {
        t.push(&f).unwrap();
        n += 1;
        if stop(t) {
            break;
        }
    }
    n
}

#[test]
fn the_keys_pause_undo_and_quit() {
    let mut src = frames("cardboard_box");
    let k = src.intrinsics();
    let (link, end) = channel();
    let mut t = Teacher::new(k, TeachOptions::default(), None).unwrap();
    t.attach_display(link);
    // Until the first plane is saved.
    push_until(&mut t, &mut src, |t| t.planes().len() == 1);
    // `u`: the plane is undone on the next frame, and the log says the key did it.
    end.cmd.send(Command::Undo).unwrap();
    push_until(&mut t, &mut src, |_| true);
    assert!(t.planes().is_empty());
    // Space: paused at once, with the reason on the display; space again resumes.
    end.cmd.send(Command::TogglePause).unwrap();
    push_until(&mut t, &mut src, |_| true);
    assert!(t.paused());
    let why = t.display_state().paused.unwrap();
    assert_eq!(t.pause_reason(), Some(why.as_str()));
    assert!(why.contains("space"), "{why}");
    end.cmd.send(Command::TogglePause).unwrap();
    push_until(&mut t, &mut src, |t| !t.paused());
    assert!(!t.paused(), "resumed after space again (hands up)");
    // `q`: the loop stops after this frame.
    end.cmd.send(Command::Quit).unwrap();
    push_until(&mut t, &mut src, |_| true);
    assert!(t.quit_requested());
    let r = t.finish();
    let keys: Vec<String> = r
        .events
        .iter()
        .filter(|e| e.kind == "key")
        .map(|e| e.detail["action"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(keys, ["undo", "pause", "resume", "quit"]);
    let kinds = kinds(&r);
    let at = |k: &str| kinds.iter().position(|x| x == k).unwrap();
    assert!(at("plane_saved") < at("plane_undone"));
    assert!(kinds.contains(&"paused".to_string()) && kinds.contains(&"resumed".to_string()));
    assert!(r.quit);
}

#[test]
fn quitting_from_the_display_ends_the_run_and_keeps_what_was_taught() {
    let bar = indicatif::ProgressBar::hidden();
    let mut src = frames("cardboard_box");
    let n = src.len_hint().unwrap();
    let (link, end) = channel();
    end.cmd.send(Command::Quit).unwrap();
    let (r, stop) = run_source(
        &mut src,
        TeachOptions::default(),
        false,
        None,
        &bar,
        Some(link),
    )
    .unwrap();
    assert!(stop.is_none());
    assert!(r.quit);
    assert_eq!(r.frames, 1, "stopped after the first of {n} frames");
    // A window that closes (its end dropped) quits the same way.
    let mut src = frames("cardboard_box");
    let (link, end) = channel();
    drop(end);
    let (r, _) = run_source(
        &mut src,
        TeachOptions::default(),
        false,
        None,
        &bar,
        Some(link),
    )
    .unwrap();
    assert!(r.quit && r.frames == 1);
}

/// Frames as fast as they can be made, `n` of them, 1 ms apart in time.
struct Burst {
    n: u32,
    next: u32,
}

impl FrameSource for Burst {
    fn intrinsics(&self) -> pointpath::frame::Intrinsics {
        pointpath::frame::Intrinsics {
            width: 8,
            height: 6,
            fx: 10.0,
            fy: 10.0,
            cx: 4.0,
            cy: 3.0,
        }
    }
    fn name(&self) -> String {
        "burst".into()
    }
    fn len_hint(&self) -> Option<usize> {
        None
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, pointpath::io::IoError> {
        if self.next == self.n {
            return Ok(None);
        }
        self.next += 1;
        std::thread::sleep(Duration::from_millis(1));
        Ok(Some(Frame {
            index: self.next - 1,
            t_ms: (self.next - 1) as f64,
            width: 8,
            height: 6,
            depth: vec![1000; 48],
            bodies: Vec::new(),
        }))
    }
}

#[test]
fn a_live_reader_keeps_only_fresh_frames_and_a_lossless_one_keeps_all() {
    // The loop takes 20 ms per frame, the camera delivers one every millisecond.
    let take_all = |latest: bool| {
        let mut r = ReadAhead::new(Box::new(Burst { n: 200, next: 0 }), latest);
        let mut got = Vec::new();
        while let Some(f) = r.next_frame().unwrap() {
            assert!(r.arrived().is_some());
            got.push(f.index);
            std::thread::sleep(Duration::from_millis(20));
        }
        (got, r.live_drops().unwrap())
    };
    let (got, [late, startup]) = take_all(true);
    assert!(got.len() < 100, "{} of 200 kept", got.len());
    assert_eq!(
        got.len() + late + startup,
        200,
        "every frame kept or counted"
    );
    assert!(got.windows(2).all(|w| w[0] < w[1]), "in order");
    assert_eq!(
        *got.last().unwrap(),
        199,
        "the newest frame is never dropped"
    );
    let (got, [late, startup]) = take_all(false);
    assert_eq!(got, (0..200).collect::<Vec<_>>());
    assert_eq!(late + startup, 0);
}
