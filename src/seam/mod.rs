//! Seams of several edges: a polyline through the faces an operator confirmed in turn, its
//! interior corners where three planes meet (computed analytically when they are well
//! conditioned, else the nearest points of the two edge lines, with a warning), closed when its
//! last edge meets its first. An edge may be an outline of a face (where it ends against nothing
//! in view, [`crate::edge::outline`]): it stands between the face and the plane through the
//! outline perpendicular to it, so its corners are three-plane corners too.

pub mod program;

use crate::plane::Plane;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// Which faces each further edge lies between.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum SeamMode {
    /// The new face and the face confirmed just before it (a bracket's edges in turn).
    #[default]
    Chain,
    /// The new face and the first face (a tray's floor, a lid: the first face is in every edge).
    Reference,
}

/// Three planes meet at a corner only when the normals' determinant is at least this (1 for
/// three perpendicular planes, 0 when two are parallel or all three share a line direction).
/// 0.15 is a third plane about 9° from being parallel to the other two planes' edge.
pub const MIN_CORNER_DET: f64 = 0.15;

/// An analytic corner farther than this from both edges' own ends is not believed either (a
/// plane fitted to the wrong surface): metres.
pub const MAX_CORNER_SHIFT_M: f64 = 0.05;

/// How far beyond the seam's extent (the largest distance between its interior corners) the
/// corner of its last and first edge may lie for the seam to close, as a multiple of it.
pub const CLOSE_EXTENT: f64 = 1.5;

/// What kind of edge a seam edge is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeKind {
    /// Where two confirmed faces' planes meet.
    #[default]
    Intersection,
    /// Where a confirmed face ends against a depth jump; its second plane is the boundary
    /// plane through the outline, perpendicular to the face.
    Outline,
}

/// One edge of a seam: the faces (indices into the seam's planes) and its ends as measured on
/// its own (before the corners join it to its neighbours).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SeamEdge {
    pub faces: [usize; 2],
    pub start: [f64; 3],
    pub end: [f64; 3],
    pub kind: EdgeKind,
}

/// One taught edge before the seam is assembled: its measured ends and, for an outline, the
/// boundary plane standing in for the face out of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    pub start: [f64; 3],
    pub end: [f64; 3],
    pub outline: Option<Plane>,
}

/// The seam through `pieces` (edge i taught with face i + 1, see [`edge_faces`]) on the
/// confirmed faces' planes. A face confirmed for an outline is the face it outlines again: in
/// chain mode the next edge joins that face. Each outline's boundary plane is appended to the
/// planes, and its edge lies between the outlined face and it.
pub fn assemble(mode: SeamMode, face_planes: Vec<Plane>, pieces: &[Piece]) -> Option<Seam> {
    if face_planes.len() != pieces.len() + 1 {
        return None;
    }
    let mut alias: Vec<usize> = (0..face_planes.len()).collect();
    let mut planes = face_planes;
    let mut edges = Vec::with_capacity(pieces.len());
    for (i, pc) in pieces.iter().enumerate() {
        let [a, b] = edge_faces(mode, i);
        let a = alias[a];
        let (faces, kind) = match pc.outline {
            Some(bp) => {
                alias[b] = a;
                planes[b] = planes[a];
                planes.push(bp);
                ([a, planes.len() - 1], EdgeKind::Outline)
            }
            None => ([a, alias[b]], EdgeKind::Intersection),
        };
        edges.push(SeamEdge {
            faces,
            start: pc.start,
            end: pc.end,
            kind,
        });
    }
    build(mode, planes, edges)
}

/// How a corner of the polyline was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CornerKind {
    /// A free end of the first or last edge (measured on the edge).
    End,
    /// Where three planes meet.
    ThreePlanes,
    /// The planes were ill conditioned: the midpoint of the two edge lines' nearest points.
    NearestPoints,
}

/// A vertex of the seam's polyline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Corner {
    pub p: [f64; 3],
    pub kind: CornerKind,
    /// The normals' determinant of the three planes (for interior corners).
    pub det: Option<f64>,
}

