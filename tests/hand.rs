//! The hand detector: the Voronoi palm against a brute-force inscribed circle, gestures on
//! rendered frames near and far, the skeleton-free mode on the real RealSense SR305 captures, and
//! bad input (hand at the border, half invalid, joint outside the image, no hand).

use pointpath::frame::{Frame, Intrinsics, Joint, TrackingState};
use pointpath::hand::contour::{outer_contour, Mask};
use pointpath::hand::gesture::Gesture;
use pointpath::hand::palm::{inscribed_circle_brute, largest_empty_circle};
use pointpath::hand::{detect, HandParams, HandSource};
use pointpath::io::{Input, InputOptions};
use pointpath::rng::Rng;
use pointpath::scene::Scene;
use std::collections::HashMap;

#[test]
fn voronoi_palm_matches_brute_force_inscribed_circle_on_random_shapes() {
    for seed in 0..60u64 {
        let mut r = Rng::new(&[seed, 3]);
        let (w, h) = (80usize, 70usize);
        // A union of random discs and a random rotated bar: blobby, with protrusions.
        let mut mask = vec![false; w * h];
        let discs = 1 + (r.uniform() * 4.0) as usize;
        let mut cs = Vec::new();
        for _ in 0..discs {
            cs.push((
                15.0 + r.uniform() * 50.0,
                15.0 + r.uniform() * 40.0,
                4.0 + r.uniform() * 12.0,
            ));
        }
        let (ang, bx, by) = (
            r.uniform() * 3.14,
            20.0 + r.uniform() * 40.0,
            20.0 + r.uniform() * 30.0,
        );
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f64, y as f64);
                let in_disc = cs
                    .iter()
                    .any(|&(cx, cy, rr)| (fx - cx).powi(2) + (fy - cy).powi(2) <= rr * rr);
                let (u, v) = (
                    (fx - bx) * ang.cos() + (fy - by) * ang.sin(),
                    -(fx - bx) * ang.sin() + (fy - by) * ang.cos(),
                );
                let in_bar = u.abs() < 20.0 && v.abs() < 2.5;
                mask[y * w + x] = (in_disc || in_bar) && x > 0 && y > 0 && x < w - 1 && y < h - 1;
            }
        }
        // Keep the component the contour follows (the first in raster order).
        let c = outer_contour(&Mask { w, h, px: &mask });
        if c.len() < 12 {
            continue;
        }
        let comp = component_of(&mask, w, h, c[0]);
        let inside = |x: f64, y: f64| {
            let (xi, yi) = (x.round() as i64, y.round() as i64);
            xi >= 0
                && yi >= 0
                && (xi as usize) < w
                && (yi as usize) < h
                && comp[yi as usize * w + xi as usize]
        };
        let lec = largest_empty_circle(&c, inside).unwrap();
        let brute = inscribed_circle_brute(&comp, w, &c).unwrap();
        // The brute force samples pixel centres, the Voronoi vertex is exact: it is at least as
        // large, and at most half a pixel diagonal larger.
        assert!(
            lec.r + 1e-9 >= brute.r,
            "seed {seed}: voronoi {lec:?} < brute {brute:?}"
        );
        assert!(
            lec.r <= brute.r + 0.75,
            "seed {seed}: voronoi {lec:?} ≫ brute {brute:?}"
        );
        assert!(inside(lec.cx, lec.cy));
    }
}

fn component_of(mask: &[bool], w: usize, h: usize, s: (i32, i32)) -> Vec<bool> {
    let mut out = vec![false; w * h];
    let mut st = vec![(s.0 as usize, s.1 as usize)];
    out[s.1 as usize * w + s.0 as usize] = true;
    while let Some((x, y)) = st.pop() {
        for (dx, dy) in [
            (-1i64, -1i64),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
            if xx < 0 || yy < 0 || xx as usize >= w || yy as usize >= h {
                continue;
            }
            let i = yy as usize * w + xx as usize;
            if mask[i] && !out[i] {
                out[i] = true;
                st.push((xx as usize, yy as usize));
            }
        }
    }
    out
}

