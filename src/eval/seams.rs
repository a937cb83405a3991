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

/// How a taught seam compares with the true one.
#[derive(Clone, Debug, Serialize)]
pub struct SeamScore {
    /// Each true corner's error in order, mm (a closed seam's repeated first corner once).
    pub corner_errors_mm: Vec<f64>,
    /// The polyline's Hausdorff distance from the true one, mm.
    pub hausdorff_mm: f64,
    /// The largest Hausdorff distance of an outline edge's stretch (corner to corner) from the
    /// true one, mm; `None` without outline edges.
    pub outline_hausdorff_mm: Option<f64>,
    pub closed: bool,
    pub should_close: bool,
}

fn distinct_corners(points: usize, closed: bool) -> usize {
    points - usize::from(closed && points > 0)
}

/// Scores `got` against the true seam's corner points `want` (closed or not); an error when
/// the corner counts differ.
pub fn score(got: &Seam, want: &[[f64; 3]], should_close: bool) -> Result<SeamScore, String> {
    let pts = got.points();
    if pts.len() != want.len() {
        return Err(format!(
            "{} corners, the truth has {}",
            pts.len(),
            want.len()
        ));
    }
    let mm = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt() * 1000.0
    };
    let corner_errors_mm = pts
        .iter()
        .zip(want)
        .take(distinct_corners(want.len(), should_close))
        .map(|(g, w)| mm(*g, *w))
        .collect();
    // Segment k of the polyline is edge k (open or closed).
    let outline = got
        .edges
        .iter()
        .enumerate()
        .filter(|(_, e)| e.kind == crate::seam::EdgeKind::Outline)
        .map(|(k, _)| crate::seam::hausdorff(&pts[k..k + 2], &want[k..k + 2]) * 1000.0)
        .fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.max(h))));
    Ok(SeamScore {
        corner_errors_mm,
        hausdorff_mm: crate::seam::hausdorff(&pts, want) * 1000.0,
        outline_hausdorff_mm: outline,
        closed: got.closed,
        should_close,
    })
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

/// The scene of spec `name` and its true seam; an error when it has none.
fn seam_scene(name: &str) -> Result<(Scene, Seam), String> {
    let scene = crate::scene::record::variant(name).map_err(|e| e.to_string())?;
    let truth = scene
        .true_seam()
        .ok_or_else(|| format!("{name}: not a seam scene (it needs three or more teach faces)"))?;
    Ok((scene, truth))
}

/// Runs `attempts` renders (noise seed 1000 + attempt) of each scene (a spec of
/// [`crate::scene::record::variant`]).
pub fn run(
    scenes: &[&str],
    attempts: usize,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<SeamStats>, String> {
    let cfg = PreprocessConfig::default();
    let mut out = Vec::new();
    for name in scenes {
        let (mut scene, truth) = seam_scene(name)?;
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
        let mut acc = Acc::new(name, attempts, &truth);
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
            acc.seam_ms.push(t0.elapsed().as_secs_f64() * 1000.0);
            acc.add(
                a,
                taught.and_then(|s| score(&s, &want, truth.closed)),
                progress,
            );
            progress.inc(1);
        }
        out.push(acc.stats());
    }
    Ok(out)
}

/// Gathers the scores of a scene's attempts into its [`SeamStats`].
struct Acc {
    name: String,
    attempts: usize,
    should_close: bool,
    per_corner: Vec<Vec<f64>>,
    hausdorff: Vec<f64>,
    outline: Vec<f64>,
    seam_ms: Vec<f64>,
    closed: usize,
    failures: usize,
}

impl Acc {
    fn new(name: &str, attempts: usize, truth: &Seam) -> Acc {
        Acc {
            name: name.to_string(),
            attempts,
            should_close: truth.closed,
            per_corner: vec![Vec::new(); distinct_corners(truth.corners.len(), truth.closed)],
            hausdorff: Vec::new(),
            outline: Vec::new(),
            seam_ms: Vec::new(),
            closed: 0,
            failures: 0,
        }
    }

