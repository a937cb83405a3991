// pointpath.bilateral — edge-preserving bilateral filter on depth (Tomasi & Manduchi 1998).
//
// Inputs:  @group(0) @binding(0) params: BilateralParams (uniform)
//          @group(0) @binding(1) src: array<f32>  (read)  — depth in mm, 0 = invalid
// Outputs: @group(0) @binding(2) dst: array<f32>  (write) — filtered depth in mm, 0 where src is 0
// Weight of a valid tap at offset (dx, dy) with depth d, centre depth c:
//   exp2(-(dx² + dy²)·ks - (d - c)²·kr),  ks = log2(e)/(2σs²),  kr = log2(e)/(2σr²)
// where σr is fixed or grows with depth like the Kinect v2 axial noise (σr·σz(z)/σz(1 m)).
// Invalid taps and taps outside the image get weight 0; invalid centres stay invalid.
// Layout for speed on CPU-like drivers (lavapipe): the window radius is the pipeline constant
// RADIUS, so the loops unroll; each invocation filters STRIP horizontally adjacent pixels and
// loads each row segment of the shared window once.
// Dispatch: 2D, workgroups of 16×4 invocations, each covering STRIP×1 pixels.
// CPU reference: src/cpu/bilateral.rs (one pixel per call; the arithmetic per tap is the same).
// Coordinates are clamped before every load, so the module runs without bounds checks.

struct BilateralParams {
    width: u32,
    height: u32,
    radius: i32,
    adaptive: u32,
    ks: f32,
    sigma_r_mm: f32,
    _pad0: f32,
    _pad1: f32,
}

override RADIUS: i32 = 2;
const STRIP: i32 = 4;
const MAXR: i32 = 15;

@group(0) @binding(0) var<uniform> params: BilateralParams;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

const LOG2E: f32 = 1.4426950408889634;

@compute @workgroup_size(16, 4, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let x0 = i32(gid.x) * STRIP;
    let y = i32(gid.y);
    if (x0 >= w || y >= h) {
        return;
    }
    let r = RADIUS;
    // Centre depths and their range coefficients.
    var c: array<f32, 4>;
    var kr: array<f32, 4>;
    var wsum: array<f32, 4>;
    var acc: array<f32, 4>;
    for (var k = 0; k < STRIP; k = k + 1) {
        let ck = src[y * w + min(x0 + k, w - 1)];
        c[k] = ck;
        var sr = params.sigma_r_mm;
        if (params.adaptive != 0u) {
            let z = ck * 0.001;
            sr = sr * (1.5 - 0.5 * z + 0.3 * z * z) * (1.0 / 1.3);
        }
        kr[k] = LOG2E / (2.0 * sr * sr);
        wsum[k] = 0.0;
        acc[k] = 0.0;
    }
    var seg: array<f32, 34>;
    var ok: array<bool, 34>;
    for (var dy = -r; dy <= r; dy = dy + 1) {
        let yy = y + dy;
        let row = clamp(yy, 0, h - 1) * w;
        let yin = yy >= 0 && yy < h;
        for (var j = 0; j < STRIP + 2 * r; j = j + 1) {
            let xx = x0 - r + j;
            let d = src[row + clamp(xx, 0, w - 1)];
            seg[j] = d;
            ok[j] = yin && xx >= 0 && xx < w && d > 0.0;
        }
        for (var k = 0; k < STRIP; k = k + 1) {
            for (var dx = -r; dx <= r; dx = dx + 1) {
                let j = k + dx + r;
                let d = seg[j];
                let dz = d - c[k];
                let wt = exp2(-f32(dx * dx + dy * dy) * params.ks - dz * dz * kr[k]);
                let wv = select(0.0, wt, ok[j]);
                wsum[k] = wsum[k] + wv;
                acc[k] = acc[k] + wv * d;
            }
        }
    }
    for (var k = 0; k < STRIP; k = k + 1) {
        let x = x0 + k;
        if (x < w) {
            dst[y * w + x] = select(0.0, acc[k] / wsum[k], c[k] > 0.0);
        }
    }
}
