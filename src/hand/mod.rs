//! Fingertips and gestures from the depth image (the paper's §3): skeleton hand joint → ROI →
//! depth-band foreground → contour → Voronoi largest empty circle (palm) → k-curvature in merged
//! contour ROIs around the hull's candidates → arm circle (the paper's 3.5·r; 4.5·r here) and 110° cone
//! filters → finger
//! count → gesture → debounce. Fingers foreshortened toward or away from the camera, which
//! k-curvature cannot see, are found by their reach in 3D (toward: nearer than the palm; away:
//! behind the depth band). Without a skeleton the hands are the nearest hand-sized extremities.

mod axis;
mod blobs;
pub mod contour;
mod fingertips;
pub mod gesture;
pub mod palm;
mod ray;
mod roi;
pub mod track;

pub use blobs::{SECOND_HAND_M, SECOND_HAND_PALM_RATIO};
pub use fingertips::{merge_rois, MAX_PALM_R_M};
pub use roi::{PALM_DEPTH_OF_INFERRED_JOINT_M, PALM_DEPTH_OF_JOINT_M};

use crate::background::Background;
use crate::frame::{Frame, Intrinsics};
use gesture::Gesture;
use palm::Circle;
use serde::Serialize;

/// Detector settings. The paper's numbers are marked with their section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HandParams {
    /// Side of the ROI at the hand's depth, metres (§3: the ROI scales with 1/z).
    pub roi_m: f64,
    /// Foreground band in front of / behind the hand's depth, metres. Behind, it must hold a
    /// thumb or finger pointing away from the camera (up to ~10 cm behind the knuckles) and
    /// still leave out the body behind the hand.
    pub band_front_m: f64,
    pub band_back_m: f64,
    /// The band behind the hand's depth when a background is given, metres: the background
    /// already removes the surface, so a finger pointing away from the camera (down onto a
    /// bench, 10 cm deeper than the knuckles) is kept whole.
    pub band_back_bg_m: f64,
    /// Candidates beyond this many palm radii from the palm centre are the arm. The paper (§3)
    /// uses 3.5·r; the default here is 4.5·r: with 3.5·r, `eval hand` on the gestures scene
    /// falls from 99.1 % to 49.2 % gesture accuracy (extended fingertips lie beyond 3.5 radii of
    /// the largest empty circle at Kinect v2 resolution and are dropped as arm).
    pub arm_circle: f64,
    /// Candidates more than this many degrees from the wrist → hand-centre direction are
    /// dropped (§3: 110°).
    pub max_angle_deg: f64,
    /// Candidates nearer than this many palm radii are knuckles, not fingertips.
    pub min_tip_radii: f64,
    /// k of the k-curvature, as a fraction of the palm radius in pixels.
    pub k_frac: f64,
    /// A contour point is a fingertip peak when its k-curvature angle is at most this, degrees.
    pub tip_angle_deg: f64,
    /// Half-length of the contour ROI around each candidate, in multiples of k.
    pub roi_frac: f64,
    /// Finger radius, metres: the 3D tip is taken this far inside the silhouette.
    pub finger_radius_m: f64,
    /// A finger extended toward the camera is foreshortened in the image, where k-curvature
    /// cannot see it; in 3D it still reaches this many (3D) palm radii from the palm centre
    /// (an index finger about 3.2, the curled fingers of a fist at most about 1.7).
    pub reach_radii: f64,
    /// A 2D fingertip whose 3D point lies nearer than this many palm radii to the palm centre
    /// is a knuckle or a curled finger's edge, not a fingertip.
    pub min_tip_reach_radii: f64,
    /// Frames a gesture must repeat before it is published.
    pub debounce: usize,
}

impl HandParams {
    /// The band behind the hand's depth: wider when a background removes the surface.
    fn band_back(&self, with_bg: bool) -> f64 {
        if with_bg {
            self.band_back_bg_m
        } else {
            self.band_back_m
        }
    }
}

/// Pixel `i` of depth `d` (mm) is valid and, with a background, in front of it by more than the
/// background's own margin there (a pixel the background has no depth for counts as in front).
fn in_front(d: u16, bg: Option<&Background>, i: usize) -> bool {
    d > 0 && bg.is_none_or(|b| b.in_front(i, d))
}