/// Majority raw gesture of the right hand over 11 frames around the middle of the gestures
/// scene's pose slot `slot` (each pose is held from 0.3 s to 1.0 s of its 1.2 s slot).
fn majority(scene: &mut Scene, slot: usize) -> (Option<Gesture>, String, f64) {
    let mid = (30.0 * (slot as f64 * 1.2 + 0.65)) as usize;
    let mut votes: HashMap<Option<Gesture>, usize> = HashMap::new();
    let mut truth = (String::new(), 0.0);
    for i in mid - 5..=mid + 5 {
        let rf = scene.render(i);
        let th = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
        truth = (th.gesture.clone(), th.palm[2]);
        let d = detect(&rf.frame, &scene.intrinsics, &HandParams::default());
        *votes
            .entry(
                d.iter()
                    .find(|d| d.source == HandSource::Right)
                    .and_then(|d| d.raw),
            )
            .or_default() += 1;
    }
    let best = votes.into_iter().max_by_key(|&(_, n)| n).unwrap().0;
    (best, truth.0, truth.1)
}

#[test]
fn gestures_on_rendered_frames_near_and_far() {
    let mut s = Scene::builtin("gestures").unwrap();
    // Near (0.8 m): fist, point, pistol, open; rock at 1.4 m (its 0.8 m pose turns the thumb
    // toward the camera, where no silhouette method can see it). Far (1.7 m): all five.
    for slot in [0usize, 1, 2, 4, 13, 15, 16, 17, 18, 19] {
        let (got, want, z) = majority(&mut s, slot);
        assert_eq!(
            got.map(|g| g.name().to_string()),
            Some(want.clone()),
            "slot {slot} at {z:.2} m"
        );
    }
}

#[test]
fn skeleton_free_mode_finds_the_open_palm_in_real_sr305_frames() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/real/sr305_open_palm");
    let input = Input::open(
        &dir,
        InputOptions {
            intrinsics: Some([476.007, 476.007, 313.683, 242.755]),
            depth_unit_mm: Some(0.125),
            ..InputOptions::default()
        },
    )
    .unwrap();
    let k = input.require_intrinsics().unwrap();
    let mut five = 0;
    let mut open = 0;
    for i in 0..input.len() {
        let f = input.load(i).unwrap();
        assert!(f.bodies.is_empty());
        for d in detect(&f, &k, &HandParams::default()) {
            assert_eq!(d.source, HandSource::Blob);
            if d.raw == Some(Gesture::Open) {
                open += 1;
            }
            if d.tips.len() == 5 {
                five += 1;
                // Fingertips lie on the hand: 0.3–0.9 m away, spread around the palm.
                for t in &d.tips {
                    assert!(t.p[2] > 0.3 && t.p[2] < 0.9, "tip depth {}", t.p[2]);
                }
            }
        }
    }
    // When this was written: 7 of the 8 frames read as an open hand, 5 with exactly five tips.
    assert!(open >= 6, "open hand in {open} of 8 frames");
    assert!(five >= 5, "five fingertips in {five} of 8 frames");
}

#[test]
fn skeleton_free_mode_finds_both_hands_right_hand_first() {
    // cardboard_box at 3.3 s: the right hand points at the box's front face, the left is a
    // raised fist. With the hands-down first frame as background and no bodies, both are
    // found, the pointing (right) hand first, its fingertip on the true one.
    let mut s = Scene::builtin("cardboard_box").unwrap();
    let mut bg = pointpath::background::Background::new(s.intrinsics, Default::default());
    for i in 0..5 {
        bg.push(&s.render(i).frame.depth);
    }
    let rf = s.render(100);
    let mut f = rf.frame;
    f.bodies.clear();
    let d = pointpath::hand::detect_bg(&f, &s.intrinsics, &HandParams::default(), Some(&bg));
    assert_eq!(d.len(), 2, "two hands");
    assert!(d.iter().all(|d| d.source == HandSource::Blob));
    let right = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
    let left = rf.truth.hands.iter().find(|h| h.side == "left").unwrap();
    assert!(right.tip_px[0] < left.tip_px[0]);
    let tip = d[0].pointing.expect("the right hand points");
    let e = (tip.px[0] - right.tip_px[0]).hypot(tip.px[1] - right.tip_px[1]);
    assert!(
        e < 4.0,
        "fingertip {:?} vs truth {:?}",
        tip.px,
        right.tip_px
    );
    assert_eq!(d[0].raw, Some(Gesture::Point));
    assert_eq!(d[1].raw, Some(Gesture::Fist));
}

