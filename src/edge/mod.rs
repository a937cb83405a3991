//! The edge between two planes (the paper's §4.3): boundary adjacency of their regions gives edge
//! points ([`adjacency`]); the paper's variant fits a 3D line through them ([`line`]), the
//! accurate variant intersects the fitted planes (refitted without the multipath band at a
//! concave crease, [`crease`]) and finds its ends where the observed surface leaves the line
//! ([`ends`]). [`json`] is the edge JSON of DESIGN.md.

pub mod adjacency;
pub mod crease;
pub mod ends;
pub mod json;
pub mod line;
pub mod outline;

pub use line::{fit_line, intersect};

use crate::plane::fit::{fit, FittedPlane};
use crate::plane::{NormalFrame, PlaneError, Region};

/// How the line and its end points are found.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's: total-least-squares 3D line through the edge points, ends at the extreme
    /// projections.
    Paper,
    /// Plane–plane intersection; ends from the trimmed extent of the edge points.
    Accurate,
}

/// Edge-finding settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EdgeParams {
    /// Boundary pixels of the two regions pair up when within this many pixels…
    pub pixel_tol: u32,
    /// …and this 3D distance, metres.
    pub dist_tol_m: f64,
    /// Smallest angle between the planes, degrees (below: "nearly parallel").
    pub min_angle_deg: f64,
    /// Fewest edge points for a line.
    pub min_edge_points: usize,
    /// Fraction trimmed at each end of the edge points' extent (accurate variant).
    pub trim: f64,
    /// Erosion of each region before its plane fit, pixels.
    pub erode_px: usize,
    /// Factor on the growing thresholds for the one retry when a region comes out too small.
    pub retry_relax: f64,
    /// At a concave crease (an inside corner), points nearer the crease line than this are
    /// left out of both plane fits, metres: there a time-of-flight camera's light bounces
    /// between the faces (multipath) and measures them too far away, which tilts both planes
    /// and moves the line away from the camera.
    pub crease_exclusion_m: f64,
}

impl Default for EdgeParams {
    fn default() -> Self {
        EdgeParams {
            pixel_tol: 3,
            dist_tol_m: 0.015,
            min_angle_deg: 20.0,
            min_edge_points: 10,
            trim: 0.01,
            erode_px: 2,
            retry_relax: 1.6,
            crease_exclusion_m: 0.03,
        }
    }
}

/// A 3D line: a point and a unit direction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Line {
    pub point: [f64; 3],
    pub direction: [f64; 3],
}

/// One variant's answer.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Segment {
    pub line: Line,
    pub start: [f64; 3],
    pub end: [f64; 3],
}

/// Everything the edge finder produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EdgeResult {
    pub planes: [FittedPlane; 2],
    pub angle_deg: f64,
    /// Edge points, metres, camera frame.
    pub edge_points: Vec<[f64; 3]>,
    /// Their pixel indices (for overlays).
    #[serde(skip)]
    pub edge_pixels: Vec<usize>,
    pub paper: Segment,
    pub accurate: Segment,
}

impl EdgeResult {
    /// The segment of the chosen variant.
    pub fn segment(&self, m: Method) -> &Segment {
        match m {
            Method::Paper => &self.paper,
            Method::Accurate => &self.accurate,
        }
    }
}

/// Why no edge was found.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EdgeError {
    #[error(transparent)]
    Plane(#[from] PlaneError),
    #[error("both seeds grew the same plane ({overlap:.0} % of the smaller region is shared): point at two different faces")]
    SamePlane { overlap: f64 },
    #[error("the planes are nearly parallel ({angle:.1}° apart, at least {min:.1}° needed)")]
    NearlyParallel { angle: f64, min: f64 },
    #[error("the two regions share no boundary ({found} edge points, at least {min} needed): are the faces adjacent?")]
    NoSharedBoundary { found: usize, min: usize },
    #[error("no outline of the face near where it was pointed at ({found} boundary points where the face ends against a depth jump; a straight run of at least {min} within {reach_mm:.0} mm of the pointed spot is needed): point at the face close to its far edge")]
    NoOutline {
        found: usize,
        min: usize,
        reach_mm: f64,
    },
    #[error("an end of the edge is not seen: a face's pixels beside it run into pixels without depth {short_mm:.0} mm before the two faces stop meeting (a hole or a shadow in the depth there): point again, or move the camera so that the whole edge is in view")]
    EndNotSeen { short_mm: f64 },
    #[error("the edge found runs {edge_mm:.0} mm, under half of the {face_mm:.0} mm its faces run along it: the two regions touch over only part of it (holes or a gap along the contact): point again, or at faces that meet along their length")]
    ShortOfFaces { edge_mm: f64, face_mm: f64 },
}

