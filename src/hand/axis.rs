//! The arm's direction from a hand mask alone (without a skeleton): its principal axis, pointed
//! away from where it leaves the ROI, or from its narrow end to its wide end.

/// Principal axis of a mask through its pixels, pointing from the end that touches the ROI border
/// (the arm leaving the ROI) toward the other; from the centroid toward `c` otherwise.
pub(super) fn principal_dir(mask: &[bool], w: usize, h: usize, c: (f64, f64)) -> [f64; 2] {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        n += 1.0;
        sx += (i % w) as f64;
        sy += (i / w) as f64;
    }
    let (mx, my) = (sx / n, sy / n);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    let mut border = (0.0, 0.0, 0.0);
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        cxx += (x - mx) * (x - mx);
        cxy += (x - mx) * (y - my);
        cyy += (y - my) * (y - my);
        if x == 0.0 || y == 0.0 || x == (w - 1) as f64 || y == (h - 1) as f64 {
            border = (border.0 + x, border.1 + y, border.2 + 1.0);
        }
    }
    let ang = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let mut d = [ang.cos(), ang.sin()];
    // Orient: away from the border contact (the arm), or toward the palm centre.
    let (fx, fy) = if border.2 > 0.0 {
        (mx - border.0 / border.2, my - border.1 / border.2)
    } else {
        (c.0 - mx, c.1 - my)
    };
    if d[0] * fx + d[1] * fy < 0.0 {
        d = [-d[0], -d[1]];
    }
    d
}

/// Orients axis `d` from the mask's narrower end toward its wider end (perpendicular extent of
/// the pixels beyond a third of the half-length on each side).
pub(super) fn narrow_to_wide(mask: &[bool], w: usize, d: [f64; 2]) -> [f64; 2] {
    let pts: Vec<(f64, f64)> = mask
        .iter()
        .enumerate()
        .filter(|(_, &m)| m)
        .map(|(i, _)| ((i % w) as f64, (i / w) as f64))
        .collect();
    let n = pts.len().max(1) as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let along = |p: &(f64, f64)| (p.0 - mx) * d[0] + (p.1 - my) * d[1];
    let across = |p: &(f64, f64)| -(p.0 - mx) * d[1] + (p.1 - my) * d[0];
    let half = pts.iter().map(|p| along(p).abs()).fold(0.0, f64::max);
    let extent = |sign: f64| {
        let v: Vec<f64> = pts
            .iter()
            .filter(|p| along(p) * sign > half / 3.0)
            .map(across)
            .collect();
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let (pos, neg) = (extent(1.0), extent(-1.0));
    if pos.is_finite() && neg.is_finite() && pos < neg {
        [-d[0], -d[1]]
    } else {
        d
    }
}
