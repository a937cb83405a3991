//! GPU normals.wgsl vs its CPU reference on fresh random frames with holes.
//! Tolerances: vertices within 1e-6 m + 1e-6 relative (one multiply–divide, possibly contracted to
//! FMA on the GPU: a few ULP); normal components within 2e-4 — the tangents difference two
//! vertices a pixel or two apart (a few mm), so an ULP-level vertex difference (1e-7 m at 1 m) is
//! a 1e-4-level relative tangent difference. Validity of both must match exactly: the jump test
//! compares the same IEEE products on both sides.

mod common;
use pointpath::cpu::preprocess::{CpuPreprocessor, Want};
use pointpath::frame::Intrinsics;
use pointpath::gpu::FramePipeline;
use pointpath::params::PreprocessConfig;

#[test]
fn normals_match_cpu_on_random_frames() {
    let ctx = common::gpu();
    for (w, h, seed) in [(512u32, 424u32, 21u64), (64, 48, 22), (2, 2, 23)] {
        let k = Intrinsics {
            width: w,
            height: h,
            ..Intrinsics::KINECT_V2
        };
        // Radius 0 makes the bilateral an identity, so the normals see the raw random depth.
        let cfg = PreprocessConfig {
            frames: 1,
            min_valid: 1,
            radius: 0,
            ..Default::default()
        };
        let mut g = FramePipeline::new(ctx.clone(), k, cfg).unwrap();
        let mut c = CpuPreprocessor::new(k, cfg).unwrap();
        let d = common::random_depth(w, h, seed);
        g.push(&d).unwrap();
        c.push(&d).unwrap();
        let want = Want {
            vertices: true,
            normals: true,
            ..Default::default()
        };
        let go = g.run(want).unwrap();
        let (gv, gn) = (go.vertices.unwrap().to_vec(), go.normals.unwrap().to_vec());
        let co = c.run(want).unwrap();
        let (cv, cn) = (co.vertices.unwrap(), co.normals.unwrap());
        let mut valid_normals = 0;
        for i in 0..gv.len() {
            assert_eq!(gv[i][3], cv[i][3], "vertex validity at {i}");
            assert_eq!(
                gn[i][3], cn[i][3],
                "normal validity at {i}: gpu {:?} cpu {:?}",
                gn[i], cn[i]
            );
            for j in 0..3 {
                assert!(
                    (gv[i][j] - cv[i][j]).abs() <= 1e-6 + 1e-6 * cv[i][j].abs(),
                    "vertex {i}: {:?} vs {:?}",
                    gv[i],
                    cv[i]
                );
                assert!(
                    (gn[i][j] - cn[i][j]).abs() <= 2e-4,
                    "normal {i}: {:?} vs {:?}",
                    gn[i],
                    cn[i]
                );
            }
            if cn[i][3] > 0.0 {
                valid_normals += 1;
                let len: f32 = cn[i][..3].iter().map(|x| x * x).sum::<f32>().sqrt();
                assert!((len - 1.0).abs() < 1e-5);
                let dot: f32 = (0..3).map(|j| cn[i][j] * cv[i][j]).sum();
                assert!(dot <= 0.0, "normal {i} faces away from the camera");
            }
        }
        assert!(
            w * h < 16 || valid_normals > (w * h / 4) as usize,
            "{w}×{h}: only {valid_normals} normals"
        );
    }
}
