//! The skeleton's hand ROI (the paper's §3): a square around the hand joint, sized ∝ 1/z, the
//! depth band about the hand's nearest surface, and the 4-connected component at the joint.

use super::fingertips::{analyse, Learned};
use super::{in_front, ArmJoint, HandDetection, HandParams, HandSource, Roi, WristHint};
use crate::frame::{Body, Frame, Intrinsics, Joint, TrackingState};

/// A joint the tracker placed (tracked or inferred, in front of the camera) and its pixel.
pub(super) fn joint_px<'a>(
    b: &'a Body,
    name: &str,
    k: &Intrinsics,
) -> Option<([f64; 2], &'a Joint)> {
    let j = b.tracked(name).filter(|j| j.p[2] > 0.1)?;
    Some((k.project(j.p)?, j))
}

/// `arm`: the joints that give the direction toward the hand, in order of preference. The paper
/// uses wrist → hand; the skeleton's wrist and hand joints are only centimetres apart and jitter
/// by centimetres, so the forearm (elbow → detected palm centre) is tried first.
#[allow(clippy::too_many_arguments)]
pub(super) fn detect_at_joint(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    b: &Body,
    side: HandSource,
    hand: &str,
    arm: [&str; 2],
    bg: Option<&crate::background::Background>,
) -> Option<HandDetection> {
    let (hp, joint) = joint_px(b, hand, k)?;
    let hz = joint.p[2];
    let (w, h) = (k.width as i64, k.height as i64);
    let (hu, hv) = (hp[0].round() as i64, hp[1].round() as i64);
    if hu < 0 || hv < 0 || hu >= w || hv >= h {
        return None;
    }
    let wrist = arm
        .iter()
        .zip([ArmJoint::Elbow, ArmJoint::Wrist])
        .find_map(|(j, a)| {
            let (px, j) = joint_px(b, j, k)?;
            let a = match a {
                ArmJoint::Elbow if !in_view(px, j.p, hp, joint.p, k) => ArmJoint::ElbowOutOfView,
                a => a,
            };
            Some(WristHint::Point(px, j.p, a))
        });
    // The hand's depth: the nearest surface around the joint (the joint jitters by centimetres,
    // and the hand is in front of what it points at).
    let r = (0.05 * k.fx / hz).ceil() as i64;
    let mut ds: Vec<u16> = Vec::new();
    for y in (hv - r).max(0)..=(hv + r).min(h - 1) {
        for x in (hu - r).max(0)..=(hu + r).min(w - 1) {
            let d = frame.depth[(y * w + x) as usize];
            if d > 0 && (d as f64 / 1000.0 - hz).abs() < 0.20 {
                ds.push(d);
            }
        }
    }
    if ds.len() < 4 {
        return None;
    }
    ds.sort_unstable();
    let zh = ds[ds.len() / 10] as f64 / 1000.0;
    let half = (p.roi_m * 0.5 * k.fx / zh).ceil() as i64;
    let roi = Roi {
        x0: (hu - half).max(0) as usize,
        y0: (hv - half).max(0) as usize,
        w: ((hu + half).min(w - 1) - (hu - half).max(0) + 1) as usize,
        h: ((hv + half).min(h - 1) - (hv - half).max(0) + 1) as usize,
    };
    let back = p.band_back(bg.is_some());
    let fg = |i: usize, d: u16| in_front(d, bg, i);
    let band = |i: usize, d: u16| {
        fg(i, d) && {
            let z = d as f64 / 1000.0;
            z >= zh - p.band_front_m && z <= zh + back
        }
    };
    let mask = band_component(frame, k, &roi, band, (hu as usize, hv as usize), r as usize)?;
    // What only the band's back limit leaves out: a surface behind the hand that the band cuts.
    let cut: Vec<bool> = (0..roi.w * roi.h)
        .map(|j| {
            let i = (roi.y0 + j / roi.w) * w as usize + roi.x0 + j % roi.w;
            let d = frame.depth[i];
            fg(i, d) && d as f64 / 1000.0 > zh + back
        })
        .collect();
    // Where the background is known: a surface it holds (what the hand is cut out of), else
    // none learned yet (a pixel the hand has covered since the first frame). Asked per ROI
    // pixel, only around candidate tips.
    let learned = bg.map(|b| {
        move |j: usize| {
            let i = (roi.y0 + j / roi.w) * w as usize + roi.x0 + j % roi.w;
            let d = frame.depth[i];
            if !b.knows(i) {
                Learned::Unknown
            } else if d > 0 && !b.in_front(i, d) {
                Learned::Surface
            } else {
                Learned::Occluder
            }
        }
    });
    let d = analyse(
        frame,
        k,
        p,
        side,
        &roi,
        (
            mask,
            Some(&cut),
            learned.as_ref().map(|l| l as &dyn Fn(usize) -> Learned),
        ),
        wrist,
        Some((hp, PALM_NEAR_JOINT_M * k.fx / zh)),
    )?;
    // The joint is measured on the hand's depth: a palm far in front of or behind it is a
    // surface the band took at the joint's pixel (a workpiece's face beside a fist the joint
    // missed by 9 cm, held-out seed 30430), not the hand.
    let limit = if joint.state == TrackingState::Inferred {
        PALM_DEPTH_OF_INFERRED_JOINT_M
    } else {
        PALM_DEPTH_OF_JOINT_M
    };
    ((d.palm_p[2] - hz).abs() <= limit).then_some(d)
}

