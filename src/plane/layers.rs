//! A grown region that spans two parallel surfaces a small step apart (a sheet-metal flange on
//! the bench it lies on, a lid on its box) is cut to the surface that holds the seed.
//!
//! The grower accepts pixels within `max_dist_m` (8 mm) of the region's plane, so a face and a
//! parallel surface 4 mm below it (the flange of a 4 mm angle profile and the bench) grow into
//! one region, whose fit is the larger of the two: on randomized teach-ins at an angle's inside
//! corner the flange's plane came out as the bench's, and the taught crease lay 4 mm off it.
//! Seen from the seed, the two are two levels of the residuals about the region's fit: the seed
//! patch's level and the region's. Where they differ by more than a step that noise could make,
//! the pixels nearer the seed's level (the residuals averaged over 7×7 pixels), connected to the
//! seed, are the face. The cut is kept only where that face is parallel to the rest and the
//! level jumps at their border: a step between parallel surfaces, not a bend (multipath near a
//! crease) nor a surface that curves gently (a real sensor's depth bows a table: on 4 of the 24
//! real boxes of `mosd_boxes_learn` the seed on the table lay 2.0–2.3 mm off the table's fit,
//! and a cut without the border test took 10–15 % of the table and moved the edge line by
//! 2–3 mm).

use super::fit::fit;
use super::{NormalFrame, Region};

/// The smallest step between the seed's level and the region's that splits the region, metres.
pub const LAYER_MIN_STEP_M: f64 = 0.002;

/// The step must also be this many robust σ (1.4826 · MAD of the region's residuals) of the
/// region's own noise: the seed patch's median over about 100 pixels moves by σ/10 with noise,
/// so a level 15 times that far off is another surface (or a systematic error that the
/// parallel and border tests reject), not noise. (At 2.5σ, a 4 mm flange on a bench seen with
/// σ = 1.5 mm stayed merged.)
pub const LAYER_MIN_STEP_SIGMA: f64 = 1.5;

/// The seed's surface and the rest must be parallel within this many degrees: a step between
/// parallel surfaces. A region bent by multipath near a crease (up to 6 mm over 3 cm) or cut
/// along a structured-light depth terrace gives a band tilted far more, and stays whole.
pub const LAYER_MAX_TILT_DEG: f64 = 2.0;

/// Half-side of the seed patch whose median residual is the seed's level, pixels.
const SEED_HALF_PX: i64 = 5;

/// Half-side of the window the residuals are averaged over before the pixels are classed,
/// pixels: 7×7 pixels cut the noise σ sevenfold, so the classes follow the surfaces, not the
/// noise.
const SMOOTH_HALF_PX: i64 = 3;

/// Across the layer's border (from 2 px inside it to 2 px beyond it, 5 px apart), the averaged
/// residual must change by at least this fraction of the step, in the median over the border:
/// a step averaged over 7 px changes by 5/7 of itself there (2.4–3.0 mm for the 3.5–4 mm steps
/// of the randomized teach-ins' flanges), a gentle curve by its slope over 5 px and by the
/// noise the classing selects (0.47–0.49 mm for the 2.0–2.3 mm bows of the real tables).
pub const LAYER_BORDER_JUMP: f64 = 0.5;

/// `region` cut to the layer holding the seed (u, v) where it spans two parallel surfaces a
/// step apart ([`LAYER_MIN_STEP_M`], [`LAYER_MIN_STEP_SIGMA`], [`LAYER_MAX_TILT_DEG`],
/// [`LAYER_BORDER_JUMP`]); else `region` unchanged. A cut keeps at least `min_pixels` pixels,
/// and its plane is their least-squares fit.
pub fn seed_layer(
    nf: &NormalFrame,
    mut region: Region,
    (u, v): (i64, i64),
    min_pixels: usize,
) -> Region {
    // A third surface (a step on a step) is cut on the next pass.
    for _ in 0..2 {
        match cut_once(nf, &region, (u, v), min_pixels) {
            Some(r) => region = r,
            None => break,
        }
    }
    region
}

