//! `pointpath teach`, the main job: a scene or a recording through the teach loop, the printout,
//! the outputs written together, then the send.

use super::{in_file, open_scene, progress, CliError, Report};
use crate::gpu::Backend;
use crate::io::{self, Input, InputOptions, InputSource};
use crate::robot::Workspace;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `pointpath teach`.
#[derive(Clone, Debug)]
pub struct TeachCli {
    /// A recording (session directory, folder of depth PNGs, PNG, PCD) or a scene (file or
    /// built-in name); `None`: the built-in cardboard_box scene.
    pub input: Option<String>,
    /// How to read inputs that do not describe themselves (PNG intrinsics and depth unit).
    pub input_opts: InputOptions,
    pub out: PathBuf,
    pub json: Option<PathBuf>,
    pub backend: Backend,
    pub calib: Option<PathBuf>,
    pub send_ur: Option<String>,
    pub workspace: Workspace,
    pub seed: Option<u64>,
    /// Drop the bodies from every frame (a plain depth camera) and run without the safety gate.
    pub no_skeleton: bool,
    /// The hand that gives the gestures.
    pub hand: crate::teach::hands::HandChoice,
    /// Teach from a live `pointpath-stream/1` stream instead: `HOST:PORT` to listen on (one
    /// sender), or `-` for standard input.
    pub listen: Option<String>,
    /// Write the operator display's pictures here (every `view_every`-th frame and every frame
    /// with an event).
    pub view_png: Option<PathBuf>,
    pub view_every: usize,
    /// Record the teach-in as a ROS 2 MCAP file (`--mcap`).
    pub mcap: Option<PathBuf>,
    /// Play the input at its timestamps, dropping late frames.
    pub realtime: bool,
    /// Show the operator display window (`--view`).
    pub view: bool,
    /// Which faces a seam's further edges lie between; `None`: a scene's own mode, else chain.
    pub seam: Option<crate::seam::SeamMode>,
    /// Blend radius at a seam's corners, metres.
    pub blend_m: f64,
    pub progress: bool,
}

impl TeachCli {
    /// The defaults of `pointpath teach` on `input`.
    pub fn new(input: Option<String>, out: PathBuf) -> Self {
        TeachCli {
            input,
            input_opts: InputOptions::default(),
            out,
            json: None,
            backend: Backend::Auto,
            calib: None,
            send_ur: None,
            workspace: Workspace::default(),
            seed: None,
            no_skeleton: false,
            hand: crate::teach::hands::HandChoice::Auto,
            listen: None,
            view_png: None,
            view_every: 10,
            mcap: None,
            realtime: false,
            view: false,
            seam: None,
            blend_m: crate::seam::program::DEFAULT_BLEND_M,
            progress: false,
        }
    }
}

/// True when `spec` names a recording rather than a scene.
pub(super) fn is_recording(spec: &str) -> bool {
    let p = Path::new(spec);
    p.is_dir()
        || p.extension().is_some_and(|e| {
            ["png", "pcd", "mcap", "bag"]
                .iter()
                .any(|x| e.eq_ignore_ascii_case(x))
        })
}

/// Runs the teach loop over the input of `o`: the result, the truth (when the input has one),
/// the input's name and the error that stopped reading (the teach-in up to there is kept).
/// With `view`, the loop runs on a thread of its own and this thread shows the window.
pub fn teach_run(o: &TeachCli) -> Result<TeachRun, CliError> {
    if !o.view {
        return teach_loop(o, None);
    }
    if !crate::viz::window::display_available() {
        return Err(CliError::Usage(
            "--view needs a screen, and DISPLAY is not set; --view-png DIR writes the same pictures without one".into(),
        ));
    }
    let (link, end) = crate::viz::live::channel();
    std::thread::scope(|sc| {
        let h = sc.spawn(move || teach_loop(o, Some(link)));
        let shown = crate::viz::window::run(end, "pointpath teach");
        let mut run = h
            .join()
            .map_err(|_| CliError::Usage("the teach loop stopped unexpectedly".into()))??;
        run.view = Some(shown.map_err(CliError::Usage)?);
        Ok(run)
    })
}