/// A taught seam: planes, edges, the polyline's corners in order, and whether it is closed (its
/// first and last corner are then the same point).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Seam {
    pub mode: SeamMode,
    pub planes: Vec<Plane>,
    pub edges: Vec<SeamEdge>,
    pub corners: Vec<Corner>,
    pub closed: bool,
    pub warnings: Vec<String>,
}

fn v(p: [f64; 3]) -> Vector3<f64> {
    Vector3::from(p)
}

fn arr(x: Vector3<f64>) -> [f64; 3] {
    [x.x, x.y, x.z]
}

/// The point where three planes meet and the normals' determinant, when it is at least
/// [`MIN_CORNER_DET`].
pub fn corner3(a: &Plane, b: &Plane, c: &Plane) -> (Option<[f64; 3]>, f64) {
    let m = Matrix3::from_rows(&[
        v(a.normal).transpose(),
        v(b.normal).transpose(),
        v(c.normal).transpose(),
    ]);
    let det = m.determinant().abs();
    if !(det >= MIN_CORNER_DET) {
        return (None, det);
    }
    let p = m
        .lu()
        .solve(&Vector3::new(-a.d, -b.d, -c.d))
        .filter(|x| x.iter().all(|c| c.is_finite()));
    (p.map(arr), det)
}

/// The midpoint of the nearest points of lines `a0→a1` and `b0→b1`; for (nearly) parallel
/// lines, the midpoint of `a`'s end nearest `b` and `b`'s end nearest `a`.
pub fn nearest_points(a: [[f64; 3]; 2], b: [[f64; 3]; 2]) -> [f64; 3] {
    let (p, q) = (v(a[0]), v(b[0]));
    let (u, w) = (v(a[1]) - p, v(b[1]) - q);
    let r = p - q;
    let (aa, bb, cc, dd, ee) = (u.dot(&u), u.dot(&w), w.dot(&w), u.dot(&r), w.dot(&r));
    let den = aa * cc - bb * bb;
    if den > 1e-9 * aa * cc && aa > 0.0 && cc > 0.0 {
        let s = (bb * ee - cc * dd) / den;
        let t = (aa * ee - bb * dd) / den;
        return arr((p + u * s + q + w * t) / 2.0);
    }
    // Parallel: join the two nearest ends.
    let mut best = (f64::INFINITY, a[1], b[0]);
    for x in a {
        for y in b {
            let d = (v(x) - v(y)).norm();
            if d < best.0 {
                best = (d, x, y);
            }
        }
    }
    arr((v(best.1) + v(best.2)) / 2.0)
}

/// [`nearest_points`] of the two edges' lines, unless that lies farther than
/// [`MAX_CORNER_SHIFT_M`] or half the edge's length from either edge's nearer end (lines close
/// to parallel meet far away): then the midpoint of those two ends.
fn bounded_nearest(e: &SeamEdge, f: &SeamEdge) -> [f64; 3] {
    let p = nearest_points([e.start, e.end], [f.start, f.end]);
    let near = |x: &SeamEdge| {
        let gap = [x.start, x.end]
            .into_iter()
            .map(|q| dist(q, p))
            .fold(f64::INFINITY, f64::min);
        gap <= MAX_CORNER_SHIFT_M.max(0.5 * dist(x.start, x.end))
    };
    if near(e) && near(f) {
        return p;
    }
    let mut best = (f64::INFINITY, e.end, f.start);
    for x in [e.start, e.end] {
        for y in [f.start, f.end] {
            if dist(x, y) < best.0 {
                best = (dist(x, y), x, y);
            }
        }
    }
    arr((v(best.1) + v(best.2)) / 2.0)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (v(a) - v(b)).norm()
}

/// The faces of the `i`-th edge (0-based) for `mode`: edge i joins face i+1 to face i (chain)
/// or to face 0 (reference).
pub fn edge_faces(mode: SeamMode, i: usize) -> [usize; 2] {
    match mode {
        SeamMode::Chain => [i, i + 1],
        SeamMode::Reference => [0, i + 1],
    }
}

