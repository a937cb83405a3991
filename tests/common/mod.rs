//! Shared test helpers: the GPU context (lavapipe in CI), random depth frames with holes,
//! dumping images for inspection when a parity check fails, and golden files.
#![allow(dead_code)]

use pointpath::gpu::GpuContext;
use pointpath::rng::Rng;
use std::sync::Arc;

/// The GPU context. The test command installs lavapipe, so no adapter is a failure, not a skip.
pub fn gpu() -> Arc<GpuContext> {
    match GpuContext::new() {
        Ok(c) => Arc::new(c),
        Err(e) => panic!("GPU parity tests need a Vulkan adapter (run `bash .ci/test.sh`, which installs lavapipe): {e}"),
    }
}

/// A random depth frame (mm): smooth tilted planes at 0.5–4.5 m, per-pixel noise, 8 % single
/// holes and a few rectangular holes.
pub fn random_depth(w: u32, h: u32, seed: u64) -> Vec<u16> {
    let mut r = Rng::new(&[seed, 77]);
    let (a, b, c) = (
        500.0 + r.uniform() * 3000.0,
        (r.uniform() - 0.5) * 8.0,
        (r.uniform() - 0.5) * 8.0,
    );
    let step = (r.uniform() * w as f64) as u32;
    let mut d: Vec<u16> = (0..w * h)
        .map(|i| {
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            let base = a + b * u + c * v + if (i % w) > step { 300.0 } else { 0.0 };
            let z = base + r.normal() * 3.0;
            if r.uniform() < 0.08 || !(1.0..65000.0).contains(&z) {
                0
            } else {
                z.round() as u16
            }
        })
        .collect();
    for _ in 0..4 {
        let (x0, y0) = (
            (r.uniform() * w as f64) as u32,
            (r.uniform() * h as f64) as u32,
        );
        let (rw, rh) = (
            1 + (r.uniform() * 30.0) as u32,
            1 + (r.uniform() * 30.0) as u32,
        );
        for y in y0..(y0 + rh).min(h) {
            for x in x0..(x0 + rw).min(w) {
                d[(y * w + x) as usize] = 0;
            }
        }
    }
    d
}

/// Writes two float images as 16-bit PNGs (scaled) under `test-artifacts/` for inspection.
pub fn dump(name: &str, w: u32, h: u32, a: &[f32], b: &[f32], scale: f32) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("test-artifacts");
    let _ = std::fs::create_dir_all(&dir);
    for (tag, img) in [("gpu", a), ("cpu", b)] {
        let px: Vec<u16> = img
            .iter()
            .map(|v| (v * scale).clamp(0.0, 65535.0) as u16)
            .collect();
        let _ = pointpath::io::png::write_depth(&dir.join(format!("{name}_{tag}.png")), w, h, &px);
    }
    eprintln!(
        "wrote {name}_gpu.png and {name}_cpu.png to {}",
        dir.display()
    );
}

/// Compares `got` with `tests/golden/NAME` (`POINTPATH_BLESS=1` rewrites the file).
pub fn golden(name: &str, got: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    if std::env::var_os("POINTPATH_BLESS").is_some() {
        std::fs::write(&path, got).unwrap();
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|_| panic!("missing golden file {}", path.display()));
    assert_eq!(
        got, want,
        "{name} differs from its golden file (POINTPATH_BLESS=1 rewrites it)"
    );
}
