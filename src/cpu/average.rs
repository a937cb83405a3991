//! CPU reference of `shaders/average.wgsl`: mean of the valid samples of the last N frames.

use crate::params::AverageParams;

/// One invocation: the mean (mm) at pixel `i` over every ring slot (`frames`; slots not yet
/// filled hold zeros), 0 when fewer than `min_valid` samples are valid. The shader handles two
/// pixels per invocation with this same arithmetic.
#[inline]
pub fn invocation(p: &AverageParams, frames: &[&[u16]], i: usize) -> f32 {
    let mut sum = 0u32;
    let mut n = 0u32;
    for f in frames {
        let d = f[i] as u32;
        if d != 0 {
            sum += d;
            n += 1;
        }
    }
    if n > 0 && n >= p.min_valid {
        sum as f32 / n as f32
    } else {
        0.0
    }
}

/// Whole image: `out[i]` for every pixel.
pub fn run(p: &AverageParams, frames: &[&[u16]], out: &mut [f32]) {
    super::for_each_invocation(out, |i| invocation(p, frames, i));
}
