// pointpath.grow_find — the union–find root of a pixel, shared by grow_merge, grow_compress and
// grow_reduce (the host prepends it after grow_common.wgsl, see `crate::gpu::grow::source`).
// It uses the including stage's `params: GrowParams` and `labels: array<atomic<u32>>`.
// Parents only point to smaller indices, so the walk ends; every index is clamped to the
// buffer (width·height elements).

fn find(x: u32) -> u32 {
    let last = params.width * params.height - 1u;
    var r = x;
    loop {
        let p = min(atomicLoad(&labels[r]), last);
        if (p == r) {
            break;
        }
        r = p;
    }
    return r;
}
