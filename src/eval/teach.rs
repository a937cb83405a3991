//! `pointpath eval teach`: randomized teach-ins end to end (see `scene::random`). Each seed's
//! scene is rendered and taught exactly as `pointpath teach` would; the truth is read only to
//! score the result. A teach-in succeeds when its path exists, runs the right way and both
//! corners are within [`SUCCESS_MM`] of the true ones; every failure is put down to one cause.

use super::corners::{corner_errors, CornerErrors};
use crate::edge::Method;
use crate::scene::random::{generate, RandomScene};
use crate::scene::record::SceneSource;
use crate::scene::Scene;
use crate::teach::run::{run_source, TeachOptions, TeachResult};
use serde::Serialize;
use std::sync::Arc;

/// A teach-in succeeds when both corners are within this distance of the truth, mm.
pub const SUCCESS_MM: f64 = 10.0;

/// What became of one teach-in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Success,
    /// The gate never let input count.
    GateNeverOpen,
    /// Fewer than two confirmations were read (no point → fist, or it paused at the time).
    NoGesture,
    /// A confirmation's seed fell outside the image, on an invalid pixel or a sparse patch.
    SeedInvalid,
    /// Both planes were saved, but the edge or the path was rejected.
    EdgeRejected,
    /// A saved plane is none of the faces taught (more than 10° or 2 cm off the nearest).
    WrongPlane,
    /// The path exists on the right planes, but a corner is off by more than [`SUCCESS_MM`] or
    /// the segment runs backwards.
    Inaccurate,
}

impl Outcome {
    pub const ALL: [Outcome; 7] = [
        Outcome::Success,
        Outcome::GateNeverOpen,
        Outcome::NoGesture,
        Outcome::SeedInvalid,
        Outcome::EdgeRejected,
        Outcome::WrongPlane,
        Outcome::Inaccurate,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::GateNeverOpen => "gate never open",
            Outcome::NoGesture => "no gesture",
            Outcome::SeedInvalid => "seed on an invalid pixel",
            Outcome::EdgeRejected => "edge rejected",
            Outcome::WrongPlane => "wrong plane",
            Outcome::Inaccurate => "inaccurate corners",
        }
    }
}

/// One teach-in's result.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    pub seed: u64,
    pub sensor: &'static str,
    pub style: &'static str,
    pub placement: crate::scene::random::Placement,
    pub left_handed: bool,
    pub concave: bool,
    pub raised_from_start: bool,
    pub outcome: Outcome,
    /// Corner errors (start, end) when an edge was found, mm.
    pub errors_mm: Option<[f64; 2]>,
    /// Each end's offset along the true edge (start, end), mm: positive past the true corner,
    /// negative short of it ([`super::corners::CornerErrors::along_mm`]).
    pub along_mm: Option<[f64; 2]>,
    /// The last error event's message, for failures.
    pub detail: Option<String>,
}

/// Scores a finished teach-in against the scene's truth: the outcome, the accurate segment's
/// corner errors where an edge was found, and the last error's message.
pub fn score(r: &TeachResult, scene: &Scene) -> (Outcome, Option<CornerErrors>, Option<String>) {
    let truth = scene.truth_header();
    let last_error = r
        .events
        .iter()
        .rev()
        .find(|e| e.kind == "error")
        .map(|e| e.detail["message"].as_str().unwrap_or("").to_string());
    let errors = r.edge.as_ref().map(|e| {
        let s = e.segment(Method::Accurate);
        corner_errors(s.start, s.end, &truth)
    });
    let saved = r.planes.len();
    if !r.events.iter().any(|e| e.kind == "resumed") {
        return (Outcome::GateNeverOpen, None, last_error);
    }
    let seed_msg = |m: &str| m.contains("seed") && !m.contains("same plane");
    if r.path.is_none() {
        let outcome = match &last_error {
            Some(m) if seed_msg(m) => Outcome::SeedInvalid,
            // Parallel faces drop both (`teach::run`): an edge refused, however few are left.
            Some(m) if m.contains("nearly parallel") => Outcome::EdgeRejected,
            Some(_) if saved + 1 >= 2 || r.edge.is_some() => Outcome::EdgeRejected,
            Some(m) if m.contains("plane") || m.contains("region") => Outcome::SeedInvalid,
            _ => Outcome::NoGesture,
        };
        return (outcome, errors, last_error);
    }
    // Each saved plane against the true faces: a right plane is one of them (a first face
    // that gave way to its pointing's other candidate is saved after the face beside it, so
    // the order need not be the truth's; the path's direction is scored by the corners).
    for p in &r.planes {
        let (angle, off) = truth
            .planes
            .iter()
            .map(|t| {
                let dot: f64 = (0..3).map(|k| p.normal[k] * t.normal[k]).sum();
                let angle = dot.abs().min(1.0).acos().to_degrees();
                // The true corners lie on the true plane; a right plane passes near them.
                let off = [truth.start, truth.end]
                    .iter()
                    .map(|c| (0..3).map(|k| p.normal[k] * c[k]).sum::<f64>() + p.d)
                    .fold(0.0f64, |a, b| a.max(b.abs()));
                (angle, off)
            })
            .min_by(|a, b| (a.0 / 10.0 + a.1 / 0.02).total_cmp(&(b.0 / 10.0 + b.1 / 0.02)))
            .unwrap_or((90.0, f64::INFINITY));
        if angle > 10.0 || off > 0.02 {
            return (
                Outcome::WrongPlane,
                errors,
                Some(format!(
                    "a saved plane is {angle:.1}° and {:.0} mm off the nearest true face",
                    off * 1000.0
                )),
            );
        }
    }
    let c = errors.expect("a path has an edge");
    if c.swapped || c.start_mm > SUCCESS_MM || c.end_mm > SUCCESS_MM {
        return (Outcome::Inaccurate, Some(c), None);
    }
    (Outcome::Success, Some(c), None)
}