/// An edge covers at least this fraction of the extent along it of the face that runs along it
/// least (2nd–98th percentile of its pixels' positions along the line). A box's, an angle's
/// or a step's faces run the whole edge, so that the accurate ends cover a median 0.97 of the
/// reference segment on the real boxes of `mosd_boxes_learn`. Held-out seed 31319 (an angle's
/// web at 2.2 m, contact holes) gave an edge of 18 points, 51 mm of the web's 360 mm, and a
/// path whose one end was 302 mm off.
pub const MIN_EDGE_OF_FACE: f64 = 0.5;

/// An end read where a face runs into pixels without depth ([`ends::ExtentEnds::seen`]) may
/// lie at most this many pixels short of the edge points' trimmed extent (where the two
/// regions still touch along the line): beyond that the faces are known to go on past it, and
/// nothing measured says how far (randomized seed 180, contact holes at 2.4 m: one face's
/// pixels beside the line stopped 13 cm inside the edge points, and the path covered 7 cm of
/// a 44 cm edge). The trimmed extent lies inside the true one, a pixel or two from the ends.
pub const END_UNSEEN_MAX_PX: f64 = 3.0;

/// Two regions sharing more than this percentage of the smaller one are the same face.
pub const SAME_FACE_PCT: f64 = 50.0;

/// The percentage of the smaller region's pixels that the other region shares.
pub fn overlap_pct(a: &Region, b: &Region) -> f64 {
    let shared = a
        .mask
        .iter()
        .zip(&b.mask)
        .filter(|(x, y)| **x && **y)
        .count();
    100.0 * shared as f64 / a.pixels.min(b.pixels).max(1) as f64
}