fn cut_once(nf: &NormalFrame, r: &Region, (u, v): (i64, i64), min_pixels: usize) -> Option<Region> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let n = r.mask.len();
    let valid = |i: usize| r.mask[i] && nf.vertices[i][3] > 0.0;
    let whole = fit(nf, &r.mask, 0, 3).ok()?;
    let res: Vec<f64> = (0..n)
        .map(|i| {
            let q = nf.vertices[i];
            if valid(i) {
                whole.plane.dist([q[0] as f64, q[1] as f64, q[2] as f64])
            } else {
                0.0
            }
        })
        .collect();
    let mut all: Vec<f64> = (0..n).filter(|&i| valid(i)).map(|i| res[i]).collect();
    if all.len() < 2 * min_pixels {
        return None;
    }
    let median = |v: &mut Vec<f64>| {
        let m = v.len() / 2;
        *v.select_nth_unstable_by(m, |a, b| a.total_cmp(b)).1
    };
    let level = median(&mut all);
    let mut dev: Vec<f64> = all.iter().map(|x| (x - level).abs()).collect();
    let sigma = 1.4826 * median(&mut dev);
    // The seed patch's pixels: its level, and where the layer's flood starts.
    let patch_px: Vec<usize> = ((v - SEED_HALF_PX).max(0)..=(v + SEED_HALF_PX).min(h - 1))
        .flat_map(|y| {
            ((u - SEED_HALF_PX).max(0)..=(u + SEED_HALF_PX).min(w - 1))
                .map(move |x| (y * w + x) as usize)
        })
        .filter(|&i| valid(i))
        .collect();
    if patch_px.len() < 10 {
        return None;
    }
    let seed_level = median(&mut patch_px.iter().map(|&i| res[i]).collect());
    let step = (seed_level - level).abs();
    if step < LAYER_MIN_STEP_M.max(LAYER_MIN_STEP_SIGMA * sigma) {
        return None;
    }
    let smooth = box_mean(
        &res,
        &valid,
        w as usize,
        h as usize,
        SMOOTH_HALF_PX as usize,
    );
    // The seed's layer: the pixels whose averaged residual is nearer its level than the
    // region's, connected (8-way) to the seed patch; a pixel of the other level with 5 of its 8
    // neighbours on the layer (a speck inside it) joins it.
    let mid = 0.5 * (seed_level + level);
    let upper = seed_level > level;
    let on = |i: usize| valid(i) && ((smooth[i] > mid) == upper);
    let mut layer = vec![false; n];
    let mut stack: Vec<usize> = patch_px.iter().copied().filter(|&i| on(i)).collect();
    for &i in &stack {
        layer[i] = true;
    }
    let at = |i: usize, dx: i64, dy: i64| {
        let (x, y) = ((i as i64) % w + dx, (i as i64) / w + dy);
        (x >= 0 && y >= 0 && x < w && y < h).then(|| (y * w + x) as usize)
    };
    while let Some(i) = stack.pop() {
        for (dx, dy) in neighbours_8() {
            if let Some(j) = at(i, dx, dy).filter(|&j| !layer[j] && on(j)) {
                layer[j] = true;
                stack.push(j);
            }
        }
    }
    let specks: Vec<usize> = (0..n)
        .filter(|&i| {
            r.mask[i]
                && !layer[i]
                && neighbours_8()
                    .filter(|&(dx, dy)| at(i, dx, dy).is_some_and(|j| layer[j]))
                    .count()
                    >= 5
        })
        .collect();
    for i in specks {
        layer[i] = true;
    }
    let rest: Vec<bool> = (0..n).map(|i| r.mask[i] && !layer[i]).collect();
    let (fl, fr) = (fit(nf, &layer, 0, 3).ok()?, fit(nf, &rest, 0, 3).ok()?);
    if fl.pixels < min_pixels || fl.plane.angle_deg(&fr.plane) > LAYER_MAX_TILT_DEG {
        return None;
    }
    // The jump across the border: from 2 px inside the layer to 2 px beyond it, along each
    // 4-neighbour step that leaves the layer for the rest.
    let mut jumps: Vec<f64> = Vec::new();
    for b in (0..n).filter(|&i| layer[i] && valid(i)) {
        for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let out = at(b, dx, dy).filter(|&j| rest[j]);
            let inner = at(b, -2 * dx, -2 * dy).filter(|&j| layer[j] && valid(j));
            let outer = out
                .and_then(|_| at(b, 3 * dx, 3 * dy))
                .filter(|&j| rest[j] && valid(j));
            if let (Some(a), Some(c)) = (inner, outer) {
                jumps.push((smooth[a] - smooth[c]).abs());
            }
        }
    }
    if jumps.len() < 10 || median(&mut jumps) < LAYER_BORDER_JUMP * step {
        return None;
    }
    Some(Region {
        pixels: layer.iter().filter(|&&m| m).count(),
        mask: layer,
        plane: fl.plane,
        iterations: r.iterations,
        converged: r.converged,
    })
}

/// The offsets of a pixel's 8 neighbours.
fn neighbours_8() -> impl Iterator<Item = (i64, i64)> {
    (-1..=1)
        .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
        .filter(|&d| d != (0, 0))
}

/// The mean of `v` over the `valid` pixels of the (2·half + 1)² window about each pixel (0 where
/// the window holds none), by summed-area tables.
fn box_mean(
    v: &[f64],
    valid: &impl Fn(usize) -> bool,
    w: usize,
    h: usize,
    half: usize,
) -> Vec<f64> {
    let (mut sum, mut cnt) = (
        vec![0.0f64; (w + 1) * (h + 1)],
        vec![0u32; (w + 1) * (h + 1)],
    );
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let (s, c) = if valid(i) { (v[i], 1) } else { (0.0, 0) };
            let j = (y + 1) * (w + 1) + x + 1;
            sum[j] = s + sum[j - 1] + sum[j - w - 1] - sum[j - w - 2];
            cnt[j] = c + cnt[j - 1] + cnt[j - w - 1] - cnt[j - w - 2];
        }
    }
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let (x0, y0) = (x.saturating_sub(half), y.saturating_sub(half));
            let (x1, y1) = ((x + half + 1).min(w), (y + half + 1).min(h));
            let a = |xx: usize, yy: usize| yy * (w + 1) + xx;
            let s = sum[a(x1, y1)] - sum[a(x0, y1)] - sum[a(x1, y0)] + sum[a(x0, y0)];
            let c = cnt[a(x1, y1)] + cnt[a(x0, y0)] - cnt[a(x0, y1)] - cnt[a(x1, y0)];
            if c > 0 {
                s / c as f64
            } else {
                0.0
            }
        })
        .collect()
}
