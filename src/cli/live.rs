//! `pointpath eval live`: a recording streamed at its frame rate over loopback into
//! `teach --listen --realtime` (optionally with the window), measuring arrival → event latency,
//! drops and the display's rate.

use super::teach::{is_recording, teach_run, TeachCli};
use super::{open_scene, progress, CliError};
use crate::frame::Frame;
use crate::gpu::Backend;
use crate::io::{FrameSource, InputOptions};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Options of `eval live`.
#[derive(Clone, Debug)]
pub struct LiveCli {
    /// A recording or scene (default: the built-in menu_jog scene, which opens the menu, jogs
    /// and pauses); it is played over and over until `seconds` have passed.
    pub input: Option<String>,
    pub seconds: f64,
    pub view: bool,
    pub backend: Backend,
    pub json: Option<std::path::PathBuf>,
    pub progress: bool,
}

/// The figures of one run.
#[derive(Debug, Serialize)]
pub struct LiveReport {
    pub input: String,
    pub fps: f64,
    pub seconds: f64,
    pub sent: usize,
    pub processed: usize,
    pub dropped_late: usize,
    /// Frames dropped while the engine started (before it took its first frame).
    pub dropped_startup: usize,
    /// Arrival → processing done over all frames: median, p99, ms.
    pub frame_ms: [f64; 2],
    /// The same over the frames that raised an event (the debounce's earlier frames excluded).
    pub event_ms: Option<[f64; 2]>,
    pub event_frames: usize,
    /// Engine time per frame (the loop alone), ms.
    pub loop_ms: f64,
    /// Pictures the window showed per second, with `view`.
    pub display_fps: Option<f64>,
    /// Snapshots the loop dropped because the window was busy.
    pub display_dropped: Option<usize>,
}

fn median_p99(v: &[f64]) -> [f64; 2] {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    [
        crate::edge::line::quantile(&s, 0.5),
        crate::edge::line::quantile(&s, 0.99),
    ]
}

/// Every frame of `spec`, in memory.
fn load(
    spec: &str,
    show: bool,
) -> Result<(crate::frame::Intrinsics, Vec<Frame>, String), CliError> {
    let read = |src: &mut dyn FrameSource| -> Result<_, CliError> {
        let bar = progress(src.len_hint().unwrap_or(0) as u64, show, "loading");
        let b = crate::io::Buffered::read_all(src, &bar)?;
        bar.finish_and_clear();
        Ok((src.intrinsics(), b.into_frames(), src.name()))
    };
    let (k, frames, name) = if is_recording(spec) {
        let input = crate::io::Input::open(Path::new(spec), InputOptions::default())?;
        read(&mut crate::io::InputSource::new(input)?)?
    } else {
        let mut scene = open_scene(spec)?;
        read(&mut crate::scene::record::SceneSource::new(&mut scene))?
    };
    if frames.len() < 2 {
        return Err(CliError::Usage(format!(
            "{spec}: eval live needs at least 2 frames, it has {}",
            frames.len()
        )));
    }
    Ok((k, frames, name))
}

/// Sends `frames` over and over at `period_ms` to `port` for `seconds`, with timestamps and
/// indices running on; returns how many it sent.
fn sender(
    port: u16,
    k: crate::frame::Intrinsics,
    frames: Vec<Frame>,
    period_ms: f64,
    seconds: f64,
) -> std::thread::JoinHandle<Result<usize, String>> {
    std::thread::spawn(move || {
        let conn = (0..400)
            .find_map(|_| {
                std::net::TcpStream::connect(("127.0.0.1", port))
                    .map_err(|_| std::thread::sleep(std::time::Duration::from_millis(25)))
                    .ok()
            })
            .ok_or("the teach loop did not listen")?;
        conn.set_nodelay(true).ok();
        let mut w = crate::io::StreamWriter::new(conn, k).map_err(|e| e.to_string())?;
        let t0 = std::time::Instant::now();
        let total = (seconds * 1000.0 / period_ms).round().max(1.0) as usize;
        for n in 0..total {
            let mut f = frames[n % frames.len()].clone();
            f.index = n as u32;
            f.t_ms = n as f64 * period_ms;
            let due = std::time::Duration::from_secs_f64(f.t_ms / 1000.0);
            if let Some(wait) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(wait);
            }
            w.frame(&f).map_err(|e| format!("sending stopped: {e}"))?;
        }
        Ok(total)
    })
}

