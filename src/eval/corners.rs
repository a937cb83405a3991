//! `pointpath eval corners`: the paper's Table 1 — corner-point error over repeated attempts on
//! the material scenes, both edge variants, beside the paper's figures.

use crate::edge::{edge_from_seeds, EdgeParams, Method};
use crate::io::session::Truth;
use crate::params::PreprocessConfig;
use crate::plane::{GrowParams, Grower};
use crate::scene::Scene;
use std::sync::Arc;

/// The paper's Table 1: (scene, mean mm, σ mm) of the corner points (20 tries each).
pub const PAPER: [(&str, f64, f64); 3] = [
    ("cardboard_box", 5.14, 1.24),
    ("aluminium_treated", 7.17, 1.84),
    ("aluminium_angle", 6.99, 4.44),
];

/// Distance statistics of one scene and variant.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Stats {
    pub scene: String,
    pub method: Method,
    /// Every corner distance, mm (two per successful attempt).
    pub errors_mm: Vec<f64>,
    pub failures: usize,
    /// Attempts whose segment ran backwards (counted in the errors as they are).
    pub swapped: usize,
    pub mean_mm: f64,
    pub std_mm: f64,
    /// ISO 9283 repeatability form: mean + 3σ.
    pub repeatability_mm: f64,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The corner errors of a found segment against the truth.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CornerErrors {
    /// Found start to true start, mm.
    pub start_mm: f64,
    /// Found end to true end, mm.
    pub end_mm: f64,
    /// True when the segment runs backwards (its start nearer the true end): a robot would
    /// run the seam the wrong way, so this counts as an error, and the distances above are
    /// measured start to start regardless.
    pub swapped: bool,
    /// Each found end's offset along the true edge from its true corner, mm: positive past the
    /// corner (the path runs on beyond the workpiece), negative short of it (start, end).
    pub along_mm: [f64; 2],
}

impl CornerErrors {
    /// Both distances, mm.
    pub fn both(&self) -> [f64; 2] {
        [self.start_mm, self.end_mm]
    }
}

/// Corner errors of a found segment against the truth: start against start, end against end
/// (both are ordered left to right in the image), and whether it runs backwards.
pub fn corner_errors(start: [f64; 3], end: [f64; 3], t: &Truth) -> CornerErrors {
    let straight = dist(start, t.start) + dist(end, t.end);
    let crossed = dist(start, t.end) + dist(end, t.start);
    // The true edge's unit direction, start to end (zero for a degenerate truth).
    let len = dist(t.start, t.end);
    let u: [f64; 3] = std::array::from_fn(|k| (t.end[k] - t.start[k]) / len.max(1e-12));
    let along = |p: [f64; 3], c: [f64; 3], out: f64| {
        out * (0..3).map(|k| (p[k] - c[k]) * u[k]).sum::<f64>() * 1000.0
    };
    CornerErrors {
        start_mm: dist(start, t.start) * 1000.0,
        end_mm: dist(end, t.end) * 1000.0,
        swapped: crossed < straight,
        along_mm: [along(start, t.start, -1.0), along(end, t.end, 1.0)],
    }
}

/// The seeds a pointing operator gives in a rendered teach-in: the true fingertip pixel of the
/// right hand in the last pointing frame before each fist.
pub fn truth_seeds(t: &Truth) -> Option<[(i64, i64); 2]> {
    let mut seeds = Vec::new();
    let mut last_point: Option<(i64, i64)> = None;
    let mut prev = String::new();
    for f in &t.frames {
        let Some(h) = f.hands.iter().find(|h| h.side == "right") else {
            continue;
        };
        if h.gesture == "point" {
            last_point = Some((h.tip_px[0].round() as i64, h.tip_px[1].round() as i64));
        }
        if h.gesture == "fist" && prev == "point" {
            if let Some(s) = last_point.take() {
                seeds.push(s);
            }
        }
        prev = h.gesture.clone();
    }
    (seeds.len() >= 2).then(|| [seeds[0], seeds[1]])
}

/// The two seeds of a built-in teach-in scene (see [`truth_seeds`]), from its timeline alone.
pub fn scene_seeds(scene: &Scene) -> Option<[(i64, i64); 2]> {
    let mut t = scene.truth_header();
    t.frames = (0..scene.frame_count())
        .map(|i| scene.render_truth_only(i))
        .collect();
    truth_seeds(&t)
}

/// Summary statistics of a list of errors.
pub fn stats(
    scene: &str,
    method: Method,
    errors_mm: Vec<f64>,
    failures: usize,
    swapped: usize,
) -> Stats {
    let n = errors_mm.len().max(1) as f64;
    let mean = errors_mm.iter().sum::<f64>() / n;
    let var = errors_mm.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let std = var.sqrt();
    Stats {
        scene: scene.into(),
        method,
        errors_mm,
        failures,
        swapped,
        mean_mm: mean,
        std_mm: std,
        repeatability_mm: mean + 3.0 * std,
    }
}

