//! Least-squares plane fit (nalgebra SVD) on a region's interior, eroded away from its boundary
//! where the normals are rounded (the cause of the paper's inward corner bias).

use super::{NormalFrame, Plane, PlaneError};
use nalgebra::{Matrix3, Vector3};

/// A fitted plane with its support.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FittedPlane {
    pub plane: Plane,
    /// Pixels used for the fit (after erosion).
    pub pixels: usize,
    /// RMS distance of those points from the plane, metres.
    pub rms_m: f64,
}

/// Erodes a mask with a (2r+1)² square: a pixel stays when every pixel within r is in the mask.
pub fn erode(mask: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    if r == 0 {
        return mask.to_vec();
    }
    // Separable: rows then columns, each a running count of members in the window.
    let pass = |src: &[bool], along_rows: bool| -> Vec<bool> {
        let mut out = vec![false; w * h];
        let (outer, inner) = if along_rows { (h, w) } else { (w, h) };
        for o in 0..outer {
            let at = |i: usize| if along_rows { o * w + i } else { i * w + o };
            for i in 0..inner {
                let lo = i.saturating_sub(r);
                let hi = (i + r).min(inner - 1);
                out[at(i)] = i >= r && i + r < inner && (lo..=hi).all(|j| src[at(j)]);
            }
        }
        out
    };
    let rows = pass(mask, true);
    pass(&rows, false)
}

/// Fits a plane to the valid vertices of `mask` eroded by `erode_px`; falls back to the
/// un-eroded mask when erosion leaves fewer than `min_pixels`.
pub fn fit(
    nf: &NormalFrame,
    mask: &[bool],
    erode_px: usize,
    min_pixels: usize,
) -> Result<FittedPlane, PlaneError> {
    let (w, h) = (nf.k.width as usize, nf.k.height as usize);
    let eroded = erode(mask, w, h, erode_px);
    let count = |m: &[bool]| {
        m.iter()
            .enumerate()
            .filter(|&(i, &b)| b && nf.vertices[i][3] > 0.0)
            .count()
    };
    let use_mask = if count(&eroded) >= min_pixels.max(3) {
        &eroded[..]
    } else {
        mask
    };
    let mut c = Vector3::zeros();
    let mut n = 0usize;
    for (i, &b) in use_mask.iter().enumerate() {
        if b && nf.vertices[i][3] > 0.0 {
            let q = nf.vertices[i];
            c += Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64);
            n += 1;
        }
    }
    if n < 3 {
        return Err(PlaneError::Fit(format!("only {n} points")));
    }
    c /= n as f64;
    let mut s = Matrix3::zeros();
    for (i, &b) in use_mask.iter().enumerate() {
        if b && nf.vertices[i][3] > 0.0 {
            let q = nf.vertices[i];
            let d = Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64) - c;
            s += d * d.transpose();
        }
    }
    let svd = s.svd(true, true);
    let vt = svd
        .v_t
        .ok_or_else(|| PlaneError::Fit("SVD did not converge".into()))?;
    let k = (0..3)
        .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
        .unwrap_or(2);
    let normal = vt.row(k).transpose();
    let plane = Plane::through([c.x, c.y, c.z], [normal.x, normal.y, normal.z])
        .ok_or_else(|| PlaneError::Fit("degenerate normal".into()))?;
    let rms = (svd.singular_values[k] / n as f64).sqrt();
    Ok(FittedPlane {
        plane,
        pixels: n,
        rms_m: rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erosion_shrinks_a_square_by_r() {
        let (w, h) = (12, 10);
        let mask: Vec<bool> = (0..w * h)
            .map(|i| (2..9).contains(&(i % w)) && (1..8).contains(&(i / w)))
            .collect();
        let e = erode(&mask, w, h, 2);
        let kept: Vec<usize> = (0..w * h).filter(|&i| e[i]).collect();
        assert_eq!(kept.len(), 3 * 3);
        assert!(kept
            .iter()
            .all(|&i| (4..7).contains(&(i % w)) && (3..6).contains(&(i / w))));
    }
}