/// Finds the edge between two grown regions.
pub fn find_edge(
    nf: &NormalFrame,
    a: &Region,
    b: &Region,
    p: &EdgeParams,
) -> Result<EdgeResult, EdgeError> {
    let overlap = overlap_pct(a, b);
    if overlap > SAME_FACE_PCT {
        return Err(EdgeError::SamePlane { overlap });
    }
    let min_px = 50;
    let mut fa = fit(nf, &a.mask, p.erode_px, min_px)?;
    let mut fb = fit(nf, &b.mask, p.erode_px, min_px)?;
    let angle = fa.plane.angle_deg(&fb.plane);
    if angle < p.min_angle_deg {
        return Err(EdgeError::NearlyParallel {
            angle,
            min: p.min_angle_deg,
        });
    }
    if let Some((ra, rb)) = crease::refit(nf, a, b, &fa, &fb, p, min_px) {
        (fa, fb) = (ra, rb);
    }
    let angle = fa.plane.angle_deg(&fb.plane);
    let edge_pixels = adjacency::edge_pixels(nf, a, b, p)?;
    let pts: Vec<[f64; 3]> = edge_pixels
        .iter()
        .map(|&i| line::arr(line::vertex(nf.vertices[i])))
        .collect();
    // Paper variant: the regression line, ends at the extreme projections.
    let pl = line::fit_line(&pts).ok_or(EdgeError::NoSharedBoundary {
        found: pts.len(),
        min: p.min_edge_points,
    })?;
    let (t0, t1) = pts
        .iter()
        .map(|q| pl.param(*q))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    let paper = line::ordered(&nf.k, pl, t0, t1);
    // Accurate variant: the planes' intersection.
    let al = line::intersect(&fa.plane, &fb.plane, pl.point).ok_or(EdgeError::NearlyParallel {
        angle,
        min: p.min_angle_deg,
    })?;
    let mut ts: Vec<f64> = pts.iter().map(|q| al.param(*q)).collect();
    ts.sort_by(|a, b| a.total_cmp(b));
    let (lo, hi) = (
        line::quantile(&ts, p.trim),
        line::quantile(&ts, 1.0 - p.trim),
    );
    let mid = line::quantile(&ts, 0.5);
    // The ends: where both faces' own pixels run beside the line ([`ends::extent_ends`]).
    // Where the walk along the line itself (the surface lying on it, plus the silhouette's mixed
    // pixel) agrees with that within a pixel, its finer answer; where it does not (a face
    // against the bench the line runs on along, holes or shadows at the contact that stop the
    // walk a pixel or two early), the extent. Where a third face closes the edge, the corner is
    // where the three fitted planes meet.
    let (extent, seen): ([f64; 2], [bool; 2]) =
        match ends::extent_ends(nf, a, b, &fa, &fb, &al, mid, (lo, hi)) {
            Some(e) => (e.t, e.seen),
            None => ([lo, hi], [true; 2]),
        };
    let mut te = extent;
    for (k, sign) in [(0usize, -1.0), (1, 1.0)] {
        let hint = if k == 0 { lo } else { hi };
        let walk = ends::support_end(nf, &al, mid, sign, hint).map(|t| {
            t + sign * ends::silhouette_extension(nf, &al, [0.0; 3], t, sign).unwrap_or(0.0)
        });
        let px = ends::metres_per_pixel(nf, &al, te[k]).unwrap_or(0.004);
        if let Some(wt) = walk.filter(|wt| (wt - te[k]).abs() <= px) {
            te[k] = wt;
        }
        let corner = ends::third_plane_corner(nf, a, b, &fa.plane, &fb.plane, &al, te[k], sign, p);
        if let Some(c) = corner {
            te[k] = al.param(c);
        }
        // An end where a face only runs out of depth, well short of where the regions still
        // touch along the line, is not seen: fail closed.
        let short = if k == 0 { te[0] - lo } else { hi - te[1] };
        if !seen[k] && corner.is_none() && short > END_UNSEEN_MAX_PX * px {
            return Err(EdgeError::EndNotSeen {
                short_mm: short * 1000.0,
            });
        }
    }
    let (t_lo, t_hi) = (te[0], te[1]);
    // Two faces that meet along an edge run along it about as far as it does (the smaller one,
    // at least): an edge over a small part of both faces' extent along it is a few pixels where
    // two regions touch, not the edge they share, and its path would cover a fraction of it.
    let along = |r: &Region| {
        let mut t: Vec<f64> = (0..r.mask.len())
            .filter(|&i| r.mask[i] && nf.vertices[i][3] > 0.0)
            .map(|i| al.param(line::arr(line::vertex(nf.vertices[i]))))
            .collect();
        t.sort_by(f64::total_cmp);
        (!t.is_empty()).then(|| line::quantile(&t, 0.98) - line::quantile(&t, 0.02))
    };
    if let (Some(ea), Some(eb)) = (along(a), along(b)) {
        let face = ea.min(eb);
        if t_hi - t_lo < MIN_EDGE_OF_FACE * face {
            return Err(EdgeError::ShortOfFaces {
                edge_mm: (t_hi - t_lo) * 1000.0,
                face_mm: face * 1000.0,
            });
        }
    }
    let accurate = line::ordered(&nf.k, al, t_lo, t_hi);
    Ok(EdgeResult {
        planes: [fa, fb],
        angle_deg: angle,
        edge_points: pts,
        edge_pixels,
        paper,
        accurate,
    })
}

/// Grows the two regions from their seeds ([`crate::plane::grow_with_retry`]).
pub fn grow_regions(
    nf: &NormalFrame,
    seeds: [(i64, i64); 2],
    grower: crate::plane::Grower,
    gp: &crate::plane::GrowParams,
    ep: &EdgeParams,
    mut gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<[Region; 2], EdgeError> {
    let ra = crate::plane::grow_with_retry(
        nf,
        seeds[0],
        grower,
        gp,
        ep.retry_relax,
        gpu.as_deref_mut(),
    )?;
    let rb = crate::plane::grow_with_retry(nf, seeds[1], grower, gp, ep.retry_relax, gpu)?;
    Ok([ra, rb])
}

/// Grows both regions from their seeds and finds the edge between them.
pub fn edge_from_seeds(
    nf: &NormalFrame,
    seeds: [(i64, i64); 2],
    grower: crate::plane::Grower,
    gp: &crate::plane::GrowParams,
    ep: &EdgeParams,
    gpu: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<(EdgeResult, [Region; 2]), EdgeError> {
    let [ra, rb] = grow_regions(nf, seeds, grower, gp, ep, gpu)?;
    let e = find_edge(nf, &ra, &rb, ep)?;
    Ok((e, [ra, rb]))
}
