// pointpath.grow_common — structs shared by the grow_*.wgsl stages (prepended by the host,
// src/gpu/grow.rs, and by the naga validation test).
//
// GrowParams: the uniform of every grow stage (`crate::params::GrowUniform`).
// GrowState: the storage block grow_finalize.wgsl updates (`crate::params::GrowState`).

struct GrowParams {
    width: u32,
    height: u32,
    seed: u32,
    max_iters: u32,
    cos_max: f32,
    max_dist: f32,
    _pad0: f32,
    _pad1: f32,
}

struct GrowState {
    plane: vec4<f32>,
    count: u32,
    done: u32,
    iter: u32,
    _pad: u32,
    counts: array<u32, 16>,
}
