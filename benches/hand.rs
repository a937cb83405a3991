//! Hand detection per frame (both hands of the skeleton, or the skeleton-free blob).

use criterion::{criterion_group, criterion_main, Criterion};
use pointpath::hand::{detect, HandParams};
use pointpath::scene::Scene;

fn bench(c: &mut Criterion) {
    let mut s = Scene::builtin("gestures").unwrap();
    let k = s.intrinsics;
    let p = HandParams::default();
    let mut g = c.benchmark_group("hand");
    for (name, frame) in [
        ("open_0.8m", 163usize),
        ("point_1.4m", 415),
        ("open_2.0m", 883),
    ] {
        let f = s.render(frame).frame;
        g.bench_function(name, |b| b.iter(|| detect(&f, &k, &p)));
        let mut free = f.clone();
        free.bodies.clear();
        g.bench_function(format!("{name}_skeleton_free"), |b| {
            b.iter(|| detect(&free, &k, &p))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
