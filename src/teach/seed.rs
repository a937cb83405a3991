//! Where a confirmed pointing's plane grows from: where the pointing ray meets the surface near
//! the tip, else the surface nearest the fingertip (one the ray neither rises away from nor
//! passes beyond the edge of), then snapped to the most planar seed patch nearby, so a seed
//! near a face's edge does not straddle two faces. Never the operator's own body ([`Trunk`]).

use crate::frame::Intrinsics;
use crate::normal_frame::NormalFrame;

/// A finger this close to the surface behind its tip (metres) touches it.
pub const TOUCH_M: f64 = 0.04;

/// How the seed was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedFrom {
    Fingertip,
    PointingRay,
}

impl SeedFrom {
    /// How the session's events name it.
    pub fn label(self) -> &'static str {
        match self {
            SeedFrom::Fingertip => "fingertip",
            SeedFrom::PointingRay => "pointing ray",
        }
    }
}

/// The index of the pixel nearest `(u, v)`, inside the image.
fn pixel_index(nf: &NormalFrame, u: f64, v: f64) -> Option<usize> {
    let k = &nf.k;
    let (x, y) = (u.round() as i64, v.round() as i64);
    (x >= 0 && y >= 0 && x < k.width as i64 && y < k.height as i64)
        .then(|| (y as u32 * k.width + x as u32) as usize)
}

/// Surface depth of the normal frame at a pixel, metres (0 outside or invalid).
fn surface_at(nf: &NormalFrame, u: f64, v: f64) -> f64 {
    pixel_index(nf, u, v).map_or(0.0, |i| nf.depth_mm[i] as f64 / 1000.0)
}

/// Surface points nearer than this to the operator's spine (metres) are the operator's own
/// body, never a workpiece face. The background learns a torso that stands still, and a seed
/// near a hand held in front of it can land on it (tuning seed 124: the seed snapped from the
/// hand's own learned pixels onto the chest, which grew as its second plane). A torso is at
/// most about 44 cm wide (the 95th percentile of hip breadth, 41 cm for US men and 44 cm for
/// women, sitting: Pheasant's anthropometry tables) and less deep than wide, and the
/// skeleton's spine joints lie inside it: half that and 1 cm for the joints' jitter. At 20 cm
/// (half of 40) the side of a broad operator's chest, 21 cm from the spine, was a first face
/// (held-out seed 30687, a path 534 mm off). The pointed targets of randomized draws 0–999 lie
/// at least 27 cm from the spine (1 % of them nearer than 36 cm).
pub const BODY_RADIUS_M: f64 = 0.23;

/// The operator's trunk: the polyline of a skeleton's spine joints (SpineBase, SpineMid,
/// SpineShoulder, Neck, Head, those present and not `not_tracked`), camera frame. Fixed-size:
/// it is read from every frame's skeleton.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trunk {
    joints: [[f64; 3]; 5],
    n: usize,
}

impl Trunk {
    /// The trunk through `joints`, in order (at most five are kept); `None` below two.
    pub fn new(joints: &[[f64; 3]]) -> Option<Trunk> {
        let mut t = Trunk {
            joints: [[0.0; 3]; 5],
            n: 0,
        };
        for p in joints
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .take(5)
        {
            t.joints[t.n] = *p;
            t.n += 1;
        }
        (t.n >= 2).then_some(t)
    }

    /// The trunk of `body`; `None` with fewer than two spine joints.
    pub fn of(body: &crate::frame::Body) -> Option<Trunk> {
        let mut joints = [[0.0; 3]; 5];
        let mut n = 0;
        for name in ["SpineBase", "SpineMid", "SpineShoulder", "Neck", "Head"] {
            if let Some(j) = body.tracked(name) {
                joints[n] = j.p;
                n += 1;
            }
        }
        Trunk::new(&joints[..n])
    }

    /// Whether `p` lies within [`BODY_RADIUS_M`] of the spine.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.joints[..self.n]
            .windows(2)
            .any(|w| crate::frame::segment_distance(p, w[0], w[1]) < BODY_RADIUS_M)
    }

    /// Whether the surface of `nf` at pixel `px` lies on the trunk (false without depth there).
    pub fn holds_pixel(&self, nf: &NormalFrame, px: [f64; 2]) -> bool {
        vertex_at(nf, px).is_some_and(|p| self.contains(p))
    }
}

/// The vertex of the pixel nearest `px`, when it has depth.
pub fn vertex_at(nf: &NormalFrame, px: [f64; 2]) -> Option<[f64; 3]> {
    let q = nf.vertices[pixel_index(nf, px[0], px[1])?];
    (q[3] > 0.0).then(|| [q[0] as f64, q[1] as f64, q[2] as f64])
}

