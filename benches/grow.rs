//! Plane growing per plane at 512×424: the GPU parallel grower, its CPU reference and the
//! paper's sequential grower, on a rendered cardboard-box normal frame.

use criterion::{criterion_group, criterion_main, Criterion};
use pointpath::gpu::grow::GpuGrower;
use pointpath::gpu::GpuContext;
use pointpath::params::PreprocessConfig;
use pointpath::plane::{grow_parallel, seq, GrowParams};
use pointpath::preprocess::normal_frame;
use pointpath::scene::Scene;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let mut s = Scene::builtin("cardboard_box").unwrap();
    let k = s.intrinsics;
    let frames: Vec<Vec<u16>> = (0..5).map(|i| s.render(i).frame.depth).collect();
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    let nf = normal_frame(k, &refs, PreprocessConfig::default(), None).unwrap();
    let p = GrowParams::default();
    let (u, v) = pointpath::eval::corners::scene_seeds(&s).unwrap()[1];
    let mut g = c.benchmark_group("grow");
    g.sample_size(20);
    g.bench_function("cpu_parallel_reference", |b| {
        b.iter(|| grow_parallel(&nf, u, v, &p, None).unwrap())
    });
    g.bench_function("cpu_sequential_paper", |b| {
        b.iter(|| seq::grow(&nf, u, v, &p).unwrap())
    });
    if let Ok(ctx) = GpuContext::new() {
        let mut grower = GpuGrower::new(Arc::new(ctx), k.width, k.height).unwrap();
        grower.upload(&nf).unwrap();
        g.bench_function("gpu_parallel", |b| {
            b.iter(|| grow_parallel(&nf, u, v, &p, Some(&mut grower)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
