//! GPU bilateral.wgsl vs its CPU reference on fresh random frames with holes.
//! Tolerance 0.05 mm: the weights are exp2 of the same argument, which Vulkan lets the GPU
//! compute within 3 + 2·|x| ULP; a filtered value is a weighted mean of its window, so a weight
//! error of ~1e-5 relative moves it by at most that fraction of the window's depth spread
//! (≤ 4 m here): ≤ 0.04 mm, 30× below the sensor's 1.3 mm noise. Validity must match exactly.

mod common;
use pointpath::cpu::preprocess::{CpuPreprocessor, Want};
use pointpath::frame::Intrinsics;
use pointpath::gpu::FramePipeline;
use pointpath::params::PreprocessConfig;

#[test]
fn bilateral_matches_cpu_on_random_frames() {
    let ctx = common::gpu();
    for (w, h, seed) in [(512u32, 424u32, 11u64), (83, 57, 12), (3, 2, 13)] {
        let k = Intrinsics {
            width: w,
            height: h,
            ..Intrinsics::KINECT_V2
        };
        for (radius, adaptive, sr) in [(2u32, true, 4.0f32), (0, false, 10.0), (5, false, 30.0)] {
            let cfg = PreprocessConfig {
                frames: 1,
                min_valid: 1,
                radius,
                adaptive,
                sigma_r_mm: sr,
                ..Default::default()
            };
            let mut g = FramePipeline::new(ctx.clone(), k, cfg).unwrap();
            let mut c = CpuPreprocessor::new(k, cfg).unwrap();
            let d = common::random_depth(w, h, seed + radius as u64);
            g.push(&d).unwrap();
            c.push(&d).unwrap();
            let want = Want {
                filtered: true,
                ..Default::default()
            };
            let gf = g.run(want).unwrap().filtered.unwrap().to_vec();
            let cf = c.run(want).unwrap().filtered.unwrap().to_vec();
            let mut worst = 0.0f32;
            let mut invalid_mismatch = 0;
            for (a, b) in gf.iter().zip(&cf) {
                if (*a == 0.0) != (*b == 0.0) {
                    invalid_mismatch += 1;
                }
                assert!(a.is_finite());
                worst = worst.max((a - b).abs());
            }
            if worst > 0.05 || invalid_mismatch > 0 {
                common::dump("bilateral", w, h, &gf, &cf, 10.0);
            }
            assert_eq!(invalid_mismatch, 0);
            assert!(
                worst <= 0.05,
                "{w}×{h} r={radius}: worst difference {worst} mm"
            );
        }
    }
}
