//! CPU reference of `shaders/grow_*.wgsl`: candidate mask, connected components (smallest index
//! as root, so the labels are unique whatever the order), region sums in the shader's order,
//! plane refit and convergence; iterated exactly as the GPU does.

use crate::normal_frame::NormalFrame;
use crate::params::{GrowState, GrowUniform, NO_LABEL};

/// grow_mask.wgsl, one invocation: own index when a candidate, else [`NO_LABEL`].
#[inline]
pub fn mask_invocation(p: &GrowUniform, st: &GrowState, nf: &NormalFrame, i: usize) -> u32 {
    let n = nf.normals[i];
    let q = nf.vertices[i];
    let pl = st.plane;
    let dn = n[0] * pl[0] + n[1] * pl[1] + n[2] * pl[2];
    let dist = pl[0] * q[0] + pl[1] * q[1] + pl[2] * q[2] + pl[3];
    if n[3] > 0.0 && dn >= p.cos_max && dist.abs() <= p.max_dist {
        i as u32
    } else {
        NO_LABEL
    }
}

fn find(l: &mut [u32], x: u32) -> u32 {
    let mut r = x;
    while l[r as usize] != r {
        let p = l[r as usize];
        l[r as usize] = l[p as usize]; // path halving
        r = p;
    }
    r
}

/// grow_merge.wgsl + grow_compress.wgsl: 4-connected components of the candidates in `labels`
/// (own index or [`NO_LABEL`] on entry); on return every candidate holds its component's
/// smallest pixel index.
pub fn label_components(labels: &mut [u32], w: usize, h: usize) {
    for i in 0..w * h {
        if labels[i] == NO_LABEL {
            continue;
        }
        for j in [(i % w > 0).then(|| i - 1), (i >= w).then(|| i - w)]
            .into_iter()
            .flatten()
        {
            if labels[j] != NO_LABEL {
                let (a, b) = (find(labels, i as u32), find(labels, j as u32));
                if a < b {
                    labels[b as usize] = a;
                } else if b < a {
                    labels[a as usize] = b;
                }
            }
        }
    }
    for i in 0..w * h {
        if labels[i] != NO_LABEL {
            labels[i] = find(labels, i as u32);
        }
    }
}

/// grow_reduce.wgsl `seed_root`: the seed's label, or the first candidate's in square rings of
/// radius 1…5 around it, row by row; [`NO_LABEL`] when there is none.
pub fn seed_root(p: &GrowUniform, labels: &[u32]) -> u32 {
    let (w, h) = (p.width as i64, p.height as i64);
    let (sx, sy) = ((p.seed % p.width) as i64, (p.seed / p.width) as i64);
    for r in 0..=5i64 {
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (sx + dx, sy + dy);
                if dx.abs().max(dy.abs()) == r && x >= 0 && y >= 0 && x < w && y < h {
                    let l = labels[(y * w + x) as usize];
                    if l != NO_LABEL {
                        return l;
                    }
                }
            }
        }
    }
    NO_LABEL
}

/// grow_reduce.wgsl: per 4096-pixel group, (Σn, count) and (Σp, 0) over the seed's component,
/// summed in the shader's order (16 serial sums per invocation, then the 256 in order).
pub fn reduce(p: &GrowUniform, nf: &NormalFrame, labels: &[u32], partials: &mut Vec<[f32; 4]>) {
    let n_px = (p.width * p.height) as usize;
    let groups = n_px.div_ceil(4096);
    partials.clear();
    let root = seed_root(p, labels);
    let mut sn = [[0f32; 4]; 256];
    let mut sp = [[0f32; 4]; 256];
    for g in 0..groups {
        for l in 0..256 {
            let (mut a, mut b) = ([0f32; 4], [0f32; 4]);
            if root != NO_LABEL {
                for j in 0..16 {
                    let i = g * 4096 + j * 256 + l;
                    if i < n_px && labels[i] == root {
                        let (n, q) = (nf.normals[i], nf.vertices[i]);
                        let (na, qb) = ([n[0], n[1], n[2], 1.0], [q[0], q[1], q[2], 0.0]);
                        for c in 0..4 {
                            a[c] += na[c];
                            b[c] += qb[c];
                        }
                    }
                }
            }
            sn[l] = a;
            sp[l] = b;
        }
        let (mut tn, mut tp) = ([0f32; 4], [0f32; 4]);
        for l in 0..256 {
            for c in 0..4 {
                tn[c] += sn[l][c];
                tp[c] += sp[l][c];
            }
        }
        partials.push(tn);
        partials.push(tp);
    }
}

/// The region has stopped changing: its size moved by at most one pixel in a thousand (at
/// least one pixel) since the last iteration; a large noisy plane flickers by a few pixels at
/// its rim forever. grow_finalize.wgsl tests the same.
pub fn stable(prev: u32, count: u32) -> bool {
    count.abs_diff(prev) <= (prev / 1000).max(1)
}

/// grow_finalize.wgsl: sum the partials in order, refit, decide convergence.
pub fn finalize(p: &GrowUniform, partials: &[[f32; 4]], st: &mut GrowState) {
    if st.done != 0 {
        return;
    }
    let (mut sn, mut sp) = ([0f32; 4], [0f32; 4]);
    for g in 0..partials.len() / 2 {
        for c in 0..4 {
            sn[c] += partials[2 * g][c];
            sp[c] += partials[2 * g + 1][c];
        }
    }
    let count = sn[3] as u32;
    let it = st.iter;
    st.counts[it.min(15) as usize] = count;
    st.iter = it + 1;
    if count == 0 || stable(st.count, count) || it + 1 >= p.max_iters {
        st.done = 1;
    }
    if count > 0 {
        let c = [sp[0] / sn[3], sp[1] / sn[3], sp[2] / sn[3]];
        let len = (sn[0] * sn[0] + sn[1] * sn[1] + sn[2] * sn[2]).sqrt();
        if len > 0.0 {
            let mut n = [sn[0] / len, sn[1] / len, sn[2] / len];
            let mut d = -(n[0] * c[0] + n[1] * c[1] + n[2] * c[2]);
            if d < 0.0 {
                n = [-n[0], -n[1], -n[2]];
                d = -d;
            }
            st.plane = [n[0], n[1], n[2], d];
        }
    }
    st.count = count;
}

/// The whole parallel grower on the CPU: returns the final labels and state.
pub fn grow(p: &GrowUniform, nf: &NormalFrame, init: GrowState) -> (Vec<u32>, GrowState) {
    let (w, h) = (p.width as usize, p.height as usize);
    let mut st = init;
    let mut labels = vec![NO_LABEL; w * h];
    let mut partials = Vec::new();
    for _ in 0..p.max_iters.max(1) {
        if st.done != 0 {
            break;
        }
        super::for_each_invocation(&mut labels, |i| mask_invocation(p, &st, nf, i));
        label_components(&mut labels, w, h);
        reduce(p, nf, &labels, &mut partials);
        finalize(p, &partials, &mut st);
    }
    (labels, st)
}
