//! `pointpath bench`: per-stage CPU vs GPU timings (median ms) and where the GPU time goes.

use crate::cpu::preprocess::{CpuPreprocessor, PreprocessError, Want};
use crate::frame::Intrinsics;
use crate::gpu::pipeline::Stages;
use crate::gpu::{FramePipeline, GpuContext};
use crate::params::PreprocessConfig;
use crate::scene::Scene;
use std::sync::Arc;
use std::time::Instant;

/// One row of the table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub stage: String,
    pub size: String,
    pub cpu_ms: Option<f64>,
    /// One submission with this stage alone, waited for (what a caller pays).
    pub gpu_ms: Option<f64>,
    /// The kernel alone: 20 dispatches in one pass, per dispatch (no submit round trip).
    pub kernel_ms: Option<f64>,
}

impl Row {
    /// GPU time over CPU time.
    pub fn ratio(&self) -> Option<f64> {
        Some(self.gpu_ms? / self.cpu_ms?)
    }
}

/// Median wall time of `f` in milliseconds over `iters` runs after `warm` warm-up runs.
pub fn median_ms<E>(
    warm: usize,
    iters: usize,
    mut f: impl FnMut() -> Result<(), E>,
) -> Result<f64, E> {
    for _ in 0..warm {
        f()?;
    }
    let mut t = Vec::with_capacity(iters);
    for _ in 0..iters.max(1) {
        let t0 = Instant::now();
        f()?;
        t.push(t0.elapsed().as_secs_f64() * 1000.0);
    }
    t.sort_by(|a, b| a.total_cmp(b));
    Ok(t[t.len() / 2])
}

/// Frames for a size: rendered Kinect v2 frames at 512×424, random smooth depth elsewhere.
fn frames_for(k: &Intrinsics, n: usize) -> Vec<Vec<u16>> {
    if *k == Intrinsics::KINECT_V2 {
        if let Ok(mut s) = Scene::builtin("cardboard_box") {
            return (0..n).map(|i| s.render(40 + i).frame.depth).collect();
        }
    }
    (0..n)
        .map(|f| {
            let mut r = crate::rng::Rng::new(&[f as u64, 99]);
            (0..k.len())
                .map(|i| {
                    let (u, v) = ((i % k.width as usize) as f64, (i / k.width as usize) as f64);
                    let z = 1200.0 + 0.3 * u + 0.2 * v + r.normal() * 2.0;
                    if r.uniform() < 0.03 {
                        0
                    } else {
                        z as u16
                    }
                })
                .collect()
        })
        .collect()
}