impl Default for HandParams {
    fn default() -> Self {
        HandParams {
            roi_m: 0.45,
            band_front_m: 0.10,
            band_back_m: 0.12,
            band_back_bg_m: 0.15,
            arm_circle: 4.5,
            max_angle_deg: 110.0,
            min_tip_radii: 1.4,
            k_frac: 0.9,
            tip_angle_deg: 70.0,
            roi_frac: 1.5,
            finger_radius_m: 0.008,
            reach_radii: 2.3,
            min_tip_reach_radii: 1.6,
            debounce: gesture::DEBOUNCE_FRAMES,
        }
    }
}

/// The palm circle's radius is measured to the contour's pixel centres, inside the silhouette:
/// on discs of 4–12 px it runs 0.5–1.0 px short of the disc's (mean 0.9; tests/hand.rs), and a
/// band or a sensor's flying-pixel filter that cuts the silhouette's mixed pixels takes more.
/// Near the camera that is a few per cent; at 1.9 m, where a palm is 6 px, it is 15 %, and a
/// pointing tip at the arm circle's edge fell in and out of it frame by frame (the other
/// renderer's teach-in read `point` in half the frames of its first hold).
pub const PALM_R_SHORT_PX: f64 = 1.0;

impl HandParams {
    /// Radius of the arm circle around a palm circle of radius `r` px, pixels: `arm_circle`
    /// palm radii, the radius taken to the silhouette ([`PALM_R_SHORT_PX`]).
    pub fn arm_circle_px(&self, r: f64) -> f64 {
        self.arm_circle * (r + PALM_R_SHORT_PX)
    }
}

/// Which hand, and from what it was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HandSource {
    Right,
    Left,
    /// No skeleton: the nearest compact blob.
    Blob,
}

/// One fingertip.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tip {
    /// Contour peak, pixels.
    pub px: [f64; 2],
    /// The 3D fingertip (inside the silhouette, robust depth), metres.
    pub p: [f64; 3],
    /// Its k-curvature angle, degrees.
    pub angle_deg: f64,
}

/// A detected hand.
#[derive(Clone, Debug, Serialize)]
pub struct HandDetection {
    pub source: HandSource,
    pub palm: Circle,
    /// Palm centre, metres.
    pub palm_p: [f64; 3],
    /// Palm radius, metres.
    pub palm_r_m: f64,
    pub tips: Vec<Tip>,
    /// Gesture of this frame's finger count (before debouncing).
    pub raw: Option<Gesture>,
    /// The pointing fingertip: the tip farthest from the palm centre.
    pub pointing: Option<Tip>,
    /// Where the pointing ray meets the scene, pixels (beyond the paper).
    pub pointed_px: Option<[f64; 2]>,
    /// The pointing ray's origin, metres: a point on the pointing finger's axis behind its tip
    /// (the axis fitted to the finger's own pixels), or the palm centre where no axis fits. The
    /// ray runs from here through the tip.
    pub ray_from: [f64; 3],
    /// Whether `ray_from` lies on the finger's fitted axis (else it is the palm centre).
    pub axis_fitted: bool,
    /// Wrist → palm direction used by the cone filter (image, unit).
    pub wrist_dir: [f64; 2],
    /// For overlays: the contour (pixels) and the hull candidates kept/dropped.
    #[serde(skip)]
    pub contour: Vec<(i32, i32)>,
    #[serde(skip)]
    pub candidates: Vec<((i32, i32), bool)>,
    /// The hand's pixels (image indices): what the background model must not learn.
    #[serde(skip)]
    pub pixels: Vec<u32>,
}

impl HandDetection {
    /// A detection made up for tests of what consumes detections (the state machine, hand
    /// selection): a 20 px palm at (`palm_cx`, 100) px, 1.5 m away, showing `raw`; a `point`
    /// has one fingertip 30 px right of the palm.
    #[doc(hidden)]
    pub fn synthetic(source: HandSource, raw: Option<Gesture>, palm_cx: f64) -> Self {
        let tips = match raw {
            Some(Gesture::Point) => vec![Tip {
                px: [palm_cx + 30.0, 100.0],
                p: [0.0, 0.0, 1.5],
                angle_deg: 30.0,
            }],
            _ => Vec::new(),
        };
        HandDetection {
            source,
            palm: Circle {
                cx: palm_cx,
                cy: 100.0,
                r: 20.0,
            },
            palm_p: [0.0, 0.0, 1.5],
            palm_r_m: 0.04,
            pointing: tips.first().copied(),
            tips,
            raw,
            pointed_px: None,
            ray_from: [0.0, 0.0, 1.5],
            axis_fitted: false,
            wrist_dir: [0.0, -1.0],
            contour: Vec::new(),
            candidates: Vec::new(),
            pixels: Vec::new(),
        }
    }
}

