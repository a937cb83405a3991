//! Boundary adjacency (the paper's §4.3): the boundary pixels of each region that lie near a
//! boundary pixel of the other, in the image and in 3D, are the edge points.

use super::line::vertex;
use super::{EdgeError, EdgeParams};
use crate::plane::{NormalFrame, Region};

/// Pixels of `mask` with a 4-neighbour outside it (or on the image border).
pub fn inner_boundary(mask: &[bool], w: usize, h: usize) -> Vec<usize> {
    (0..w * h)
        .filter(|&i| {
            mask[i] && {
                let (x, y) = (i % w, i / w);
                x == 0
                    || y == 0
                    || x + 1 == w
                    || y + 1 == h
                    || !mask[i - 1]
                    || !mask[i + 1]
                    || !mask[i - w]
                    || !mask[i + w]
            }
        })
        .collect()
}

/// The edge points of two regions as pixel indices: boundary pixels of either within
/// `pixel_tol` pixels and `dist_tol_m` metres of a boundary pixel of the other. Where noisy
/// normals (structured-light depth steps, say) leave a band between the regions, the
/// tolerances widen (×2, then ×3) before giving up.
///
/// # Errors
/// Fewer than `min_edge_points` edge points even at the widest tolerance.
pub fn edge_pixels(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    p: &EdgeParams,
) -> Result<Vec<usize>, EdgeError> {
    let (w, h) = (nf.k.width as usize, nf.k.height as usize);
    let ba = inner_boundary(&a.mask, w, h);
    let bb = inner_boundary(&b.mask, w, h);
    let mut is_bb = vec![false; w * h];
    for &i in &bb {
        is_bb[i] = true;
    }
    let mut is_ba = vec![false; w * h];
    for &i in &ba {
        is_ba[i] = true;
    }
    let near = |i: usize, other: &[bool], t: i64, tol2: f64| -> bool {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let pi = vertex(nf.vertices[i]);
        for yy in (y - t).max(0)..=(y + t).min(h as i64 - 1) {
            for xx in (x - t).max(0)..=(x + t).min(w as i64 - 1) {
                let j = yy as usize * w + xx as usize;
                if other[j] && nf.vertices[j][3] > 0.0 {
                    let d = vertex(nf.vertices[j]) - pi;
                    if d.dot(&d) <= tol2 {
                        return true;
                    }
                }
            }
        }
        false
    };
    let mut edge = Vec::new();
    for scale in [1.0, 2.0, 3.0] {
        let t = (p.pixel_tol as f64 * scale).round() as i64;
        let tol2 = (p.dist_tol_m * scale).powi(2);
        edge = ba
            .iter()
            .copied()
            .filter(|&i| nf.vertices[i][3] > 0.0 && near(i, &is_bb, t, tol2))
            .collect();
        edge.extend(
            bb.iter()
                .copied()
                .filter(|&i| nf.vertices[i][3] > 0.0 && near(i, &is_ba, t, tol2)),
        );
        if edge.len() >= p.min_edge_points {
            return Ok(edge);
        }
    }
    Err(EdgeError::NoSharedBoundary {
        found: edge.len(),
        min: p.min_edge_points,
    })
}