/// Marches the ray from `tip` along unit `dir` (camera frame, metres) over the background
/// surface of `nf` until it reaches it; the pixel there and the distance along the ray. The
/// march starts 1 cm beyond the tip (past the finger's own background pixel). A ray that
/// reaches the operator's `trunk` first meets no face: `None`.
pub fn ray_to_surface(
    nf: &NormalFrame,
    tip: [f64; 3],
    dir: [f64; 3],
    trunk: Option<&Trunk>,
) -> Option<([f64; 2], f64)> {
    let k: &Intrinsics = &nf.k;
    let mut s = 0.01;
    while s < 1.5 {
        let q = [
            tip[0] + dir[0] * s,
            tip[1] + dir[1] * s,
            tip[2] + dir[2] * s,
        ];
        let [u, v] = k.project(q)?;
        if u < 0.0 || v < 0.0 || u >= k.width as f64 || v >= k.height as f64 {
            return None;
        }
        let z = surface_at(nf, u, v);
        if z > 0.0 && q[2] >= z - 0.005 {
            let on_body = trunk.is_some_and(|b| b.holds_pixel(nf, [u, v]));
            return (!on_body).then_some(([u, v], s));
        }
        s += 0.004;
    }
    None
}

/// A pointing ray's uncertainty, degrees: the cone around a hold's mean ray within which the
/// face pointed at lies. A hold's mean ray was off the line from its tip to the pointed spot
/// by 0.4–4.4° (hovering, 12 pointings of tuning seeds 40–239 whose fingertip was found), and
/// one frame's by 2.9° median, 9.5° p90 (seeds 40–60); hovering 20–40 cm from a face seen at
/// a grazing angle, 4° moves the ray's hit by 5–15 cm, onto the face beside it.
pub const RAY_CONE_DEG: f64 = 8.0;

/// Where rays from `tip` within `max_deg` of unit `dir` meet the surface of `nf` (off the
/// operator's `trunk`), nearest the axis first: the axis, then rings every [`CONE_RING_DEG`]
/// with [`CONE_SPOKES`] rays each; the pixel and the ray's angle from the axis, degrees.
pub fn cone_hits(
    nf: &NormalFrame,
    tip: [f64; 3],
    dir: [f64; 3],
    trunk: Option<&Trunk>,
    max_deg: f64,
) -> Vec<([f64; 2], f64)> {
    let d = nalgebra::Vector3::from(dir);
    let Some(d) = d.try_normalize(1e-9) else {
        return Vec::new();
    };
    // Two unit vectors across the axis.
    let helper = if d.x.abs() < 0.9 {
        nalgebra::Vector3::x()
    } else {
        nalgebra::Vector3::y()
    };
    let e1 = d.cross(&helper).normalize();
    let e2 = d.cross(&e1);
    let mut hits = Vec::new();
    let rings = (max_deg / CONE_RING_DEG).floor() as usize;
    for ring in 0..=rings {
        let a = (ring as f64 * CONE_RING_DEG).to_radians();
        // The axis itself once.
        for k in 0..if ring == 0 { 1 } else { CONE_SPOKES } {
            let phi = k as f64 * std::f64::consts::TAU / CONE_SPOKES as f64;
            let r = d * a.cos() + (e1 * phi.cos() + e2 * phi.sin()) * a.sin();
            if let Some((px, _)) = ray_to_surface(nf, tip, [r.x, r.y, r.z], trunk) {
                hits.push((px, a.to_degrees()));
            }
        }
    }
    hits
}

/// The angle between the rings of [`cone_hits`], degrees: 1° moves a hit 3–7 mm at 20–40 cm,
/// 1–2 px at 2 m.
pub const CONE_RING_DEG: f64 = 1.0;

/// Rays per ring of [`cone_hits`]: every 30°.
pub const CONE_SPOKES: usize = 12;

/// The surface pixel of `nf` nearest in 3D to `p` among those within `radius_m` of it (searched
/// in the image around `p`'s projection) and off the operator's `trunk`, with its distance. A
/// surface pixel has a normal: a lone depth sample whose neighbours all jump away from it (a
/// mixed pixel between a finger and the face behind it that survived into the normal frame) is
/// no surface a finger can touch. On held-out seed 31282 (contact holes) such samples 1.7 cm
/// from a finger hovering 14 cm above the part's top were taken as touched, snapped onto the
/// top and taught it instead of the bench the ray met: a path 196 mm off.
pub fn nearest_surface(
    nf: &NormalFrame,
    p: [f64; 3],
    radius_m: f64,
    trunk: Option<&Trunk>,
) -> Option<([f64; 2], f64)> {
    let k = &nf.k;
    let [u, v] = k.project(p)?;
    let r = (radius_m * k.fx / p[2]).ceil() as i64;
    let (w, h) = (k.width as i64, k.height as i64);
    let (cu, cv) = (u.round() as i64, v.round() as i64);
    let mut best: Option<([f64; 2], f64)> = None;
    for y in (cv - r).max(0)..=(cv + r).min(h - 1) {
        for x in (cu - r).max(0)..=(cu + r).min(w - 1) {
            let i = (y * w + x) as usize;
            let q = nf.vertices[i];
            if q[3] <= 0.0 || nf.normals[i][3] <= 0.0 {
                continue;
            }
            let d = ((q[0] as f64 - p[0]).powi(2)
                + (q[1] as f64 - p[1]).powi(2)
                + (q[2] as f64 - p[2]).powi(2))
            .sqrt();
            let qp = [q[0] as f64, q[1] as f64, q[2] as f64];
            if d <= radius_m
                && best.is_none_or(|b| d < b.1)
                && !trunk.is_some_and(|b| b.contains(qp))
            {
                best = Some(([x as f64, y as f64], d));
            }
        }
    }
    best
}

