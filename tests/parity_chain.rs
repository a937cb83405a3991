//! The whole chain (average → bilateral → normals) on GPU vs CPU, on rendered scenes, plus the
//! pipeline's clean failures. Tolerances: average 1e-6 relative (GPU division, see
//! parity_average.rs); filtered 0.01 mm (exp2 ULPs times the window's spread, which on a scene is
//! small; 0.0015 mm was the worst seen); vertices 1e-6 m; normals 1e-3 per component, because
//! here the normals difference the *filtered* depths, whose ≤ 0.01 mm difference over a tangent of
//! ~8 mm (two pixels at 1.4 m) moves a normal by ~1e-3 (2.4e-4 was the worst seen). A filtered
//! value a few ULP apart can also flip a neighbour's jump test, so up to 0.01 % of normals may
//! differ in validity (none did when this was written).

mod common;
use pointpath::cpu::preprocess::{CpuPreprocessor, PreprocessError, Want};
use pointpath::frame::Intrinsics;
use pointpath::gpu::FramePipeline;
use pointpath::params::PreprocessConfig;
use pointpath::scene::Scene;

#[test]
fn chain_matches_cpu_on_rendered_scenes() {
    let ctx = common::gpu();
    for name in ["cardboard_box", "aluminium_angle"] {
        let mut s = Scene::builtin(name).unwrap();
        let k = s.intrinsics;
        let cfg = PreprocessConfig::default();
        let mut g = FramePipeline::new(ctx.clone(), k, cfg).unwrap();
        let mut c = CpuPreprocessor::new(k, cfg).unwrap();
        for i in 0..5 {
            let f = s.render(i).frame;
            g.push(&f.depth).unwrap();
            c.push(&f.depth).unwrap();
        }
        let go = g.run(Want::ALL).unwrap();
        let (ga, gf, gv, gn) = (
            go.average.unwrap().to_vec(),
            go.filtered.unwrap().to_vec(),
            go.vertices.unwrap().to_vec(),
            go.normals.unwrap().to_vec(),
        );
        let co = c.run(Want::ALL).unwrap();
        let (ca, cf, cv, cn) = (
            co.average.unwrap(),
            co.filtered.unwrap(),
            co.vertices.unwrap(),
            co.normals.unwrap(),
        );
        let n = ga.len();
        let worst = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max)
        };
        let wn = (0..n)
            .filter(|&i| gn[i][3] == cn[i][3])
            .map(|i| {
                (0..3)
                    .map(|j| (gn[i][j] - cn[i][j]).abs())
                    .fold(0.0f32, f32::max)
            })
            .fold(0.0f32, f32::max);
        eprintln!(
            "{name}: worst |Δ| average {} mm, filtered {} mm, normal {}",
            worst(&ga, ca),
            worst(&gf, cf),
            wn
        );
        let mut flips = 0;
        for i in 0..n {
            assert_eq!(ga[i] == 0.0, ca[i] == 0.0);
            assert!(
                (ga[i] - ca[i]).abs() <= 1e-6 * ca[i].max(1.0),
                "{name} average {i}"
            );
            assert!(
                (gf[i] - cf[i]).abs() <= 0.01,
                "{name} filtered {i}: {} vs {}",
                gf[i],
                cf[i]
            );
            assert_eq!(gv[i][3], cv[i][3]);
            if gn[i][3] != cn[i][3] {
                flips += 1;
                continue;
            }
            for j in 0..3 {
                assert!((gv[i][j] - cv[i][j]).abs() <= 1e-6 + 1e-6 * cv[i][j].abs());
                assert!(
                    (gn[i][j] - cn[i][j]).abs() <= 1e-3,
                    "{name} normal {i}: {:?} vs {:?}",
                    gn[i],
                    cn[i]
                );
            }
        }
        assert!(
            flips * 10_000 <= n,
            "{name}: {flips} normals differ in validity"
        );
        // The normal frame is mostly valid on a rendered scene.
        assert!(cn.iter().filter(|v| v[3] > 0.0).count() > n * 8 / 10);
    }
}

#[test]
fn all_zero_input_gives_all_invalid_output_without_nan() {
    let ctx = common::gpu();
    let k = Intrinsics {
        width: 128,
        height: 96,
        ..Intrinsics::KINECT_V2
    };
    let cfg = PreprocessConfig::default();
    let mut g = FramePipeline::new(ctx, k, cfg).unwrap();
    let mut c = CpuPreprocessor::new(k, cfg).unwrap();
    for _ in 0..5 {
        g.push(&vec![0u16; k.len()]).unwrap();
        c.push(&vec![0u16; k.len()]).unwrap();
    }
    for o in [g.run(Want::ALL).unwrap(), c.run(Want::ALL).unwrap()] {
        assert!(o.average.unwrap().iter().all(|&v| v == 0.0));
        assert!(o.filtered.unwrap().iter().all(|&v| v == 0.0));
        assert!(o.vertices.unwrap().iter().all(|v| *v == [0.0; 4]));
        assert!(o.normals.unwrap().iter().all(|v| *v == [0.0; 4]));
    }
}

#[test]
fn no_nan_or_infinity_on_extreme_depths() {
    let ctx = common::gpu();
    let k = Intrinsics {
        width: 64,
        height: 64,
        ..Intrinsics::KINECT_V2
    };
    let cfg = PreprocessConfig {
        frames: 2,
        min_valid: 1,
        ..Default::default()
    };
    let mut g = FramePipeline::new(ctx, k, cfg).unwrap();
    let mut c = CpuPreprocessor::new(k, cfg).unwrap();
    let d: Vec<u16> = (0..k.len())
        .map(|i| [1u16, 65535, 0, 2, 65534][i % 5])
        .collect();
    for _ in 0..2 {
        g.push(&d).unwrap();
        c.push(&d).unwrap();
    }
    for o in [g.run(Want::ALL).unwrap(), c.run(Want::ALL).unwrap()] {
        assert!(o
            .average
            .unwrap()
            .iter()
            .chain(o.filtered.unwrap())
            .all(|v| v.is_finite()));
        assert!(o
            .vertices
            .unwrap()
            .iter()
            .chain(o.normals.unwrap())
            .flatten()
            .all(|v| v.is_finite()));
    }
}

#[test]
fn wrong_frame_size_and_empty_ring_are_errors() {
    let ctx = common::gpu();
    let k = Intrinsics {
        width: 32,
        height: 24,
        ..Intrinsics::KINECT_V2
    };
    let mut g = FramePipeline::new(ctx, k, PreprocessConfig::default()).unwrap();
    assert!(matches!(g.run(Want::ALL), Err(PreprocessError::Empty)));
    let e = g.push(&vec![1000u16; 100]).unwrap_err();
    assert!(e.to_string().contains("32×24"), "{e}");
    let mut c = CpuPreprocessor::new(k, PreprocessConfig::default()).unwrap();
    assert!(c.push(&vec![1000u16; 33 * 24]).is_err());
    assert!(CpuPreprocessor::new(
        k,
        PreprocessConfig {
            min_valid: 9,
            ..Default::default()
        }
    )
    .is_err());
}
