// pointpath.average — per-pixel mean of the valid samples of the last N depth frames.
//
// Inputs:  @group(0) @binding(0) params: AverageParams (uniform)
//          @group(0) @binding(1) frames: array<u32>  (read) — SLOTS ring slots of `slot_words`
//                                words each; two u16 depths (mm) per word, the even pixel in the
//                                low half; 0 = no measurement (slots not yet filled hold zeros)
// Outputs: @group(0) @binding(2) avg: array<f32>     (write) — mean depth in mm over the valid
//                                samples; 0 where fewer than `min_valid` samples are valid
// Dispatch: one invocation per word (two pixels), 1D, workgroups of 64. The slot count is the
// pipeline constant SLOTS, so the loop unrolls. CPU reference: src/cpu/average.rs (per pixel).
// Indices are in bounds by construction (word < slot_words, slot < SLOTS = slots allocated, the
// odd pixel written only when it exists), so the module runs without bounds checks.

struct AverageParams {
    width: u32,
    height: u32,
    count: u32,
    min_valid: u32,
    slot_words: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

override SLOTS: u32 = 5u;

@group(0) @binding(0) var<uniform> params: AverageParams;
@group(0) @binding(1) var<storage, read> frames: array<u32>;
@group(0) @binding(2) var<storage, read_write> avg: array<f32>;

fn mean(sum: u32, n: u32) -> f32 {
    var out = 0.0;
    if (n > 0u && n >= params.min_valid) {
        out = f32(sum) / f32(n);
    }
    return out;
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let word = gid.x;
    if (word >= params.slot_words) {
        return;
    }
    var sum0 = 0u;
    var n0 = 0u;
    var sum1 = 0u;
    var n1 = 0u;
    for (var s = 0u; s < SLOTS; s = s + 1u) {
        let v = frames[s * params.slot_words + word];
        let d0 = v & 0xffffu;
        let d1 = v >> 16u;
        sum0 = sum0 + d0;
        n0 = n0 + select(0u, 1u, d0 != 0u);
        sum1 = sum1 + d1;
        n1 = n1 + select(0u, 1u, d1 != 0u);
    }
    let i = word * 2u;
    avg[i] = mean(sum0, n0);
    if (i + 1u < params.width * params.height) {
        avg[i + 1u] = mean(sum1, n1);
    }
}