/// Runs the preprocessing benchmarks at each size; `gpu` is `None` for CPU-only.
pub fn preprocess_rows(
    gpu: Option<&Arc<GpuContext>>,
    sizes: &[Intrinsics],
    iters: usize,
) -> Result<Vec<Row>, PreprocessError> {
    let cfg = PreprocessConfig::default();
    let mut rows = Vec::new();
    for k in sizes {
        let size = format!("{}×{}", k.width, k.height);
        let frames = frames_for(k, cfg.frames as usize);
        let mut cpu = CpuPreprocessor::new(*k, cfg)?;
        for f in &frames {
            cpu.push(f)?;
        }
        // CPU stages, timed one by one on the same data.
        let (pa, pb, pn) = cfg.shader_params(k, cfg.frames);
        let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
        let mut avg = vec![0f32; k.len()];
        let mut filt = vec![0f32; k.len()];
        let mut verts = vec![[0f32; 4]; k.len()];
        let mut norms = vec![[0f32; 4]; k.len()];
        let ok = |_: ()| Ok::<(), PreprocessError>(());
        let c_avg = median_ms(1, iters, || {
            ok(crate::cpu::average::run(&pa, &refs, &mut avg))
        })?;
        let c_bil = median_ms(1, iters, || {
            ok(crate::cpu::bilateral::run(&pb, &avg, &mut filt))
        })?;
        let c_nrm = median_ms(1, iters, || {
            ok(crate::cpu::normals::run(&pn, &filt, &mut verts, &mut norms))
        })?;
        let c_chain = median_ms(1, iters, || cpu.run(Want::default()).map(|_| ()))?;
        let mut g = [None; 6];
        let mut kern = [None; 4];
        if let Some(ctx) = gpu {
            let mut p = FramePipeline::new(ctx.clone(), *k, cfg)?;
            for f in &frames {
                p.push(f)?;
            }
            // One full run first, so every stage's input buffer holds real data.
            p.run(Want::default())?;
            let none = Want::default();
            let only = |a, b, n| Stages {
                average: a,
                bilateral: b,
                normals: n,
            };
            g[0] = Some(median_ms(2, iters, || {
                p.run_stages(only(true, false, false), none).map(|_| ())
            })?);
            g[1] = Some(median_ms(2, iters, || {
                p.run_stages(only(false, true, false), none).map(|_| ())
            })?);
            g[2] = Some(median_ms(2, iters, || {
                p.run_stages(only(false, false, true), none).map(|_| ())
            })?);
            g[3] = Some(median_ms(2, iters, || {
                p.run_stages(Stages::ALL, none).map(|_| ())
            })?);
            g[4] = Some(median_ms(2, iters, || {
                p.run_stages(only(false, false, false), none).map(|_| ())
            })?);
            let stage_sets = [
                only(true, false, false),
                only(false, true, false),
                only(false, false, true),
                Stages::ALL,
            ];
            for (j, st) in stage_sets.into_iter().enumerate() {
                let mut t = Vec::new();
                for _ in 0..5 {
                    t.push(p.time_in_one_pass(st, 20)? / 20.0);
                }
                t.sort_by(|a, b| a.total_cmp(b));
                kern[j] = Some(t[2]);
            }
            g[5] = Some(median_ms(2, iters, || {
                p.push(&frames[0])?;
                p.run(Want::NORMAL_FRAME).map(|_| ())
            })?);
            let mut checked = FramePipeline::with_checks(ctx.clone(), *k, cfg, true)?;
            for f in &frames {
                checked.push(f)?;
            }
            checked.run(Want::default())?;
            let gb = median_ms(2, iters, || {
                checked
                    .run_stages(only(false, true, false), none)
                    .map(|_| ())
            })?;
            let mut t = Vec::new();
            for _ in 0..5 {
                t.push(checked.time_in_one_pass(only(false, true, false), 20)? / 20.0);
            }
            t.sort_by(|a, b| a.total_cmp(b));
            rows.push(Row {
                stage: "bilateral, bounds-checked module".into(),
                size: size.clone(),
                cpu_ms: None,
                gpu_ms: Some(gb),
                kernel_ms: Some(t[2]),
            });
        }
        let mut push =
            |stage: &str, cpu_ms: Option<f64>, gpu_ms: Option<f64>, kernel_ms: Option<f64>| {
                rows.push(Row {
                    stage: stage.into(),
                    size: size.clone(),
                    cpu_ms,
                    gpu_ms,
                    kernel_ms,
                })
            };
        push("average (N=5)", Some(c_avg), g[0], kern[0]);
        push(
            &format!("bilateral ({}×{})", 2 * cfg.radius + 1, 2 * cfg.radius + 1),
            Some(c_bil),
            g[1],
            kern[1],
        );
        push("normals + vertices", Some(c_nrm), g[2], kern[2]);
        push("chain avg+bilateral+normals", Some(c_chain), g[3], kern[3]);
        push("  empty submit+wait (overhead)", None, g[4], None);
        push("  chain + upload + normal-frame readback", None, g[5], None);
    }
    Ok(rows)
}