fn teach_loop(
    o: &TeachCli,
    display: Option<crate::viz::live::DisplayLink>,
) -> Result<TeachRun, CliError> {
    use crate::teach::run::{run_source, TeachOptions};
    let ctx = crate::gpu::select(o.backend)?;
    let mut opts = TeachOptions::default();
    if let Some(p) = &o.calib {
        opts.calib = Some(crate::robot::Transform::load(p)?);
    }
    if o.no_skeleton {
        opts.teach.gate = crate::teach::GateMode::Off;
    }
    opts.hand_choice = o.hand;
    opts.realtime = o.realtime;
    opts.seam_mode = o.seam.unwrap_or_default();
    if !(o.blend_m.is_finite() && (0.0..=0.05).contains(&o.blend_m)) {
        return Err(CliError::Usage(format!(
            "--blend-mm {}: give 0 to 50 mm",
            o.blend_m * 1000.0
        )));
    }
    opts.blend_m = o.blend_m;
    opts.mcap = o.mcap.clone();
    if let Some(host) = &o.send_ur {
        opts.link = format!("UR {host}, sent once the path is written");
    }
    if let Some(d) = &o.view_png {
        std::fs::create_dir_all(d).map_err(|e| crate::io::IoError::os(d, e))?;
        opts.view_png = Some((d.clone(), o.view_every.max(1)));
    }
    if let Some(addr) = &o.listen {
        if o.input.is_some() {
            return Err(CliError::Usage(
                "give either an INPUT or --listen, not both".into(),
            ));
        }
        let bar = progress(0, o.progress, "teaching");
        // The stream is read on a thread of its own: frames are taken as they arrive, and
        // each one's latency counts from its arrival.
        let inner: Box<dyn crate::io::FrameSource + Send> = if addr == "-" {
            Box::new(crate::io::StreamSource::new(
                std::io::stdin(),
                "standard input",
            )?)
        } else {
            let (conn, peer) = accept_one(addr)?;
            Box::new(crate::io::StreamSource::new(
                std::io::BufReader::new(conn),
                &format!("stream from {peer}"),
            )?)
        };
        let mut src = crate::io::ReadAhead::new(inner, o.realtime);
        let (result, stopped) = run_source(&mut src, opts, o.no_skeleton, ctx, &bar, display)?;
        bar.finish_and_clear();
        return Ok(TeachRun {
            result,
            truth: None,
            name: format!("live stream ({addr})"),
            stopped,
            view: None,
        });
    }
    let spec = o.input.clone().unwrap_or_else(|| "cardboard_box".into());
    if is_recording(&spec) {
        let p = Path::new(&spec);
        let input = Input::open(p, o.input_opts.clone())?;
        if !o.no_skeleton && !input.has_bodies() {
            return Err(in_file(
                p,
                "no frame has a skeleton, and the safety gate needs one (input counts only while both hands are above the navel); pass --no-skeleton to teach without the gate",
            ));
        }
        let truth = input.session().map(|s| s.truth()).transpose()?.flatten();
        let mut src = InputSource::new(input)?;
        let bar = progress(input_len(&src), o.progress, "teaching");
        let (result, stopped) = run_source(&mut src, opts, o.no_skeleton, ctx, &bar, display)?;
        bar.finish_and_clear();
        Ok(TeachRun {
            result,
            truth,
            name: spec,
            stopped,
            view: None,
        })
    } else {
        let mut scene = open_scene(&spec)?;
        if let Some(s) = o.seed {
            scene.set_seed(s);
        }
        let truth = scene.truth_header();
        let name = scene.cfg.name.clone();
        if o.seam.is_none() {
            opts.seam_mode = scene.cfg.seam.unwrap_or_default();
        }
        let mut src = crate::scene::record::SceneSource::new(&mut scene);
        let (result, stopped) = if o.realtime {
            // Rendered first: played at its timestamps, the scene is a camera, and a camera's
            // frames cost the engine nothing to make.
            let bar = progress(scene_len(&src), o.progress, "rendering");
            let mut frames = crate::io::Buffered::read_all(&mut src, &bar)?;
            bar.finish_and_clear();
            let bar = progress(scene_len(&src), o.progress, "teaching");
            let r = run_source(&mut frames, opts, o.no_skeleton, ctx, &bar, display)?;
            bar.finish_and_clear();
            r
        } else {
            let bar = progress(scene_len(&src), o.progress, "teaching");
            let r = run_source(&mut src, opts, o.no_skeleton, ctx, &bar, display)?;
            bar.finish_and_clear();
            r
        };
        Ok(TeachRun {
            result,
            truth: (!truth.planes.is_empty()).then_some(truth),
            name,
            stopped,
            view: None,
        })
    }
}

