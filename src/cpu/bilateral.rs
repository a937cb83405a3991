//! CPU reference of `shaders/bilateral.wgsl`: edge-preserving bilateral filter on depth (mm).

use crate::params::BilateralParams;

const LOG2E: f32 = std::f32::consts::LOG2_E;

/// One invocation: the filtered depth at pixel `i` (0 where the centre is invalid).
#[inline]
pub fn invocation(p: &BilateralParams, src: &[f32], i: usize) -> f32 {
    let (w, h) = (p.width as i32, p.height as i32);
    let (x, y) = ((i % p.width as usize) as i32, (i / p.width as usize) as i32);
    let c = src[i];
    if c <= 0.0 {
        return 0.0;
    }
    let mut sr = p.sigma_r_mm;
    if p.adaptive != 0 {
        let z = c * 0.001;
        sr = sr * (1.5 - 0.5 * z + 0.3 * z * z) * (1.0 / 1.3);
    }
    let kr = LOG2E / (2.0 * sr * sr);
    let r = p.radius;
    let mut wsum = 0.0f32;
    let mut acc = 0.0f32;
    for dy in -r..=r {
        let yy = y + dy;
        let row = yy.clamp(0, h - 1) * w;
        for dx in -r..=r {
            let xx = x + dx;
            let d = src[(row + xx.clamp(0, w - 1)) as usize];
            let inside = xx >= 0 && xx < w && yy >= 0 && yy < h && d > 0.0;
            let dz = d - c;
            let wt = (-((dx * dx + dy * dy) as f32) * p.ks - dz * dz * kr).exp2();
            let wv = if inside { wt } else { 0.0 };
            wsum += wv;
            acc += wv * d;
        }
    }
    acc / wsum
}

/// Whole image.
pub fn run(p: &BilateralParams, src: &[f32], out: &mut [f32]) {
    super::for_each_invocation(out, |i| invocation(p, src, i));
}
