//! CPU reference of `shaders/average.wgsl`: mean of the valid samples of the last N frames, a
//! lone sample far from their median (a flying pixel's flicker) left out.

use crate::params::AverageParams;

/// A lone sample is left out when it lies farther than 1/`KEEP_DIV` of the pixel's median depth
/// from it (8.3 %: 167 mm at 2 m). A time-of-flight pixel at a silhouette flickers between the
/// face, the background and flying depths anywhere between them as lateral jitter moves the
/// boundary frame to frame; averaged in, one flying sample of five moved a face's pixel 2–3 px
/// inside its silhouette by 10–25 cm (tuning seed 648, 1.7 m), so the face ended there and the
/// path 14 mm short. Axial noise stays well inside (3σ of Kinect v2's model is under 0.6 % of
/// depth from 1 to 4.5 m), and so do a structured-light sensor's disparity steps (z/(f·b·8):
/// 0.9 % at 3 m for Kinect v1). So does a hand-held camera's motion over the window: on the real
/// Kinect v1 box (`tests/data/real/pcl_box_on_carpet`) a front-face pixel read 869, 889 and
/// 908 mm in three frames; a 2 % bound there broke the face, and the edge came out 23 mm long
/// instead of about 0.2 m.
pub const KEEP_DIV: u32 = 12;

/// One invocation: at pixel `i`, over every ring slot (`frames`; slots not yet filled hold
/// zeros), the mean (mm) of the valid samples, leaving out one that lies farther than
/// 1/[`KEEP_DIV`] from their lower median (the ⌊(n−1)/2⌋-th smallest of the n valid ones);
/// where two or more lie that far, the pixel changes surface in the window (an occluder that
/// came or went) and all are averaged, as the paper does; 0 when fewer than `min_valid`
/// samples are valid. The shader handles two pixels per invocation with this same integer
/// arithmetic.
#[inline]
pub fn invocation(p: &AverageParams, frames: &[&[u16]], i: usize) -> f32 {
    let mut valid = [0u32; 64];
    let mut n = 0usize;
    let (mut lo, mut hi, mut all) = (u32::MAX, 0u32, 0u32);
    for f in frames {
        let d = f[i] as u32;
        if d != 0 && n < valid.len() {
            valid[n] = d;
            n += 1;
            (lo, hi, all) = (lo.min(d), hi.max(d), all + d);
        }
    }
    if n == 0 || (n as u32) < p.min_valid {
        return 0.0;
    }
    // All within 1/12 of the smallest, so of the median: all kept (most pixels; no sort).
    if (hi - lo) * KEEP_DIV <= lo {
        return all as f32 / n as f32;
    }
    let valid = &mut valid[..n];
    valid.sort_unstable();
    let med = valid[(n - 1) / 2];
    let (mut sum, mut kept) = (0u32, 0u32);
    for &d in valid.iter() {
        if d.abs_diff(med) * KEEP_DIV <= med {
            sum += d;
            kept += 1;
        }
    }
    if kept + 1 < n as u32 {
        return all as f32 / n as f32;
    }
    sum as f32 / kept as f32
}

/// Whole image: `out[i]` for every pixel.
pub fn run(p: &AverageParams, frames: &[&[u16]], out: &mut [f32]) {
    super::for_each_invocation(out, |i| invocation(p, frames, i));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(samples: &[u16], min_valid: u32) -> f32 {
        let frames: Vec<Vec<u16>> = samples.iter().map(|&d| vec![d]).collect();
        let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
        let p = AverageParams {
            width: 1,
            height: 1,
            count: samples.len() as u32,
            min_valid,
            slot_words: 1,
            ..Default::default()
        };
        invocation(&p, &refs, 0)
    }

    /// Noise is averaged; a lone flying sample among a face's is left out; where two or more
    /// lie far from the median, all are averaged; too few valid samples give 0, and holes do
    /// not count.
    #[test]
    fn the_mean_leaves_out_a_lone_sample_far_from_the_median() {
        assert_eq!(at(&[1700, 1702, 1698, 1704, 1696], 3), 1700.0);
        assert_eq!(at(&[1700, 1702, 2650, 1698, 1704], 3), 1701.0);
        assert_eq!(at(&[1700, 3500, 3504, 1702, 3502], 3), 13908.0 / 5.0);
        assert_eq!(at(&[1700, 0, 2650, 1698, 1704], 3), 5102.0 / 3.0);
        // 1/12 of the median (1700 → 141.7 mm) is kept, beyond it is not; a camera's motion of
        // 2–5 % between frames is averaged, not cut.
        assert_eq!(
            at(&[1700, 1700, 1841, 1842, 1700], 3),
            (1700 * 3 + 1841) as f32 / 4.0
        );
        assert_eq!(
            at(&[869, 889, 891, 0, 0], 3),
            (869 + 889 + 891) as f32 / 3.0
        );
        assert_eq!(at(&[1700, 0, 0, 1710, 0], 3), 0.0);
        assert_eq!(at(&[1700, 0, 0, 1710, 0], 2), 1705.0);
    }
}