/// Plane growing per plane at 512×424 on a rendered normal frame: the GPU parallel grower
/// (including the labels readback), its CPU reference, and the paper's sequential grower.
pub fn grow_rows(gpu: Option<&Arc<GpuContext>>, iters: usize) -> Result<Vec<Row>, String> {
    use crate::plane::{grow_parallel, seq, GrowParams};
    use crate::preprocess::normal_frame;
    let mut s = Scene::builtin("cardboard_box").map_err(|e| e.to_string())?;
    let k = s.intrinsics;
    let frames: Vec<Vec<u16>> = (0..5).map(|i| s.render(i).frame.depth).collect();
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    let nf =
        normal_frame(k, &refs, PreprocessConfig::default(), None).map_err(|e| e.to_string())?;
    let p = GrowParams::default();
    let seed = crate::eval::corners::scene_seeds(&s).ok_or("cardboard_box has no seeds")?[1]; // the front face
    let size = "512×424".to_string();
    let cpu_seq = median_ms(1, iters, || seq::grow(&nf, seed.0, seed.1, &p).map(|_| ()))
        .map_err(|e| e.to_string())?;
    let mut g = match gpu {
        Some(ctx) => {
            let mut g = crate::gpu::grow::GpuGrower::new(ctx.clone(), k.width, k.height)
                .map_err(|e| e.to_string())?;
            g.upload(&nf).map_err(|e| e.to_string())?;
            Some(g)
        }
        None => None,
    };
    // The box's front face (what an operator points at), and the table in front of it (a
    // plane most of the image wide: the grower's worst case).
    let mut rows = Vec::new();
    for (what, (u, v)) in [
        ("box face", seed),
        ("table", (k.width as i64 / 2, k.height as i64 - 44)),
    ] {
        let mut region = (0usize, 0u32);
        let cpu_par = median_ms(1, iters, || {
            grow_parallel(&nf, u, v, &p, None).map(|r| region = (r.pixels, r.iterations))
        })
        .map_err(|e| e.to_string())?;
        let gpu_ms = match g.as_mut() {
            Some(g) => Some(
                median_ms(2, iters, || {
                    grow_parallel(&nf, u, v, &p, Some(&mut *g)).map(|_| ())
                })
                .map_err(|e| e.to_string())?,
            ),
            None => None,
        };
        rows.push(Row {
            stage: format!("grow: {what} ({} px, {} it.)", region.0, region.1),
            size: size.clone(),
            cpu_ms: Some(cpu_par),
            gpu_ms,
            kernel_ms: None,
        });
    }
    rows.push(Row {
        stage: "grow: box face, sequential (paper)".into(),
        size,
        cpu_ms: Some(cpu_seq),
        gpu_ms: None,
        kernel_ms: None,
    });
    if let Some(g) = g.as_mut() {
        let (plane0, si) =
            crate::plane::seed_plane(&nf, seed.0, seed.1, &p).map_err(|e| e.to_string())?;
        let uni = crate::params::GrowUniform {
            width: k.width,
            height: k.height,
            seed: si as u32,
            max_iters: p.max_iters,
            cos_max: p.max_angle_deg.to_radians().cos() as f32,
            max_dist: p.max_dist_m as f32,
            ..Default::default()
        };
        let n0 = plane0.normal;
        let init = crate::params::GrowState {
            plane: [n0[0] as f32, n0[1] as f32, n0[2] as f32, plane0.d as f32],
            ..Default::default()
        };
        let t = g.time_passes(&uni, init).map_err(|e| e.to_string())?;
        for (name, ms) in [
            "mask",
            "merge (union–find)",
            "compress",
            "reduce",
            "finalize",
        ]
        .iter()
        .zip(t)
        {
            rows.push(Row {
                stage: format!("  grow pass (whole image): {name}"),
                size: "512×424".into(),
                cpu_ms: None,
                gpu_ms: None,
                kernel_ms: Some(ms),
            });
        }
    }
    Ok(rows)
}

/// Hand detection per frame (skeleton mode, right hand open at 0.8 m), CPU only.
pub fn hand_row(iters: usize) -> Option<Row> {
    let mut s = Scene::builtin("gestures").ok()?;
    let f = s.render(163).frame;
    let k = s.intrinsics;
    let p = crate::hand::HandParams::default();
    let ms = median_ms(1, iters, || {
        Ok::<(), ()>(drop(crate::hand::detect(&f, &k, &p)))
    })
    .ok()?;
    Some(Row {
        stage: "hand detection (both hands, CPU)".into(),
        size: "512×424".into(),
        cpu_ms: Some(ms),
        gpu_ms: None,
        kernel_ms: None,
    })
}