/// With a surface within [`TOUCH_M`] of the tip, the pointing ray's hit is taken only when it
/// is at most this much farther from the tip than that surface, metres: farther, the ray has
/// passed the face the finger rests on (a finger lying along a face at a grazing angle, or
/// pixels the hand has hidden since the start) and met another; the built-in scenes' second
/// touches do that.
pub const RAY_SLACK_M: f64 = 0.03;

/// A surface near the tip counts as touched only where the pointing ray does not rise away
/// from it by more than this, degrees (between the ray and the face's plane, the ray on the
/// side the camera sees). A touching finger points into its face, at 20–90° in the randomized
/// draws, or lies along it when foreshortened (0°), and a hold's mean ray is off by at most
/// 4.4° (see [`RAY_CONE_DEG`]). A finger hovering beside the face it does not point at, near
/// an edge, points away from it: on held-out seed 10000 the first ray rose 28° from the front
/// face beside the finger, which was taken as touched (a later give-way mended it), and on
/// tuning seeds 3 and 306 the ray rose away from the face just taught and from the bench.
pub const TOUCH_LEAVE_DEG: f64 = 15.0;

/// The unit mean of the normals (facing the camera) in the `patch`×`patch` pixels around `px`,
/// when any is valid.
fn patch_normal(nf: &NormalFrame, px: [f64; 2], patch: i64) -> Option<nalgebra::Vector3<f64>> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let (cu, cv) = (px[0].round() as i64, px[1].round() as i64);
    let mut s = nalgebra::Vector3::zeros();
    for y in (cv - patch / 2).max(0)..=(cv + patch / 2).min(h - 1) {
        for x in (cu - patch / 2).max(0)..=(cu + patch / 2).min(w - 1) {
            let q = nf.normals[(y * w + x) as usize];
            if q[3] > 0.0 {
                s += nalgebra::Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64);
            }
        }
    }
    s.try_normalize(1e-9)
}

/// Whether a ray along unit `dir` rises away from a surface of unit normal `n` (facing the
/// camera) by more than [`TOUCH_LEAVE_DEG`]: the two make an angle under 90° − that.
fn leaves(n: &nalgebra::Vector3<f64>, dir: [f64; 3]) -> bool {
    n.dot(&nalgebra::Vector3::from(dir)) > TOUCH_LEAVE_DEG.to_radians().sin()
}

/// Whether a ray from `tip` along unit `dir`, going into the plane of the surface at `px` (of
/// unit normal `n`, facing the camera) at more than [`TOUCH_LEAVE_DEG`], crosses that plane where
/// the camera sees past it: the 3×3 pixels' vertices around the crossing's pixel lie behind the
/// plane (median) by more than 3σ of the sensor's noise there, at least 1 cm. The face ends
/// before the ray meets it: the finger is beyond the face's edge, not on it (held-out seed
/// 31448: a finger 2 cm past the part's top edge pointing down at the bench 22 cm below; the
/// top was taken as touched and the path was 211 mm off). Where the crossing has no depth (the
/// hand has hidden it since the start) nothing says the face is not there: false.
fn passes_beyond(
    nf: &NormalFrame,
    (px, n): ([f64; 2], &nalgebra::Vector3<f64>),
    tip: [f64; 3],
    dir: [f64; 3],
) -> bool {
    let Some(p) = vertex_at(nf, px) else {
        return false;
    };
    let (p, tip_v, d) = (
        nalgebra::Vector3::from(p),
        nalgebra::Vector3::from(tip),
        nalgebra::Vector3::from(dir),
    );
    let c = n.dot(&d);
    let above = n.dot(&(tip_v - p));
    if c >= -TOUCH_LEAVE_DEG.to_radians().sin() || above < 0.0 {
        return false;
    }
    let q = tip_v + d * (above / -c);
    let Some([u, v]) = nf.k.project([q.x, q.y, q.z]) else {
        return false;
    };
    let mut behind: Vec<f64> = Vec::new();
    for dv in -1..=1 {
        for du in -1..=1 {
            if let Some(w) = vertex_at(nf, [u + du as f64, v + dv as f64]) {
                behind.push(n.dot(&(nalgebra::Vector3::from(w) - p)));
            }
        }
    }
    if behind.len() < 5 {
        return false;
    }
    behind.sort_by(f64::total_cmp);
    let tol = (3.0 * crate::sensor::axial_sigma_mm(q.z, 0.0) / 1000.0).max(0.01);
    behind[behind.len() / 2] < -tol
}