/// The three distinct planes of two edges, when there are exactly three.
fn three(e: &SeamEdge, f: &SeamEdge) -> Option<[usize; 3]> {
    let mut ids: Vec<usize> = e.faces.iter().chain(&f.faces).copied().collect();
    ids.sort_unstable();
    ids.dedup();
    (ids.len() == 3).then(|| [ids[0], ids[1], ids[2]])
}

/// The corner joining edges `e` and `f`: analytic when their three planes are well conditioned
/// and it lies near them, else the lines' nearest points (with a warning in `warn`).
fn join(planes: &[Plane], e: &SeamEdge, f: &SeamEdge, warn: &mut Vec<String>) -> Corner {
    let fallback = bounded_nearest(e, f);
    let Some([a, b, c]) = three(e, f) else {
        warn.push(format!(
            "edges {:?} and {:?} do not share a face: joined at their lines' nearest points",
            e.faces, f.faces
        ));
        return Corner {
            p: fallback,
            kind: CornerKind::NearestPoints,
            det: None,
        };
    };
    let (p, det) = corner3(&planes[a], &planes[b], &planes[c]);
    // The lines' own meeting point (their ends may stop short of the corner).
    let lines_meet = nearest_points([e.start, e.end], [f.start, f.end]);
    match p {
        Some(p) if dist(p, lines_meet) <= MAX_CORNER_SHIFT_M => Corner {
            p,
            kind: CornerKind::ThreePlanes,
            det: Some(det),
        },
        Some(p) => {
            warn.push(format!(
                "faces {a}, {b}, {c} meet {:.0} mm from where edges {:?} and {:?} come closest: joined at the edges' nearest points",
                dist(p, lines_meet) * 1000.0,
                e.faces,
                f.faces
            ));
            Corner {
                p: fallback,
                kind: CornerKind::NearestPoints,
                det: Some(det),
            }
        }
        None => {
            warn.push(format!(
                "faces {a}, {b}, {c} are ill conditioned (normals' determinant {det:.3} < {MIN_CORNER_DET}): edges {:?} and {:?} are joined at their lines' nearest points",
                e.faces, f.faces
            ));
            Corner {
                p: fallback,
                kind: CornerKind::NearestPoints,
                det: Some(det),
            }
        }
    }
}

/// The free end of `e`: the one farther from `towards`.
fn free_end(e: &SeamEdge, towards: [f64; 3]) -> [f64; 3] {
    if dist(e.start, towards) >= dist(e.end, towards) {
        e.start
    } else {
        e.end
    }
}

/// The seam through `edges` (in teaching order) on `planes`: interior corners by
/// [`join`], the first and last edge's free ends, closed when the last edge and the first meet
/// at a well-conditioned corner ahead of both free ends (see [`CLOSE_EXTENT`]).
pub fn build(mode: SeamMode, planes: Vec<Plane>, edges: Vec<SeamEdge>) -> Option<Seam> {
    let first = *edges.first()?;
    let last = *edges.last()?;
    let mut warnings = Vec::new();
    let interior: Vec<Corner> = edges
        .windows(2)
        .map(|w| join(&planes, &w[0], &w[1], &mut warnings))
        .collect();
    let (start, end) = match (interior.first(), interior.last()) {
        (Some(a), Some(b)) => (free_end(&first, a.p), free_end(&last, b.p)),
        _ => (first.start, first.end),
    };
    let mut closed = false;
    let mut corners = Vec::with_capacity(interior.len() + 2);
    if edges.len() >= 3 {
        if let Some([a, b, c]) = three(&last, &first) {
            if let (Some(p), det) = corner3(&planes[a], &planes[b], &planes[c]) {
                // The corner must lie ahead of both open ends, in the direction each edge runs
                // away from its interior corner (its measured free end may stop short of it on
                // a face with dropouts), and not beyond the seam's own size.
                let (c1, cn) = (interior[0].p, interior[interior.len() - 1].p);
                let ahead = |from: [f64; 3], free: [f64; 3]| {
                    (v(p) - v(from)).dot(&(v(free) - v(from))) > 0.0
                };
                let extent = interior
                    .iter()
                    .flat_map(|a| interior.iter().map(move |b| dist(a.p, b.p)))
                    .fold(0.0, f64::max);
                let within = dist(p, c1).max(dist(p, cn)) <= CLOSE_EXTENT * extent;
                if ahead(c1, start) && ahead(cn, end) && within {
                    closed = true;
                    let c = Corner {
                        p,
                        kind: CornerKind::ThreePlanes,
                        det: Some(det),
                    };
                    corners.push(c);
                    corners.extend(interior.iter().copied());
                    corners.push(c);
                }
            }
        }
    }
    if !closed {
        corners.push(Corner {
            p: start,
            kind: CornerKind::End,
            det: None,
        });
        corners.extend(interior.iter().copied());
        corners.push(Corner {
            p: end,
            kind: CornerKind::End,
            det: None,
        });
    }
    Some(Seam {
        mode,
        planes,
        edges,
        corners,
        closed,
        warnings,
    })
}

