// pointpath.grow_finalize — sums the partials, refits the plane (mean normal through the
// centroid, turned toward the camera) and decides convergence.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) partials: array<vec4<f32>> (read) — from grow_reduce.wgsl
// In/out:  @group(0) @binding(2) state: GrowState — plane, count, done, iter, counts[iter]
// Converged (done = 1) when the region's pixel count repeats, when it is empty, or after
// max_iters iterations. Dispatch: one workgroup of one invocation (the partials are summed in
// order, as the CPU reference does). CPU reference: src/cpu/grow.rs `finalize`.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> partials: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> state: GrowState;

@compute @workgroup_size(1, 1, 1)
fn main() {
    if (state.done != 0u) {
        return;
    }
    let groups = (params.width * params.height + 4095u) / 4096u;
    var sn = vec4<f32>(0.0);
    var sp = vec4<f32>(0.0);
    for (var g = 0u; g < groups; g = g + 1u) {
        sn = sn + partials[g * 2u];
        sp = sp + partials[g * 2u + 1u];
    }
    let count = u32(sn.w);
    let it = state.iter;
    state.counts[min(it, 15u)] = count;
    state.iter = it + 1u;
    if (count == 0u || count == state.count || it + 1u >= params.max_iters) {
        state.done = 1u;
    }
    if (count > 0u) {
        let c = sp.xyz / sn.w;
        let len = sqrt(dot(sn.xyz, sn.xyz));
        if (len > 0.0) {
            var n = sn.xyz / len;
            var d = -dot(n, c);
            if (d < 0.0) {
                n = -n;
                d = -d;
            }
            state.plane = vec4<f32>(n, d);
        }
    }
    state.count = count;
}