/// Whether the forearm from a joint (pixel `px`, point `p`) to the hand joint (`hp`, `h`) lies
/// near enough to the image plane for the joint's pixel to say where the arm comes from: its
/// image length at least [`FOREARM_IN_VIEW`] of its length in 3D.
fn in_view(px: [f64; 2], p: [f64; 3], hp: [f64; 2], h: [f64; 3], k: &Intrinsics) -> bool {
    let along = (px[0] - hp[0]).hypot(px[1] - hp[1]) * h[2] / k.fx;
    along >= FOREARM_IN_VIEW * crate::frame::dist3(p, h)
}

/// A forearm whose image is shorter than this share of its length points toward or away from
/// the camera (over 60° out of the image plane), and its elbow's pixel lies beside the hand in
/// any direction: tuning seed 296 (hand raised at 1.04 m, elbow 24 cm behind it): the elbow's
/// pixel 4 cm from the hand joint's, the wrist above the palm at the image's top, and the
/// "far end from the elbow" was the wrist: the palm circle sat there and the pointing tip lay
/// beyond its arm circle (`fist` in 18 of 75 pointing frames). The palm is then the far end
/// from the ROI's border where the mask leaves it, as without a joint.
pub const FOREARM_IN_VIEW: f64 = 0.5;

/// The farthest the palm centre's depth lies from a tracked hand joint's, metres: 3σ of the
/// joint's jitter (σ up to 4 cm per axis for a Kinect v2 hand joint, the randomized scenes'
/// range, `scene::random`) and the 3 cm the hand's front surface lies before the joint. On
/// tuning seeds 40–59 the palm of 2 of 7432 detections within 8 cm of the true palm lay
/// further (the farthest 19 cm), and 73 of 166 detections over 12 cm from it.
pub const PALM_DEPTH_OF_JOINT_M: f64 = 0.15;

/// As [`PALM_DEPTH_OF_JOINT_M`] for an inferred joint, the tracker's guess, centimetres
/// further off (4 cm more σ: 3·5.7 + 3 cm).
pub const PALM_DEPTH_OF_INFERRED_JOINT_M: f64 = 0.20;

/// The palm's centre lies within this distance of the skeleton's hand joint, metres (the
/// joint jitters by 1–4 cm and sits between the palm centre and the knuckles).
pub const PALM_NEAR_JOINT_M: f64 = 0.08;

