// pointpath.grow_reduce — per-workgroup sums over the seed's component: normals, points, count.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) vertices: array<vec4<f32>> (read)
//          @group(0) @binding(2) normals: array<vec4<f32>>  (read)
//          @group(0) @binding(3) state: GrowState           (read) — done flag
// In/out:  @group(0) @binding(4) labels: array<atomic<u32>> — union–find parents after the
//                                merge; each pixel visited is compressed to its root here
// Outputs: @group(0) @binding(5) partials: array<vec4<f32>> (write) — two per block:
//                                (Σn, count) and (Σp, 0) over its 4096 pixels
//          @group(0) @binding(6) bbox: array<atomic<u32>, 4> — the region's bounding box
//                                (x0, y0, x1, y1 inclusive) by atomicMin/atomicMax
// A pixel is in the region when its root equals the seed's root (`seed_root`). Compressing
// while other invocations follow the same pointers is safe: a label only ever becomes one of
// its ancestors.
// Workgroup k handles block g = params.block0 + k (the blocks covering params.rect; outside it
// every label is 0xffffffff, so the other blocks' sums are exact zeros and need no work).
// Invocation l first sums pixels g·4096 + j·256 + l for j = 0…15 in order, then
// invocation 0 adds the 256 sums in order, so the CPU reference repeats the same additions. One
// barrier per workgroup: barriers are costly on CPU drivers (a tree sum needed eight).
// Dispatch: 1D, block1 − block0 workgroups of 256; skipped once state.done is set.
// CPU reference: src/cpu/grow.rs `reduce`. Indices: i < width·height; seed < width·height.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> vertices: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> state: GrowState;
@group(0) @binding(4) var<storage, read_write> labels: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> bbox: array<atomic<u32>, 4>;

var<workgroup> sn: array<vec4<f32>, 256>;
var<workgroup> sp: array<vec4<f32>, 256>;
var<workgroup> wg_root: u32;

// The region's root: the seed's root, or when the seed itself is no candidate (a noisy normal),
// the label of the first candidate in square rings of radius 1…5 around it (row by row).
fn seed_root() -> u32 {
    let w = i32(params.width);
    let h = i32(params.height);
    let sx = i32(params.seed % params.width);
    let sy = i32(params.seed / params.width);
    for (var r = 0; r <= 5; r = r + 1) {
        for (var dy = -r; dy <= r; dy = dy + 1) {
            for (var dx = -r; dx <= r; dx = dx + 1) {
                let x = sx + dx;
                let y = sy + dy;
                if (max(abs(dx), abs(dy)) == r && x >= 0 && y >= 0 && x < w && y < h) {
                    let i = u32(y * w + x);
                    if (atomicLoad(&labels[i]) != 0xffffffffu) {
                        return find(i);
                    }
                }
            }
        }
    }
    return 0xffffffffu;
}

@compute @workgroup_size(256, 1, 1)
fn main(@builtin(local_invocation_id) lid: vec3<u32>,
        @builtin(workgroup_id) wid: vec3<u32>) {
    if (state.done != 0u) {
        return;
    }
    let n_px = params.width * params.height;
    let l = lid.x;
    if (l == 0u) {
        wg_root = seed_root();
    }
    workgroupBarrier();
    let root = wg_root;
    let g = params.block0 + wid.x;
    var a = vec4<f32>(0.0);
    var b = vec4<f32>(0.0);
    var lo = vec2<u32>(0xffffffffu);
    var hi = vec2<u32>(0u);
    for (var j = 0u; j < 16u; j = j + 1u) {
        let i = g * 4096u + j * 256u + l;
        if (i < n_px && atomicLoad(&labels[i]) != 0xffffffffu) {
            let r = find(i);
            atomicStore(&labels[i], r);
            if (r == root) {
                a = a + vec4<f32>(normals[i].xyz, 1.0);
                b = b + vec4<f32>(vertices[i].xyz, 0.0);
                let xy = vec2<u32>(i % params.width, i / params.width);
                lo = min(lo, xy);
                hi = max(hi, xy);
            }
        }
    }
    if (a.w > 0.0) {
        atomicMin(&bbox[0], lo.x);
        atomicMin(&bbox[1], lo.y);
        atomicMax(&bbox[2], hi.x);
        atomicMax(&bbox[3], hi.y);
    }
    sn[l] = a;
    sp[l] = b;
    workgroupBarrier();
    if (l == 0u) {
        var tn = vec4<f32>(0.0);
        var tp = vec4<f32>(0.0);
        for (var k = 0u; k < 256u; k = k + 1u) {
            tn = tn + sn[k];
            tp = tp + sp[k];
        }
        partials[g * 2u] = tn;
        partials[g * 2u + 1u] = tp;
    }
}