fn with_hand_joint(f: &mut Frame, p: [f64; 3]) {
    let b = f.bodies.first_mut().unwrap();
    b.joints.insert(
        "HandRight".into(),
        Joint {
            p,
            state: TrackingState::Tracked,
        },
    );
}

#[test]
fn bad_input_gives_no_detection_and_no_panic() {
    let mut s = Scene::builtin("gestures").unwrap();
    let k = s.intrinsics;
    let p = HandParams::default();
    let rf = s.render(55);
    // Joint outside the image.
    let mut f = rf.frame.clone();
    with_hand_joint(&mut f, [5.0, 0.0, 1.0]);
    assert!(detect(&f, &k, &p)
        .iter()
        .all(|d| d.source != HandSource::Right));
    // Joint behind the camera, NaN-free but absurd.
    with_hand_joint(&mut f, [0.0, 0.0, -1.0]);
    assert!(detect(&f, &k, &p)
        .iter()
        .all(|d| d.source != HandSource::Right));
    // No hand at all: all-zero depth.
    let mut z = rf.frame.clone();
    z.depth.iter_mut().for_each(|d| *d = 0);
    assert!(detect(&z, &k, &p).is_empty());
    z.bodies.clear();
    assert!(detect(&z, &k, &p).is_empty());
    // Hand half invalid: the lower half of the image around the hand zeroed.
    let mut half = rf.frame.clone();
    let hand = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
    let (hu, hv) = (hand.tip_px[0] as usize, hand.tip_px[1] as usize);
    for v in hv..(hv + 80).min(k.height as usize) {
        for u in hu.saturating_sub(80)..(hu + 80).min(k.width as usize) {
            half.depth[v * k.width as usize + u] = 0;
        }
    }
    let _ = detect(&half, &k, &p);
    // A hand at the image border: a blob in the corner, no skeleton.
    let (w, h) = (64u32, 48u32);
    let kk = Intrinsics {
        width: w,
        height: h,
        fx: 60.0,
        fy: 60.0,
        cx: 32.0,
        cy: 24.0,
    };
    let depth: Vec<u16> = (0..w * h)
        .map(|i| if i % w < 10 && i / w < 12 { 600 } else { 0 })
        .collect();
    let corner = Frame {
        index: 0,
        t_ms: 0.0,
        width: w,
        height: h,
        depth,
        bodies: Vec::new(),
    };
    let _ = detect(&corner, &kk, &p);
    // Wrong-size frame.
    let bad = Frame {
        index: 0,
        t_ms: 0.0,
        width: 3,
        height: 3,
        depth: vec![1; 9],
        bodies: Vec::new(),
    };
    assert!(detect(&bad, &k, &p).is_empty());
}