/// Teaches the randomized scene of `seed` and scores it.
pub fn run_one(seed: u64, gpu: Option<&Arc<crate::gpu::GpuContext>>) -> Result<Case, String> {
    run_one_with_result(seed, gpu).map(|(c, _)| c)
}

/// [`run_one`], with the teach-in's own result (its events, planes and path) beside the case.
pub fn run_one_with_result(
    seed: u64,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
) -> Result<(Case, TeachResult), String> {
    let rs: RandomScene = generate(seed);
    let mut scene = Scene::from_config(rs.cfg.clone(), std::path::Path::new("random"))
        .map_err(|e| e.to_string())?;
    let mut src = SceneSource::new(&mut scene);
    let (r, stopped) = run_source(
        &mut src,
        TeachOptions::default(),
        false,
        gpu.cloned(),
        &indicatif::ProgressBar::hidden(),
        None,
    )
    .map_err(|e| e.to_string())?;
    if let Some(e) = stopped {
        return Err(format!("seed {seed}: {e}"));
    }
    let (outcome, errors, detail) = score(&r, &scene);
    let (errors_mm, along_mm) = (errors.map(|c| c.both()), errors.map(|c| c.along_mm));
    let case = Case {
        seed,
        sensor: rs.sensor.name(),
        style: rs.style_name(),
        placement: rs.placement,
        left_handed: rs.left_handed,
        concave: rs.concave,
        raised_from_start: rs.raised_from_start,
        outcome,
        errors_mm,
        along_mm,
        detail,
    };
    Ok((case, r))
}

/// Runs `n` seeds from `first`.
pub fn run(
    first: u64,
    n: usize,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<Case>, String> {
    let mut out = Vec::with_capacity(n);
    for s in first..first + n as u64 {
        crate::interrupt::check().map_err(|e| e.to_string())?;
        out.push(run_one(s, gpu)?);
        progress.inc(1);
    }
    Ok(out)
}

/// Success rate and corner statistics of a group of cases.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub group: String,
    pub cases: usize,
    pub successes: usize,
    pub rate: f64,
    /// Over the successes' corners, mm.
    pub mean_mm: f64,
    pub mean_3sigma_mm: f64,
    pub p95_mm: f64,
    /// The successes' ends' mean offset along the true edge, mm: positive where the paths run
    /// on past the true corners, negative where they stop short (a bias the errors above hide).
    pub along_mean_mm: f64,
    /// Failures by cause, in [`Outcome::ALL`] order (success excluded).
    pub failures: Vec<(String, usize)>,
}

fn row(group: String, cases: &[&Case]) -> Row {
    let succ: Vec<&Case> = cases
        .iter()
        .copied()
        .filter(|c| c.outcome == Outcome::Success)
        .collect();
    let ok: Vec<f64> = succ
        .iter()
        .flat_map(|c| c.errors_mm.unwrap_or([f64::NAN; 2]))
        .collect();
    let n = ok.len().max(1) as f64;
    let mean = ok.iter().sum::<f64>() / n;
    let var = ok.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let mut sorted = ok.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let p95 = if sorted.is_empty() {
        f64::NAN
    } else {
        sorted[((sorted.len() - 1) as f64 * 0.95).round() as usize]
    };
    let successes = succ.len();
    let along: Vec<f64> = succ
        .iter()
        .flat_map(|c| c.along_mm.unwrap_or([f64::NAN; 2]))
        .collect();
    Row {
        group,
        cases: cases.len(),
        successes,
        rate: successes as f64 / cases.len().max(1) as f64,
        mean_mm: if ok.is_empty() { f64::NAN } else { mean },
        mean_3sigma_mm: if ok.is_empty() {
            f64::NAN
        } else {
            mean + 3.0 * var.sqrt()
        },
        p95_mm: p95,
        along_mean_mm: if along.is_empty() {
            f64::NAN
        } else {
            along.iter().sum::<f64>() / along.len() as f64
        },
        failures: Outcome::ALL[1..]
            .iter()
            .map(|o| {
                (
                    o.name().to_string(),
                    cases.iter().filter(|c| c.outcome == *o).count(),
                )
            })
            .collect(),
    }
}

