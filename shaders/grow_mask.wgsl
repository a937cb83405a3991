// pointpath.grow_mask — candidate mask of the parallel plane grower, as initial labels.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) vertices: array<vec4<f32>> (read) — metres, w = validity
//          @group(0) @binding(2) normals: array<vec4<f32>>  (read) — unit, w = validity
//          @group(0) @binding(3) state: GrowState           (read) — current plane, done flag
// Outputs: @group(0) @binding(4) labels: array<u32>         (write) — the pixel's own index when
//                                it is a candidate (normal within θ of the plane's normal and
//                                point within d of the plane) inside params.rect, 0xffffffff
//                                otherwise; written over params.outer
// Dispatch: 1D over params.outer, PX consecutive pixels of a row per invocation, workgroups of
// 256. Skipped (no writes) once state.done is set.
// CPU reference: src/cpu/grow.rs `mask_invocation`. Indices: i < width·height = buffer lengths.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> vertices: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> state: GrowState;
@group(0) @binding(4) var<storage, read_write> labels: array<u32>;

@compute @workgroup_size(256, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = strip(gid.x, params.outer);
    if (s.x >= params.outer.w || state.done != 0u) {
        return;
    }
    let pl = state.plane;
    let r = params.rect;
    let row_in = s.x >= r.y && s.x < r.w;
    for (var x = s.y; x < s.z; x = x + 1u) {
        let i = s.x * params.width + x;
        var cand = false;
        if (row_in && x >= r.x && x < r.z) {
            let n = normals[i];
            if (n.w > 0.0 && dot(n.xyz, pl.xyz) >= params.cos_max) {
                let p = vertices[i];
                cand = abs(dot(pl.xyz, p.xyz) + pl.w) <= params.max_dist;
            }
        }
        labels[i] = select(0xffffffffu, i, cand);
    }
}