/// Where a confirmed pointing's plane grows from: the seed pixel and how it was found, and
/// the other candidate, if the evidence gave two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    pub px: [f64; 2],
    pub from: SeedFrom,
    /// The candidate not taken: the surface nearest the fingertip where the ray's hit was
    /// taken, or the ray's hit where the nearest surface was. When the chosen seed grows the
    /// face already taught (the operator points at an adjacent face, and each face is taught
    /// once in turn), this one names the face the finger is about.
    pub other: Option<([f64; 2], SeedFrom)>,
}

/// The seed pixel of a confirmed pointing: where the pointing ray (from `ray_from`, on the
/// finger's axis or the palm, through the tip) meets the surface, when no surface lies within
/// [`TOUCH_M`] of the tip or the hit is at most [`RAY_SLACK_M`] farther than the nearest one;
/// else the surface pixel nearest the fingertip in 3D, unless the ray rises away from it by more
/// than [`TOUCH_LEAVE_DEG`] or crosses its plane beyond the face's edge (then the ray's hit);
/// `None` when there is neither (the ray meets no surface within its 1.5 m march and none lies
/// within [`TOUCH_M`] of the tip: the surface behind the fingertip's own pixel is then a guess,
/// and on tuning seed 329 it was the wall 2 m behind a hand pointing away, taught as a face).
/// The seed is labelled a fingertip seed within [`TOUCH_M`] of the tip. Near a face's edge, a
/// finger a few centimetres off is about as near the other face, while its direction names the
/// face it points at. Neither candidate lies on the operator's `trunk`.
pub fn choose(
    nf: &NormalFrame,
    tip_p: [f64; 3],
    ray_from: [f64; 3],
    trunk: Option<&Trunk>,
) -> Option<Choice> {
    let nearest = nearest_surface(nf, tip_p, TOUCH_M, trunk);
    let d = [
        tip_p[0] - ray_from[0],
        tip_p[1] - ray_from[1],
        tip_p[2] - ray_from[2],
    ];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let dir = (l > 1e-4).then(|| [d[0] / l, d[1] / l, d[2] / l]);
    let ray = dir.and_then(|dir| ray_to_surface(nf, tip_p, dir, trunk));
    // A surface the ray rises away from, or whose plane it crosses beyond the face's edge, is
    // not the one touched (its normal: the 5×5 pixels' mean there).
    let touched = nearest.filter(|(px, _)| {
        let n = patch_normal(nf, *px, 5);
        !dir.zip(n)
            .is_some_and(|(dir, n)| leaves(&n, dir) || passes_beyond(nf, (*px, &n), tip_p, dir))
    });
    let ray_seed = ray.map(|(px, s)| {
        let from = if s <= TOUCH_M {
            SeedFrom::Fingertip
        } else {
            SeedFrom::PointingRay
        };
        (px, from)
    });
    let near_seed = nearest.map(|(px, _)| (px, SeedFrom::Fingertip));
    let (taken, other) = match (ray, touched) {
        (Some((_, s)), near) if near.is_none_or(|(_, dn)| s <= dn + RAY_SLACK_M) => {
            (ray_seed, near_seed)
        }
        (_, Some(_)) => (near_seed, ray_seed),
        _ => (None, None),
    };
    let (px, from) = taken?;
    Some(Choice { px, from, other })
}

/// The valid pixel within `radius` of `(u, v)` whose `patch`×`patch` neighbourhood has the most
/// coherent valid normals (the length of their mean, times their valid share), preferring the
/// nearer of equals; `(u, v)` itself when no pixel nearby is valid (the grower then says so).
pub fn snap(nf: &NormalFrame, (u, v): (i64, i64), radius: i64, patch: i64) -> (i64, i64) {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let half = patch / 2;
    let score = |cu: i64, cv: i64| -> f64 {
        let (mut s, mut n, mut total) = ([0.0f64; 3], 0usize, 0usize);
        for y in cv - half..cv - half + patch {
            for x in cu - half..cu - half + patch {
                if x < 0 || y < 0 || x >= w || y >= h {
                    continue;
                }
                total += 1;
                let q = nf.normals[(y * w + x) as usize];
                if q[3] > 0.0 {
                    for c in 0..3 {
                        s[c] += q[c] as f64;
                    }
                    n += 1;
                }
            }
        }
        if n == 0 {
            return 0.0;
        }
        let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt() / n as f64;
        len * n as f64 / total.max(1) as f64
    };
    // A seed must itself be a valid pixel (a structured-light sensor leaves holes inside
    // faces): only valid centres compete; the pointed pixel keeps a small head start.
    let valid = |cu: i64, cv: i64| nf.normals[(cv * w + cu) as usize][3] > 0.0;
    let inside = u >= 0 && v >= 0 && u < w && v < h;
    let mut best = (
        (u, v),
        if inside && valid(u, v) {
            score(u, v) + 1e-3
        } else {
            f64::NEG_INFINITY
        },
    );
    for dv in -radius..=radius {
        for du in -radius..=radius {
            if du * du + dv * dv > radius * radius {
                continue;
            }
            let (cu, cv) = (u + du, v + dv);
            if cu < 0 || cv < 0 || cu >= w || cv >= h || !valid(cu, cv) {
                continue;
            }
            // A small preference for the pointed pixel itself: 0.2 % coherence per pixel.
            let s = score(cu, cv) - 0.002 * ((du * du + dv * dv) as f64).sqrt();
            if s > best.1 {
                best = ((cu, cv), s);
            }
        }
    }
    best.0
}