/// The rows: all cases, then one per pointing style, sensor model, placement and handedness.
pub fn rows(cases: &[Case]) -> Vec<Row> {
    let all: Vec<&Case> = cases.iter().collect();
    let mut out = vec![row("all".into(), &all)];
    let mut group = |name: String, f: &dyn Fn(&Case) -> bool| {
        let g: Vec<&Case> = cases.iter().filter(|c| f(c)).collect();
        if !g.is_empty() {
            out.push(row(name, &g));
        }
    };
    for st in ["touch", "hover", "mixed"] {
        group(format!("pointing {st}"), &|c| c.style == st);
    }
    for m in crate::scene::config::SensorModel::ALL {
        group(format!("sensor {}", m.name()), &|c| c.sensor == m.name());
    }
    group("operator behind".into(), &|c| {
        c.placement == crate::scene::random::Placement::Behind
    });
    group("operator beside".into(), &|c| {
        c.placement == crate::scene::random::Placement::Beside
    });
    group("left-handed".into(), &|c| c.left_handed);
    group("concave edge".into(), &|c| c.concave);
    group("hands raised from the start".into(), &|c| {
        c.raised_from_start
    });
    out
}

/// The table of [`rows`] and the failure causes.
pub fn table(cases: &[Case]) -> String {
    let rs = rows(cases);
    let mut s = format!(
        "{:<30} {:>6} {:>9} {:>9} {:>10} {:>8} {:>12}\n",
        "group", "cases", "success", "mean mm", "mean+3σ", "p95 mm", "ends along"
    );
    for r in &rs {
        s += &format!(
            "{:<30} {:>6} {:>8.1}% {:>9.2} {:>10.2} {:>8.2} {:>+12.2}\n",
            r.group,
            r.cases,
            100.0 * r.rate,
            r.mean_mm,
            r.mean_3sigma_mm,
            r.p95_mm,
            r.along_mean_mm
        );
    }
    s += "\nfailures by cause (all cases):\n";
    for (name, n) in &rs[0].failures {
        if *n > 0 {
            s += &format!("  {name:<28} {n}\n");
        }
    }
    let failed: Vec<&Case> = cases
        .iter()
        .filter(|c| c.outcome != Outcome::Success)
        .collect();
    for c in failed.iter().take(40) {
        s += &format!(
            "  seed {:>6}: {:<24} {} {} {}{}\n",
            c.seed,
            c.outcome.name(),
            c.sensor,
            c.style,
            c.errors_mm
                .map(|e| format!("corners {:.1}/{:.1} mm ", e[0], e[1]))
                .unwrap_or_default(),
            c.detail.as_deref().unwrap_or("")
        );
    }
    s
}

/// A strip plot of the successes' corner errors per sensor model and pointing style, with the
/// success rate in each row's label.
pub fn plot(cases: &[Case]) -> Result<Vec<u8>, String> {
    use crate::viz::plot::{strip_plot, StripPlot, StripRow};
    let rs = rows(cases);
    let rows_out: Vec<StripRow> = rs
        .iter()
        .filter(|r| {
            r.group.starts_with("sensor") || r.group.starts_with("pointing") || r.group == "all"
        })
        .map(|r| {
            let f: Box<dyn Fn(&Case) -> bool> = if r.group == "all" {
                Box::new(|_| true)
            } else if let Some(st) = r.group.strip_prefix("pointing ") {
                let st = st.to_string();
                Box::new(move |c: &Case| c.style == st)
            } else {
                let m = r.group.trim_start_matches("sensor ").to_string();
                Box::new(move |c: &Case| c.sensor == m)
            };
            StripRow {
                label: format!("{} ({:.0} % of {})", r.group, 100.0 * r.rate, r.cases),
                series: 0,
                values: cases
                    .iter()
                    .filter(|c| c.outcome == Outcome::Success && f(c))
                    .flat_map(|c| c.errors_mm.unwrap_or([f64::NAN; 2]))
                    .collect(),
                marks: vec![(0, r.mean_mm), (1, r.mean_3sigma_mm)],
            }
        })
        .collect();
    strip_plot(&StripPlot {
        title: "Randomized teach-ins: corner error of the successful ones".into(),
        x_desc: "corner distance from truth (mm)".into(),
        series: vec!["corner (success)".into()],
        marks: vec!["mean".into(), "mean + 3σ".into()],
        x_max: SUCCESS_MM,
        rows: rows_out,
    })
}
