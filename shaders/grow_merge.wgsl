// pointpath.grow_merge — union–find merge of 4-connected candidates (Playne & Hawick 2018,
// "A New Algorithm for Parallel Connected-Component Labelling on GPUs"). Roots only ever move to
// smaller indices (atomicMin), so whatever the execution order, each component ends with its
// smallest pixel index as root: the result is deterministic and equals the CPU reference's.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) state: GrowState   (read) — done flag
// In/out:  @group(0) @binding(2) labels: array<atomic<u32>> — parent pointers; 0xffffffff = not a
//                                candidate (never changes here)
// Dispatch: 1D over params.rect (labels outside it are 0xffffffff), PX consecutive pixels of a
// row per invocation, workgroups of 256; skipped once state.done is set.
// CPU reference: src/cpu/grow.rs `label_components`. Indices: every followed pointer is a pixel
// index (labels start as own indices and only take other pixels' roots); they are clamped anyway.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> state: GrowState;
@group(0) @binding(2) var<storage, read_write> labels: array<atomic<u32>>;

fn unite(a0: u32, b0: u32) {
    var a = a0;
    var b = b0;
    loop {
        a = find(a);
        b = find(b);
        if (a < b) {
            let old = atomicMin(&labels[b], a);
            if (old == b) {
                break;
            }
            b = old;
        } else if (b < a) {
            let old = atomicMin(&labels[a], b);
            if (old == a) {
                break;
            }
            a = old;
        } else {
            break;
        }
    }
}

@compute @workgroup_size(256, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = params.width;
    let s = strip(gid.x, params.rect);
    if (s.x >= params.rect.w || state.done != 0u) {
        return;
    }
    for (var x = s.y; x < s.z; x = x + 1u) {
        let i = s.x * w + x;
        if (atomicLoad(&labels[i]) == 0xffffffffu) {
            continue;
        }
        if (x > 0u && atomicLoad(&labels[i - 1u]) != 0xffffffffu) {
            unite(i, i - 1u);
        }
        if (s.x > 0u && atomicLoad(&labels[i - w]) != 0xffffffffu) {
            unite(i, i - w);
        }
    }
}