/// Runs `attempts` independent renders (seed = attempt) of each scene and measures both variants.
pub fn run(
    scenes: &[&str],
    attempts: usize,
    grower: Grower,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<Stats>, String> {
    let cfg = PreprocessConfig::default();
    let gp = GrowParams::default();
    let ep = EdgeParams::default();
    let mut out = Vec::new();
    let mut grower_gpu = None;
    for name in scenes {
        let mut scene = Scene::builtin(name).map_err(|e| e.to_string())?;
        let truth = scene.truth_header();
        // Seeds from the timeline (they do not depend on the noise seed).
        let seeds = scene_seeds(&scene)
            .ok_or_else(|| format!("{name}: the timeline has no two point→fist confirmations"))?;
        let k = scene.intrinsics;
        if let (Some(ctx), Grower::Parallel, None) = (gpu, grower, &grower_gpu) {
            grower_gpu = Some(
                crate::gpu::grow::GpuGrower::new(ctx.clone(), k.width, k.height)
                    .map_err(|e| e.to_string())?,
            );
        }
        let mut builder =
            crate::preprocess::NormalFrameBuilder::new(k, cfg, gpu).map_err(|e| e.to_string())?;
        let mut errs = [Vec::new(), Vec::new()];
        let mut swapped = [0usize; 2];
        let mut failures = 0;
        for a in 0..attempts {
            let nf = super::attempt_normal_frame(
                &mut scene,
                a,
                &mut builder,
                cfg.frames as usize,
                grower_gpu.as_mut(),
            )?;
            match edge_from_seeds(&nf, seeds, grower, &gp, &ep, grower_gpu.as_mut()) {
                Ok((e, _)) => {
                    for (j, m) in [Method::Paper, Method::Accurate].into_iter().enumerate() {
                        let s = e.segment(m);
                        let c = corner_errors(s.start, s.end, &truth);
                        errs[j].extend(c.both());
                        swapped[j] += c.swapped as usize;
                    }
                }
                Err(e) => {
                    progress.println(format!("{name} attempt {a}: {e}"));
                    failures += 1
                }
            }
            progress.inc(1);
        }
        for (j, m) in [Method::Paper, Method::Accurate].into_iter().enumerate() {
            out.push(stats(
                name,
                m,
                std::mem::take(&mut errs[j]),
                failures,
                swapped[j],
            ));
        }
    }
    Ok(out)
}

/// The Table 1 text: ours beside the paper's.
pub fn table(rows: &[Stats]) -> String {
    let mut s = format!(
        "{:<20} {:<9} {:>6} {:>9} {:>8} {:>10} {:>9} {:>8} | {:>10} {:>8} {:>10}\n",
        "scene",
        "method",
        "n",
        "mean mm",
        "σ mm",
        "mean+3σ",
        "failures",
        "swapped",
        "paper mean",
        "paper σ",
        "paper m+3σ"
    );
    for r in rows {
        let p = PAPER.iter().find(|p| p.0 == r.scene);
        let (pm, ps) = p.map(|p| (p.1, p.2)).unwrap_or((f64::NAN, f64::NAN));
        s += &format!(
            "{:<20} {:<9} {:>6} {:>9.2} {:>8.2} {:>10.2} {:>9} {:>8} | {:>10.2} {:>8.2} {:>10.2}\n",
            r.scene,
            format!("{:?}", r.method).to_lowercase(),
            r.errors_mm.len(),
            r.mean_mm,
            r.std_mm,
            r.repeatability_mm,
            r.failures,
            r.swapped,
            pm,
            ps,
            pm + 3.0 * ps
        );
    }
    s
}

/// The corner errors as a strip plot (PNG bytes): a row per scene and variant, the mean,
/// mean + 3σ and the paper's mean as marks.
pub fn plot(rows: &[Stats]) -> Result<Vec<u8>, String> {
    use crate::viz::plot::{strip_plot, StripPlot, StripRow};
    let x_max = rows
        .iter()
        .flat_map(|r| r.errors_mm.iter().copied().chain([r.repeatability_mm]))
        .chain(PAPER.iter().map(|p| p.1 + 3.0 * p.2))
        .filter(|v| v.is_finite())
        .fold(10.0f64, f64::max)
        .min(60.0);
    strip_plot(&StripPlot {
        title: "Corner-point error per attempt (the paper's Table 1)".into(),
        x_desc: "corner distance from truth (mm)".into(),
        series: vec!["accurate variant".into(), "paper variant".into()],
        marks: vec!["mean".into(), "mean + 3σ".into(), "paper's mean".into()],
        x_max,
        rows: rows
            .iter()
            .map(|s| StripRow {
                label: format!("{} ({:?})", s.scene, s.method).to_lowercase(),
                series: (s.method == Method::Paper) as usize,
                values: s.errors_mm.clone(),
                marks: [(0, s.mean_mm), (1, s.repeatability_mm)]
                    .into_iter()
                    .chain(PAPER.iter().find(|p| p.0 == s.scene).map(|p| (2, p.1)))
                    .collect(),
            })
            .collect(),
    })
}

/// The corner errors of a teach-in's accurate segment against the truth.
pub fn teach_errors(r: &crate::teach::run::TeachResult, t: &Truth) -> Option<CornerErrors> {
    let s = r.edge.as_ref()?.segment(Method::Accurate);
    Some(corner_errors(s.start, s.end, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A found segment 3 mm short at its start and 5 mm long at its end, each also 4 mm off the
    /// line: distances 5 and √41 mm, offsets along −3 and +5 mm.
    #[test]
    fn the_ends_offsets_along_the_edge_are_signed_past_and_short() {
        let t = Truth {
            planes: vec![],
            start: [0.0, 0.0, 1.0],
            end: [0.4, 0.0, 1.0],
            frames: vec![],
            seam: None,
        };
        let c = corner_errors([0.003, 0.004, 1.0], [0.405, 0.0, 1.004], &t);
        assert!((c.start_mm - 5.0).abs() < 1e-9 && (c.end_mm - 41f64.sqrt()).abs() < 1e-9);
        assert!((c.along_mm[0] + 3.0).abs() < 1e-9, "{:?}", c.along_mm);
        assert!((c.along_mm[1] - 5.0).abs() < 1e-9, "{:?}", c.along_mm);
        assert!(!c.swapped);
    }
}
