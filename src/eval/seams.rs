//! `eval seams`: seams of several edges on rendered scenes with truth, over independent noise
//! per attempt: every corner's error (mean, mean + 3σ), the taught polyline's Hausdorff
//! distance from the true one, and whether it closes when it should. The seeds are deep inside
//! each true face (as a clean render shows it), so this measures planes, edges and corners, not
//! the pointing (`eval hand` and `eval teach` measure that).

use crate::edge::EdgeParams;
use crate::params::PreprocessConfig;
use crate::plane::{grow_with_retry, GrowParams, Grower};
use crate::scene::Scene;
use crate::seam::{edge_faces, from_edge_results, Seam};
use serde::Serialize;
use std::sync::Arc;

/// The figures of one scene.
#[derive(Clone, Debug, Serialize)]
pub struct SeamStats {
    pub scene: String,
    pub attempts: usize,
    pub failures: usize,
    /// Per corner of the true seam (in order): errors over the attempts, mm.
    pub corner_errors_mm: Vec<Vec<f64>>,
    /// Over every corner and attempt: mean and mean + 3σ, mm.
    pub mean_mm: f64,
    pub mean3s_mm: f64,
    /// The worst corner's mean + 3σ, mm.
    pub worst_corner_mean3s_mm: f64,
    /// Hausdorff distance of each attempt's polyline from the true one, mm.
    pub hausdorff_mm: Vec<f64>,
    /// Per attempt, the largest Hausdorff distance of an outline edge (its stretch of the
    /// polyline, corner to corner) from the true one, mm; empty when the seam has none.
    pub outline_hausdorff_mm: Vec<f64>,
    /// Engine time to grow every face, find every edge and build the seam, per attempt: an
    /// upper bound on the work after the last confirm, which only adds one face. ms.
    pub seam_ms: Vec<f64>,
    /// Attempts whose seam closed, and whether the true one does.
    pub closed: usize,
    pub should_close: bool,
}

fn mean_3s(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, m + 3.0 * var.sqrt())
}

