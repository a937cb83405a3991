//! The commands of `pointpath` as library calls (src/main.rs parses the arguments): each turns
//! its options into calls of the library and the results into text. No perception, drawing or
//! file-format logic lives here. One file per group of commands: [`perception`] (preprocess,
//! edge, hand), [`robot`] (calibrate, program), [`teach`] (the main job), [`eval`] (the
//! evaluations and the benchmark).

mod eval;
mod live;
mod perception;
mod robot;
mod seam;
mod teach;

pub use eval::{bench, eval_corners, eval_edges, eval_hand, eval_teach};
pub use live::{eval_live, LiveCli, LiveReport};
pub use perception::{edge, hand, preprocess};
pub use robot::{calibrate, program, ProgramCli};
pub use seam::{eval_seams, variants as seam_variants, SEAM_SCENES};
pub use teach::{stream, teach, teach_run, TeachCli, TeachRun};

use crate::io::{self, InputOptions};
use crate::scene::Scene;
use std::path::Path;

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

/// The randomized teach-in scene of `seed` (see [`crate::scene::random`]).
pub fn random_scene(seed: u64) -> Result<Scene, CliError> {
    let r = crate::scene::random::generate(seed);
    let mut s = Scene::from_config(r.cfg.clone(), Path::new(&format!("random {seed}")))?;
    s.source_toml = r.toml();
    Ok(s)
}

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
/// `pointpath convert`: any input to a session directory, a ROS 2 MCAP recording or a ROS 1
/// bag.
pub fn convert(
    input: &Path,
    out: &Path,
    opts: InputOptions,
    show: bool,
) -> Result<String, CliError> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let inp = io::Input::open(input, opts)?;
    let k = inp.require_intrinsics()?;
    let bar = progress(inp.len() as u64, show, "frames");
    let each = |write: &mut dyn FnMut(&crate::frame::Frame) -> Result<(), io::IoError>| {
        for i in 0..inp.len() {
            crate::interrupt::check()
                .map_err(|e| CliError::Usage(format!("{}: {e}", out.display())))?;
            write(&inp.load(i)?)?;
            bar.inc(1);
        }
        Ok::<(), CliError>(())
    };
    let written = if ext == "mcap" {
        io::output::check_file(out)?;
        let mut w = io::mcap_out::RecordingWriter::create(out, k)?;
        each(&mut |f| w.write(f))?;
        w.finish()?
    } else if ext == "bag" {
        io::output::check_file(out)?;
        let mut w = io::bag_out::BagWriter::create(out, k)?;
        each(&mut |f| w.write(f))?;
        w.finish()?
    } else {
        let sensor = inp.sensor.clone().unwrap_or_else(|| inp.kind.to_string());
        let mut w = io::SessionWriter::create(out, &format!("converted from {sensor}"), k)?;
        each(&mut |f| w.write_frame(f))?;
        w.finish()?
    };
    bar.finish_and_clear();
    let bodies = (0..inp.len())
        .filter(|&i| inp.load(i).is_ok_and(|f| !f.bodies.is_empty()))
        .count();
    Ok(format!(
        "{} ({}) → {}: {} frames, {}×{}, skeletons in {bodies}\n",
        input.display(),
        inp.kind,
        written.display(),
        inp.len(),
        k.width,
        k.height
    ))
}

pub fn info(path: &Path, opts: InputOptions) -> Result<String, CliError> {
    Ok(io::info::summary(path, opts)?)
}
