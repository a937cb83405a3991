// pointpath.average — per-pixel mean of the valid samples of the last N depth frames, a lone
// sample over 1/12 (8.3 %) from their median (a flying pixel's flicker) left out.
//
// Inputs:  @group(0) @binding(0) params: AverageParams (uniform)
//          @group(0) @binding(1) frames: array<u32>  (read) — SLOTS ring slots of `slot_words`
//                                words each; two u16 depths (mm) per word, the even pixel in the
//                                low half; 0 = no measurement (slots not yet filled hold zeros)
// Outputs: @group(0) @binding(2) avg: array<f32>     (write) — mean depth in mm over the valid
//                                samples (a lone outlier left out); 0 where fewer than
//                                `min_valid` samples are valid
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

// Kept: within 1/KEEP_DIV of the median (cpu/average.rs KEEP_DIV: why 1/12).
const KEEP_DIV: u32 = 12u;

// The pixel in the half `sh` (0 or 16) of each slot's word: the mean of its valid samples,
// one left out where it alone lies over 1/KEEP_DIV from their lower median (the ((n-1)/2)-th
// smallest of the n valid ones, found by counting: x is it when fewer than k+1 samples lie
// below it and more than k at or below it), all where two or more do; 0 when fewer than
// min_valid are valid.
fn robust_mean(w: ptr<function, array<u32, 64>>, sh: u32) -> f32 {
    var n = 0u;
    var lo = 0xffffffffu;
    var hi = 0u;
    var all = 0u;
    for (var s = 0u; s < SLOTS; s = s + 1u) {
        let x = ((*w)[s] >> sh) & 0xffffu;
        let valid = x != 0u;
        n = n + select(0u, 1u, valid);
        lo = select(lo, min(lo, x), valid);
        hi = select(hi, max(hi, x), valid);
        all = all + x;
    }
    if (n == 0u || n < params.min_valid) {
        return 0.0;
    }
    // All within 1/12 of the smallest, so of the median: all kept (most pixels).
    if ((hi - lo) * KEEP_DIV <= lo) {
        return f32(all) / f32(n);
    }
    let k = (n - 1u) / 2u;
    var med = 0u;
    for (var s = 0u; s < SLOTS; s = s + 1u) {
        let x = ((*w)[s] >> sh) & 0xffffu;
        var less = 0u;
        var leq = 0u;
        for (var t = 0u; t < SLOTS; t = t + 1u) {
            let y = ((*w)[t] >> sh) & 0xffffu;
            let valid = y != 0u;
            less = less + select(0u, 1u, valid && y < x);
            leq = leq + select(0u, 1u, valid && y <= x);
        }
        if (x != 0u && less <= k && k < leq) {
            med = x;
        }
    }
    var sum = 0u;
    var kept = 0u;
    for (var s = 0u; s < SLOTS; s = s + 1u) {
        let x = ((*w)[s] >> sh) & 0xffffu;
        let diff = max(x, med) - min(x, med);
        let keep = x != 0u && diff * KEEP_DIV <= med;
        sum = sum + select(0u, x, keep);
        kept = kept + select(0u, 1u, keep);
    }
    if (kept + 1u < n) {
        return f32(all) / f32(n);
    }
    return f32(sum) / f32(kept);
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let word = gid.x;
    if (word >= params.slot_words) {
        return;
    }
    var w: array<u32, 64>;
    for (var s = 0u; s < SLOTS; s = s + 1u) {
        w[s] = frames[s * params.slot_words + word];
    }
    let i = word * 2u;
    avg[i] = robust_mean(&w, 0u);
    if (i + 1u < params.width * params.height) {
        avg[i + 1u] = robust_mean(&w, 16u);
    }
}