    /// One attempt's score, or why it failed (printed above the progress bar).
    fn add(&mut self, a: usize, r: Result<SeamScore, String>, progress: &indicatif::ProgressBar) {
        match r {
            Ok(sc) => {
                for (i, e) in sc.corner_errors_mm.iter().enumerate() {
                    self.per_corner[i].push(*e);
                }
                self.hausdorff.push(sc.hausdorff_mm);
                self.outline.extend(sc.outline_hausdorff_mm);
                self.closed += sc.closed as usize;
            }
            Err(msg) => {
                progress.suspend(|| eprintln!("{} attempt {a}: {msg}", self.name));
                self.failures += 1;
            }
        }
    }

    fn stats(self) -> SeamStats {
        let all: Vec<f64> = self.per_corner.iter().flatten().copied().collect();
        let (mean, mean3s) = mean_3s(&all);
        let worst = self
            .per_corner
            .iter()
            .map(|c| mean_3s(c).1)
            .fold(0.0, f64::max);
        SeamStats {
            scene: self.name,
            attempts: self.attempts,
            failures: self.failures,
            corner_errors_mm: self.per_corner,
            mean_mm: mean,
            mean3s_mm: mean3s,
            worst_corner_mean3s_mm: worst,
            hausdorff_mm: self.hausdorff,
            outline_hausdorff_mm: self.outline,
            seam_ms: self.seam_ms,
            closed: self.closed,
            should_close: self.should_close,
        }
    }
}

/// Like [`run`], but taught end to end by pointing: each attempt (noise seed 1000 + attempt)
/// runs the scene's whole operator timeline through the teach loop, gestures, safety gate and
/// pointing ray included, in the scene's seam mode. `seam_ms` is the engine time of the frame
/// that took the last confirm (its face, edge and the whole seam).
pub fn run_pointing(
    scenes: &[&str],
    attempts: usize,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<SeamStats>, String> {
    let mut out = Vec::new();
    for name in scenes {
        let (mut scene, truth) = seam_scene(name)?;
        if scene.cfg.operator.is_none() {
            return Err(format!("{name}: the scene has no operator to point"));
        }
        let want = truth.points();
        let fps = scene.cfg.fps;
        let mut acc = Acc::new(name, attempts, &truth);
        for a in 0..attempts {
            scene.set_seed(1000 + a as u64);
            let o = crate::teach::run::TeachOptions {
                seam_mode: scene.cfg.seam.unwrap_or_default(),
                ..Default::default()
            };
            let mut src = crate::scene::record::SceneSource::new(&mut scene);
            let (r, stopped) = crate::teach::run::run_source(
                &mut src,
                o,
                false,
                gpu.cloned(),
                &indicatif::ProgressBar::hidden(),
                None,
            )
            .map_err(|e| format!("{name}: {e}"))?;
            let last = r.events.iter().rev().find(|e| e.kind == "plane_saved");
            if let Some(e) = last {
                let i = (e.t_ms / 1000.0 * fps).round() as usize;
                acc.seam_ms.extend(r.timings.get(i).map(|t| t.ms));
            }
            let taught = match (stopped, r.seam) {
                (Some(e), _) => Err(format!("reading stopped: {e}")),
                (None, Some(s)) => score(&s, &want, truth.closed),
                (None, None) => Err(format!(
                    "no seam: {} face(s) saved ({})",
                    r.planes.len(),
                    r.events
                        .iter()
                        .filter(|e| e.kind == "error")
                        .map(|e| e.detail["message"].as_str().unwrap_or("?").to_string())
                        .collect::<Vec<_>>()
                        .join("; ")
                )),
            };
            acc.add(a, taught, progress);
            progress.inc(1);
        }
        out.push(acc.stats());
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
    s + "corner: every corner over every attempt; worst corner: the largest per-corner mean + 3σ; hausdorff: the polyline's, mean / max over attempts; outline: the worst outline edge's Hausdorff (corner to corner), mean / max; closed: attempts that closed / that should; seam ms: median engine time per attempt (from seeds: growing every face and edge, an upper bound on the work after the last confirm; --pointing: the frame that took the last confirm)\n"
}