/// A taught edge of a seam: between two confirmed faces, or an outline of one.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Taught {
    Intersection(crate::edge::EdgeResult),
    Outline(crate::edge::outline::OutlineEdge),
}

impl Taught {
    /// The accurate segment (intersection) or the fitted outline.
    pub fn segment(&self) -> &crate::edge::Segment {
        match self {
            Taught::Intersection(e) => e.segment(crate::edge::Method::Accurate),
            Taught::Outline(o) => &o.segment,
        }
    }
}

/// The edge taught by confirming region `b` after region `a`: an outline of `a` near the
/// pointed pixel `near_px` when `b` is the same face again (they share more than
/// [`crate::edge::SAME_FACE_PCT`] and their planes are closer than the edge's smallest angle),
/// else the two faces' intersection.
pub fn teach_edge(
    nf: &crate::plane::NormalFrame,
    a: &crate::plane::Region,
    b: &crate::plane::Region,
    near_px: (i64, i64),
    ep: &crate::edge::EdgeParams,
    op: &crate::edge::outline::OutlineParams,
) -> Result<Taught, crate::edge::EdgeError> {
    if crate::edge::overlap_pct(a, b) > crate::edge::SAME_FACE_PCT
        && a.plane.angle_deg(&b.plane) < ep.min_angle_deg
    {
        let plane = crate::plane::fit::fit(nf, &a.mask, ep.erode_px, 50)?.plane;
        crate::edge::outline::find_outline(nf, a, &plane, near_px, op).map(Taught::Outline)
    } else {
        crate::edge::find_edge(nf, a, b, ep).map(Taught::Intersection)
    }
}

/// The seam through taught edges in teaching order (edge i between the faces [`edge_faces`]
/// gives): each face's plane as fitted for the first edge it is in, each intersection's ends
/// from its accurate segment, each outline's from its fitted run.
pub fn from_edge_results(mode: SeamMode, results: &[&Taught]) -> Option<Seam> {
    let mut planes: Vec<Option<Plane>> = vec![None; results.len() + 1];
    let mut pieces = Vec::with_capacity(results.len());
    for (i, e) in results.iter().enumerate() {
        let faces = edge_faces(mode, i);
        let s = e.segment();
        let outline = match e {
            Taught::Intersection(r) => {
                for (j, f) in faces.iter().enumerate() {
                    planes[*f].get_or_insert(r.planes[j].plane);
                }
                None
            }
            Taught::Outline(o) => {
                planes[faces[0]].get_or_insert(o.plane);
                planes[faces[1]].get_or_insert(o.plane);
                Some(o.boundary)
            }
        };
        pieces.push(Piece {
            start: s.start,
            end: s.end,
            outline,
        });
    }
    // Every face is in some edge: reference mode's faces 1.. each in one, face 0 in all.
    let planes = planes.into_iter().collect::<Option<Vec<_>>>()?;
    assemble(mode, planes, &pieces)
}