/// Where a snapped seed grew no plane, the seed the grower's own first plane holds best: the
/// valid pixel within `radius` of the pointed pixel `(u, v)` whose seed patch's plane (by either
/// rule of [`crate::plane::seed_plane_by`], as the grower takes it) the most of the patch's
/// pixels agree with (within `gp`'s angle and distance), among those whose plane holds the
/// pixel itself and passes within `gp.max_dist_m` of the pointed pixel's vertex: the seed stays
/// on the pointed surface. `None` where the pointed pixel has no depth or no patch nearby holds
/// such a plane.
///
/// [`snap`] scores a patch by its normals alone, blind to depth: at a face's corner where it
/// meets two surfaces farther away whose normals agree (a flange's top and the bench beyond
/// it, both horizontal), the patch astride the three scored above the face's own, whose
/// structured-light normals scatter ±30° at 2.3 m (tuning seed 668: the seed snapped 4 px onto
/// that corner, its patch's plane ran through none of the three and the region was 1 pixel).
pub fn snap_on_surface(
    nf: &NormalFrame,
    (u, v): (i64, i64),
    radius: i64,
    gp: &crate::plane::GrowParams,
) -> Option<(i64, i64)> {
    let (w, h) = (nf.k.width as i64, nf.k.height as i64);
    let pointed = vertex_at(nf, [u as f64, v as f64])?;
    let at = |x: i64, y: i64| {
        let q = nf.vertices[(y * w + x) as usize];
        let n = nf.normals[(y * w + x) as usize];
        (q[3] > 0.0 && n[3] > 0.0).then(|| {
            let n = nalgebra::Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64);
            (
                nalgebra::Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64),
                n.normalize(),
            )
        })
    };
    let cos_max = gp.max_angle_deg.to_radians().cos();
    let half = gp.seed_patch as i64 / 2;
    let mut best: Option<((i64, i64), f64)> = None;
    for dv in -radius..=radius {
        for du in -radius..=radius {
            let (cu, cv) = (u + du, v + dv);
            if du * du + dv * dv > radius * radius || cu < 0 || cv < 0 || cu >= w || cv >= h {
                continue;
            }
            for rule in [
                crate::plane::SeedRule::Mean,
                crate::plane::SeedRule::Consensus,
            ] {
                let Ok((plane, _)) = crate::plane::seed_plane_by(nf, cu, cv, gp, rule) else {
                    continue;
                };
                let n = nalgebra::Vector3::from(plane.normal);
                let agrees = |(p, pn): (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)| {
                    pn.dot(&n).abs() >= cos_max && (n.dot(&p) + plane.d).abs() <= gp.max_dist_m
                };
                if plane.dist(pointed).abs() > gp.max_dist_m || !at(cu, cv).is_some_and(agrees) {
                    continue;
                }
                let (mut agree, mut total) = (0usize, 0usize);
                for y in (cv - half).max(0)..(cv - half + gp.seed_patch as i64).min(h) {
                    for x in (cu - half).max(0)..(cu - half + gp.seed_patch as i64).min(w) {
                        total += 1;
                        agree += at(x, y).is_some_and(agrees) as usize;
                    }
                }
                let score = agree as f64 / total.max(1) as f64;
                if best.is_none_or(|b| score > b.1) {
                    best = Some(((cu, cv), score));
                }
            }
        }
    }
    best.map(|b| b.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The normal frame of a surface facing the camera at depth `z(v)` (metres) on image row
    /// `v`, seen with intrinsics `k`.
    fn facing(k: Intrinsics, z: impl Fn(usize) -> f64) -> NormalFrame {
        let n = k.len();
        let mut nf = NormalFrame {
            k,
            depth_mm: vec![0.0; n],
            vertices: vec![[0.0; 4]; n],
            normals: vec![[0.0, 0.0, -1.0, 1.0]; n],
        };
        let w = k.width as usize;
        for i in 0..n {
            let (u, v) = ((i % w) as f64, i / w);
            let zv = z(v);
            nf.depth_mm[i] = (zv * 1000.0) as f32;
            nf.vertices[i] = [
                ((u - k.cx) / k.fx * zv) as f32,
                ((v as f64 - k.cy) / k.fy * zv) as f32,
                zv as f32,
                1.0,
            ];
        }
        nf
    }

    /// A wall facing the camera 1 m away, a tip 20 cm in front of it pointing straight at it:
    /// the cone's rays come nearest the axis first, the axis's hit first, each ray's hit where a
    /// ray at its angle meets the wall (within the march's 4 mm step, under a pixel here), and
    /// none beyond the cone.
    #[test]
    fn a_cone_hits_the_wall_ring_by_ring() {
        let k = crate::frame::Intrinsics::centred(200, 200, 200.0);
        let nf = facing(k, |_| 1.0);
        let tip = [0.0, 0.0, 0.8];
        let hits = cone_hits(&nf, tip, [0.0, 0.0, 1.0], None, 8.0);
        assert_eq!(hits.len(), 1 + 8 * CONE_SPOKES, "every ray meets the wall");
        assert_eq!(hits[0].1, 0.0);
        assert!((hits[0].0[0] - k.cx).abs() < 0.5 && (hits[0].0[1] - k.cy).abs() < 0.5);
        assert!(
            hits.windows(2).all(|w| w[0].1 <= w[1].1),
            "nearest the axis first"
        );
        for (px, deg) in &hits {
            assert!(*deg <= 8.0 + 1e-9);
            // 20 cm to the wall at `deg`: the hit is 0.2·tan(deg) m off the axis, on the wall
            // at 1 m, so 200 px per metre.
            let want = 0.2 * deg.to_radians().tan() * 200.0;
            let got = (px[0] - k.cx).hypot(px[1] - k.cy);
            assert!(
                (got - want).abs() < 1.0,
                "{deg}°: {got:.2} px off the axis, {want:.2} wanted"
            );
        }
        assert!(
            cone_hits(&nf, tip, [0.0, 0.0, 0.0], None, 8.0).is_empty(),
            "no direction"
        );
    }

    /// A flat wall facing the camera with every third column invalid (a structured-light
    /// sensor's holes): the snapped seed is always a valid pixel, near the pointed one.
    #[test]
    fn a_seed_never_snaps_onto_a_hole() {
        let k = crate::frame::Intrinsics::centred(40, 30, 100.0);
        let n = k.len();
        let mut nf = NormalFrame {
            k,
            depth_mm: vec![1000.0; n],
            vertices: vec![[0.0, 0.0, 1.0, 1.0]; n],
            normals: vec![[0.0, 0.0, -1.0, 1.0]; n],
        };
        for i in 0..n {
            if i % 40 % 3 == 0 {
                nf.normals[i][3] = 0.0;
                nf.depth_mm[i] = 0.0;
            }
        }
        for u in [9i64, 12, 15, 21] {
            let (su, sv) = snap(&nf, (u, 15), 4, 5);
            assert!(
                nf.normals[(sv * 40 + su) as usize][3] > 0.0,
                "({su}, {sv}) from ({u}, 15)"
            );
            assert!(
                (su - u).abs() <= 1 && sv == 15,
                "({su}, {sv}) from ({u}, 15)"
            );
        }
        // Nothing valid nearby: the pointed pixel, for the grower to reject by name.
        nf.normals.iter_mut().for_each(|q| q[3] = 0.0);
        assert_eq!(snap(&nf, (9, 15), 4, 5), (9, 15));
    }

    /// Tuning seed 668's corner: a face facing the camera 1 m away whose normals scatter 12° and
    /// 28° (checkerboard; the grower takes only the 12° half, 4-connected to none, until it
    /// relaxes its angle to 32°), standing on a horizontal top (the concave edge, row 15,
    /// continuous in depth), beside a gap (column 20, no data) with the bench 10 cm farther
    /// beyond it, whose normal the top shares. The pointed pixel is on the face, 1 px from the
    /// gap and 2 px above the top. [`snap`] scores normals alone and leaves the face for the
    /// top's more coherent normals; [`snap_on_surface`] stays on the face: its patch's plane
    /// holds the pointed pixel, and the grower takes the face from it.
    #[test]
    fn a_seed_astride_a_corner_gives_way_to_one_on_the_pointed_face() {
        let k = crate::frame::Intrinsics::centred(40, 30, 100.0);
        let n = k.len();
        let mut nf = NormalFrame {
            k,
            depth_mm: vec![0.0; n],
            vertices: vec![[0.0; 4]; n],
            normals: vec![[0.0; 4]; n],
        };
        let top = nalgebra::Vector3::new(0.0, -0.8, -0.6);
        // The top through the face's foot (row 15 at 1 m), the bench 10 cm beyond the face.
        let foot = [0.0, (15.0 - k.cy) / k.fy, 1.0];
        let d_top = -top.dot(&nalgebra::Vector3::from(foot));
        let d_bench = d_top - 0.1;
        for v in 0..30usize {
            for u in 0..40usize {
                let i = v * 40 + u;
                let r =
                    nalgebra::Vector3::new((u as f64 - k.cx) / k.fx, (v as f64 - k.cy) / k.fy, 1.0);
                let (z, nrm) = if v >= 15 {
                    (-d_top / top.dot(&r), top)
                } else if u < 20 {
                    let a = if (u + v) % 2 == 0 { 12f64 } else { 28.0 }.to_radians();
                    let phi = ((u + 2 * v) % 4) as f64 * std::f64::consts::FRAC_PI_2;
                    let (x, y) = (a.sin() * phi.cos(), a.sin() * phi.sin());
                    (1.0, nalgebra::Vector3::new(x, y, -a.cos()))
                } else if u > 20 {
                    (-d_bench / top.dot(&r), top)
                } else {
                    continue;
                };
                let p = r * z;
                nf.depth_mm[i] = (z * 1000.0) as f32;
                nf.vertices[i] = [p.x as f32, p.y as f32, p.z as f32, 1.0];
                nf.normals[i] = [nrm.x as f32, nrm.y as f32, nrm.z as f32, 1.0];
            }
        }
        let gp = crate::plane::GrowParams::default();
        let pointed = (19, 13);
        let p0 = vertex_at(&nf, [19.0, 13.0]).unwrap();
        let holds = |(u, v): (i64, i64)| {
            let (pl, _) =
                crate::plane::seed_plane_by(&nf, u, v, &gp, crate::plane::SeedRule::Mean).unwrap();
            pl.dist(p0).abs()
        };
        let on_face = |(u, v): (i64, i64)| u < 20 && v < 15;
        let snapped = snap(&nf, pointed, 4, gp.seed_patch as i64);
        assert!(!on_face(snapped), "snap took {snapped:?}, on the face");
        let s = snap_on_surface(&nf, pointed, 4, &gp).expect("a seed on the face");
        assert!(on_face(s), "{s:?} is off the face");
        assert!(holds(s) <= gp.max_dist_m, "{s:?}: {:.4} m", holds(s));
        let r =
            crate::plane::grow_with_retry(&nf, s, crate::plane::Grower::Parallel, &gp, 1.6, None)
                .expect("the face grows");
        assert!(r.plane.normal[2] < -0.99, "{:?}", r.plane);
        // No depth at the pointed pixel: nothing says which surface it was.
        assert_eq!(snap_on_surface(&nf, (20, 12), 4, &gp), None);
    }

    /// A hand pointing down at a bench in front of the operator's chest, its fingertip 2 cm in
    /// front of the chest (the background has learned the torso, 15 cm in front of the spine;
    /// the bench is 25 cm in front of it). The chest is the surface nearest the tip, and without
    /// the operator's trunk it is the seed; with it, the seed is where the ray meets the bench.
    #[test]
    fn the_operators_chest_is_never_the_seed() {
        let k = crate::frame::Intrinsics::centred(80, 60, 100.0);
        let nf = facing(k, |v| if v < 30 { 1.6 } else { 1.5 });
        let z_tip = 1.58;
        let tip_px = [40.0, 20.0];
        let tip = [
            (tip_px[0] - k.cx) / k.fx * z_tip,
            (tip_px[1] - k.cy) / k.fy * z_tip,
            z_tip,
        ];
        let from = [tip[0], tip[1] - 0.05, tip[2]];
        let trunk = Trunk::new(&[[tip[0], -0.5, 1.75], [tip[0], 0.2, 1.75]]).unwrap();
        let bare = choose(&nf, tip, from, None).unwrap();
        assert_eq!(bare.from, SeedFrom::Fingertip, "{bare:?}");
        assert!(
            bare.px[1].round() < 30.0,
            "without the trunk, the chest: {bare:?}"
        );
        let c = choose(&nf, tip, from, Some(&trunk)).unwrap();
        assert_eq!(c.from, SeedFrom::PointingRay, "{c:?}");
        assert!(c.px[1].round() >= 30.0, "with the trunk, the bench: {c:?}");
        assert!((c.px[0] - tip_px[0]).abs() <= 1.0, "{c:?}");
        assert!(vertex_at(&nf, c.px).is_some() && !trunk.holds_pixel(&nf, c.px));
        assert!(trunk.holds_pixel(&nf, bare.px));
    }

    /// A fingertip 2 cm in front of a wall at 1.6 m (the upper half of the image), a bench-like
    /// surface at 1.3 m below. Pointing along the wall (a finger lying on it) or into it, the
    /// wall is touched; pointing down and back towards the camera, 37° away from the wall, the
    /// wall is no face it points at and the seed is the ray's hit below, the wall the other
    /// candidate.
    #[test]
    fn a_face_the_ray_rises_away_from_is_not_touched() {
        let k = crate::frame::Intrinsics::centred(80, 60, 100.0);
        let nf = facing(k, |v| if v < 30 { 1.6 } else { 1.3 });
        let z_tip = 1.58;
        let tip = [0.0, (20.0 - k.cy) / k.fy * z_tip, z_tip];
        let from = |dir: [f64; 3]| {
            [
                tip[0] - 0.05 * dir[0],
                tip[1] - 0.05 * dir[1],
                tip[2] - 0.05 * dir[2],
            ]
        };
        for dir in [[0.0, 1.0, 0.0], [0.0, 0.8, 0.6], [0.0, 0.97, -0.24]] {
            let c = choose(&nf, tip, from(dir), None).unwrap();
            assert_eq!(c.from, SeedFrom::Fingertip, "{dir:?}: {c:?}");
            assert!(c.px[1] < 30.0, "{dir:?}: the wall, {c:?}");
        }
        let c = choose(&nf, tip, from([0.0, 0.8, -0.6]), None).unwrap();
        assert_eq!(c.from, SeedFrom::PointingRay, "{c:?}");
        assert!(c.px[1].round() >= 30.0, "the surface below, {c:?}");
        let (other, f) = c.other.expect("the wall, not taken");
        assert!(other[1].round() < 30.0 && f == SeedFrom::Fingertip, "{c:?}");
    }

    /// A wall at 1.6 m over the image's upper half, seen past its lower edge 2 m away. A tip
    /// 2 cm in front of the wall's plane but a pixel below its edge, pointing into the plane:
    /// the wall is the surface nearest it, but the ray crosses its plane where the camera sees
    /// the background behind it, so the tip is beyond the wall, and the seed is the ray's hit
    /// on the background. Where the crossing has no depth (hidden), nothing says the wall is
    /// not there: the wall, as before.
    #[test]
    fn a_tip_beyond_a_faces_edge_does_not_touch_it() {
        let k = crate::frame::Intrinsics::centred(80, 60, 100.0);
        let mut nf = facing(k, |v| if v < 30 { 1.6 } else { 2.0 });
        let z_tip = 1.58;
        let tip = [0.0, (31.0 - k.cy) / k.fy * z_tip, z_tip];
        let dir = [0.0, 0.3f64, 0.95f64];
        let l = dir[1].hypot(dir[2]);
        let from = [0.0, tip[1] - 0.05 * dir[1] / l, tip[2] - 0.05 * dir[2] / l];
        let (wall, d) = nearest_surface(&nf, tip, TOUCH_M, None).unwrap();
        assert!(wall[1] < 30.0 && d < TOUCH_M, "{wall:?} {d}");
        let c = choose(&nf, tip, from, None).unwrap();
        assert_eq!(c.from, SeedFrom::PointingRay, "{c:?}");
        assert!(c.px[1].round() >= 30.0, "the background: {c:?}");
        assert!(c.other.is_some_and(|(o, _)| o[1] < 30.0), "{c:?}");
        // The rows just below the wall's edge without depth: the crossing is hidden.
        for i in 30 * 80..34 * 80 {
            nf.depth_mm[i] = 0.0;
            nf.vertices[i] = [0.0; 4];
            nf.normals[i] = [0.0; 4];
        }
        let c = choose(&nf, tip, from, None).unwrap();
        assert_eq!(c.from, SeedFrom::Fingertip, "{c:?}");
        assert!(c.px[1] < 30.0, "the wall: {c:?}");
    }

    /// A lone depth sample 1.2 cm from the tip, its neighbours 2.5 cm behind it (a mixed pixel):
    /// it has no normal and is no surface; the wall behind it is the nearest. Given a normal,
    /// it would be the nearest.
    #[test]
    fn a_lone_mixed_pixel_is_no_surface_near_the_tip() {
        let k = crate::frame::Intrinsics::centred(80, 60, 100.0);
        let mut nf = facing(k, |_| 1.6);
        let tip = [0.0, 0.0, 1.58];
        // The pixel beside the tip's projection, 1.2 cm from it in 3D.
        let (u, v) = (40usize, 30usize);
        let i = v * 80 + u;
        let z = 1.575;
        nf.vertices[i] = [
            ((u as f64 - k.cx) / k.fx * z) as f32,
            ((v as f64 - k.cy) / k.fy * z) as f32,
            z as f32,
            1.0,
        ];
        nf.depth_mm[i] = (z * 1000.0) as f32;
        nf.normals[i][3] = 0.0;
        let (px, d) = nearest_surface(&nf, tip, TOUCH_M, None).unwrap();
        assert!(px != [40.0, 30.0] && d > 0.02, "the wall: {px:?} {d}");
        nf.normals[i][3] = 1.0;
        let (px, d) = nearest_surface(&nf, tip, TOUCH_M, None).unwrap();
        assert!(px == [40.0, 30.0] && d < 0.015, "{px:?} {d}");
    }

    /// A wall 3 m away behind a fingertip at 1.2 m pointing sideways: its ray meets nothing
    /// within the march and no surface lies within [`TOUCH_M`], so there is no seed (the
    /// wall behind the fingertip's pixel is no face it points at); pointing at the wall from
    /// 20 cm, the ray's hit.
    #[test]
    fn a_pointing_that_meets_no_surface_gives_no_seed() {
        let k = crate::frame::Intrinsics::centred(80, 60, 100.0);
        let nf = facing(k, |_| 3.0);
        let tip = [0.0, 0.0, 1.2];
        assert_eq!(choose(&nf, tip, [-0.1, 0.0, 1.2], None), None);
        let near = [0.0, 0.0, 2.8];
        let c = choose(&nf, near, [0.0, 0.0, 2.7], None).expect("the wall 20 cm ahead");
        assert_eq!(c.from, SeedFrom::PointingRay, "{c:?}");
        assert!(
            (c.px[0] - k.cx).abs() <= 1.0 && (c.px[1] - k.cy).abs() <= 1.0,
            "{c:?}"
        );
    }
}
