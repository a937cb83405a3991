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
    #[error(transparent)]
    Edge(#[from] crate::edge::EdgeError),
    #[error(transparent)]
    Calib(#[from] crate::robot::CalibError),
    #[error(transparent)]
    Send(#[from] crate::robot::send::SendError),
    #[error("tool orientation: {0}")]
    Pose(#[from] crate::robot::pose::PoseError),
    #[error(transparent)]
    Teach(#[from] crate::teach::run::TeachError),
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
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if path.is_file() && ext != "png" && ext != "pcd" {
        // Not a depth input: say what it is rather than fail (a capture folder holds readmes too).
        let bytes = std::fs::read(path).map_err(|e| io::IoError::Os {
            path: path.to_path_buf(),
            source: e,
        })?;
        let head = &bytes[..bytes.len().min(4096)];
        let kind = if !head.contains(&0) && std::str::from_utf8(head).is_ok() {
            format!(
                "text, {} lines",
                String::from_utf8_lossy(&bytes).lines().count()
            )
        } else {
            "binary".to_string()
        };
        let _ = writeln!(s, "{}: not a depth input ({kind}, {} bytes); depth inputs are session directories, folders of 16-bit PNGs, .png and .pcd", path.display(), bytes.len());
        return Ok(s);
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
    rows.extend(bench::grow_rows(ctx.as_ref(), iters).map_err(CliError::Usage)?);
    rows.extend(bench::hand_row(iters));
    rows.extend(bench::teach_row(ctx.as_ref()));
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

/// The edge JSON of DESIGN.md for one variant.
pub fn edge_json(e: &crate::edge::EdgeResult, m: crate::edge::Method) -> serde_json::Value {
    let s = e.segment(m);
    serde_json::json!({
        "planes": e.planes.iter().map(|p| serde_json::json!({"normal": p.plane.normal, "d": p.plane.d, "pixels": p.pixels, "rms_m": p.rms_m})).collect::<Vec<_>>(),
        "angle_deg": e.angle_deg,
        "edge_points": e.edge_points.len(),
        "method": m,
        "line": {"point": s.line.point, "direction": s.line.direction},
        "start": s.start,
        "end": s.end,
        "variants": {
            "paper": {"line": {"point": e.paper.line.point, "direction": e.paper.line.direction}, "start": e.paper.start, "end": e.paper.end},
            "accurate": {"line": {"point": e.accurate.line.point, "direction": e.accurate.line.direction}, "start": e.accurate.start, "end": e.accurate.end},
        },
    })
}

/// Draws the paper's Fig. 5: the two regions tinted, edge points red, seeds and the segment.
pub fn edge_overlay(
    nf: &crate::plane::NormalFrame,
    regions: &[crate::plane::Region; 2],
    e: Option<&crate::edge::EdgeResult>,
    m: crate::edge::Method,
    seeds: [(i64, i64); 2],
) -> Canvas {
    let k = nf.k;
    let mm: Vec<u16> = nf
        .depth_mm
        .iter()
        .map(|v| v.round().clamp(0.0, 65535.0) as u16)
        .collect();
    let mut c = Canvas::from_depth(k.width, k.height, &mm);
    // Grey background, regions in blue and green.
    for i in 0..k.len() {
        let px = &mut c.rgb[i * 3..i * 3 + 3];
        let g = ((px[0] as u32 + px[1] as u32 + px[2] as u32) / 6) as u8;
        let tint = if regions[0].mask[i] {
            [g / 2, g / 2, 200]
        } else if regions[1].mask[i] {
            [g / 2, 190, g / 2]
        } else {
            [g, g, g]
        };
        px.copy_from_slice(&tint);
    }
    if let Some(e) = e {
        for &i in &e.edge_pixels {
            c.put(
                (i % k.width as usize) as i64,
                (i / k.width as usize) as i64,
                [255, 0, 0],
            );
        }
        let s = e.segment(m);
        if let (Some(a), Some(b)) = (k.project(s.start), k.project(s.end)) {
            c.line(a, b, [255, 255, 0]);
            c.circle(a, 5.0, [255, 255, 0]);
            c.circle(b, 5.0, [255, 255, 0]);
        }
    }
    for (u, v) in seeds {
        c.dot([u as f64, v as f64], 2, [255, 0, 255]);
    }
    c
}

/// `pointpath edge`: normal frame of the input, two planes, their edge; returns the JSON text.
#[allow(clippy::too_many_arguments)]
pub fn edge(
    path: &Path,
    opts: InputOptions,
    seeds: [(i64, i64); 2],
    method: crate::edge::Method,
    grower: crate::plane::Grower,
    backend: crate::gpu::Backend,
    overlay: Option<&Path>,
) -> Result<String, CliError> {
    let input = Input::open(path, opts)?;
    let k = input.require_intrinsics()?;
    let cfg = crate::params::PreprocessConfig::default();
    let n = input.len().min(cfg.frames as usize);
    let frames: Vec<Vec<u16>> = (0..n)
        .map(|i| input.load(i).map(|f| f.depth))
        .collect::<Result<_, _>>()?;
    if frames.iter().all(|f| f.iter().all(|&d| d == 0)) {
        return Err(CliError::Usage(format!(
            "{}: every depth sample is 0 (no data)",
            path.display()
        )));
    }
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    let ctx = crate::gpu::select(backend)?;
    let nf = crate::plane::normal_frame(k, &refs, cfg, ctx.as_ref())?;
    let mut g = match (&ctx, grower) {
        (Some(c), crate::plane::Grower::Parallel) => {
            let mut g = crate::gpu::grow::GpuGrower::new(c.clone(), k.width, k.height)?;
            g.upload(&nf)?;
            Some(g)
        }
        _ => None,
    };
    let ep = crate::edge::EdgeParams::default();
    let regions = crate::edge::grow_regions(
        &nf,
        seeds,
        grower,
        &crate::plane::GrowParams::default(),
        &ep,
        g.as_mut(),
    )?;
    let e = match crate::edge::find_edge(&nf, &regions[0], &regions[1], &ep) {
        Ok(e) => e,
        Err(err) => {
            // Show the user what was grown, so the seeds can be corrected.
            if let Some(p) = overlay {
                let c = edge_overlay(&nf, &regions, None, method, seeds);
                io::png::write_rgb(p, k.width, k.height, &c.rgb)?;
                eprintln!(
                    "pointpath: the regions that were grown are drawn in {}",
                    p.display()
                );
            }
            return Err(err.into());
        }
    };
    if let Some(p) = overlay {
        let c = edge_overlay(&nf, &regions, Some(&e), method, seeds);
        io::png::write_rgb(p, k.width, k.height, &c.rgb)?;
    }
    serde_json::to_string_pretty(&edge_json(&e, method)).map_err(|e| CliError::Usage(e.to_string()))
}

/// A strip plot of corner errors per scene and variant (mm on the x axis), as RGB.
pub fn error_plot(rows: &[crate::eval::corners::Stats]) -> Canvas {
    let (w, row_h) = (720u32, 40u32);
    let h = row_h * rows.len() as u32 + 40;
    let mut c = Canvas {
        width: w,
        height: h,
        rgb: vec![255; (w * h * 3) as usize],
    };
    let max_mm = rows
        .iter()
        .flat_map(|r| r.errors_mm.iter().copied())
        .fold(10.0f64, f64::max)
        .min(40.0);
    let x = |mm: f64| 160.0 + (mm / max_mm).min(1.0) * (w as f64 - 180.0);
    for t in 0..=(max_mm as i64) {
        let gx = x(t as f64);
        let col = if t % 5 == 0 {
            [170, 170, 170]
        } else {
            [225, 225, 225]
        };
        c.line([gx, 10.0], [gx, h as f64 - 25.0], col);
    }
    for (r, s) in rows.iter().enumerate() {
        let y = 20.0 + r as f64 * row_h as f64;
        let col = if s.method == crate::edge::Method::Accurate {
            [0, 110, 220]
        } else {
            [220, 80, 0]
        };
        for (j, e) in s.errors_mm.iter().enumerate() {
            let jitter = ((j * 7919) % 13) as f64 - 6.0;
            c.dot([x(*e), y + jitter], 1, col);
        }
        c.line(
            [x(s.mean_mm), y - 12.0],
            [x(s.mean_mm), y + 12.0],
            [0, 0, 0],
        );
        c.line(
            [x(s.repeatability_mm), y - 8.0],
            [x(s.repeatability_mm), y + 8.0],
            [120, 0, 120],
        );
        if let Some(p) = crate::eval::corners::PAPER.iter().find(|p| p.0 == s.scene) {
            c.line([x(p.1), y - 12.0], [x(p.1), y + 12.0], [0, 160, 0]);
        }
        // Row label as a colour key: scene index bars on the left.
        for k in 0..=(r / 2) {
            c.dot([12.0 + k as f64 * 10.0, y], 3, [60, 60, 60]);
        }
        c.dot([120.0, y], 4, col);
    }
    c
}

/// `pointpath eval corners`: Table 1, printed; JSON and a plot when asked.
pub fn eval_corners(
    attempts: usize,
    grower: crate::plane::Grower,
    backend: crate::gpu::Backend,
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
    if let Some(p) = json {
        let text =
            serde_json::to_string_pretty(&rows).map_err(|e| CliError::Usage(e.to_string()))?;
        io::write_atomic(p, text.as_bytes())?;
    }
    if let Some(p) = plot {
        let c = error_plot(&rows);
        io::png::write_rgb(p, c.width, c.height, &c.rgb)?;
        out += &format!("\nplot: {} (dots: corner errors, rows top to bottom in table order; orange paper variant, blue accurate; black: mean, purple: mean+3σ, green: the paper's mean)\n", p.display());
    }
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
        let text = serde_json::to_string_pretty(&e).map_err(|e| CliError::Usage(e.to_string()))?;
        io::write_atomic(p, text.as_bytes())?;
    }
    Ok(format!(
        "scenes: {}\n{}",
        names.join(", "),
        crate::eval::hand::report(&e)
    ))
}

/// Draws the paper's Fig. 3 for one hand: contour, Voronoi edges, palm circle, the 3.5·r arm
/// circle, the 110° cone, hull candidates (kept green, dropped grey), fingertips, pointed pixel.
pub fn hand_overlay(
    c: &mut Canvas,
    d: &crate::hand::HandDetection,
    p: &crate::hand::HandParams,
    depth: &[u16],
    w: usize,
) {
    let inside = |x: f64, y: f64| {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        xi >= 0 && yi >= 0 && (xi as usize) < w && (yi as u32) < c.height && {
            let i = yi as usize * w + xi as usize;
            depth[i] > 0
                && d.contour
                    .iter()
                    .any(|&(cx, cy)| (cx as i64 - xi).abs() <= 40 && (cy as i64 - yi).abs() <= 40)
        }
    };
    for (a, b) in crate::hand::palm::voronoi_edges(&d.contour, |x, y| {
        (x - d.palm.cx).hypot(y - d.palm.cy) < p.arm_circle * d.palm.r && inside(x, y)
    }) {
        c.line(a, b, [0, 160, 200]);
    }
    for &(x, y) in &d.contour {
        c.put(x as i64, y as i64, [255, 255, 255]);
    }
    let ctr = [d.palm.cx, d.palm.cy];
    c.circle(ctr, d.palm.r, [0, 255, 0]);
    c.circle(ctr, p.arm_circle * d.palm.r, [255, 255, 0]);
    let base = d.wrist_dir[1].atan2(d.wrist_dir[0]);
    for s in [-1.0, 1.0] {
        let a = base + s * p.max_angle_deg.to_radians();
        let l = p.arm_circle * d.palm.r;
        c.line(
            ctr,
            [ctr[0] + l * a.cos(), ctr[1] + l * a.sin()],
            [255, 0, 255],
        );
    }
    for &((x, y), kept) in &d.candidates {
        c.dot(
            [x as f64, y as f64],
            1,
            if kept { [0, 200, 0] } else { [110, 110, 110] },
        );
    }
    for t in &d.tips {
        c.dot(t.px, 2, [255, 0, 0]);
    }
    if let Some(px) = d.pointed_px {
        c.circle(px, 4.0, [255, 128, 0]);
        if let Some(t) = d.pointing {
            c.line(t.px, px, [255, 128, 0]);
        }
    }
}

/// `pointpath hand`: detections for every frame of an input.
pub fn hand(
    path: &Path,
    opts: InputOptions,
    json: Option<&Path>,
    overlay: Option<&Path>,
    background: bool,
    no_skeleton: bool,
    show: bool,
) -> Result<String, CliError> {
    use crate::hand::{detect_bg, gesture::Debouncer, HandParams, HandSource};
    let input = Input::open(path, opts)?;
    let k = input.require_intrinsics()?;
    let p = HandParams::default();
    if let Some(dir) = overlay {
        std::fs::create_dir_all(dir).map_err(|e| io::IoError::Os {
            path: dir.to_path_buf(),
            source: e,
        })?;
    }
    let bar = progress(input.len() as u64, show, "frames");
    let mut deb: std::collections::HashMap<&'static str, Debouncer> =
        std::collections::HashMap::new();
    let mut frames = Vec::new();
    let mut text = String::new();
    let bg = if background && !input.is_empty() {
        Some(input.load(0)?.depth)
    } else {
        None
    };
    for i in 0..input.len() {
        let mut f = input.load(i)?;
        if no_skeleton {
            f.bodies.clear();
        }
        let dets = detect_bg(&f, &k, &p, bg.as_deref());
        let mut hands = Vec::new();
        let mut blobs = 0;
        for d in &dets {
            // Skeleton-free blobs come left to right: the first is the operator's right hand.
            let key = match d.source {
                HandSource::Right => "right",
                HandSource::Left => "left",
                HandSource::Blob => {
                    blobs += 1;
                    if blobs == 1 {
                        "blob"
                    } else {
                        "blob2"
                    }
                }
            };
            let pubd = deb
                .entry(key)
                .or_insert_with(|| Debouncer::new(p.debounce))
                .push(d.raw);
            let _ = writeln!(
                text,
                "frame {:>5} {:>5}: palm ({:.0}, {:.0}) r {:.1} px, {} tips, raw {:?}, debounced {:?}{}",
                f.index,
                key,
                d.palm.cx,
                d.palm.cy,
                d.palm.r,
                d.tips.len(),
                d.raw,
                pubd,
                d.pointing.map(|t| format!(", tip ({:.0}, {:.0}) at {:.3} m", t.px[0], t.px[1], t.p[2])).unwrap_or_default()
            );
            hands.push(serde_json::json!({"side": key, "detection": d, "debounced": pubd}));
        }
        if dets.is_empty() {
            let _ = writeln!(text, "frame {:>5}: no hand", f.index);
        }
        if let Some(dir) = overlay {
            let mut c = Canvas::from_depth(k.width, k.height, &f.depth);
            for d in &dets {
                hand_overlay(&mut c, d, &p, &f.depth, k.width as usize);
            }
            io::png::write_rgb(
                &dir.join(format!("hand_{i:06}.png")),
                k.width,
                k.height,
                &c.rgb,
            )?;
        }
        frames.push(serde_json::json!({"index": f.index, "t_ms": f.t_ms, "hands": hands}));
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(p) = json {
        let doc = serde_json::json!({"params": p, "frames": frames});
        let s = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Usage(e.to_string()))?;
        io::write_atomic(p, s.as_bytes())?;
        return Ok(format!("wrote {} frames to {}\n", input.len(), p.display()));
    }
    Ok(text)
}

/// `pointpath calibrate`: the Kabsch fit and its residual; the transform JSON when asked.
pub fn calibrate(pairs: &Path, out: Option<&Path>) -> Result<String, CliError> {
    let (cam, base) = crate::robot::calib::read_pairs(pairs)?;
    let (t, rms) = crate::robot::calib::solve(&cam, &base)?;
    let json = t.to_json();
    let mut s = format!(
        "{} point pairs, RMS residual {:.2} mm\n",
        cam.len(),
        rms * 1000.0
    );
    match out {
        Some(p) => {
            io::write_atomic(p, json.as_bytes())?;
            s += &format!("wrote {}\n", p.display());
        }
        None => s += &(json + "\n"),
    }
    Ok(s)
}

/// `pointpath program`: an edge JSON → a robot program in the base frame (and to a UR robot).
pub fn program(
    edge: &Path,
    calib: Option<&Path>,
    format: crate::robot::writers::Format,
    offset: f64,
    speed: f64,
    out: Option<&Path>,
    send_ur: Option<&str>,
) -> Result<String, CliError> {
    let text = std::fs::read_to_string(edge).map_err(|e| io::IoError::Os {
        path: edge.to_path_buf(),
        source: e,
    })?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::Usage(format!("{}: not an edge JSON: {e}", edge.display())))?;
    let get3 = |x: &serde_json::Value, what: &str| -> Result<[f64; 3], CliError> {
        let a = x.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
            CliError::Usage(format!("{}: '{what}' is not [x, y, z]", edge.display()))
        })?;
        let mut o = [0.0; 3];
        for (k, e) in a.iter().enumerate() {
            o[k] = e.as_f64().filter(|f| f.is_finite()).ok_or_else(|| {
                CliError::Usage(format!("{}: '{what}' has a non-number", edge.display()))
            })?;
        }
        Ok(o)
    };
    let planes = v["planes"]
        .as_array()
        .filter(|p| p.len() == 2)
        .ok_or_else(|| CliError::Usage(format!("{}: needs two 'planes'", edge.display())))?;
    let (n1, n2) = (
        get3(&planes[0]["normal"], "planes[0].normal")?,
        get3(&planes[1]["normal"], "planes[1].normal")?,
    );
    let (start, end) = (get3(&v["start"], "start")?, get3(&v["end"], "end")?);
    if !(offset >= 0.0 && offset < 1.0 && speed > 0.0 && speed <= 1.0) {
        return Err(CliError::Usage(
            "--offset must be 0–1 m and --speed 0–1 m/s".into(),
        ));
    }
    let t = match calib {
        Some(p) => crate::robot::Transform::load(p)?,
        None => crate::robot::Transform::identity(),
    };
    let path = crate::robot::pose::fillet_path(
        t.rotate(n1),
        t.rotate(n2),
        t.apply(start),
        t.apply(end),
        offset,
        speed,
        0.25,
    )?;
    let extra = serde_json::json!({"camera": {"start": start, "end": end, "planes": v["planes"].clone()}, "calibrated": calib.is_some()});
    let prog = crate::robot::writers::write(format, &path, extra);
    let mut s = String::new();
    if let Some(host) = send_ur {
        if format != crate::robot::writers::Format::Urscript {
            return Err(CliError::Usage(
                "--send-ur sends URScript: use --format urscript".into(),
            ));
        }
        crate::robot::send::send_ur(host, &prog, std::time::Duration::from_secs(3))?;
        s += &format!("sent {} bytes of URScript to {host}\n", prog.len());
    }
    match out {
        Some(p) => {
            io::write_atomic(p, prog.as_bytes())?;
            s += &format!("wrote {}\n", p.display());
        }
        None if send_ur.is_none() => s += &prog,
        None => {}
    }
    Ok(s)
}

/// Options of `pointpath teach`.
#[derive(Clone, Debug)]
pub struct TeachCli {
    pub input: Option<String>,
    pub out: std::path::PathBuf,
    pub json: Option<std::path::PathBuf>,
    pub backend: crate::gpu::Backend,
    pub calib: Option<std::path::PathBuf>,
    pub send_ur: Option<String>,
    pub seed: Option<u64>,
    /// Drop the bodies from every frame (a plain depth camera).
    pub no_skeleton: bool,
    pub progress: bool,
}

/// Runs the teach loop over an input; returns the result, the truth (if any) and frames/s.
pub fn teach_run(
    o: &TeachCli,
) -> Result<
    (
        crate::teach::run::TeachResult,
        Option<crate::io::session::Truth>,
        crate::frame::Intrinsics,
        String,
        Vec<String>,
    ),
    CliError,
> {
    use crate::teach::run::{TeachOptions, Teacher};
    let ctx = crate::gpu::select(o.backend)?;
    let mut opts = TeachOptions::default();
    if let Some(p) = &o.calib {
        opts.calib = crate::robot::Transform::load(p)?;
    }
    let spec = o.input.clone().unwrap_or_else(|| "cardboard_box".into());
    let p = Path::new(&spec);
    let is_session = p.is_dir() && p.join("session.json").exists();
    let mut sent = Vec::new();
    let mut send = |t: &Teacher, sent_once: &mut bool| -> Result<(), CliError> {
        if let (Some(host), Some(path), false) = (&o.send_ur, t.path(), *sent_once) {
            if !t.paused() {
                let prog = crate::robot::writers::urscript(path);
                crate::robot::send::send_ur(host, &prog, std::time::Duration::from_secs(3))?;
                sent.push(format!(
                    "sent the URScript program ({} bytes) to {host}",
                    prog.len()
                ));
                *sent_once = true;
            }
        }
        Ok(())
    };
    let mut sent_once = false;
    if is_session {
        let input = Input::open(p, InputOptions::default())?;
        let k = input.require_intrinsics()?;
        let truth = input.session().map(|s| s.truth()).transpose()?.flatten();
        let mut t = Teacher::new(k, opts, ctx.clone())?;
        let bar = progress(input.len() as u64, o.progress, "teaching");
        for i in 0..input.len() {
            let mut f = input.load(i)?;
            if o.no_skeleton {
                f.bodies.clear();
            }
            t.push(&f)?;
            send(&t, &mut sent_once)?;
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok((t.finish(), truth, k, spec, sent))
    } else {
        let mut scene = open_scene(&spec)?;
        if let Some(s) = o.seed {
            scene.set_seed(s);
        }
        let k = scene.intrinsics;
        let truth = scene.truth_header();
        let mut t = Teacher::new(k, opts, ctx.clone())?;
        let n = scene.frame_count();
        let bar = progress(n as u64, o.progress, "teaching");
        for i in 0..n {
            let mut f = scene.render(i).frame;
            if o.no_skeleton {
                f.bodies.clear();
            }
            t.push(&f)?;
            send(&t, &mut sent_once)?;
            bar.inc(1);
        }
        bar.finish_and_clear();
        let truth = (!truth.planes.is_empty()).then_some(truth);
        Ok((t.finish(), truth, k, scene.cfg.name.clone(), sent))
    }
}

/// `pointpath teach`: the main job.
pub fn teach(o: &TeachCli) -> Result<String, CliError> {
    use crate::edge::Method;
    let (r, truth, k, name, sent) = teach_run(o)?;
    let mut s = format!(
        "pointpath teach: {name} — {} frames, {:.1} frames/s in the teach loop\n\nevents:\n",
        r.frames,
        r.frames as f64 / r.loop_s.max(1e-9)
    );
    for e in &r.events {
        let _ = writeln!(
            s,
            "  {:>8.1} ms  {:<12} {}",
            e.t_ms,
            e.kind,
            if e.detail.is_null() {
                String::new()
            } else {
                e.detail.to_string()
            }
        );
    }
    std::fs::create_dir_all(&o.out).map_err(|e| io::IoError::Os {
        path: o.out.clone(),
        source: e,
    })?;
    let mut doc = serde_json::json!({"scene": name, "events": r.events, "planes": r.planes, "frames": r.frames});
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
            let _ = writeln!(
                s,
                "  robot frame:  start {:?} end {:?} (m), quaternion {:?}",
                round3(path.start.position),
                round3(path.end.position),
                path.start.quaternion.map(|q| (q * 1e4).round() / 1e4)
            );
            doc["edge"] = edge_json(e, Method::Accurate);
            doc["path"] = serde_json::json!({"camera": {"start": seg.start, "end": seg.end}, "robot": {"start": path.start, "end": path.end, "approach": path.approach, "retreat": path.retreat}});
            for f in [
                crate::robot::writers::Format::Urscript,
                crate::robot::writers::Format::Krl,
                crate::robot::writers::Format::Rapid,
                crate::robot::writers::Format::Json,
            ] {
                let prog = crate::robot::writers::write(
                    f,
                    path,
                    serde_json::json!({"camera": {"start": seg.start, "end": seg.end}, "angle_deg": e.angle_deg}),
                );
                io::write_atomic(
                    &o.out.join(format!("path.{}", f.extension())),
                    prog.as_bytes(),
                )?;
            }
            if let Some(nf) = &r.normal_frame {
                let regions = [r.planes[0].region.clone(), r.planes[1].region.clone()];
                let seeds = [
                    (r.planes[0].seed[0], r.planes[0].seed[1]),
                    (r.planes[1].seed[0], r.planes[1].seed[1]),
                ];
                let c = edge_overlay(nf, &regions, Some(e), Method::Accurate, seeds);
                io::png::write_rgb(&o.out.join("teach_overlay.png"), k.width, k.height, &c.rgb)?;
            }
            let _ = writeln!(
                s,
                "  wrote path.script, path.src, path.mod, path.json and teach_overlay.png to {}",
                o.out.display()
            );
            if let Some(t) = &truth {
                let err = crate::eval::corners::corner_errors(seg.start, seg.end, t);
                let _ = writeln!(
                    s,
                    "  corner error against truth: start {:.2} mm, end {:.2} mm",
                    err[0], err[1]
                );
                doc["truth_error_mm"] = serde_json::json!({"start": err[0], "end": err[1]});
            }
        }
        _ => {
            let _ = writeln!(s, "\nno path: {} plane(s) saved", r.planes.len());
        }
    }
    if !r.jog.is_empty() {
        doc["jog"] = serde_json::to_value(&r.jog).unwrap_or_default();
    }
    for line in sent {
        let _ = writeln!(s, "  {line}");
    }
    if let Some(p) = &o.json {
        let text =
            serde_json::to_string_pretty(&doc).map_err(|e| CliError::Usage(e.to_string()))?;
        io::write_atomic(p, text.as_bytes())?;
    }
    Ok(s)
}

fn round3(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| (v * 1000.0).round() / 1000.0)
}
