//! Preprocessing stages, CPU reference vs GPU shader, at Kinect v2 (512×424) and Azure Kinect
//! class (1024×1024) sizes. GPU rows are one submission waited for (what a caller pays).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use pointpath::cpu::preprocess::{CpuPreprocessor, Want};
use pointpath::frame::Intrinsics;
use pointpath::gpu::pipeline::Stages;
use pointpath::gpu::{FramePipeline, GpuContext};
use pointpath::params::PreprocessConfig;
use pointpath::rng::Rng;
use std::sync::Arc;

fn frame(k: &Intrinsics, seed: u64) -> Vec<u16> {
    let mut r = Rng::new(&[seed]);
    (0..k.len())
        .map(|i| {
            let (u, v) = ((i % k.width as usize) as f64, (i / k.width as usize) as f64);
            if r.uniform() < 0.03 {
                0
            } else {
                (1200.0 + 0.3 * u + 0.2 * v + r.normal() * 2.0) as u16
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let gpu = GpuContext::new().ok().map(Arc::new);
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
    let cfg = PreprocessConfig::default();
    let stages = [
        (
            "average",
            Stages {
                average: true,
                bilateral: false,
                normals: false,
            },
        ),
        (
            "bilateral",
            Stages {
                average: false,
                bilateral: true,
                normals: false,
            },
        ),
        (
            "normals",
            Stages {
                average: false,
                bilateral: false,
                normals: true,
            },
        ),
        ("chain", Stages::ALL),
    ];
    for (name, st) in stages {
        let mut g = c.benchmark_group(name);
        g.sample_size(20);
        for k in &sizes {
            let size = format!("{}x{}", k.width, k.height);
            let frames: Vec<Vec<u16>> = (0..cfg.frames as u64).map(|s| frame(k, s)).collect();
            let (pa, pb, pn) = cfg.shader_params(k, cfg.frames);
            let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
            let mut avg = vec![0f32; k.len()];
            pointpath::cpu::average::run(&pa, &refs, &mut avg);
            let mut filt = vec![0f32; k.len()];
            pointpath::cpu::bilateral::run(&pb, &avg, &mut filt);
            let mut verts = vec![[0f32; 4]; k.len()];
            let mut norms = vec![[0f32; 4]; k.len()];
            let mut cpu = CpuPreprocessor::new(*k, cfg).unwrap();
            for f in &frames {
                cpu.push(f).unwrap();
            }
            g.bench_function(BenchmarkId::new("cpu", &size), |b| {
                b.iter(|| match name {
                    "average" => pointpath::cpu::average::run(&pa, &refs, &mut avg),
                    "bilateral" => pointpath::cpu::bilateral::run(&pb, &avg, &mut filt),
                    "normals" => pointpath::cpu::normals::run(&pn, &filt, &mut verts, &mut norms),
                    _ => drop(cpu.run(Want::default()).unwrap()),
                })
            });
            if let Some(ctx) = &gpu {
                let mut p = FramePipeline::new(ctx.clone(), *k, cfg).unwrap();
                for f in &frames {
                    p.push(f).unwrap();
                }
                p.run(Want::default()).unwrap();
                g.bench_function(BenchmarkId::new("gpu", &size), |b| {
                    b.iter(|| {
                        let _ = p.run_stages(st, Want::default()).unwrap();
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
