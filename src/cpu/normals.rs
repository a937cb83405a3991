//! CPU reference of `shaders/normals.wgsl`: vertex map and per-pixel normals facing the camera.

use crate::params::NormalsParams;

/// A vertex or normal as the shader stores it: xyz and a validity flag w (1 or 0).
pub use crate::normal_frame::Vec4;

#[inline]
fn vertex(p: &NormalsParams, depth: &[f32], x: i32, y: i32) -> Vec4 {
    let (w, h) = (p.width as i32, p.height as i32);
    let d = depth[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let ok = x >= 0 && x < w && y >= 0 && y < h && d > 0.0;
    let z = d * 0.001;
    if ok {
        [
            (x as f32 - p.cx) * z / p.fx,
            (y as f32 - p.cy) * z / p.fy,
            z,
            1.0,
        ]
    } else {
        [0.0; 4]
    }
}

#[inline]
fn tangent(p: &NormalsParams, a: Vec4, c: Vec4, b: Vec4) -> Vec4 {
    let lim = p.jump * c[2];
    let oka = a[3] > 0.0 && (a[2] - c[2]).abs() < lim;
    let okb = b[3] > 0.0 && (b[2] - c[2]).abs() < lim;
    if oka && okb {
        [b[0] - a[0], b[1] - a[1], b[2] - a[2], 1.0]
    } else if okb {
        [b[0] - c[0], b[1] - c[1], b[2] - c[2], 1.0]
    } else if oka {
        [c[0] - a[0], c[1] - a[1], c[2] - a[2], 1.0]
    } else {
        [0.0; 4]
    }
}

/// One invocation: (vertex, normal) of pixel `i`.
#[inline]
pub fn invocation(p: &NormalsParams, depth: &[f32], i: usize) -> (Vec4, Vec4) {
    let x = (i % p.width as usize) as i32;
    let y = (i / p.width as usize) as i32;
    let c = vertex(p, depth, x, y);
    let mut n = [0.0f32; 4];
    if c[3] > 0.0 {
        let tx = tangent(p, vertex(p, depth, x - 1, y), c, vertex(p, depth, x + 1, y));
        let ty = tangent(p, vertex(p, depth, x, y - 1), c, vertex(p, depth, x, y + 1));
        if tx[3] > 0.0 && ty[3] > 0.0 {
            let mut m = [
                tx[1] * ty[2] - tx[2] * ty[1],
                tx[2] * ty[0] - tx[0] * ty[2],
                tx[0] * ty[1] - tx[1] * ty[0],
            ];
            if m[0] * c[0] + m[1] * c[1] + m[2] * c[2] > 0.0 {
                m = [-m[0], -m[1], -m[2]];
            }
            let len2 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
            if len2 > 1e-20 {
                let s = 1.0 / len2.sqrt();
                n = [m[0] * s, m[1] * s, m[2] * s, 1.0];
            }
        }
    }
    (c, n)
}

/// Whole image: vertices and normals.
pub fn run(p: &NormalsParams, depth: &[f32], vertices: &mut [Vec4], normals: &mut [Vec4]) {
    super::for_each_invocation2(vertices, normals, |i| invocation(p, depth, i));
}
