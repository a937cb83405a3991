//! The GPU plane grower (grow_*.wgsl) against its CPU reference (src/cpu/grow.rs).
//! On the same candidate mask the connected-component labels must match exactly (both end with
//! each component's smallest pixel index as its label). Over the whole iterated grow on rendered
//! scenes, float rounding of the plane refit (GPU division and sqrt are a few ULP off) can flip a
//! pixel sitting on a threshold, so there they must agree on at least 99.9 % of pixels.

mod common;
use pointpath::cpu::grow as cpu_grow;
use pointpath::gpu::grow::GpuGrower;
use pointpath::params::{PreprocessConfig, NO_LABEL};
use pointpath::plane::{grow_parallel, normal_frame, GrowParams};
use pointpath::rng::Rng;
use pointpath::scene::Scene;

fn random_mask(w: usize, h: usize, seed: u64, density: f64) -> Vec<bool> {
    let mut r = Rng::new(&[seed, 5]);
    // Blobs and noise: spirals and long snakes make deep union-find trees.
    let mut m: Vec<bool> = (0..w * h).map(|_| r.uniform() < density).collect();
    for _ in 0..6 {
        let (mut x, mut y) = (
            (r.uniform() * w as f64) as i64,
            (r.uniform() * h as f64) as i64,
        );
        for _ in 0..(w * 3) {
            if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                m[y as usize * w + x as usize] = true;
            }
            match (r.uniform() * 4.0) as u32 {
                0 => x += 1,
                1 => x -= 1,
                2 => y += 1,
                _ => y -= 1,
            }
        }
    }
    m
}

#[test]
fn components_match_exactly_on_random_masks() {
    let ctx = common::gpu();
    for (w, h) in [(512usize, 424usize), (97, 31), (1, 50), (300, 1)] {
        let mut g = GpuGrower::new(ctx.clone(), w as u32, h as u32).unwrap();
        for (seed, density) in [
            (1u64, 0.3),
            (2, 0.55),
            (3, 0.6),
            (4, 0.9),
            (5, 0.0),
            (6, 1.0),
        ] {
            let mask = random_mask(w, h, seed + w as u64, density);
            let gl = g.label_components(&mask).unwrap().to_vec();
            let mut cl: Vec<u32> = mask
                .iter()
                .enumerate()
                .map(|(i, &m)| if m { i as u32 } else { NO_LABEL })
                .collect();
            cpu_grow::label_components(&mut cl, w, h);
            let diff = gl.iter().zip(&cl).filter(|(a, b)| a != b).count();
            assert_eq!(
                diff, 0,
                "{w}×{h} seed {seed} density {density}: {diff} labels differ"
            );
            // And the labels are right: 4-neighbours in the mask share a label.
            for i in 0..w * h {
                if mask[i] && i % w > 0 && mask[i - 1] {
                    assert_eq!(cl[i], cl[i - 1]);
                }
                if mask[i] && i >= w && mask[i - w] {
                    assert_eq!(cl[i], cl[i - w]);
                }
                assert!(!mask[i] || cl[i] as usize <= i);
            }
        }
    }
}

#[test]
fn full_grow_agrees_on_rendered_scenes() {
    let ctx = common::gpu();
    for name in ["cardboard_box", "aluminium_treated"] {
        let mut s = Scene::builtin(name).unwrap();
        let seeds = pointpath::eval::corners::scene_seeds(&s).unwrap();
        let k = s.intrinsics;
        let frames: Vec<Vec<u16>> = (0..5).map(|i| s.render(i).frame.depth).collect();
        let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
        let nf = normal_frame(k, &refs, PreprocessConfig::default(), None).unwrap();
        let mut g = GpuGrower::new(ctx.clone(), k.width, k.height).unwrap();
        g.upload(&nf).unwrap();
        let p = GrowParams::default();
        for (u, v) in seeds {
            let cpu = grow_parallel(&nf, u, v, &p, None).unwrap();
            let gpu = grow_parallel(&nf, u, v, &p, Some(&mut g)).unwrap();
            let same = cpu
                .mask
                .iter()
                .zip(&gpu.mask)
                .filter(|(a, b)| a == b)
                .count();
            let share = same as f64 / cpu.mask.len() as f64;
            assert!(share >= 0.999, "{name} seed ({u},{v}): {share}");
            assert!((cpu.pixels as f64 - gpu.pixels as f64).abs() <= 0.01 * cpu.pixels as f64);
            for c in 0..3 {
                assert!((cpu.plane.normal[c] - gpu.plane.normal[c]).abs() < 1e-4);
            }
            assert!(
                gpu.converged,
                "{name}: did not converge in {} iterations",
                gpu.iterations
            );
        }
    }
}