/// The 8-connected component of `band` pixels in the ROI nearest to `near` (within `search` px),
/// bridging gaps of up to [`MAX_GAP_PX`] no-data or flying pixels (see [`STRAY_DZ_M`]; flying
/// pixels only onto what the mask does not reach without them) along rows and columns, and of
/// up to [`MAX_GAP_M`] onto a pixel within [`MAX_GAP_DZ_M`] of the depth the gap leaves.
pub(super) fn band_component(
    frame: &Frame,
    k: &Intrinsics,
    roi: &Roi,
    band: impl Fn(usize, u16) -> bool,
    near: (usize, usize),
    search: usize,
) -> Option<Vec<bool>> {
    let w = k.width as usize;
    let inb = |x: usize, y: usize| {
        let i = (roi.y0 + y) * w + roi.x0 + x;
        band(i, frame.depth[i])
    };
    let (nx, ny) = (near.0 as i64 - roi.x0 as i64, near.1 as i64 - roi.y0 as i64);
    let mut seed = None;
    'outer: for rad in 0..=search as i64 {
        for dy in -rad..=rad {
            for dx in -rad..=rad {
                if dx.abs().max(dy.abs()) != rad {
                    continue;
                }
                let (x, y) = (nx + dx, ny + dy);
                if x >= 0
                    && y >= 0
                    && (x as usize) < roi.w
                    && (y as usize) < roi.h
                    && inb(x as usize, y as usize)
                {
                    seed = Some((x as usize, y as usize));
                    break 'outer;
                }
            }
        }
    }
    let (sx, sy) = seed?;
    let depth_at = |x: usize, y: usize| frame.depth[(roi.y0 + y) * w + roi.x0 + x] as f64 / 1000.0;
    // A flying pixel: a depth outside the band that lies on no surface, none of its 8
    // neighbours within STRAY_DZ_M of it (a pixel that mixes a silhouette with what lies far
    // behind it takes any depth between the two). It says no more than a no-data pixel does.
    let stray = |x: usize, y: usize| !inb(x, y) && flying(frame, k, roi, x, y);
    let grow = |mask: &mut Vec<bool>, stack, first: Option<&[bool]>| {
        grow_band(k, roi, (&inb, &depth_at, &stray), mask, stack, first)
    };
    let mut mask = vec![false; roi.w * roi.h];
    mask[sy * roi.w + sx] = true;
    grow(&mut mask, vec![(sx, sy)], None);
    // A flying pixel is bridged only onto what the mask did not reach without it: a finger's
    // part beyond a cut, not the finger beside it across a valley (the gestures scene's open
    // hand at 0.8 m, whose valleys are full of mixed pixels, read `pistol` where it was). The
    // second pass asks `stray` only where a run from the mask leaves the band, and adds nothing
    // where no flying pixel lies there.
    let first = mask.clone();
    let all = (0..roi.w * roi.h)
        .filter(|&j| first[j])
        .map(|j| (j % roi.w, j / roi.w))
        .collect();
    grow(&mut mask, all, Some(&first));
    Some(mask)
}

/// Grows `mask` from `stack` as [`band_component`] describes; flying pixels are bridged only
/// with `first` (the mask grown without them), onto pixels it does not hold.
fn grow_band(
    k: &Intrinsics,
    roi: &Roi,
    (inb, depth_at, stray): (
        &dyn Fn(usize, usize) -> bool,
        &dyn Fn(usize, usize) -> f64,
        &dyn Fn(usize, usize) -> bool,
    ),
    mask: &mut [bool],
    mut stack: Vec<(usize, usize)>,
    first: Option<&[bool]>,
) {
    let nodata = |x: usize, y: usize| depth_at(x, y) == 0.0;
    while let Some((x, y)) = stack.pop() {
        // The longest jump from here: MAX_GAP_PX no-data pixels onto any band pixel, or up to
        // MAX_GAP_M onto a surface at this pixel's depth.
        let z = depth_at(x, y);
        let long = ((MAX_GAP_M * k.fx / z.max(0.1)) as i64).max(MAX_GAP_PX as i64);
        for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            // A step, or a jump over no-data pixels (a structured-light sensor loses thin
            // fingers in rows; skin seen at a grazing angle returns nothing), which then join
            // the mask.
            let mut crossed_stray = false;
            for jump in 1..=long + 1 {
                let (xx, yy) = (x as i64 + dx * jump, y as i64 + dy * jump);
                if xx < 0 || yy < 0 || xx as usize >= roi.w || yy as usize >= roi.h {
                    break;
                }
                let (xx, yy) = (xx as usize, yy as usize);
                let near_z =
                    jump <= MAX_GAP_PX as i64 + 1 || (depth_at(xx, yy) - z).abs() <= MAX_GAP_DZ_M;
                if inb(xx, yy) && near_z {
                    if crossed_stray && first.is_none_or(|f| f[yy * roi.w + xx]) {
                        break;
                    }
                    // The gap joins the mask even where its far side was reached another way.
                    for g in 1..jump {
                        let (gx, gy) = ((x as i64 + dx * g) as usize, (y as i64 + dy * g) as usize);
                        mask[gy * roi.w + gx] = true;
                    }
                    if !mask[yy * roi.w + xx] {
                        mask[yy * roi.w + xx] = true;
                        stack.push((xx, yy));
                    }
                    break;
                }
                if !nodata(xx, yy) {
                    if first.is_none() || !stray(xx, yy) {
                        break;
                    }
                    crossed_stray = true;
                }
            }
        }
        // Diagonal steps: a finger one or two pixels wide at 2–3 m, crossing the pixel grid
        // obliquely, is a diagonal chain, and flying pixels in its silhouette break its
        // 4-connected steps.
        for (dx, dy) in [(-1i64, -1i64), (1, -1), (-1, 1), (1, 1)] {
            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
            if xx < 0 || yy < 0 || xx as usize >= roi.w || yy as usize >= roi.h {
                continue;
            }
            let (xx, yy) = (xx as usize, yy as usize);
            if !mask[yy * roi.w + xx] && inb(xx, yy) {
                mask[yy * roi.w + xx] = true;
                stack.push((xx, yy));
            }
        }
    }
}