/// The seam taught from `seeds` (one per face, in order) on the normal frame of the scene's
/// first frames.
pub fn teach(
    nf: &crate::plane::NormalFrame,
    seeds: &[(i64, i64)],
    mode: crate::seam::SeamMode,
    gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<Seam, String> {
    let (gp, ep) = (GrowParams::default(), EdgeParams::default());
    let mut gpu = gpu;
    // Onto the most planar valid patch nearby, as the teach loop does (dropouts on metal).
    let seeds: Vec<(i64, i64)> = seeds
        .iter()
        .map(|&s| {
            crate::teach::seed::snap(
                nf,
                s,
                crate::teach::run::SNAP_RADIUS_PX,
                gp.seed_patch as i64,
            )
        })
        .collect();
    let regions = seeds
        .iter()
        .map(|&s| {
            grow_with_retry(
                nf,
                s,
                Grower::Parallel,
                &gp,
                ep.retry_relax,
                gpu.as_deref_mut(),
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let found = (0..seeds.len() - 1)
        .map(|i| {
            let faces = edge_faces(mode, i);
            crate::seam::teach_edge(
                nf,
                &regions[faces[0]],
                &regions[faces[1]],
                seeds[faces[1]],
                &ep,
                &crate::edge::outline::OutlineParams::default(),
            )
            .map_err(|e| format!("edge {i} (faces {faces:?}): {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<&crate::seam::Taught> = found.iter().collect();
    from_edge_results(mode, &refs).ok_or_else(|| "no edges".into())
}

/// A built-in scene by spec `NAME[/MATERIAL][@SENSOR]`: the workpiece in a material preset
/// ([`crate::scene::config::Material::presets`]) and the sensor model replaced
/// ([`crate::scene::config::SensorModel`], by its scene-file name).
pub fn scene_variant(spec: &str) -> Result<Scene, String> {
    let (rest, sensor) = match spec.split_once('@') {
        Some((a, b)) => (a, Some(b)),
        None => (spec, None),
    };
    let (name, material) = match rest.split_once('/') {
        Some((a, b)) => (a, Some(b)),
        None => (rest, None),
    };
    let base = Scene::builtin(name).map_err(|e| e.to_string())?;
    if material.is_none() && sensor.is_none() {
        return Ok(base);
    }
    let mut cfg = base.cfg.clone();
    if let Some(m) = material {
        cfg = cfg.with_workpiece_material(m)?;
    }
    if let Some(sm) = sensor {
        cfg.noise.model = crate::scene::config::SensorModel::ALL
            .into_iter()
            .find(|x| x.name() == sm)
            .ok_or_else(|| {
                format!(
                    "no sensor model '{sm}' (models: {})",
                    crate::scene::config::SensorModel::ALL
                        .map(|x| x.name())
                        .join(", ")
                )
            })?;
        cfg.name = format!("{}@{sm}", cfg.name);
    }
    Scene::from_config(cfg, std::path::Path::new(&format!("scenes/{name}.toml")))
        .map_err(|e| e.to_string())
}

/// Runs `attempts` renders (noise seed 1000 + attempt) of each scene (a spec of
/// [`scene_variant`]).
pub fn run(
    scenes: &[&str],
    attempts: usize,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<SeamStats>, String> {
    let cfg = PreprocessConfig::default();
    let mut out = Vec::new();
    for name in scenes {
        let mut scene = scene_variant(name)?;
        let truth = scene.true_seam().ok_or_else(|| {
            format!("{name}: not a seam scene (it needs three or more teach faces)")
        })?;
        let mode = scene.cfg.seam.unwrap_or_default();
        let clean = scene.render(0).clean_m;
        let seeds = scene
            .cfg
            .teach_faces
            .clone()
            .iter()
            .map(|f| {
                scene
                    .teach_seed(f, &clean)
                    .ok_or_else(|| format!("{name}: face {f} is not in view"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let k = scene.intrinsics;
        let mut grower = match gpu {
            Some(c) => Some(
                crate::gpu::grow::GpuGrower::new(c.clone(), k.width, k.height)
                    .map_err(|e| e.to_string())?,
            ),
            None => None,
        };
        let mut builder =
            crate::preprocess::NormalFrameBuilder::new(k, cfg, gpu).map_err(|e| e.to_string())?;
        let want = truth.points();
        let mut per_corner = vec![Vec::new(); want.len()];
        let (mut hd, mut failures, mut closed, mut seam_ms) = (Vec::new(), 0, 0, Vec::new());
        let mut ohd = Vec::new();
        for a in 0..attempts {
            let nf = super::attempt_normal_frame(
                &mut scene,
                a,
                &mut builder,
                cfg.frames as usize,
                grower.as_mut(),
            )?;
            let t0 = std::time::Instant::now();
            let taught = teach(&nf, &seeds, mode, grower.as_mut());
            seam_ms.push(t0.elapsed().as_secs_f64() * 1000.0);
            match taught {
                Ok(s) => {
                    let got = s.points();
                    if got.len() == want.len() {
                        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                            let d = ((g[0] - w[0]).powi(2)
                                + (g[1] - w[1]).powi(2)
                                + (g[2] - w[2]).powi(2))
                            .sqrt();
                            per_corner[i].push(d * 1000.0);
                        }
                        hd.push(crate::seam::hausdorff(&got, &want) * 1000.0);
                        // Segment k of the polyline is edge k (open or closed).
                        let outl = s
                            .edges
                            .iter()
                            .enumerate()
                            .filter(|(_, e)| e.kind == crate::seam::EdgeKind::Outline)
                            .map(|(k, _)| {
                                crate::seam::hausdorff(&got[k..k + 2], &want[k..k + 2]) * 1000.0
                            })
                            .fold(f64::NAN, f64::max);
                        if !outl.is_nan() {
                            ohd.push(outl);
                        }
                        closed += s.closed as usize;
                    } else {
                        let msg = format!(
                            "{name} attempt {a}: {} corners, the truth has {}",
                            got.len(),
                            want.len()
                        );
                        progress.suspend(|| eprintln!("{msg}"));
                        failures += 1;
                    }
                }
                Err(e) => {
                    progress.suspend(|| eprintln!("{name} attempt {a}: {e}"));
                    failures += 1;
                }
            }
            progress.inc(1);
        }
        // A closed seam's first and last corner are one point: count it once.
        if truth.closed {
            per_corner.pop();
        }
        let all: Vec<f64> = per_corner.iter().flatten().copied().collect();
        let (mean, mean3s) = mean_3s(&all);
        let worst = per_corner.iter().map(|c| mean_3s(c).1).fold(0.0, f64::max);
        out.push(SeamStats {
            scene: name.to_string(),
            attempts,
            failures,
            corner_errors_mm: per_corner,
            mean_mm: mean,
            mean3s_mm: mean3s,
            worst_corner_mean3s_mm: worst,
            hausdorff_mm: hd,
            outline_hausdorff_mm: ohd,
            seam_ms,
            closed,
            should_close: truth.closed,
        });
    }
    Ok(out)
}

/// The table: one row per scene.
pub fn table(rows: &[SeamStats]) -> String {
    let mean_max = |v: &[f64]| {
        if v.is_empty() {
            "—".to_string()
        } else {
            format!(
                "{:.2} / {:.2}",
                v.iter().sum::<f64>() / v.len() as f64,
                v.iter().copied().fold(0.0, f64::max)
            )
        }
    };
    let mut s = format!(
        "{:<36} {:>8} {:>6} {:>10} {:>12} {:>13} {:>13} {:>13} {:>9} {:>8}\n",
        "scene",
        "attempts",
        "failed",
        "corner mm",
        "corner m+3σ",
        "worst corner",
        "hausdorff mm",
        "outline mm",
        "closed",
        "seam ms"
    );
    for r in rows {
        s += &format!(
            "{:<36} {:>8} {:>6} {:>10.2} {:>12.2} {:>13.2} {:>13} {:>13} {:>4}/{:<4} {:>8.0}\n",
            r.scene,
            r.attempts,
            r.failures,
            r.mean_mm,
            r.mean3s_mm,
            r.worst_corner_mean3s_mm,
            mean_max(&r.hausdorff_mm),
            mean_max(&r.outline_hausdorff_mm),
            r.closed,
            if r.should_close {
                r.attempts - r.failures
            } else {
                0
            },
            {
                let mut t = r.seam_ms.clone();
                t.sort_by(f64::total_cmp);
                t.get(t.len() / 2).copied().unwrap_or(0.0)
            }
        );
    }
    s + "corner: every corner over every attempt; worst corner: the largest per-corner mean + 3σ; hausdorff: the polyline's, mean / max over attempts; outline: the worst outline edge's Hausdorff (corner to corner), mean / max; closed: attempts that closed / that should; seam ms: median engine time for all faces and edges (the work after the last confirm is one face of it)\n"
}
