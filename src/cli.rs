//! The command-line interface's commands as library functions (so tests can reach them).

use crate::io::{self, Input, InputOptions, SessionWriter};
use crate::scene::Scene;
use crate::viz::Canvas;
use std::fmt::Write as _;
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
}

/// Opens a scene by path, or by built-in name (`cardboard_box`, …) when no such file exists.
pub fn open_scene(spec: &str) -> Result<Scene, CliError> {
    let p = Path::new(spec);
    if p.exists() {
        return Ok(Scene::load(p)?);
    }
    let name = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if crate::scene::BUILTIN.iter().any(|(n, _)| *n == name) && !spec.contains('/') {
        return Ok(Scene::builtin(&name)?);
    }
    Err(CliError::Usage(format!(
        "{spec}: no such scene file (built-in scenes: {})",
        crate::scene::BUILTIN
            .iter()
            .map(|b| b.0)
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// Options of `pointpath render`.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    pub seed: Option<u64>,
    pub frames: Option<usize>,
    pub preview: bool,
    pub progress: bool,
}

/// Renders a scene into a session directory with truth.json (and previews). Returns the number
/// of frames written.
pub fn render(scene: &mut Scene, out: &Path, opts: &RenderOptions) -> Result<usize, CliError> {
    if let Some(s) = opts.seed {
        scene.set_seed(s);
    }
    let n = opts.frames.unwrap_or_else(|| scene.frame_count());
    if n == 0 {
        return Err(CliError::Usage("--frames must be at least 1".into()));
    }
    let mut w = SessionWriter::create(out, "kinect-v2 (simulated)", scene.intrinsics)?;
    let mut truth = scene.truth_header();
    let bar = progress(n as u64, opts.progress, "rendering");
    let k = scene.intrinsics;
    if opts.preview {
        std::fs::create_dir_all(w.staging_dir().join("preview")).map_err(|e| io::IoError::Os {
            path: out.join("preview"),
            source: e,
        })?;
    }
    for i in 0..n {
        let rf = scene.render(i);
        w.write_frame(&rf.frame)?;
        if opts.preview {
            let mut c = Canvas::from_depth(k.width, k.height, &rf.frame.depth);
            for b in &rf.frame.bodies {
                c.skeleton(b, &k);
            }
            for h in &rf.truth.hands {
                c.circle(h.tip_px, 4.0, [0, 255, 0]);
            }
            let p = w.staging_dir().join(format!("preview/{i:06}.png"));
            io::png::write_rgb(&p, k.width, k.height, &c.rgb)?;
        }
        truth.frames.push(rf.truth);
        bar.inc(1);
    }
    bar.finish_and_clear();
    w.write_truth(&truth)?;
    w.finish()?;
    Ok(n)
}

/// A progress bar on stderr (hidden when `show` is false or stderr is no terminal).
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

/// `pointpath info`: a summary of any supported input, as text.
pub fn info(path: &Path, opts: InputOptions) -> Result<String, CliError> {
    let mut s = String::new();
    if path.is_file()
        && path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        if let (w, h, io::png::PngKind::Other(color)) = io::png::probe(path)? {
            let _ = writeln!(
                s,
                "{}: PNG image, {w}×{h}, {color}: a colour/8-bit image, no depth data",
                path.display()
            );
            return Ok(s);
        }
    }
    let input = Input::open(path, opts)?;
    let _ = writeln!(s, "{}: {}", path.display(), input.kind);
    if let Some(sensor) = &input.sensor {
        let _ = writeln!(s, "  sensor:      {sensor}");
    }
    let first = input.load(0)?;
    let _ = writeln!(s, "  frames:      {}", input.len());
    let _ = writeln!(s, "  resolution:  {}×{}", first.width, first.height);
    match &input.intrinsics {
        Some(k) => {
            let _ = writeln!(
                s,
                "  intrinsics:  fx={:.3} fy={:.3} cx={:.3} cy={:.3}{}",
                k.fx,
                k.fy,
                k.cx,
                k.cy,
                if input.kind == "pcd" && opts.intrinsics.is_none() {
                    " (estimated from the points)"
                } else {
                    ""
                }
            );
        }
        None => {
            let _ = writeln!(s, "  intrinsics:  unknown (pass --intrinsics fx,fy,cx,cy)");
        }
    }
    let unit = opts.depth_unit_mm.unwrap_or(1.0);
    if input.kind != "session" && input.kind != "pcd" {
        let _ = writeln!(
            s,
            "  depth unit:  {unit} mm per PNG unit{}",
            if opts.depth_unit_mm.is_none() {
                " (assumed; --depth-unit to change)"
            } else {
                ""
            }
        );
    }
    let (mut lo, mut hi, mut valid, mut with_bodies) = (u16::MAX, 0u16, 0.0, 0usize);
    let n = input.len();
    for i in 0..n {
        let f = if i == 0 {
            first.clone()
        } else {
            input.load(i)?
        };
        if let Some((a, b)) = f.depth_range() {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        valid += f.valid_share();
        if !f.bodies.is_empty() {
            with_bodies += 1;
        }
    }
    if hi == 0 {
        let _ = writeln!(s, "  depth range: no valid pixel");
    } else {
        let _ = writeln!(
            s,
            "  depth range: {:.3}–{:.3} m",
            lo as f64 / 1000.0,
            hi as f64 / 1000.0
        );
    }
    let _ = writeln!(s, "  valid share: {:.1} %", 100.0 * valid / n as f64);
    let _ = writeln!(
        s,
        "  bodies:      {}",
        if with_bodies == 0 {
            "none (skeleton-free input)".to_string()
        } else {
            format!("in {with_bodies} of {n} frames")
        }
    );
    if let Some(sess) = input.session() {
        match sess.truth()? {
            Some(t) => {
                let _ = writeln!(
                    s,
                    "  truth:       {} planes, edge {:.1} mm long, {} frames",
                    t.planes.len(),
                    1000.0
                        * ((t.end[0] - t.start[0]).powi(2)
                            + (t.end[1] - t.start[1]).powi(2)
                            + (t.end[2] - t.start[2]).powi(2))
                        .sqrt(),
                    t.frames.len()
                );
            }
            None => {
                let _ = writeln!(s, "  truth:       none");
            }
        }
    }
    Ok(s)
}

/// `pointpath bench`: the timing table (and JSON rows when asked).
pub fn bench(
    backend: crate::gpu::Backend,
    iters: usize,
    json: Option<&Path>,
    progress: bool,
) -> Result<String, CliError> {
    use crate::eval::bench;
    let ctx = crate::gpu::select(backend)?;
    let mut out = String::new();
    match &ctx {
        Some(c) => {
            let _ = writeln!(out, "GPU: {}", c.describe());
        }
        None => {
            let _ = writeln!(out, "GPU: none (CPU backend)");
        }
    }
    let _ = writeln!(
        out,
        "CPU: {} threads; median of {iters} runs\n",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let sizes = [
        crate::frame::Intrinsics::KINECT_V2,
        crate::frame::Intrinsics {
            width: 1024,
            height: 1024,
            fx: 504.0,
            fy: 504.0,
            cx: 511.5,
            cy: 511.5,
        },
    ];
    let bar = progress_spinner(progress, "benchmarking");
    let mut rows = bench::preprocess_rows(ctx.as_ref(), &sizes, iters)?;
    rows.extend(bench::render_row(iters.min(20)));
    bar.finish_and_clear();
    out += &bench::table(&rows);
    if let Some(p) = json {
        let text =
            serde_json::to_string_pretty(&rows).map_err(|e| CliError::Usage(e.to_string()))?;
        io::write_atomic(p, text.as_bytes())?;
    }
    Ok(out)
}

fn progress_spinner(show: bool, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_message(what.to_string());
    b.enable_steady_tick(std::time::Duration::from_millis(120));
    b
}

/// Colours a normal map for people: (n + 1) / 2 as RGB, black where invalid.
pub fn normal_picture(normals: &[[f32; 4]]) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(normals.len() * 3);
    for n in normals {
        if n[3] > 0.0 {
            rgb.extend(
                n[..3]
                    .iter()
                    .map(|c| ((c * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8),
            );
        } else {
            rgb.extend_from_slice(&[0, 0, 0]);
        }
    }
    rgb
}

/// `pointpath preprocess`: the normal frame of an input as `filtered.png` (16-bit mm),
/// `filtered_preview.png` and `normals.png`; returns a summary.
pub fn preprocess(
    path: &Path,
    opts: InputOptions,
    out: &Path,
    backend: crate::gpu::Backend,
    start: usize,
) -> Result<String, CliError> {
    use crate::cpu::preprocess::{CpuPreprocessor, Want};
    let input = Input::open(path, opts)?;
    let k = input.require_intrinsics()?;
    let cfg = crate::params::PreprocessConfig::default();
    let ctx = crate::gpu::select(backend)?;
    let n = (input.len().saturating_sub(start)).min(cfg.frames as usize);
    if n == 0 {
        return Err(CliError::Usage(format!(
            "{}: no frame at index {start} (input has {})",
            path.display(),
            input.len()
        )));
    }
    let t0 = std::time::Instant::now();
    let (filtered, normals, used) = match &ctx {
        Some(c) => {
            let mut p = crate::gpu::FramePipeline::new(c.clone(), k, cfg)?;
            for i in start..start + n {
                p.push(&input.load(i)?.depth)?;
            }
            let o = p.run(Want::NORMAL_FRAME)?;
            (
                o.filtered.unwrap_or_default().to_vec(),
                o.normals.unwrap_or_default().to_vec(),
                c.info.name.clone(),
            )
        }
        None => {
            let mut p = CpuPreprocessor::new(k, cfg)?;
            for i in start..start + n {
                p.push(&input.load(i)?.depth)?;
            }
            let o = p.run(Want::NORMAL_FRAME)?;
            (
                o.filtered.unwrap_or_default().to_vec(),
                o.normals.unwrap_or_default().to_vec(),
                "cpu".to_string(),
            )
        }
    };
    let ms = t0.elapsed().as_secs_f64() * 1000.0;
    std::fs::create_dir_all(out).map_err(|e| io::IoError::Os {
        path: out.to_path_buf(),
        source: e,
    })?;
    let mm: Vec<u16> = filtered
        .iter()
        .map(|v| v.round().clamp(0.0, 65535.0) as u16)
        .collect();
    io::png::write_depth(&out.join("filtered.png"), k.width, k.height, &mm)?;
    let c = Canvas::from_depth(k.width, k.height, &mm);
    io::png::write_rgb(&out.join("filtered_preview.png"), k.width, k.height, &c.rgb)?;
    io::png::write_rgb(
        &out.join("normals.png"),
        k.width,
        k.height,
        &normal_picture(&normals),
    )?;
    let valid = normals.iter().filter(|n| n[3] > 0.0).count();
    Ok(format!(
        "{}: averaged {n} frames on {used} in {ms:.1} ms (including setup); {:.1} % of pixels have a normal\nwrote {}/filtered.png, filtered_preview.png, normals.png\n",
        path.display(),
        100.0 * valid as f64 / k.len() as f64,
        out.display()
    ))
}