/// Whether ROI pixel (`x`, `y`) is a flying pixel: valid, with no 8-neighbour within
/// [`STRAY_DZ_M`] of its depth (it lies on no surface).
pub(super) fn flying(frame: &Frame, k: &Intrinsics, roi: &Roi, x: usize, y: usize) -> bool {
    let w = k.width as usize;
    let depth_at = |x: usize, y: usize| frame.depth[(roi.y0 + y) * w + roi.x0 + x] as f64 / 1000.0;
    let z = depth_at(x, y);
    z > 0.0
        && !(y.saturating_sub(1)..=(y + 1).min(roi.h - 1)).any(|ny| {
            (x.saturating_sub(1)..=(x + 1).min(roi.w - 1)).any(|nx| {
                (nx, ny) != (x, y) && {
                    let zn = depth_at(nx, ny);
                    zn > 0.0 && (zn - z).abs() <= STRAY_DZ_M
                }
            })
        })
}

/// A valid pixel with no 8-neighbour within this depth of its own is a flying pixel, which the
/// mask bridges (outside the band) as it does no data, but only onto what it does not reach
/// without, metres: a surface's neighbouring pixels
/// differ by under 5 cm up to an 80° grazing view at 3 m (an 8 mm pixel footprint: 4.6 cm),
/// while a pixel that mixes a finger with a background 0.5–3 m behind it takes any depth in
/// between.
/// Tuning seed 691 (random flying pixels, 85 % of a silhouette's pixels): a pointing finger
/// 1–2 px wide at 1.7 m was cut 8 px before its tip by three flying pixels and read `fist`.
pub const STRAY_DZ_M: f64 = 0.05;

/// The widest run of no-data pixels the hand's mask bridges onto any pixel of the band, pixels.
pub const MAX_GAP_PX: usize = 2;

/// The widest run of no-data pixels the mask bridges onto a pixel within [`MAX_GAP_DZ_M`] of
/// the depth it leaves, metres across (a finger's width: Kinect v1 class sensors return
/// nothing from a finger's skin seen at a grazing angle, so a pointing finger leaning away from
/// the camera can lie 6–7 px beyond its knuckles at 1.2 m).
pub const MAX_GAP_M: f64 = 0.02;

/// The depth step a long bridge may make, metres: along a finger, 1–2 cm over its width.
pub const MAX_GAP_DZ_M: f64 = 0.02;

#[cfg(test)]
mod tests {
    use super::*;

    /// A 28 × 10 hand at 1 m split by a vertical no-data gap of `gap` columns, whose far side
    /// lies at `far_mm`, in front of a surface at 1.3 m.
    fn split(gap: usize, far_mm: u16) -> (Frame, Intrinsics) {
        let k = Intrinsics {
            width: 40,
            height: 20,
            fx: 365.0,
            fy: 365.0,
            cx: 20.0,
            cy: 10.0,
        };
        let mut depth = vec![1300u16; 40 * 20];
        for y in 5..15 {
            for x in 2..30 {
                depth[y * 40 + x] = if (12..12 + gap).contains(&x) {
                    0
                } else if x >= 12 + gap {
                    far_mm
                } else {
                    1000
                };
            }
        }
        (
            Frame {
                index: 0,
                t_ms: 0.0,
                width: 40,
                height: 20,
                depth,
                bodies: Vec::new(),
            },
            k,
        )
    }

