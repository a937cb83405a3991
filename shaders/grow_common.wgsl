// pointpath.grow_common — structs shared by the grow_*.wgsl stages (prepended by the host,
// src/gpu/grow.rs, and by the naga validation test).
//
// GrowParams: the uniform of every grow stage (`crate::params::GrowUniform`).
// GrowState: the storage block grow_finalize.wgsl updates (`crate::params::GrowState`).
// PX: pixels per invocation of the per-pixel stages (a run of consecutive pixels of one row of
// a rectangle; `crate::gpu::grow::PX`).
// strip(): the pixels of invocation `g` over rectangle `r`: its row and first/last column.

struct GrowParams {
    width: u32,
    height: u32,
    seed: u32,
    max_iters: u32,
    cos_max: f32,
    max_dist: f32,
    // The reduce's 4096-pixel blocks block0..block1 (those covering rect).
    block0: u32,
    block1: u32,
    // x0, y0, x1, y1 (ends exclusive): the pixels this iteration examines; every label
    // outside it is 0xffffffff.
    rect: vec4<u32>,
    // The rectangle the mask writes: rect and the previous iteration's rect.
    outer: vec4<u32>,
}

struct GrowState {
    plane: vec4<f32>,
    count: u32,
    done: u32,
    iter: u32,
    retry: u32,
    counts: array<u32, 16>,
    bbox: vec4<u32>,
}

const PX: u32 = 8u;


// Invocation g's run of pixels in rectangle r (x0, y0, x1, y1): row, first column, end column
// (exclusive). The row is r.w or more when g is past the rectangle.
fn strip(g: u32, r: vec4<u32>) -> vec3<u32> {
    let per_row = (r.z - r.x + PX - 1u) / PX;
    let row = r.y + g / max(per_row, 1u);
    let x0 = r.x + (g % max(per_row, 1u)) * PX;
    return vec3<u32>(row, x0, min(x0 + PX, r.z));
}
