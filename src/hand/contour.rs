//! Border following (Moore-neighbour tracing) of a binary mask's outer contour, and the convex
//! hull of a contour (Andrew's monotone chain).

/// A mask of `w × h` pixels; true = foreground.
pub struct Mask<'a> {
    pub w: usize,
    pub h: usize,
    pub px: &'a [bool],
}

impl Mask<'_> {
    fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.px[y as usize * self.w + x as usize]
    }
}

// The 8 neighbours clockwise (image coordinates, y down) starting at west.
const DIRS: [(i64, i64); 8] = [
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
];

/// The outer contour of the 8-connected component that holds the first foreground pixel in
/// raster order: ordered (clockwise on screen), closed (the last point neighbours the first), one
/// pixel thick, each boundary pixel once per visit. Empty when the mask is empty; one point for a
/// single pixel.
pub fn outer_contour(m: &Mask<'_>) -> Vec<(i32, i32)> {
    let Some(start) = m.px.iter().position(|&b| b) else {
        return Vec::new();
    };
    let s = ((start % m.w) as i64, (start / m.w) as i64);
    let dir_of = |dx: i64, dy: i64| DIRS.iter().position(|&d| d == (dx, dy)).unwrap_or(0);
    // Moore-neighbour tracing: from pixel p with a background neighbour b, search p's neighbours
    // clockwise starting after b; the first foreground one is the next contour pixel and the one
    // searched just before it becomes its background neighbour. The start pixel is the first in
    // raster order, so its west neighbour is background.
    let step = |p: (i64, i64), back: usize| -> Option<((i64, i64), usize)> {
        for k in 1..=8 {
            let d = (back + k) % 8;
            let q = (p.0 + DIRS[d].0, p.1 + DIRS[d].1);
            if m.at(q.0, q.1) {
                let prev = (back + k - 1) % 8;
                let b = (p.0 + DIRS[prev].0, p.1 + DIRS[prev].1);
                return Some((q, dir_of(b.0 - q.0, b.1 - q.1)));
            }
        }
        None
    };
    let mut out = vec![(s.0 as i32, s.1 as i32)];
    let Some((second, mut back)) = step(s, 0) else {
        return out;
    };
    let mut p = second;
    // Stop when the start is left again the same way it was first left (Jacob's criterion).
    for _ in 0..4 * m.w * m.h + 8 {
        if p == s {
            match step(p, back) {
                Some((q, _)) if q == second => return out,
                _ => {}
            }
        }
        out.push((p.0 as i32, p.1 as i32));
        let Some((q, b)) = step(p, back) else { break };
        p = q;
        back = b;
    }
    out
}

/// Convex hull of points, counter-clockwise in math orientation (clockwise on screen), no
/// repeated or collinear points.
pub fn convex_hull(pts: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut p: Vec<(i64, i64)> = pts.iter().map(|&(x, y)| (x as i64, y as i64)).collect();
    p.sort_unstable();
    p.dedup();
    if p.len() < 3 {
        return p.iter().map(|&(x, y)| (x as i32, y as i32)).collect();
    }
    let cross = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(i64, i64)> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<(i64, i64)> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
        .into_iter()
        .map(|(x, y)| (x as i32, y as i32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask_of(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let w = rows[0].len();
        (
            rows.iter()
                .flat_map(|r| r.chars().map(|c| c == '#'))
                .collect(),
            w,
            rows.len(),
        )
    }

    #[test]
    fn contour_of_a_square_is_its_ring_in_order() {
        let (px, w, h) = mask_of(&["......", ".####.", ".####.", ".####.", "......"]);
        let c = outer_contour(&Mask { w, h, px: &px });
        assert_eq!(c.len(), 10, "{c:?}");
        assert_eq!(c[0], (1, 1));
        for k in 0..c.len() {
            let (a, b) = (c[k], c[(k + 1) % c.len()]);
            assert!(
                (a.0 - b.0).abs() <= 1 && (a.1 - b.1).abs() <= 1,
                "{a:?} → {b:?} not adjacent"
            );
        }
        let mut u = c.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), c.len(), "each boundary pixel once");
    }

    #[test]
    fn contour_follows_a_thin_spur_both_ways() {
        let (px, w, h) = mask_of(&[
            ".......", "...#...", "...#...", ".#####.", ".#####.", ".......",
        ]);
        let c = outer_contour(&Mask { w, h, px: &px });
        // The spur's tip is visited once, its stem twice (up and down).
        assert_eq!(c.iter().filter(|&&p| p == (3, 1)).count(), 1);
        assert_eq!(c.iter().filter(|&&p| p == (3, 2)).count(), 2);
        assert!(outer_contour(&Mask {
            w: 3,
            h: 3,
            px: &[false; 9]
        })
        .is_empty());
        let one = [false, false, false, false, true, false, false, false, false];
        assert_eq!(
            outer_contour(&Mask {
                w: 3,
                h: 3,
                px: &one
            }),
            vec![(1, 1)]
        );
    }

    #[test]
    fn hull_of_an_l_shape() {
        let pts = [(0, 0), (0, 4), (1, 1), (4, 0), (1, 4), (4, 1), (2, 2)];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 5, "{h:?}");
        assert!(!h.contains(&(1, 1)) && !h.contains(&(2, 2)));
    }
}
