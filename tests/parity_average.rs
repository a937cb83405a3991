//! GPU average.wgsl vs its CPU reference on fresh random frames with holes, and on one scene seen
//! again and again with flying-pixel outliers in a random few of its samples (so that pixels
//! with none, one and several outliers all occur).
//! Tolerance: the mean is f32(sum)/f32(n); Vulkan allows 2.5 ULP for f32 division, so values may
//! differ by a few ULP (≤ 1e-6 relative, under 0.005 mm at 4.5 m). Validity must match exactly.

mod common;
use pointpath::cpu::preprocess::{CpuPreprocessor, Want};
use pointpath::frame::Intrinsics;
use pointpath::gpu::FramePipeline;
use pointpath::params::PreprocessConfig;

#[test]
fn average_matches_cpu_on_random_frames_with_holes() {
    let ctx = common::gpu();
    for (w, h, seed) in [(512u32, 424u32, 1u64), (97, 61, 2), (1, 7, 3)] {
        let k = Intrinsics {
            width: w,
            height: h,
            ..Intrinsics::KINECT_V2
        };
        for (frames, min_valid) in [(5u32, 3u32), (3, 1), (7, 7)] {
            let cfg = PreprocessConfig {
                frames,
                min_valid,
                ..Default::default()
            };
            let mut g = FramePipeline::new(ctx.clone(), k, cfg).unwrap();
            let mut c = CpuPreprocessor::new(k, cfg).unwrap();
            // Push more frames than the ring holds, checking after each (partial ring too).
            let still = common::random_depth(w, h, seed * 100 + 99);
            let mut r = pointpath::rng::Rng::new(&[seed, frames as u64, 5]);
            for f in 0..2 * (frames + 2) {
                let d = if f < frames + 2 {
                    common::random_depth(w, h, seed * 100 + f as u64)
                } else {
                    still
                        .iter()
                        .map(|&z| {
                            let fly = r.uniform() < 0.2;
                            let by = 20.0 + r.uniform() * 1500.0;
                            if fly && z > 0 {
                                (z as f64 + by).min(65000.0) as u16
                            } else {
                                z
                            }
                        })
                        .collect()
                };
                g.push(&d).unwrap();
                c.push(&d).unwrap();
                let want = Want {
                    average: true,
                    ..Default::default()
                };
                let ga = g.run(want).unwrap().average.unwrap().to_vec();
                let ca = c.run(want).unwrap().average.unwrap().to_vec();
                let mut bad = 0;
                for (a, b) in ga.iter().zip(&ca) {
                    if (*a == 0.0) != (*b == 0.0) || (a - b).abs() > 1e-6 * b.abs().max(1.0) {
                        bad += 1;
                    }
                }
                if bad > 0 {
                    common::dump("average", w, h, &ga, &ca, 10.0);
                }
                assert_eq!(
                    bad,
                    0,
                    "{w}×{h} N={frames} K={min_valid} after {} frames",
                    f + 1
                );
            }
        }
    }
}
