//! The GPU plane grower (grow_*.wgsl) against its CPU reference (src/cpu/grow.rs).
//! On the same candidate mask the connected-component labels must match exactly (both end with
//! each component's smallest pixel index as its label). Over the whole iterated grow on rendered
//! scenes, float rounding of the plane refit (GPU division and sqrt are a few ULP off) can flip a
//! pixel sitting on a threshold, so there the two regions must overlap with an intersection over
//! union of at least 99.9 % (one pixel in a thousand of the region, not of the image).

mod common;
use pointpath::cpu::grow as cpu_grow;
use pointpath::gpu::grow::GpuGrower;
use pointpath::params::{PreprocessConfig, NO_LABEL};
use pointpath::plane::{grow_parallel, GrowParams};
use pointpath::preprocess::normal_frame;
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
            // Agreement over the regions' own pixels (intersection over union): over the whole
            // image the background would make any two regions look alike.
            let both = cpu
                .mask
                .iter()
                .zip(&gpu.mask)
                .filter(|(a, b)| **a && **b)
                .count();
            let either = cpu
                .mask
                .iter()
                .zip(&gpu.mask)
                .filter(|(a, b)| **a || **b)
                .count();
            let iou = both as f64 / either.max(1) as f64;
            assert!(iou >= 0.999, "{name} seed ({u},{v}): IoU {iou}");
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

/// A flat wall at z = 1 m facing the camera, valid where `mask` holds: every plane quantity is
/// exact in f32 (normals (0, 0, −1), distances 0), so the GPU and CPU growers must give the very
/// same region, pixel for pixel.
fn flat_frame(w: u32, h: u32, mask: &[bool]) -> pointpath::plane::NormalFrame {
    let k = pointpath::frame::Intrinsics::centred(w, h, 365.0);
    let n = (w * h) as usize;
    let mut nf = pointpath::plane::NormalFrame {
        k,
        depth_mm: vec![0.0; n],
        vertices: vec![[0.0; 4]; n],
        normals: vec![[0.0; 4]; n],
    };
    for i in 0..n {
        if mask[i] {
            let (u, v) = ((i % w as usize) as f64, (i / w as usize) as f64);
            nf.depth_mm[i] = 1000.0;
            nf.vertices[i] = [
                ((u - k.cx) / k.fx) as f32,
                ((v - k.cy) / k.fy) as f32,
                1.0,
                1.0,
            ];
            nf.normals[i] = [0.0, 0.0, -1.0, 1.0];
        }
    }
    nf
}

#[test]
fn rectangle_growth_gives_the_whole_image_region_exactly() {
    // The GPU grower works on a rectangle around the seed, then around the last region, and
    // reruns an iteration on the whole image when the region reaches the rectangle's side.
    // Snakes and near-percolating noise make regions that leave every rectangle.
    let ctx = common::gpu();
    let (w, h) = (512u32, 424u32);
    let mut g = GpuGrower::new(ctx.clone(), w, h).unwrap();
    let p = GrowParams {
        min_pixels: 1,
        ..GrowParams::default()
    };
    let mut beyond_first = 0;
    for (seed, density) in [(11u64, 0.62), (12, 0.66), (13, 0.3), (14, 0.9), (15, 0.595)] {
        let mask = random_mask(w as usize, h as usize, seed, density);
        let nf = flat_frame(w, h, &mask);
        g.upload(&nf).unwrap();
        // Seeds: a pixel of the largest component, and one of a small component.
        let mut cl: Vec<u32> = mask
            .iter()
            .enumerate()
            .map(|(i, &m)| if m { i as u32 } else { NO_LABEL })
            .collect();
        cpu_grow::label_components(&mut cl, w as usize, h as usize);
        let mut sizes = std::collections::HashMap::new();
        for &l in cl.iter().filter(|&&l| l != NO_LABEL) {
            *sizes.entry(l).or_insert(0usize) += 1;
        }
        let big = *sizes
            .iter()
            .max_by_key(|(l, n)| (**n, std::cmp::Reverse(**l)))
            .unwrap()
            .0;
        let small = sizes
            .iter()
            .filter(|(_, n)| **n >= 3)
            .min_by_key(|(l, n)| (**n, **l))
            .map(|(l, _)| *l);
        for root in std::iter::once(big).chain(small) {
            // The component's middle pixel (in index order) as the seed.
            let members: Vec<usize> = (0..cl.len()).filter(|&i| cl[i] == root).collect();
            let s = members[members.len() / 2];
            let (u, v) = ((s % w as usize) as i64, (s / w as usize) as i64);
            let (cpu, gpu) = match (
                grow_parallel(&nf, u, v, &p, None),
                grow_parallel(&nf, u, v, &p, Some(&mut g)),
            ) {
                (Ok(c), Ok(g)) => (c, g),
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string());
                    continue;
                }
                (a, b) => panic!(
                    "seed {seed} ({u},{v}): cpu {:?} vs gpu {:?}",
                    a.err(),
                    b.err()
                ),
            };
            let diff = cpu
                .mask
                .iter()
                .zip(&gpu.mask)
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(diff, 0, "seed {seed} ({u},{v}): {diff} pixels differ");
            assert_eq!(cpu.plane.normal, gpu.plane.normal);
            assert_eq!(cpu.plane.d, gpu.plane.d);
            let (x0, x1) = members.iter().fold((usize::MAX, 0), |(a, b), &i| {
                (a.min(i % w as usize), b.max(i % w as usize))
            });
            if (x1 - x0) as u32 > 2 * pointpath::gpu::grow::FIRST_HALF {
                beyond_first += 1;
            }
        }
    }
    assert!(
        beyond_first >= 2,
        "only {beyond_first} regions left the first rectangle"
    );
}
