//! The palm as the largest empty circle of the hand contour: the Voronoi vertex (circumcentre of
//! a Delaunay triangle of contour points, via spade) inside the hand that is farthest from every
//! contour point — after Gesing's result that the largest empty circle's centre is a Voronoi
//! vertex. Plus the brute-force distance-transform version the tests compare it with.

use spade::{DelaunayTriangulation, Point2, Triangulation};

/// A circle in pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Circle {
    pub cx: f64,
    pub cy: f64,
    pub r: f64,
}

/// Delaunay triangulation of the distinct contour points; `None` below three.
fn triangulate(contour: &[(i32, i32)]) -> Option<DelaunayTriangulation<Point2<f64>>> {
    let mut pts: Vec<Point2<f64>> = contour
        .iter()
        .map(|&(x, y)| Point2::new(x as f64, y as f64))
        .collect();
    pts.sort_by(|a, b| {
        (a.x, a.y)
            .partial_cmp(&(b.x, b.y))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    pts.dedup();
    if pts.len() < 3 {
        return None;
    }
    DelaunayTriangulation::bulk_load(pts).ok()
}

/// Largest empty circle of `contour` whose centre lies inside the mask (`inside(x, y)`).
/// `None` for fewer than three distinct points or no Voronoi vertex inside.
pub fn largest_empty_circle(
    contour: &[(i32, i32)],
    inside: impl Fn(f64, f64) -> bool,
) -> Option<Circle> {
    empty_circles(contour, inside)
        .into_iter()
        .max_by(|a, b| a.r.total_cmp(&b.r))
}

/// Every empty circle of `contour` centred on a Voronoi vertex inside the mask (`inside`): the
/// candidates among which [`largest_empty_circle`] takes the largest.
pub fn empty_circles(contour: &[(i32, i32)], inside: impl Fn(f64, f64) -> bool) -> Vec<Circle> {
    let Some(t) = triangulate(contour) else {
        return Vec::new();
    };
    t.inner_faces()
        .filter_map(|f| {
            let (c, r2) = f.circumcircle();
            (r2.is_finite() && c.x.is_finite() && c.y.is_finite() && inside(c.x, c.y)).then(|| {
                Circle {
                    cx: c.x,
                    cy: c.y,
                    r: r2.sqrt(),
                }
            })
        })
        .collect()
}

/// Brute force: the mask pixel farthest from every contour point (the maximum of the distance
/// transform), as a circle. For tests and comparison.
pub fn inscribed_circle_brute(mask: &[bool], w: usize, contour: &[(i32, i32)]) -> Option<Circle> {
    let mut best: Option<Circle> = None;
    for (i, &m) in mask.iter().enumerate() {
        if !m {
            continue;
        }
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        let d2 = contour
            .iter()
            .map(|&(cx, cy)| (cx as f64 - x).powi(2) + (cy as f64 - y).powi(2))
            .fold(f64::INFINITY, f64::min);
        if best.is_none_or(|b| d2 > b.r * b.r) {
            best = Some(Circle {
                cx: x,
                cy: y,
                r: d2.sqrt(),
            });
        }
    }
    best
}

/// Voronoi edges of the contour points that lie inside the hand (both ends inside), for overlays:
/// segments between the circumcentres of adjacent Delaunay triangles.
pub fn voronoi_edges(
    contour: &[(i32, i32)],
    inside: impl Fn(f64, f64) -> bool,
) -> Vec<([f64; 2], [f64; 2])> {
    let Some(t) = triangulate(contour) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for e in t.undirected_edges() {
        let d = e.as_directed();
        if let (Some(a), Some(b)) = (d.face().as_inner(), d.rev().face().as_inner()) {
            let (ca, cb) = (a.circumcenter(), b.circumcenter());
            if inside(ca.x, ca.y) && inside(cb.x, cb.y) {
                out.push(([ca.x, ca.y], [cb.x, cb.y]));
            }
        }
    }
    out
}