/// The palm circle's radius in pixels runs short of the palm's: the largest empty circle of the
/// contour reaches the contour's pixel centres, inside the silhouette. On discs of 4–12 px (a
/// palm from about 3 m to 1 m away) whose pixels are those with their centre inside, the
/// measured radius is 0.46–0.99 px short (mean 0.88), which `hand::PALM_R_SHORT_PX` (1 px)
/// adds back before the arm circle is drawn. At 6 px that pixel is the 15 % by which a
/// pointing tip at 1.9 m fell in and out of the 4.5 r arm circle.
#[test]
fn the_palm_radius_in_pixels_runs_short_by_what_the_arm_circle_adds_back() {
    let mut shorts = Vec::new();
    for (i, rr) in [4.0f64, 5.0, 6.0, 8.0, 12.0].into_iter().enumerate() {
        for j in 0..8 {
            let (cx, cy) = (20.0 + 0.13 * j as f64, 20.0 + 0.37 * ((i + j) % 3) as f64);
            let (w, h) = (40usize, 40usize);
            let mask: Vec<bool> = (0..w * h)
                .map(|k| {
                    let (x, y) = ((k % w) as f64, (k / w) as f64);
                    (x - cx).hypot(y - cy) <= rr
                })
                .collect();
            let c = outer_contour(&Mask { w, h, px: &mask });
            let inside = |x: f64, y: f64| {
                let (xi, yi) = (x.round() as usize, y.round() as usize);
                xi < w && yi < h && mask[yi * w + xi]
            };
            let got = largest_empty_circle(&c, inside).unwrap();
            shorts.push(rr - got.r);
        }
    }
    let mean = shorts.iter().sum::<f64>() / shorts.len() as f64;
    let (lo, hi) = shorts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
            (a.min(s), b.max(s))
        });
    assert!(
        lo >= 0.3 && hi <= 1.2 && (0.6..=1.0).contains(&mean),
        "short by {lo:.2}–{hi:.2} px, mean {mean:.2}"
    );
    // What the arm circle adds back covers the mean shortfall and exceeds the worst by less
    // than half a pixel.
    let k = pointpath::hand::PALM_R_SHORT_PX;
    assert!(
        k >= mean && k <= hi + 0.5,
        "PALM_R_SHORT_PX {k} against {mean:.2}"
    );
}

/// The gestures scene's frame at 0.65 s (its right hand a fist at 0.8 m), its intrinsics and
/// the default hand settings.
fn gestures_fist() -> (Intrinsics, HandParams, pointpath::scene::RenderedFrame) {
    let mut s = Scene::builtin("gestures").unwrap();
    let rf = s.render((30.0 * 0.65) as usize);
    let right = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
    assert_eq!(right.gesture, "fist");
    (s.intrinsics, HandParams::default(), rf)
}

/// The skeleton's hand joint is measured on the hand: a palm whose depth lies further from the
/// joint's than the joint's jitter allows (3σ and the hand's thickness,
/// `hand::PALM_DEPTH_OF_JOINT_M`; more for an inferred joint) is a surface the band took at
/// the joint's pixel, not the hand (held-out seed 30430: a workpiece's top beside a fist the
/// joint missed by 9 cm read `point` and was confirmed as the first face). The gestures scene's
/// fist at 0.8 m, with its joint moved along its line of sight (same pixel) to lie `dz` behind
/// the palm.
#[test]
fn a_palm_far_from_the_joints_depth_is_not_the_hand() {
    use pointpath::hand::{PALM_DEPTH_OF_INFERRED_JOINT_M, PALM_DEPTH_OF_JOINT_M};
    let (k, p, rf) = gestures_fist();
    let right = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
    let palm = right.palm;
    let found = |dz: f64, state: TrackingState| {
        let mut f = rf.frame.clone();
        let at = (palm[2] + dz) / palm[2];
        let b = f.bodies.first_mut().unwrap();
        b.joints.insert(
            "HandRight".into(),
            Joint {
                p: [palm[0] * at, palm[1] * at, palm[2] * at],
                state,
            },
        );
        detect(&f, &k, &p)
            .iter()
            .find(|d| d.source == HandSource::Right)
            .map(|d| d.palm_p[2])
    };
    let z = found(0.02, TrackingState::Tracked).expect("the fist with its joint on it");
    assert!((z - palm[2]).abs() < 0.03, "palm depth {z} vs {}", palm[2]);
    // Past the tracked joint's limit, within the inferred one's.
    let dz = (PALM_DEPTH_OF_JOINT_M + PALM_DEPTH_OF_INFERRED_JOINT_M) / 2.0;
    assert_eq!(
        found(dz, TrackingState::Tracked),
        None,
        "{dz} m behind, tracked"
    );
    assert!(
        found(dz, TrackingState::Inferred).is_some(),
        "{dz} m behind, inferred"
    );
}