/// A hand's pixels lie within this distance of its palm centre, metres: the longest hands
/// (21 cm) reach about 13 cm from the palm centre to the fingertip; beyond is the forearm or
/// whatever the mask merged with.
pub const HAND_EXTENT_M: f64 = 0.15;

/// A hand's palm and curled fingers lie within this many palm radii of its centre: the palm
/// radius is the largest circle inside the hand (3.5–4.75 cm for palms 7–9.5 cm wide), and a
/// fist's knuckles and curled fingers reach about 1.7 of them from its centre.
pub const PALM_DISC_RADII: f64 = 2.0;

/// An extended finger lies within this many palm radii of the segment from the palm centre to
/// its tip: 0.6 (2.1–2.9 cm) is about three finger radii (7–10 mm), room for the finger's
/// width where the tip sits off its axis at the contour's peak.
pub const FINGER_RADII: f64 = 0.6;

/// The pixels (image indices) of the detected hands that a background model must not learn:
/// each hand's mask pixels on the hand the detector found, that is within
/// [`PALM_DISC_RADII`] palm radii of the palm centre or [`FINGER_RADII`] palm radii of the
/// segment from it to a fingertip, and within [`HAND_EXTENT_M`] of the palm centre, grown by
/// two pixels (the mixed pixels along its silhouette). The rest of a mask is what the hand
/// merged with, and that is learned: where a hand is raised from the first frame next to a
/// surface at its depth, its mask takes that surface in before there is any background, and
/// kept out of the model the surface stays foreground, so it stays in the hand's mask, frame
/// after frame (randomized seed 30321: a fist beside the box took its face in and read as
/// `point` for the first 3 s; seeds 69, 94 and 181: a hand merged with the body put the
/// fingertip on it). Only hands found at a skeleton's hand joint count: a skeleton-free blob
/// is the nearest extremity in front of the background, and before there is a background that
/// can be the bench edge; were it kept out, it would stay a "hand".
pub fn occluder_pixels(dets: &[HandDetection], depth: &[u16], k: &Intrinsics) -> Vec<u32> {
    let (w, h) = (k.width as i64, k.height as i64);
    let mut mark = vec![false; depth.len()];
    for d in dets.iter().filter(|d| d.source != HandSource::Blob) {
        let (pc, pr) = ([d.palm.cx, d.palm.cy], d.palm.r);
        let tips: Vec<[f64; 2]> = d.tips.iter().map(|t| t.px).collect();
        // Image points as points of the plane z = 0, for the segment distance.
        let on_hand = |x: f64, y: f64| {
            let q = [x, y, 0.0];
            let c = [pc[0], pc[1], 0.0];
            let dc = (x - pc[0]).hypot(y - pc[1]);
            dc <= PALM_DISC_RADII * pr
                || tips.iter().any(|t| {
                    crate::edge::line::to_segment(q, c, [t[0], t[1], 0.0]) <= FINGER_RADII * pr
                })
        };
        for &i in &d.pixels {
            let Some(&z) = depth.get(i as usize) else {
                continue;
            };
            let (x, y) = ((i as i64 % w), (i as i64 / w));
            if !on_hand(x as f64, y as f64) {
                continue;
            }
            if z > 0 {
                let q = k.deproject(x as f64, y as f64, z as f64 / 1000.0);
                let dd = (0..3)
                    .map(|a| (q[a] - d.palm_p[a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                if dd > HAND_EXTENT_M {
                    continue;
                }
            }
            for yy in (y - 2).max(0)..=(y + 2).min(h - 1) {
                for xx in (x - 2).max(0)..=(x + 2).min(w - 1) {
                    mark[(yy * w + xx) as usize] = true;
                }
            }
        }
    }
    (0..mark.len() as u32)
        .filter(|&i| mark[i as usize])
        .collect()
}

struct Roi {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
}

impl Roi {
    /// Whether ROI pixel `j` (row-major in the ROI) lies on the ROI's border.
    fn on_border(&self, j: usize) -> bool {
        let (x, y) = (j % self.w, j / self.w);
        x == 0 || y == 0 || x + 1 == self.w || y + 1 == self.h
    }
}

/// Detects the hands of one frame: the skeleton's hands when a body is tracked, else the nearest
/// compact blob. Returns no detection (never an error) for a hand that is not there.
pub fn detect(frame: &Frame, k: &Intrinsics, p: &HandParams) -> Vec<HandDetection> {
    detect_bg(frame, k, p, None)
}

/// As [`detect`], with a background depth (mm, the scene without the operator's hands, e.g. the
/// normal frame): only pixels at least `bg_margin_m` in front of it are foreground, which keeps
/// a hand apart from the surface it points at closely.
pub fn detect_bg(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    bg: Option<&Background>,
) -> Vec<HandDetection> {
    let bg = bg.filter(|b| b.intrinsics().len() == k.len());
    if frame.depth.len() != k.len() {
        return Vec::new();
    }
    let mut out = Vec::new();
    let body = frame.bodies.first();
    let mut from_skeleton = false;
    if let Some(b) = body {
        for (side, hand, wrist) in [
            (HandSource::Right, "HandRight", ["ElbowRight", "WristRight"]),
            (HandSource::Left, "HandLeft", ["ElbowLeft", "WristLeft"]),
        ] {
            if let Some(d) = roi::detect_at_joint(frame, k, p, b, side, hand, wrist, bg) {
                out.push(d);
            }
            from_skeleton |= b.tracked(hand).is_some();
        }
    }
    if !from_skeleton {
        out.extend(blobs::detect_blob(frame, k, p, bg));
    }
    out
}

/// As [`detect_bg`] with the background learned so far, the way the teach loop detects: none
/// before the model holds a frame.
pub fn detect_learned(
    frame: &Frame,
    k: &Intrinsics,
    p: &HandParams,
    bg: &Background,
) -> Vec<HandDetection> {
    detect_bg(frame, k, p, (bg.frames() > 0).then_some(bg))
}

/// Teaches `bg` a frame's depth with its detected hands kept out ([`occluder_pixels`]), after
/// they were detected in front of it ([`detect_learned`]).
pub fn learn_background(
    bg: &mut Background,
    depth: &[u16],
    dets: &[HandDetection],
    k: &Intrinsics,
) {
    bg.push_except(depth, &occluder_pixels(dets, depth, k));
}

/// Where the arm comes from: a joint's pixel and 3D position (the direction is taken to the
/// detected palm centre) and which joint it is, or an image direction.
#[derive(Clone, Copy, Debug)]
enum WristHint {
    Point([f64; 2], [f64; 3], ArmJoint),
    Dir([f64; 2]),
}

/// The skeleton joint a [`WristHint::Point`] is: the elbow, 25–30 cm from the palm, or the
/// wrist, 6–8 cm from it, which jitters by about that much.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ArmJoint {
    Elbow,
    /// The elbow of a forearm pointing toward or away from the camera
    /// ([`roi::FOREARM_IN_VIEW`]): its pixel lies beside the hand in any direction, so it
    /// gives the arm's direction but not which end of the mask the arm is.
    ElbowOutOfView,
    Wrist,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `point` hand (palm radius 20 px at (100, 100), tip at (130, 100), 1.5 m away at
    /// f = 600 px: a 5 cm palm radius) whose mask also holds a patch 44–52 px (11–13 cm) from
    /// the palm centre on the other side, within [`HAND_EXTENT_M`] (a surface it merged with):
    /// the palm and the finger are occluders, the patch is not.
    #[test]
    fn occluders_are_the_hands_palm_and_fingers_not_what_its_mask_merged_with() {
        let k = Intrinsics::centred(200, 200, 600.0);
        let mut d = HandDetection::synthetic(HandSource::Right, Some(Gesture::Point), 100.0);
        let at = |x: u32, y: u32| y * 200 + x;
        // Palm and finger (to x = 130) and the merged patch x 60–68, y 130–138.
        d.pixels = (85..=130)
            .flat_map(|x| (90..=110).map(move |y| at(x, y)))
            .chain((60..=68).flat_map(|x| (130..=138).map(move |y| at(x, y))))
            .collect();
        let depth = vec![1500u16; k.len()];
        let occ: std::collections::HashSet<u32> =
            occluder_pixels(&[d], &depth, &k).into_iter().collect();
        for (x, y, want, what) in [
            (100, 100, true, "the palm centre"),
            (128, 100, true, "the finger"),
            (64, 134, false, "the merged patch"),
        ] {
            assert_eq!(occ.contains(&at(x, y)), want, "{what} at ({x}, {y})");
        }
    }
}
