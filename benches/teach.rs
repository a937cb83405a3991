//! The whole teach loop per frame over the cardboard_box teach-in (pre-rendered), CPU and GPU.

use criterion::{criterion_group, criterion_main, Criterion};
use pointpath::gpu::GpuContext;
use pointpath::scene::Scene;
use pointpath::teach::run::Teacher;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let mut s = Scene::builtin("cardboard_box").unwrap();
    let k = s.intrinsics;
    let frames: Vec<_> = (0..s.frame_count()).map(|i| s.render(i).frame).collect();
    let mut g = c.benchmark_group("teach");
    g.sample_size(10);
    let gpu = GpuContext::new().ok().map(Arc::new);
    for (name, ctx) in [("cpu_150_frames", None), ("gpu_150_frames", gpu)] {
        if name.starts_with("gpu") && ctx.is_none() {
            continue;
        }
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut t = Teacher::new(k, Default::default(), ctx.clone()).unwrap();
                for f in &frames {
                    t.push(f).unwrap();
                }
                t.finish()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
