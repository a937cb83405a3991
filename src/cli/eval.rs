//! `pointpath bench` and `eval corners | edges | hand`.

use super::{in_file, open_scene, progress, CliError};
use crate::gpu::Backend;
use crate::io;
use crate::io::Outputs;
use crate::plane::Grower;
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

/// Writes an evaluation's JSON document and plot, both or neither (staged, so a failure leaves
/// no half of them), and notes the plot in `out`.
pub(super) fn write_outputs(
    out: &mut String,
    json: Option<(&Path, serde_json::Result<String>)>,
    plot: Option<(&Path, &dyn Fn() -> Result<Vec<u8>, String>)>,
) -> Result<(), CliError> {
    let mut o = Outputs::new();
    if let Some((p, text)) = json {
        let text = text.map_err(|e| in_file(p, e))?;
        o.file(p, text.as_bytes())?;
    }
    if let Some((p, draw)) = plot {
        let png = draw().map_err(|e| in_file(p, e))?;
        o.file(p, &png)?;
        let _ = writeln!(out, "\nplot: {}", p.display());
    }
    o.commit()?;
    Ok(())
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
    let mut text = text;
    let doc = json.map(|p| (p, serde_json::to_string_pretty(&rows)));
    write_outputs(&mut text, doc, None)?;
    Ok(text)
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
    let doc = json.map(|p| (p, serde_json::to_string_pretty(&rows)));
    let draw = || corners::plot(&rows);
    write_outputs(&mut out, doc, plot.map(|p| (p, &draw as &dyn Fn() -> _)))?;
    Ok(out)
}

/// `pointpath eval hand`.
pub fn eval_hand(
    scenes: &[String],
    randomize: Option<(u64, usize)>,
    frames: Option<usize>,
    json: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    let (names, loaded): (Vec<String>, Vec<Scene>) = match randomize {
        Some((seed, n)) => {
            let v: Vec<Scene> = (seed..seed + n as u64)
                .map(super::random_scene)
                .collect::<Result<_, _>>()?;
            (
                vec![format!("randomized seeds {seed}–{}", seed + n as u64 - 1)],
                v,
            )
        }
        None => {
            let names: Vec<String> = if scenes.is_empty() {
                vec!["gestures".into()]
            } else {
                scenes.to_vec()
            };
            let v = names
                .iter()
                .map(|n| open_scene(n))
                .collect::<Result<_, _>>()?;
            (names, v)
        }
    };
    let total: usize = loaded
        .iter()
        .map(|s| frames.unwrap_or(usize::MAX).min(s.frame_count()))
        .sum();
    let bar = progress(total as u64, show, "frames");
    let e = crate::eval::hand::run(&loaded, &crate::hand::HandParams::default(), frames, &bar);
    bar.finish_and_clear();
    let mut out = format!(
        "scenes: {}\n{}",
        names.join(", "),
        crate::eval::hand::report(&e)
    );
    let doc = json.map(|p| (p, serde_json::to_string_pretty(&e)));
    write_outputs(&mut out, doc, None)?;
    Ok(out)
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
    let doc = json.map(|p| {
        let d = serde_json::json!({"summary": edges::summarize(&results), "cases": results});
        (p, serde_json::to_string_pretty(&d))
    });
    write_outputs(&mut out, doc, None)?;
    Ok(out)
}

/// `pointpath eval teach`: randomized teach-ins.
pub fn eval_teach(
    scenes: usize,
    seed: u64,
    backend: Backend,
    json: Option<&Path>,
    plot: Option<&Path>,
    show: bool,
) -> Result<String, CliError> {
    use crate::eval::teach;
    for p in json.iter().chain(plot.iter()) {
        io::output::check_file(p)?;
    }
    let ctx = crate::gpu::select(backend)?;
    let bar = progress(scenes as u64, show, "teach-ins");
    let t0 = std::time::Instant::now();
    let cases = teach::run(seed, scenes, ctx.as_ref(), &bar).map_err(CliError::Usage)?;
    bar.finish_and_clear();
    let mut out = format!(
        "Randomized teach-ins, seeds {seed}–{} ({}), on {}, {:.0} s; success: both corners within {} mm\n\n",
        seed + scenes as u64 - 1,
        if seed >= 10_000 { "held out" } else { "tuning range" },
        ctx.as_ref().map(|c| c.info.name.clone()).unwrap_or_else(|| "cpu".into()),
        t0.elapsed().as_secs_f64(),
        teach::SUCCESS_MM
    );
    out += &teach::table(&cases);
    let doc = json.map(|p| {
        let d = serde_json::json!({"rows": teach::rows(&cases), "cases": cases});
        (p, serde_json::to_string_pretty(&d))
    });
    let draw = || teach::plot(&cases);
    write_outputs(&mut out, doc, plot.map(|p| (p, &draw as &dyn Fn() -> _)))?;
    Ok(out)
}