/// Listens on `addr` (HOST:PORT) and accepts one sender (waits up to 60 s).
fn accept_one(addr: &str) -> Result<(std::net::TcpStream, std::net::SocketAddr), CliError> {
    let l = std::net::TcpListener::bind(addr)
        .map_err(|e| CliError::Usage(format!("--listen {addr}: cannot listen there: {e}")))?;
    l.set_nonblocking(true)
        .map_err(|e| CliError::Usage(format!("--listen {addr}: {e}")))?;
    let t0 = std::time::Instant::now();
    loop {
        match l.accept() {
            Ok((c, peer)) => {
                c.set_nonblocking(false)
                    .map_err(|e| CliError::Usage(format!("--listen {addr}: {e}")))?;
                // A sender that stops mid-frame ends the teach-in with an error, not a hang.
                c.set_read_timeout(Some(std::time::Duration::from_secs(10)))
                    .map_err(|e| CliError::Usage(format!("--listen {addr}: {e}")))?;
                return Ok((c, peer));
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if t0.elapsed() > std::time::Duration::from_secs(60) {
                    return Err(CliError::Usage(format!(
                        "--listen {addr}: no sender connected within 60 s"
                    )));
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => return Err(CliError::Usage(format!("--listen {addr}: {e}"))),
        }
    }
}

fn input_len(s: &InputSource) -> u64 {
    use crate::io::FrameSource;
    s.len_hint().unwrap_or(0) as u64
}

fn scene_len(s: &crate::scene::record::SceneSource) -> u64 {
    use crate::io::FrameSource;
    s.len_hint().unwrap_or(0) as u64
}

/// What [`teach_run`] produced.
pub struct TeachRun {
    pub result: crate::teach::run::TeachResult,
    pub truth: Option<crate::io::session::Truth>,
    pub name: String,
    pub stopped: Option<crate::teach::run::TeachError>,
    /// What the display window did, with `view`.
    pub view: Option<crate::viz::window::WindowStats>,
}

/// `pointpath teach`: the main job. Prints the events and the path; writes the programs, the
/// overlay and the JSON together; then sends (calibrated paths only) and reports the outcome.
pub fn teach(o: &TeachCli) -> Result<Report, CliError> {
    if o.send_ur.is_some() && o.calib.is_none() {
        return Err(CliError::Usage(
            "--send-ur needs --calib: without a calibration the path is in the camera frame, not the robot's".into(),
        ));
    }
    io::output::check_dir(&o.out)?;
    if let Some(j) = &o.json {
        io::output::check_file(j)?;
    }
    if let Some(m) = &o.mcap {
        io::output::check_file(m)?;
    }
    let TeachRun {
        result: r,
        truth,
        name,
        stopped,
        view,
    } = teach_run(o)?;
    let (mut s, no_path) = crate::teach::output::summary(&r, &name);
    if let (Some(v), Some((sent, dropped))) = (&view, r.display) {
        let _ = writeln!(
            s,
            "display: {} pictures shown, {:.1} per second; {sent} handed over, {dropped} dropped while it was busy",
            v.shown,
            v.fps()
        );
    }
    let mut doc = crate::teach::output::document(&r, &name);
    let true_seam = truth.as_ref().and_then(|t| t.seam.as_ref());
    if let (Some(seam), Some(ts)) = (&r.seam, true_seam) {
        match crate::eval::seams::score(seam, &ts.corners, ts.closed) {
            Ok(sc) => {
                let c = &sc.corner_errors_mm;
                let _ = writeln!(
                    s,
                    "  seam against truth: corners {} mm (mean {:.2}, max {:.2}), Hausdorff {:.2} mm{}, {}",
                    c.iter().map(|e| format!("{e:.2}")).collect::<Vec<_>>().join(" / "),
                    c.iter().sum::<f64>() / c.len().max(1) as f64,
                    c.iter().copied().fold(0.0, f64::max),
                    sc.hausdorff_mm,
                    sc.outline_hausdorff_mm
                        .map(|o| format!(", outline edges {o:.2} mm"))
                        .unwrap_or_default(),
                    match (sc.closed, sc.should_close) {
                        (true, true) => "closed, as it should be",
                        (false, false) => "open, as it should be",
                        (true, false) => "closed, but the true seam is open",
                        (false, true) => "OPEN, but the true seam is closed",
                    }
                );
                doc["truth_error_mm"] = serde_json::json!({ "seam": sc });
            }
            Err(e) => {
                let _ = writeln!(s, "  seam against truth: {e}");
            }
        }
    } else if let Some(err) = truth
        .as_ref()
        .and_then(|t| crate::eval::corners::teach_errors(&r, t))
    {
        let _ = writeln!(
            s,
            "  corner error against truth: start {:.2} mm, end {:.2} mm{}",
            err.start_mm,
            err.end_mm,
            if err.swapped {
                " (the segment runs backwards)"
            } else {
                ""
            }
        );
        doc["truth_error_mm"] =
            serde_json::json!({"start": err.start_mm, "end": err.end_mm, "swapped": err.swapped});
    }
    let mut failure: Option<CliError> = stopped
        .map(|e| {
            CliError::Usage(format!(
                "{name}: reading stopped: {e} (what was taught before is kept)"
            ))
        })
        .or(no_path.map(CliError::Usage));
    let written =
        match crate::teach::output::write(&r, &doc, &o.out, o.json.as_deref(), &o.workspace) {
            Ok(w) => w,
            Err(e) => {
                // Nothing is written when the outputs are refused: the recording neither.
                if let Some(Ok(p)) = &r.mcap {
                    let _ = std::fs::remove_file(p);
                }
                return Err(e.into());
            }
        };
    if !written.is_empty() {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        let _ = writeln!(s, "  wrote {}", names.join(", "));
    }
    match &r.mcap {
        Some(Ok(p)) => {
            let _ = writeln!(s, "  recorded {} (open it in Foxglove)", p.display());
        }
        Some(Err(e)) => {
            failure = failure.or(Some(CliError::Usage(format!("--mcap: {e}"))));
        }
        None => {}
    }
    if let Some(host) = &o.send_ur {
        if failure.is_none() {
            match crate::teach::output::send(
                &r,
                host,
                &o.workspace,
                std::time::Duration::from_secs(3),
            ) {
                Ok(d) => {
                    let _ = writeln!(
                        s,
                        "  sent the URScript program ({} bytes) to {}; the controller went on sending state",
                        d.bytes, d.addr
                    );
                }
                Err(e) => {
                    failure = Some(CliError::Send(format!("{e} (the path files are written)")))
                }
            }
        } else {
            s += "  not sent to the robot: the teach-in did not complete\n";
        }
    }
    Ok(Report { text: s, failure })
}

/// `pointpath stream`: sends a recording (or a rendered scene) as a `pointpath-stream/1`
/// stream to `to` (`HOST:PORT`, or `-` for standard output), at its timestamps with
/// `realtime`. Returns a one-line summary.
pub fn stream(
    spec: &str,
    input_opts: InputOptions,
    to: &str,
    realtime: bool,
) -> Result<String, CliError> {
    if is_recording(spec) {
        let mut src = InputSource::new(Input::open(Path::new(spec), input_opts)?)?;
        send_stream(&mut src, to, realtime)
    } else {
        let mut scene = open_scene(spec)?;
        let mut src = crate::scene::record::SceneSource::new(&mut scene);
        send_stream(&mut src, to, realtime)
    }
}

fn send_stream(
    src: &mut dyn crate::io::FrameSource,
    to: &str,
    realtime: bool,
) -> Result<String, CliError> {
    let out: Box<dyn std::io::Write> = if to == "-" {
        Box::new(std::io::BufWriter::new(std::io::stdout().lock()))
    } else {
        use std::net::ToSocketAddrs;
        let addr = to
            .to_socket_addrs()
            .map_err(|e| CliError::Usage(format!("--to {to}: {e}")))?
            .next()
            .ok_or_else(|| CliError::Usage(format!("--to {to}: no address")))?;
        let c = std::net::TcpStream::connect_timeout(&addr, std::time::Duration::from_secs(5))
            .map_err(|e| CliError::Usage(format!("--to {to}: cannot connect: {e}")))?;
        c.set_nodelay(true).ok();
        Box::new(c)
    };
    let send_err = |e: std::io::Error| CliError::Usage(format!("--to {to}: sending stopped: {e}"));
    let mut w = crate::io::StreamWriter::new(out, src.intrinsics()).map_err(send_err)?;
    let (t0, mut first_ms, mut n) = (std::time::Instant::now(), None, 0usize);
    while let Some(f) = src.next_frame()? {
        if realtime {
            // Each frame leaves at its own timestamp after the first's.
            let start = *first_ms.get_or_insert(f.t_ms);
            let due = std::time::Duration::from_secs_f64(((f.t_ms - start) / 1000.0).max(0.0));
            if let Some(wait) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        w.frame(&f).map_err(send_err)?;
        n += 1;
    }
    Ok(format!(
        "pointpath stream: sent {n} frames of {} to {to} in {:.1} s\n",
        src.name(),
        t0.elapsed().as_secs_f64()
    ))
}
