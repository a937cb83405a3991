// pointpath.grow_compress — path compression after the merge: every candidate's label becomes
// its component's root (the component's smallest pixel index). Used for plain connected
// components (`GpuGrower::label_components`); inside the grow loop the reduce compresses.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) state: GrowState   (read) — done flag
// In/out:  @group(0) @binding(2) labels: array<atomic<u32>>
// Dispatch: 1D over params.rect, PX consecutive pixels of a row per invocation, workgroups of
// 256; skipped once state.done is set.
// CPU reference: src/cpu/grow.rs `label_components`. Indices clamped as in grow_merge.wgsl.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> state: GrowState;
@group(0) @binding(2) var<storage, read_write> labels: array<atomic<u32>>;

@compute @workgroup_size(256, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = strip(gid.x, params.rect);
    if (s.x >= params.rect.w || state.done != 0u) {
        return;
    }
    for (var x = s.y; x < s.z; x = x + 1u) {
        let i = s.x * params.width + x;
        if (atomicLoad(&labels[i]) == 0xffffffffu) {
            continue;
        }
        atomicStore(&labels[i], find(i));
    }
}