/// The whole teach loop (hand detection, state machine, normal frame and planes when they are
/// made, edge) over the cardboard_box teach-in, pre-rendered: frames per second, CPU and GPU.
pub fn teach_row(gpu: Option<&Arc<GpuContext>>) -> Option<Row> {
    let mut s = Scene::builtin("cardboard_box").ok()?;
    let k = s.intrinsics;
    let frames: Vec<crate::frame::Frame> =
        (0..s.frame_count()).map(|i| s.render(i).frame).collect();
    let fps = |ctx: Option<Arc<GpuContext>>| -> Option<f64> {
        let mut t = crate::teach::run::Teacher::new(k, Default::default(), ctx).ok()?;
        let t0 = Instant::now();
        for f in &frames {
            t.push(f).ok()?;
        }
        Some(frames.len() as f64 / t0.elapsed().as_secs_f64())
    };
    let cpu = fps(None)?;
    let g = gpu.and_then(|c| fps(Some(c.clone())));
    // Reported as ms per frame; the stage name carries the frames per second.
    Some(Row {
        stage: format!(
            "teach loop: {:.0} fps cpu, {} fps gpu",
            cpu,
            g.map(|x| format!("{x:.0}")).unwrap_or_else(|| "—".into())
        ),
        size: "512×424".into(),
        cpu_ms: Some(1000.0 / cpu),
        gpu_ms: g.map(|x| 1000.0 / x),
        kernel_ms: None,
    })
}

/// Scene rendering time per frame (CPU only).
pub fn render_row(iters: usize) -> Option<Row> {
    let mut s = Scene::builtin("cardboard_box").ok()?;
    let ms = median_ms(1, iters, || Ok::<(), ()>(drop(s.render(45)))).ok()?;
    Some(Row {
        stage: "scene render (operator in view)".into(),
        size: "512×424".into(),
        cpu_ms: Some(ms),
        gpu_ms: None,
        kernel_ms: None,
    })
}

/// Formats rows as an aligned text table.
pub fn table(rows: &[Row]) -> String {
    let f = |v: Option<f64>| {
        v.map(|x| format!("{x:9.3}"))
            .unwrap_or_else(|| format!("{:>9}", "—"))
    };
    let mut s = format!(
        "{:<42} {:>10} {:>9} {:>9} {:>8} {:>9}\n",
        "stage", "size", "cpu ms", "gpu ms", "gpu/cpu", "kernel ms"
    );
    for r in rows {
        let ratio = r
            .ratio()
            .map(|x| format!("{x:8.2}"))
            .unwrap_or_else(|| format!("{:>8}", "—"));
        s += &format!(
            "{:<42} {:>10} {} {} {} {}\n",
            r.stage,
            r.size,
            f(r.cpu_ms),
            f(r.gpu_ms),
            ratio,
            f(r.kernel_ms)
        );
    }
    s += "\ngpu ms: one submission of that stage alone, waited for; kernel ms: 20 dispatches in one pass,\n\
          per dispatch (the kernel without the submit round trip); gpu/cpu: gpu ms over cpu ms.\n";
    s
}

/// The whole `pointpath bench` table as text, and its rows: the preprocessing chain at 512×424
/// and 1024×1024, the grower, the hand detector, the teach loop and the renderer.
pub fn report(gpu: Option<&Arc<GpuContext>>, iters: usize) -> Result<(String, Vec<Row>), String> {
    let mut out = String::new();
    match gpu {
        Some(c) => out += &format!("GPU: {}\n", c.describe()),
        None => out += "GPU: none (CPU backend)\n",
    }
    out += &format!(
        "CPU: {} threads; median of {iters} runs\n\n",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let sizes = [
        Intrinsics::KINECT_V2,
        Intrinsics {
            width: 1024,
            height: 1024,
            fx: 504.0,
            fy: 504.0,
            cx: 511.5,
            cy: 511.5,
        },
    ];
    let mut rows = preprocess_rows(gpu, &sizes, iters).map_err(|e| e.to_string())?;
    rows.extend(grow_rows(gpu, iters)?);
    rows.extend(hand_row(iters));
    rows.extend(teach_row(gpu));
    rows.extend(render_row(iters.min(20)));
    out += &table(&rows);
    Ok((out, rows))
}