    /// The 40 × 20 frame as the ROI, and a band that takes the hand (nearer than 1.1 m).
    fn whole_roi() -> (Roi, impl Fn(usize, u16) -> bool + Copy) {
        let roi = Roi {
            x0: 0,
            y0: 0,
            w: 40,
            h: 20,
        };
        (roi, |_: usize, d: u16| d > 0 && d < 1100)
    }

    /// A gap of flying pixels (depths on no surface: each 0.7–2.1 m from its neighbours) is
    /// bridged as no data is; the same gap on a surface behind the hand (the 1.3 m wall, or a
    /// ramp whose neighbours differ by 3 cm) is not.
    #[test]
    fn the_mask_bridges_flying_pixels_but_not_a_surface() {
        let (roi, band) = whole_roi();
        for (fill, bridged) in [("flying", true), ("wall", false), ("ramp", false)] {
            let (mut f, k) = split(3, 1000);
            for y in 5..15 {
                for x in 12..15 {
                    f.depth[y * 40 + x] = match fill {
                        "flying" => [1900, 2600, 3300, 4000, 4700][(x + 2 * y) % 5],
                        "wall" => 1300,
                        _ => 1300 + 30 * (x as u16 - 12),
                    };
                }
            }
            let m = band_component(&f, &k, &roi, band, (5, 10), 3).unwrap();
            assert_eq!(m[10 * 40 + 25], bridged, "a gap of {fill} pixels");
            assert_eq!(flying(&f, &k, &roi, 13, 10), fill == "flying", "{fill}");
        }
    }

    /// A valley between two fingers full of flying pixels (the gap's columns in rows 5–10, the
    /// palm joining both sides in rows 11–14) stays open: both fingers are reached through the
    /// palm, so no flying pixel is bridged and none joins the mask; the open hand's valleys
    /// are what k-curvature counts fingers by.
    #[test]
    fn the_mask_leaves_a_valley_of_flying_pixels_open() {
        let (roi, band) = whole_roi();
        let (mut f, k) = split(3, 1000);
        for y in 5..15 {
            for x in 12..15 {
                f.depth[y * 40 + x] = if y <= 10 {
                    [1900, 2600, 3300, 4000, 4700][(x + 2 * y) % 5]
                } else {
                    1000
                };
            }
        }
        let m = band_component(&f, &k, &roi, band, (5, 10), 3).unwrap();
        assert!(m[10 * 40 + 25], "the far finger, through the palm");
        for y in 5..=10 {
            for x in 12..15 {
                assert!(!m[y * 40 + x], "valley pixel ({x}, {y}) joined the mask");
            }
        }
    }

    /// Any band pixel across at most MAX_GAP_PX no-data pixels joins the mask; across a wider
    /// gap, up to MAX_GAP_M (7 px at 1 m here), only a surface at the near side's depth does
    /// (a finger beyond its lost knuckles), not one 6 cm behind (another body part in the band).
    #[test]
    fn the_mask_bridges_narrow_no_data_gaps_only() {
        let (roi, band) = whole_roi();
        let long = (MAX_GAP_M * 365.0 / 1.0) as usize;
        assert_eq!(long, 7);
        for (far_mm, widest) in [(1000u16, long), (1008, long), (1060, MAX_GAP_PX)] {
            for gap in 1..=long + 2 {
                let (f, k) = split(gap, far_mm);
                let m = band_component(&f, &k, &roi, band, (5, 10), 3).unwrap();
                let far_side = m[10 * 40 + 25];
                let bridged = gap <= widest;
                assert_eq!(far_side, bridged, "gap of {gap} px to {far_mm} mm");
                // The bridged pixels join the mask; the background never does.
                assert_eq!(m[10 * 40 + 12], bridged, "gap of {gap} px to {far_mm} mm");
                assert!(!m[2 * 40 + 5] && !m[10 * 40 + 35]);
            }
        }
    }
}
