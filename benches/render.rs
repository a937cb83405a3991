//! Scene renderer speed: one 512×424 Kinect v2 frame with the operator in view.

use criterion::{criterion_group, criterion_main, Criterion};
use pointpath::scene::Scene;

fn bench_render(c: &mut Criterion) {
    let mut g = c.benchmark_group("render");
    for name in ["cardboard_box", "aluminium_angle", "gestures"] {
        let mut scene = Scene::builtin(name).expect("built-in scene");
        // A frame with the hand raised and pointing.
        let i = (1.5 * scene.cfg.fps) as usize;
        g.bench_function(format!("{name}_frame"), |b| b.iter(|| scene.render(i)));
    }
    g.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
