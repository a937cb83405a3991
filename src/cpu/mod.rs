//! CPU references of the GPU stages, written loop-for-loop like their WGSL shaders.

pub mod average;
pub mod bilateral;
pub mod grow;
pub mod normals;
pub mod preprocess;

/// Runs `f(i)` for every output element, in contiguous bands over the machine's cores; `f` is the
/// body of one shader invocation.
pub fn for_each_invocation<T: Send>(out: &mut [T], f: impl Fn(usize) -> T + Sync) {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 16);
    let n = out.len();
    if threads == 1 || n < 4096 {
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(i);
        }
        return;
    }
    let band = n.div_ceil(threads);
    std::thread::scope(|s| {
        for (b, chunk) in out.chunks_mut(band).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (j, o) in chunk.iter_mut().enumerate() {
                    *o = f(b * band + j);
                }
            });
        }
    });
}

/// Like [`for_each_invocation`] for shaders with two outputs per invocation.
pub fn for_each_invocation2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize) -> (A, B) + Sync,
) {
    assert_eq!(a.len(), b.len(), "both outputs cover the same pixels");
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 16);
    let n = a.len();
    let band = if threads == 1 || n < 4096 {
        n.max(1)
    } else {
        n.div_ceil(threads)
    };
    std::thread::scope(|s| {
        for (bi, (ca, cb)) in a.chunks_mut(band).zip(b.chunks_mut(band)).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (j, (oa, ob)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
                    let (x, y) = f(bi * band + j);
                    *oa = x;
                    *ob = y;
                }
            });
        }
    });
}