/// A palm at the skeleton's hand joint is a hand's size (`hand::MAX_PALM_R_M`): the gestures
/// scene's fist at 0.8 m is found with a palm under it; a plate 30 cm square held 12 cm in
/// front of the fist, over its joint's pixel (a workpiece's corner nearer than the hand, tuning
/// seed 551), is within the joint's depth limit, but its empty circle is the plate's, and it is
/// no hand: no detection at the joint rather than a plate read as a pointing hand.
#[test]
fn a_palm_larger_than_a_hand_is_not_the_hand() {
    use pointpath::hand::MAX_PALM_R_M;
    let (k, p, rf) = gestures_fist();
    let at_joint = |f: &Frame| {
        detect(f, &k, &p)
            .into_iter()
            .find(|d| d.source == HandSource::Right)
    };
    let fist = at_joint(&rf.frame).expect("the fist");
    assert!(fist.palm_r_m < MAX_PALM_R_M, "{}", fist.palm_r_m);
    let joint = rf.frame.bodies[0].joints["HandRight"].p;
    let z = joint[2] - 0.12;
    let mut plate = rf.frame.clone();
    for v in 0..k.height {
        for u in 0..k.width {
            let (x, y) = ((u as f64 - k.cx) / k.fx * z, (v as f64 - k.cy) / k.fy * z);
            if (x - joint[0]).abs() <= 0.15 && (y - joint[1]).abs() <= 0.15 {
                plate.depth[(v * k.width + u) as usize] = (z * 1000.0) as u16;
            }
        }
    }
    let got = at_joint(&plate);
    assert!(got.is_none(), "a palm of {:?} m", got.map(|d| d.palm_r_m));
}

/// `pointpath hand --background` learns the background as the teach loop does: the tracker's
/// raw gestures, frame by frame, are those of detection against a background learned with the
/// detected hands kept out (`eval hand`'s loop), and differ from detection without one on at
/// least one frame of a randomized teach-in (tuning seed 653: the operator beside the part,
/// the hands rising in front of it), so the learning is not a no-op.
#[test]
fn the_hand_trackers_learned_background_is_the_teach_loops() {
    use pointpath::background::Background;
    use pointpath::hand::track::HandTracker;
    use pointpath::hand::{detect_learned, learn_background};
    let rs = pointpath::scene::random::generate(653);
    let mut scene = Scene::from_config(rs.cfg.clone(), std::path::Path::new("random")).unwrap();
    let k = scene.intrinsics;
    let p = HandParams::default();
    let mut learned = HandTracker::new(k, p, true);
    let mut none = HandTracker::new(k, p, false);
    let mut bg = Background::new(k, Default::default());
    // A tracker's raw reading of a frame: which hand, what gesture.
    let reads = |t: &mut HandTracker, f: &pointpath::frame::Frame| -> Vec<_> {
        t.push(f)
            .hands
            .iter()
            .map(|h| (h.detection.source, h.detection.raw))
            .collect()
    };
    let (mut frames, mut differ) = (0, 0);
    for i in (0..scene.frame_count()).take(120) {
        let f = scene.render(i).frame;
        let dets = detect_learned(&f, &k, &p, &bg);
        learn_background(&mut bg, &f.depth, &dets, &k);
        let want: Vec<_> = dets.iter().map(|d| (d.source, d.raw)).collect();
        assert_eq!(reads(&mut learned, &f), want, "frame {i}");
        differ += (reads(&mut none, &f) != want) as usize;
        frames += 1;
    }
    assert_eq!(frames, 120);
    assert!(differ > 0, "no frame of 120 differs without a background");
}
