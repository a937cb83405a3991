// pointpath.grow_reduce — per-workgroup sums over the seed's component: normals, points, count.
//
// Inputs:  @group(0) @binding(0) params: GrowParams (uniform)
//          @group(0) @binding(1) vertices: array<vec4<f32>> (read)
//          @group(0) @binding(2) normals: array<vec4<f32>>  (read)
//          @group(0) @binding(3) state: GrowState           (read) — done flag
//          @group(0) @binding(4) labels: array<u32>         (read) — compressed labels
// Outputs: @group(0) @binding(5) partials: array<vec4<f32>> (write) — two per workgroup:
//                                (Σn, count) and (Σp, 0) over its 4096 pixels
// A pixel is in the region when its label equals the seed's root (`seed_root`).
// Invocation l of workgroup g first sums pixels g·4096 + j·256 + l for j = 0…15 in order, then
// the workgroup sums those in a fixed tree (stride 128, 64, …, 1), so the CPU reference repeats
// the same additions. Few workgroups keep the barriers (costly on CPU drivers) few.
// Dispatch: 1D, one workgroup of 256 per 4096 pixels; skipped once state.done is set.
// CPU reference: src/cpu/grow.rs `reduce`. Indices: i < width·height; seed < width·height.
// GrowParams and GrowState come from grow_common.wgsl.

@group(0) @binding(0) var<uniform> params: GrowParams;
@group(0) @binding(1) var<storage, read> vertices: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> state: GrowState;
@group(0) @binding(4) var<storage, read> labels: array<u32>;
@group(0) @binding(5) var<storage, read_write> partials: array<vec4<f32>>;

var<workgroup> sn: array<vec4<f32>, 256>;
var<workgroup> sp: array<vec4<f32>, 256>;
var<workgroup> wg_root: u32;

// The region's root: the seed's label, or when the seed itself is no candidate (a noisy normal),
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
                    let l = labels[y * w + x];
                    if (l != 0xffffffffu) {
                        return l;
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
    var a = vec4<f32>(0.0);
    var b = vec4<f32>(0.0);
    if (root != 0xffffffffu) {
        for (var j = 0u; j < 16u; j = j + 1u) {
            let i = wid.x * 4096u + j * 256u + l;
            if (i < n_px && labels[i] == root) {
                a = a + vec4<f32>(normals[i].xyz, 1.0);
                b = b + vec4<f32>(vertices[i].xyz, 0.0);
            }
        }
    }
    sn[l] = a;
    sp[l] = b;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (l < s) {
            sn[l] = sn[l] + sn[l + s];
            sp[l] = sp[l] + sp[l + s];
        }
        workgroupBarrier();
    }
    if (l == 0u) {
        partials[wid.x * 2u] = sn[0];
        partials[wid.x * 2u + 1u] = sp[0];
    }
}