impl Seam {
    /// The polyline's corner positions in order.
    pub fn points(&self) -> Vec<[f64; 3]> {
        self.corners.iter().map(|c| c.p).collect()
    }

    /// The faces of segment `i` (between corner i and i + 1).
    pub fn segment_faces(&self, i: usize) -> [usize; 2] {
        self.edges[i.min(self.edges.len() - 1)].faces
    }
}

/// The Hausdorff distance between two polylines (metres): the largest distance from a point of
/// either to the other, with each sampled every millimetre.
pub fn hausdorff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let one_way = |x: &[[f64; 3]], y: &[[f64; 3]]| {
        let mut worst: f64 = 0.0;
        for w in x.windows(2) {
            let n = ((dist(w[0], w[1]) / 0.001).ceil() as usize).clamp(1, 100_000);
            for s in 0..=n {
                let t = s as f64 / n as f64;
                let p = arr(v(w[0]) + (v(w[1]) - v(w[0])) * t);
                let d = y
                    .windows(2)
                    .map(|q| crate::edge::line::to_segment(p, q[0], q[1]))
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(d);
            }
        }
        worst
    };
    if a.len() < 2 || b.len() < 2 {
        return f64::INFINITY;
    }
    one_way(a, b).max(one_way(b, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(n: [f64; 3], d: f64) -> Plane {
        Plane { normal: n, d }
    }

    #[test]
    fn three_perpendicular_planes_meet_at_their_corner_and_parallel_ones_do_not() {
        let (p, det) = corner3(
            &plane([1.0, 0.0, 0.0], -0.1),
            &plane([0.0, 1.0, 0.0], -0.2),
            &plane([0.0, 0.0, 1.0], -1.3),
        );
        let p = p.unwrap();
        assert!((det - 1.0).abs() < 1e-12);
        assert!(dist(p, [0.1, 0.2, 1.3]) < 1e-12);
        let (p, det) = corner3(
            &plane([1.0, 0.0, 0.0], -0.1),
            &plane([0.0, 1.0, 0.0], -0.2),
            &plane([0.0, 1.0, 0.0], -0.5),
        );
        assert!(p.is_none() && det < 1e-12);
    }

    #[test]
    fn nearest_points_of_crossing_and_parallel_lines() {
        // Skew lines 2 cm apart in z: the midpoint between them.
        let p = nearest_points(
            [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]],
            [[0.5, -1.0, 1.02], [0.5, 1.0, 1.02]],
        );
        assert!(dist(p, [0.5, 0.0, 1.01]) < 1e-12, "{p:?}");
        let p = nearest_points(
            [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]],
            [[1.2, 0.1, 1.0], [2.0, 0.1, 1.0]],
        );
        assert!(dist(p, [1.1, 0.05, 1.0]) < 1e-12, "{p:?}");
    }

    /// A tray's floor z = 0 (normal +z) and four inner walls of a 0.4 × 0.3 m tray.
    fn tray() -> (Vec<Plane>, Vec<SeamEdge>) {
        let planes = vec![
            plane([0.0, 0.0, 1.0], 0.0),
            plane([0.0, -1.0, 0.0], 0.15),
            plane([-1.0, 0.0, 0.0], 0.2),
            plane([0.0, 1.0, 0.0], 0.15),
            plane([1.0, 0.0, 0.0], 0.2),
        ];
        // Edges measured 3 mm short of each corner.
        let e = |i: usize, a: [f64; 3], b: [f64; 3]| SeamEdge {
            faces: [0, i],
            start: a,
            end: b,
            kind: EdgeKind::Intersection,
        };
        let edges = vec![
            e(1, [-0.197, 0.15, 0.0], [0.197, 0.15, 0.0]),
            e(2, [0.2, 0.147, 0.0], [0.2, -0.147, 0.0]),
            e(3, [0.197, -0.15, 0.0], [-0.197, -0.15, 0.0]),
            e(4, [-0.2, -0.147, 0.0], [-0.2, 0.147, 0.0]),
        ];
        (planes, edges)
    }

    #[test]
    fn hausdorff_is_the_largest_gap_either_way() {
        let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let b = [[0.0, 0.003, 0.0], [0.5, 0.001, 0.0], [1.0, 0.0, 0.0]];
        assert!((hausdorff(&a, &b) - 0.003).abs() < 1e-9);
        // A polyline that stops short is as far off as the part it misses.
        let c = [[0.0, 0.0, 0.0], [0.9, 0.0, 0.0]];
        assert!((hausdorff(&a, &c) - 0.1).abs() < 1e-9);
    }

    #[test]
    fn a_tray_in_reference_mode_is_closed_with_exact_corners() {
        let (planes, edges) = tray();
        let s = build(SeamMode::Reference, planes, edges).unwrap();
        assert!(s.closed, "{:?}", s.warnings);
        assert!(s.warnings.is_empty());
        let want = [
            [-0.2, 0.15],
            [0.2, 0.15],
            [0.2, -0.15],
            [-0.2, -0.15],
            [-0.2, 0.15],
        ];
        assert_eq!(s.corners.len(), 5);
        for (c, w) in s.corners.iter().zip(want) {
            assert!(dist(c.p, [w[0], w[1], 0.0]) < 1e-12, "{:?} vs {w:?}", c.p);
            assert_eq!(c.kind, CornerKind::ThreePlanes);
        }
    }

    #[test]
    fn a_short_measured_first_edge_still_closes_and_a_u_shape_does_not() {
        let (planes, mut edges) = tray();
        // Dropouts: the first edge measured over 3 cm only, far from the closing corner.
        edges[0].start = [0.15, 0.15, 0.0];
        edges[0].end = [0.18, 0.15, 0.0];
        let s = build(SeamMode::Reference, planes.clone(), edges.clone()).unwrap();
        assert!(s.closed);
        assert!(dist(s.corners[0].p, [-0.2, 0.15, 0.0]) < 1e-12);
        // Three walls of four: the first and last walls are parallel, nothing closes.
        let s = build(SeamMode::Reference, planes, edges[..3].to_vec()).unwrap();
        assert!(!s.closed);
        assert_eq!(s.corners.first().unwrap().kind, CornerKind::End);
    }

    #[test]
    fn an_open_seam_keeps_its_measured_free_ends() {
        let (planes, mut edges) = tray();
        edges.truncate(2);
        let s = build(SeamMode::Reference, planes, edges).unwrap();
        assert!(!s.closed);
        let p = s.points();
        assert_eq!(p.len(), 3);
        assert_eq!(p[0], [-0.197, 0.15, 0.0]);
        assert!(dist(p[1], [0.2, 0.15, 0.0]) < 1e-12);
        assert_eq!(p[2], [0.2, -0.147, 0.0]);
        assert_eq!(s.corners[0].kind, CornerKind::End);
    }

    #[test]
    fn a_degenerate_third_plane_gives_the_warned_fallback_not_a_wild_corner() {
        let (mut planes, edges) = tray();
        // The second wall turned almost parallel to the first (2° off): its corner with the
        // floor and the first wall would be metres away.
        let a = 2f64.to_radians();
        planes[2] = plane([-a.sin(), -a.cos(), 0.0], 0.15);
        let edges = vec![
            edges[0],
            SeamEdge {
                faces: [0, 2],
                start: [0.25, 0.152, 0.0],
                end: [0.45, 0.159, 0.0],
                kind: EdgeKind::Intersection,
            },
        ];
        let s = build(SeamMode::Reference, planes, edges).unwrap();
        assert_eq!(s.corners[1].kind, CornerKind::NearestPoints);
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert!(
            s.warnings[0].contains("ill conditioned"),
            "{}",
            s.warnings[0]
        );
        // Between the two measured edges, not metres off.
        let c = s.corners[1].p;
        assert!(
            c[0] > 0.19 && c[0] < 0.26 && (c[1] - 0.15).abs() < 0.01,
            "{c:?}"
        );
    }
}