/// `pointpath eval live`.
pub fn eval_live(o: &LiveCli) -> Result<String, CliError> {
    if !(o.seconds.is_finite() && o.seconds > 0.0 && o.seconds <= 3600.0) {
        return Err(CliError::Usage(format!(
            "--seconds {}: give 0 < seconds ≤ 3600",
            o.seconds
        )));
    }
    if let Some(j) = &o.json {
        crate::io::output::check_file(j)?;
    }
    let spec = o.input.clone().unwrap_or_else(|| "menu_jog".into());
    let (k, frames, name) = load(&spec, o.progress)?;
    let mut dts: Vec<f64> = frames.windows(2).map(|w| w[1].t_ms - w[0].t_ms).collect();
    dts.sort_by(f64::total_cmp);
    let period = dts[dts.len() / 2];
    if !(period.is_finite() && period > 1.0) {
        return Err(CliError::Usage(format!(
            "{spec}: its frames are {period} ms apart; eval live needs a frame rate below 1000/s"
        )));
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| CliError::Usage(format!("no loopback port: {e}")))?
        .port();
    let send = sender(port, k, frames, period, o.seconds);
    let mut t = TeachCli::new(None, std::env::temp_dir().join("pointpath-eval-live"));
    t.listen = Some(format!("127.0.0.1:{port}"));
    t.realtime = true;
    t.view = o.view;
    t.backend = o.backend;
    let run = teach_run(&t)?;
    let sent = send
        .join()
        .map_err(|_| CliError::Usage("the sender stopped unexpectedly".into()))?
        .map_err(CliError::Usage)?;
    let r = &run.result;
    if let Some(e) = &run.stopped {
        return Err(CliError::Usage(format!("the live teach-in stopped: {e}")));
    }
    let all: Vec<f64> = r.timings.iter().map(|t| t.ms).collect();
    let ev: Vec<f64> = r.timings.iter().filter(|t| t.event).map(|t| t.ms).collect();
    if all.is_empty() {
        return Err(CliError::Usage("no frame was processed".into()));
    }
    let rep = LiveReport {
        input: name,
        fps: 1000.0 / period,
        seconds: o.seconds,
        sent,
        processed: r.frames,
        dropped_late: r.dropped,
        dropped_startup: r.dropped_startup,
        frame_ms: median_p99(&all),
        event_ms: (!ev.is_empty()).then(|| median_p99(&ev)),
        event_frames: ev.len(),
        loop_ms: r.loop_s * 1000.0 / r.frames.max(1) as f64,
        display_fps: run.view.as_ref().map(|v| v.fps()),
        display_dropped: r.display.map(|d| d.1),
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "eval live: {} streamed at {:.1} frames/s for {:.0} s over loopback into teach --listen --realtime{}",
        rep.input,
        rep.fps,
        rep.seconds,
        if o.view { " --view" } else { "" }
    );
    let _ = writeln!(
        s,
        "  frames: {} sent, {} processed, {} dropped as late (target 0), {} dropped while the engine started",
        rep.sent, rep.processed, rep.dropped_late, rep.dropped_startup
    );
    let _ = writeln!(
        s,
        "  arrival → processed, every frame: median {:.2} ms, p99 {:.2} ms; the loop's own cost {:.2} ms/frame",
        rep.frame_ms[0], rep.frame_ms[1], rep.loop_ms
    );
    match rep.event_ms {
        Some([m, p]) => {
            let _ = writeln!(
                s,
                "  arrival → event, over the {} frames that raised one: median {m:.2} ms, p99 {p:.2} ms (target ≤ 10 ms median; the debounce's earlier frames not counted)",
                rep.event_frames
            );
        }
        None => s += "  no frame raised an event\n",
    }
    if let (Some(f), Some(d)) = (rep.display_fps, rep.display_dropped) {
        let _ = writeln!(
            s,
            "  display: {f:.1} pictures/s (target ≥ 25); {d} snapshots dropped while it was busy"
        );
    }
    let doc = o
        .json
        .as_deref()
        .map(|p| (p, serde_json::to_string_pretty(&rep)));
    super::eval::write_outputs(&mut s, doc, None)?;
    Ok(s)
}
