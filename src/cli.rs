//! The commands of `pointpath` as library calls (src/main.rs parses the arguments): each turns
//! its options into calls of the library and the results into text. No perception, drawing or
//! file-format logic lives here.

use crate::edge::json::EdgeJson;
use crate::edge::Method;
use crate::gpu::Backend;
use crate::io::{self, Input, InputOptions, InputSource, Outputs};
use crate::plane::Grower;
use crate::robot::Workspace;
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Errors that end a command: one clear line for the user.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Io(#[from] io::IoError),
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    #[error(transparent)]
    Preprocess(#[from] crate::cpu::preprocess::PreprocessError),
    #[error(transparent)]
    Calib(#[from] crate::robot::CalibError),
    #[error(transparent)]
    Teach(#[from] crate::teach::run::TeachError),
    #[error(transparent)]
    Output(#[from] crate::teach::output::OutputError),
    #[error(transparent)]
    EdgeJson(#[from] crate::edge::json::EdgeJsonError),
    #[error("{0}")]
    Send(String),
    /// A failure that belongs to a file: its name first.
    #[error("{path}: {msg}")]
    In { path: String, msg: String },
}

/// A failure that names the file it concerns.
pub fn in_file(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::In {
        path: path.display().to_string(),
        msg: e.to_string(),
    }
}

/// What a command printed, and whether it failed after printing (a teach-in that taught no path,
/// a program that could not be sent): the text is shown, then the failure, and the exit code is
/// non-zero.
#[derive(Debug)]
pub struct Report {
    pub text: String,
    pub failure: Option<CliError>,
}

/// A progress bar on stderr (hidden when `show` is false).
pub fn progress(n: u64, show: bool, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(n);
    b.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_message(what.to_string());
    b
}

/// Opens a scene by path, or by built-in name.
pub fn open_scene(spec: &str) -> Result<Scene, CliError> {
    Ok(crate::scene::record::open(spec)?)
}

pub use crate::scene::record::RenderOptions;

/// `pointpath render`: a scene into a session directory.
pub fn render(
    scene: &mut Scene,
    out: &Path,
    opts: &RenderOptions,
    show: bool,
) -> Result<usize, CliError> {
    let bar = progress(0, show, "rendering");
    let n = crate::scene::record::render_to(scene, out, opts, &bar)?;
    bar.finish_and_clear();
    Ok(n)
}

/// `pointpath info`.
pub fn info(path: &Path, opts: InputOptions) -> Result<String, CliError> {
    Ok(io::info::summary(path, opts)?)
}

/// `pointpath bench`: the timing table (and JSON rows when asked).
pub fn bench(
    backend: Backend,
    iters: usize,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    let ctx = crate::gpu::select(backend)?;
    let bar = progress(0, show, "benchmarking");
    let (text, rows) = crate::eval::bench::report(ctx.as_ref(), iters).map_err(CliError::Usage)?;
    bar.finish_and_clear();
    if let Some(p) = json {
        let s = serde_json::to_string_pretty(&rows).map_err(|e| in_file(p, e))?;
        let mut o = Outputs::new();
        o.file(p, s.as_bytes())?;
        o.commit()?;
    }
    Ok(text)
}

/// The first frames of an input that the normal frame averages, checked for data.
fn normal_frame_of(
    input: &Input,
    start: usize,
    backend: Backend,
) -> Result<(crate::plane::NormalFrame, String), CliError> {
    let k = input.require_intrinsics()?;
    let cfg = crate::params::PreprocessConfig::default();
    let n = input.len().saturating_sub(start).min(cfg.frames as usize);
    if n == 0 {
        return Err(in_file(
            &input.path,
            format!("no frame at index {start} (the input has {})", input.len()),
        ));
    }
    let frames: Vec<Vec<u16>> = (start..start + n)
        .map(|i| input.load(i).map(|f| f.depth))
        .collect::<Result<_, _>>()?;
    if frames.iter().all(|f| f.iter().all(|&d| d == 0)) {
        return Err(in_file(&input.path, "every depth sample is 0 (no data)"));
    }
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    let ctx = crate::gpu::select(backend)?;
    let used = ctx
        .as_ref()
        .map(|c| c.info.name.clone())
        .unwrap_or_else(|| "cpu".into());
    let nf = crate::preprocess::normal_frame(k, &refs, cfg, ctx.as_ref())?;
    Ok((nf, used))
}

/// `pointpath preprocess`: the normal frame of an input as pictures.
pub fn preprocess(
    path: &Path,
    opts: InputOptions,
    out: &Path,
    backend: Backend,
    start: usize,
) -> Result<String, CliError> {
    let input = Input::open(path, opts)?;
    let t0 = std::time::Instant::now();
    let (nf, used) = normal_frame_of(&input, start, backend)?;
    let ms = t0.elapsed().as_secs_f64() * 1000.0;
    let mut o = Outputs::new();
    let dir = o.stage_dir(out)?;
    crate::preprocess::write_pictures(&nf, &dir)?;
    o.commit()?;
    let valid = nf.normals.iter().filter(|n| n[3] > 0.0).count();
    Ok(format!(
        "{}: normal frame on {used} in {ms:.1} ms (including setup); {:.1} % of pixels have a normal\nwrote {}/filtered.png, filtered_preview.png, normals.png\n",
        path.display(),
        100.0 * valid as f64 / nf.k.len() as f64,
        out.display()
    ))
}

/// `pointpath edge`: normal frame of the input, two planes, their edge. Writes the edge JSON to
/// `json` (or returns it as the text) and the overlay, together. When no edge is found the
/// overlay still shows the regions that were grown, so the seeds can be corrected.
#[allow(clippy::too_many_arguments)]
pub fn edge(
    path: &Path,
    opts: InputOptions,
    seeds: [(i64, i64); 2],
    method: Method,
    grower: Grower,
    backend: Backend,
    json: Option<&Path>,
    overlay: Option<&Path>,
) -> Result<String, CliError> {
    for p in json.iter().chain(overlay.iter()) {
        io::output::check_file(p)?;
    }
    let input = Input::open(path, opts)?;
    let (nf, _) = normal_frame_of(&input, 0, backend)?;
    let ctx = crate::gpu::select(backend)?;
    let mut gpu = match (&ctx, grower) {
        (Some(c), Grower::Parallel) => {
            let mut g = crate::gpu::grow::GpuGrower::new(c.clone(), nf.k.width, nf.k.height)?;
            g.upload(&nf)?;
            Some(g)
        }
        _ => None,
    };
    let ep = crate::edge::EdgeParams::default();
    let gp = crate::plane::GrowParams::default();
    let regions = crate::edge::grow_regions(&nf, seeds, grower, &gp, &ep, gpu.as_mut())
        .map_err(|e| in_file(path, e))?;
    let found = crate::edge::find_edge(&nf, &regions[0], &regions[1], &ep);
    let mut o = Outputs::new();
    if let Some(p) = overlay {
        let c =
            crate::viz::overlay::edge_overlay(&nf, &regions, found.as_ref().ok(), method, seeds);
        let tmp = o.stage_file(p)?;
        io::png::write_rgb(&tmp, c.width, c.height, &c.rgb)?;
    }
    let e = match found {
        Ok(e) => e,
        Err(err) => {
            if let Some(p) = overlay {
                o.commit()?;
                return Err(in_file(
                    path,
                    format!(
                        "{err} (the regions that were grown are drawn in {})",
                        p.display()
                    ),
                ));
            }
            return Err(in_file(path, err));
        }
    };
    let text = serde_json::to_string_pretty(&EdgeJson::from_result(&e, method))
        .map_err(|e| in_file(path, e))?;
    match json {
        Some(p) => {
            o.file(p, text.as_bytes())?;
            o.commit()?;
            Ok(format!("wrote {}\n", p.display()))
        }
        None => {
            o.commit()?;
            Ok(text + "\n")
        }
    }
}

/// `pointpath hand`: the hands of every frame. The summary lines go to `text` as each frame is
/// done, the JSON is streamed into its staged file, the overlays into their staged folder; all
/// appear together when every frame was read.
#[allow(clippy::too_many_arguments)]
pub fn hand(
    path: &Path,
    opts: InputOptions,
    json: Option<&Path>,
    overlay: Option<&Path>,
    background: bool,
    no_skeleton: bool,
    show: bool,
    text: &mut dyn std::io::Write,
) -> Result<String, CliError> {
    use crate::hand::track::HandTracker;
    use std::io::Write as _;
    if let Some(p) = json {
        io::output::check_file(p)?;
    }
    if let Some(d) = overlay {
        io::output::check_dir(d)?;
    }
    let input = Input::open(path, opts)?;
    let k = input.require_intrinsics()?;
    let bg = if background {
        Some(input.load(0)?.depth)
    } else {
        None
    };
    let p = crate::hand::HandParams::default();
    let mut tracker = HandTracker::new(k, p, bg);
    let mut o = Outputs::new();
    let odir = overlay.map(|d| o.stage_dir(d)).transpose()?;
    let mut js = match json {
        Some(jp) => {
            let tmp = o.stage_file(jp)?;
            let f = std::fs::File::create(&tmp).map_err(|e| io::IoError::os(jp, e))?;
            let mut w = std::io::BufWriter::new(f);
            let head = serde_json::to_string(&p).map_err(|e| in_file(jp, e))?;
            write!(w, "{{\"params\": {head}, \"frames\": [").map_err(|e| io::IoError::os(jp, e))?;
            Some((jp, w))
        }
        None => None,
    };
    let bar = progress(input.len() as u64, show, "frames");
    for i in 0..input.len() {
        crate::interrupt::check().map_err(|e| in_file(path, e))?;
        let mut f = input.load(i)?;
        if no_skeleton {
            f.bodies.clear();
        }
        let fh = tracker.push(&f);
        if let Some((jp, w)) = js.as_mut() {
            let s = serde_json::to_string(&fh).map_err(|e| in_file(jp, e))?;
            write!(w, "{}\n{s}", if i == 0 { "" } else { "," })
                .map_err(|e| io::IoError::os(jp, e))?;
        } else {
            bar.suspend(|| text.write_all(fh.summary().as_bytes()))
                .map_err(|e| in_file(Path::new("stdout"), e))?;
        }
        if let Some(dir) = &odir {
            let mut c = crate::viz::Canvas::from_depth(k.width, k.height, &f.depth);
            for h in &fh.hands {
                crate::viz::overlay::hand_overlay(
                    &mut c,
                    &h.detection,
                    tracker.params(),
                    &f.depth,
                    k.width as usize,
                );
            }
            io::png::write_rgb(
                &dir.join(format!("hand_{i:06}.png")),
                k.width,
                k.height,
                &c.rgb,
            )?;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some((jp, mut w)) = js.take() {
        write!(w, "\n]}}\n")
            .and_then(|_| w.flush())
            .map_err(|e| io::IoError::os(jp, e))?;
    }
    o.commit()?;
    let mut s = String::new();
    if let Some(p) = json {
        let _ = writeln!(s, "wrote {} frames to {}", input.len(), p.display());
    }
    if let Some(d) = overlay {
        let _ = writeln!(s, "wrote {} overlays to {}", input.len(), d.display());
    }
    Ok(s)
}

/// `pointpath calibrate`: the Kabsch fit and its residual; the transform JSON when asked.
pub fn calibrate(pairs: &Path, out: Option<&Path>) -> Result<String, CliError> {
    let (cam, base) = crate::robot::calib::read_pairs(pairs)?;
    let (t, rms) = crate::robot::calib::solve(&cam, &base).map_err(|e| in_file(pairs, e))?;
    let json = t.to_json();
    let mut s = format!(
        "{} point pairs, RMS residual {:.2} mm\n",
        cam.len(),
        rms * 1000.0
    );
    match out {
        Some(p) => {
            let mut o = Outputs::new();
            o.file(p, json.as_bytes())?;
            o.commit()?;
            s += &format!("wrote {}\n", p.display());
        }
        None => s += &(json + "\n"),
    }
    Ok(s)
}

/// Options of `pointpath program`.
#[derive(Clone, Debug)]
pub struct ProgramCli {
    pub edge: PathBuf,
    pub calib: Option<PathBuf>,
    pub format: crate::robot::writers::Format,
    pub offset: f64,
    pub speed: f64,
    pub out: Option<PathBuf>,
    pub send_ur: Option<String>,
    pub workspace: Workspace,
}

/// `pointpath program`: an edge JSON → a robot program. Everything is checked before anything
/// is written; the program file is written before it is sent, and the send reported apart.
pub fn program(o: &ProgramCli) -> Result<Report, CliError> {
    use crate::robot::writers::Format;
    if o.send_ur.is_some() && o.calib.is_none() {
        return Err(CliError::Usage(
            "--send-ur needs --calib: without a calibration the path is in the camera frame, not the robot's".into(),
        ));
    }
    if o.send_ur.is_some() && o.format != Format::Urscript {
        return Err(CliError::Usage(
            "--send-ur sends URScript: use --format urscript".into(),
        ));
    }
    if !(0.0..1.0).contains(&o.offset) {
        return Err(CliError::Usage(format!(
            "--offset {} m: the approach distance must be 0 to 1 m",
            o.offset
        )));
    }
    if !(o.speed > 0.0 && o.speed <= crate::robot::safety::MAX_SPEED) {
        return Err(CliError::Usage(format!(
            "--speed {} m/s: the process speed must be above 0 and at most {} m/s",
            o.speed,
            crate::robot::safety::MAX_SPEED
        )));
    }
    let edge = EdgeJson::load(&o.edge)?;
    let calib = o
        .calib
        .as_deref()
        .map(crate::robot::Transform::load)
        .transpose()?;
    let path = crate::robot::pose::edge_path(
        edge.normals(),
        edge.start,
        edge.end,
        calib.as_ref(),
        o.offset,
        o.speed,
    )
    .map_err(|e| in_file(&o.edge, e))?;
    crate::robot::check_path(&path, &o.workspace).map_err(|e| in_file(&o.edge, e))?;
    let extra = serde_json::json!({"camera": {"start": edge.start, "end": edge.end, "planes": edge.planes}});
    let prog = crate::robot::writers::write(o.format, &path, extra);
    let mut text = String::new();
    if path.frame == crate::robot::PathFrame::Camera {
        text += "pointpath: not calibrated: the program is in the camera frame (pass --calib FILE for the robot base frame)\n";
    }
    match &o.out {
        Some(p) => {
            let mut out = Outputs::new();
            out.file(p, prog.as_bytes())?;
            out.commit()?;
            let _ = writeln!(text, "wrote {}", p.display());
        }
        None if o.send_ur.is_none() => text += &prog,
        None => {}
    }
    let mut failure = None;
    if let Some(host) = &o.send_ur {
        match crate::robot::send::send_ur(host, &prog, std::time::Duration::from_secs(3)) {
            Ok(d) => {
                let _ = writeln!(
                    text,
                    "sent {} bytes of URScript to {}; the controller went on sending state",
                    d.bytes, d.addr
                );
            }
            Err(e) => failure = Some(CliError::Send(format!("not sent: {e}"))),
        }
    }
    Ok(Report { text, failure })
}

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
            progress: false,
        }
    }
}

/// True when `spec` names a recording rather than a scene.
fn is_recording(spec: &str) -> bool {
    let p = Path::new(spec);
    p.is_dir()
        || p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("pcd"))
}

/// Runs the teach loop over the input of `o`: the result, the truth (when the input has one),
/// the input's name and the error that stopped reading (the teach-in up to there is kept).
pub fn teach_run(o: &TeachCli) -> Result<TeachRun, CliError> {
    use crate::teach::run::{run_source, TeachOptions};
    let ctx = crate::gpu::select(o.backend)?;
    let mut opts = TeachOptions::default();
    if let Some(p) = &o.calib {
        opts.calib = Some(crate::robot::Transform::load(p)?);
    }
    if o.no_skeleton {
        opts.teach.gate = crate::teach::GateMode::Off;
    }
    let spec = o.input.clone().unwrap_or_else(|| "cardboard_box".into());
    if is_recording(&spec) {
        let p = Path::new(&spec);
        let input = Input::open(p, o.input_opts)?;
        if !o.no_skeleton && !input.has_bodies() {
            return Err(in_file(
                p,
                "no frame has a skeleton, and the safety gate needs one (input counts only while both hands are above the navel); pass --no-skeleton to teach without the gate",
            ));
        }
        let truth = input.session().map(|s| s.truth()).transpose()?.flatten();
        let mut src = InputSource::new(input)?;
        let bar = progress(input_len(&src), o.progress, "teaching");
        let (result, stopped) = run_source(&mut src, opts, o.no_skeleton, ctx, &bar)?;
        bar.finish_and_clear();
        Ok(TeachRun {
            result,
            truth,
            name: spec,
            stopped,
        })
    } else {
        let mut scene = open_scene(&spec)?;
        if let Some(s) = o.seed {
            scene.set_seed(s);
        }
        let truth = scene.truth_header();
        let name = scene.cfg.name.clone();
        let mut src = crate::scene::record::SceneSource::new(&mut scene);
        let bar = progress(scene_len(&src), o.progress, "teaching");
        let (result, stopped) = run_source(&mut src, opts, o.no_skeleton, ctx, &bar)?;
        bar.finish_and_clear();
        Ok(TeachRun {
            result,
            truth: (!truth.planes.is_empty()).then_some(truth),
            name,
            stopped,
        })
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
    let TeachRun {
        result: r,
        truth,
        name,
        stopped,
    } = teach_run(o)?;
    let mut s = format!(
        "pointpath teach: {name} — {} frames, {:.1} frames/s in the teach loop\n",
        r.frames,
        r.frames as f64 / r.loop_s.max(1e-9)
    );
    s += match r.gate {
        crate::teach::GateMode::Skeleton => {
            "safety gate: on (input counts only while both hands are above the navel)\n"
        }
        crate::teach::GateMode::Off => {
            "safety gate: OFF (--no-skeleton): every gesture counts, wherever the hands are\n"
        }
    };
    s += "\nevents:\n";
    for e in &r.events {
        let _ = writeln!(
            s,
            "  {:>8.1} ms  {:<12} {}{}",
            e.t_ms,
            e.kind,
            if e.detail.is_null() {
                String::new()
            } else {
                e.detail.to_string()
            },
            if e.gate.is_some() { "  [gate off]" } else { "" }
        );
    }
    let mut doc = crate::teach::output::document(&r, &name);
    let mut failure: Option<CliError> = stopped.map(|e| {
        CliError::Usage(format!(
            "{name}: reading stopped: {e} (what was taught before is kept)"
        ))
    });
    match (&r.edge, &r.path) {
        (Some(e), Some(path)) => {
            let seg = e.segment(Method::Accurate);
            let _ = writeln!(
                s,
                "\nedge ({:.1}° between the planes, {} edge points)",
                e.angle_deg,
                e.edge_points.len()
            );
            let _ = writeln!(
                s,
                "  camera frame: start {:?} end {:?} (m)",
                round3(seg.start),
                round3(seg.end)
            );
            match path.frame {
                crate::robot::PathFrame::RobotBase => {
                    let _ = writeln!(
                        s,
                        "  robot frame:  start {:?} end {:?} (m), quaternion {:?}",
                        round3(path.start.position),
                        round3(path.end.position),
                        path.start.quaternion.map(|q| (q * 1e4).round() / 1e4)
                    );
                }
                crate::robot::PathFrame::Camera => {
                    s += "  NOT CALIBRATED: the path is in the camera frame (pass --calib FILE for the robot base frame); the programs say so\n";
                }
            }
            if let Some(t) = &truth {
                let err = crate::eval::corners::corner_errors(seg.start, seg.end, t);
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
                doc["truth_error_mm"] = serde_json::json!({"start": err.start_mm, "end": err.end_mm, "swapped": err.swapped});
            }
        }
        _ => {
            let mut why = format!("no path was taught: {} plane(s) saved", r.planes.len());
            if r.gate == crate::teach::GateMode::Skeleton
                && !r.events.iter().any(|e| e.kind == "resumed")
            {
                why += "; the safety gate never opened (both hands must be above the navel, with the skeleton's spine and hand joints tracked)";
            }
            let _ = writeln!(s, "\n{why}");
            failure.get_or_insert(CliError::Usage(why));
        }
    }
    let written = crate::teach::output::write(&r, &doc, &o.out, o.json.as_deref(), &o.workspace)?;
    if !written.is_empty() {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        let _ = writeln!(s, "  wrote {}", names.join(", "));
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

fn round3(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| (v * 1000.0).round() / 1000.0)
}

/// `pointpath eval corners`: the paper's Table 1; JSON and a plot when asked.
pub fn eval_corners(
    attempts: usize,
    grower: Grower,
    backend: Backend,
    json: Option<&Path>,
    plot: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    use crate::eval::corners;
    let ctx = crate::gpu::select(backend)?;
    let scenes = ["cardboard_box", "aluminium_treated", "aluminium_angle"];
    let bar = progress((attempts * scenes.len()) as u64, show, "attempts");
    let t0 = std::time::Instant::now();
    let rows = corners::run(&scenes, attempts.max(1), grower, ctx.as_ref(), &bar)
        .map_err(CliError::Usage)?;
    bar.finish_and_clear();
    let mut out = format!(
        "Corner-point error (the paper's Table 1), {attempts} attempts per scene, {:?} grower on {}, {:.1} s\n\n",
        grower,
        ctx.as_ref().map(|c| c.info.name.clone()).unwrap_or_else(|| "cpu".into()),
        t0.elapsed().as_secs_f64()
    );
    out += &corners::table(&rows);
    let mut o = Outputs::new();
    if let Some(p) = json {
        let text = serde_json::to_string_pretty(&rows).map_err(|e| in_file(p, e))?;
        o.file(p, text.as_bytes())?;
    }
    if let Some(p) = plot {
        let png = corners::plot(&rows).map_err(|e| in_file(p, e))?;
        o.file(p, &png)?;
        let _ = writeln!(out, "\nplot: {}", p.display());
    }
    o.commit()?;
    Ok(out)
}

/// `pointpath eval hand`.
pub fn eval_hand(
    scenes: &[String],
    frames: Option<usize>,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    let names: Vec<String> = if scenes.is_empty() {
        vec!["gestures".into()]
    } else {
        scenes.to_vec()
    };
    let loaded: Vec<Scene> = names
        .iter()
        .map(|n| open_scene(n))
        .collect::<Result<_, _>>()?;
    let total: usize = loaded
        .iter()
        .map(|s| frames.unwrap_or(usize::MAX).min(s.frame_count()))
        .sum();
    let bar = progress(total as u64, show, "frames");
    let e = crate::eval::hand::run(&loaded, &crate::hand::HandParams::default(), frames, &bar);
    bar.finish_and_clear();
    if let Some(p) = json {
        let text = serde_json::to_string_pretty(&e).map_err(|e| in_file(p, e))?;
        let mut o = Outputs::new();
        o.file(p, text.as_bytes())?;
        o.commit()?;
    }
    Ok(format!(
        "scenes: {}\n{}",
        names.join(", "),
        crate::eval::hand::report(&e)
    ))
}

/// `pointpath eval edges`: both variants on a reference set, side by side.
pub fn eval_edges(
    reference: &Path,
    grower: Grower,
    backend: Backend,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    use crate::eval::edges;
    if let Some(p) = json {
        io::output::check_file(p)?;
    }
    let r = edges::Reference::load(reference).map_err(CliError::Usage)?;
    let dir = reference.parent().unwrap_or(Path::new("."));
    let ctx = crate::gpu::select(backend)?;
    let bar = progress(r.cases.len() as u64, show, "cases");
    let t0 = std::time::Instant::now();
    let results = edges::run(&r, dir, grower, ctx.as_ref(), &bar).map_err(CliError::Usage)?;
    bar.finish_and_clear();
    let mut out = format!(
        "{}: {} cases ({}), {:?} grower, {:.1} s\n\n",
        reference.display(),
        r.cases.len(),
        r.sensor,
        grower,
        t0.elapsed().as_secs_f64()
    );
    out += &edges::table(&results);
    if let Some(p) = json {
        let doc = serde_json::json!({"summary": edges::summarize(&results), "cases": results});
        let text = serde_json::to_string_pretty(&doc).map_err(|e| in_file(p, e))?;
        let mut o = Outputs::new();
        o.file(p, text.as_bytes())?;
        o.commit()?;
    }
    Ok(out)
}
