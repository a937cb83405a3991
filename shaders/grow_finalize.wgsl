// pointpath.grow_finalize — sums the partials, refits the plane (mean normal through the
// centroid, turned toward the camera) and decides convergence.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) partials: array<vec4<f32>> (read) — from grow_reduce.wgsl
// In/out:  @group(0) @binding(2) state: GrowState — plane, count, done, iter, counts[iter],
//                                retry, bbox
//          @group(0) @binding(3) bbox: array<atomic<u32>, 4> — from grow_reduce.wgsl; reset here
// Only blocks block0..block1 are summed: the others are exact zeros (nothing outside rect), so
// the sums equal the CPU reference's over all blocks. When the region touches a side of rect
// that is not the image border, it may go on outside: retry = 1 and nothing is committed (the
// host reruns the iteration on the whole image).
// Converged (done = 1) when the region's pixel count is stable (within one in a thousand, at
// least one pixel), when it is empty, or after
// max_iters iterations. Dispatch: one workgroup of one invocation (the partials are summed in
// order, as the CPU reference does). CPU reference: src/cpu/grow.rs `finalize`.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> partials: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> state: GrowState;
@group(0) @binding(3) var<storage, read_write> bbox: array<atomic<u32>, 4>;

@compute @workgroup_size(1, 1, 1)
fn main() {
    if (state.done != 0u) {
        return;
    }
    var sn = vec4<f32>(0.0);
    var sp = vec4<f32>(0.0);
    for (var g = params.block0; g < params.block1; g = g + 1u) {
        sn = sn + partials[g * 2u];
        sp = sp + partials[g * 2u + 1u];
    }
    let count = u32(sn.w);
    let bb = vec4<u32>(atomicLoad(&bbox[0]), atomicLoad(&bbox[1]), atomicLoad(&bbox[2]), atomicLoad(&bbox[3]));
    atomicStore(&bbox[0], 0xffffffffu);
    atomicStore(&bbox[1], 0xffffffffu);
    atomicStore(&bbox[2], 0u);
    atomicStore(&bbox[3], 0u);
    state.bbox = bb;
    let r = params.rect;
    let leak = count > 0u && ((bb.x == r.x && r.x > 0u) || (bb.y == r.y && r.y > 0u)
        || (bb.z + 1u == r.z && r.z < params.width) || (bb.w + 1u == r.w && r.w < params.height));
    if (leak) {
        state.retry = 1u;
        return;
    }
    state.retry = 0u;
    let it = state.iter;
    state.counts[min(it, 15u)] = count;
    state.iter = it + 1u;
    // Stable: the size moved by at most one pixel in a thousand (at least one); see
    // src/cpu/grow.rs `stable`.
    let tol = max(state.count / 1000u, 1u);
    let stable = max(count, state.count) - min(count, state.count) <= tol;
    if (count == 0u || stable || it + 1u >= params.max_iters) {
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
