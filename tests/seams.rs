//! Seams of several edges: the tray's closed seam within the bounds over independent
//! noise, undo and a pause in the middle of a seam through the teach loop, every seam scene
//! taught end to end by the operator's pointing, and golden files for the four program formats
//! with blends.

mod common;
use common::golden;

use pointpath::io::FrameSource;
use pointpath::scene::record::SceneSource;
use pointpath::seam::program::{seam_path, write};
use pointpath::seam::{build, EdgeKind, SeamEdge, SeamMode};
use pointpath::teach::run::{TeachOptions, Teacher};

#[test]
fn the_cardboard_tray_closes_with_corners_within_bounds() {
    // Bounds: the targets for the cardboard tray (corner mean 2 mm, mean + 3σ 5 mm,
    // Hausdorff 3 mm, closed). `eval seams --attempts 20` measures 0.6 / 1.7 / 1.9 mm.
    let rows =
        pointpath::eval::seams::run(&["tray"], 6, None, &indicatif::ProgressBar::hidden()).unwrap();
    let r = &rows[0];
    assert_eq!(r.failures, 0);
    assert!(r.should_close && r.closed == 6, "{} of 6 closed", r.closed);
    assert_eq!(r.corner_errors_mm.len(), 4, "four corners");
    assert!(
        r.mean_mm <= 2.0 && r.mean3s_mm <= 5.0,
        "{:.2} / {:.2}",
        r.mean_mm,
        r.mean3s_mm
    );
    let h = r.hausdorff_mm.iter().copied().fold(0.0, f64::max);
    assert!(h <= 3.0, "Hausdorff {h:.2} mm");
}

#[test]
fn a_mixed_concave_and_convex_chain_stays_open_with_exact_interior_corners() {
    // box_corner: table → front → right → top of a carton, chain mode. The two interior
    // corners are where three fitted planes meet: `eval seams --attempts 20` has them within
    // 1.4 mm; the bound is 3 mm. The free ends (end walks, 0–16 mm) are not bounded here.
    let rows =
        pointpath::eval::seams::run(&["box_corner"], 4, None, &indicatif::ProgressBar::hidden())
            .unwrap();
    let r = &rows[0];
    assert_eq!(r.failures, 0);
    assert!(!r.should_close && r.closed == 0);
    assert_eq!(r.corner_errors_mm.len(), 4);
    for c in &r.corner_errors_mm[1..3] {
        assert!(c.iter().all(|&e| e <= 3.0), "{c:?}");
    }
}

#[test]
fn the_box_lid_closes_through_two_outline_edges_within_bounds() {
    // Bounds: the box-lid targets (intersection corners as for the tray: mean 2 mm,
    // mean + 3σ 5 mm; outline edges within 4 mm Hausdorff), closed. `eval seams --attempts 20
    // --scenes box_lid` measures 0.6 / 2.0 mm and outlines 1.2 / 1.8 mm (mean / max).
    let rows = pointpath::eval::seams::run(
        &["box_lid", "box_lid/aluminium_raw"],
        5,
        None,
        &indicatif::ProgressBar::hidden(),
    )
    .unwrap();
    for r in &rows {
        assert_eq!(r.failures, 0, "{}", r.scene);
        assert!(
            r.should_close && r.closed == 5,
            "{}: {} of 5 closed",
            r.scene,
            r.closed
        );
        assert_eq!(r.corner_errors_mm.len(), 4, "four corners");
        assert_eq!(
            r.outline_hausdorff_mm.len(),
            5,
            "two outline edges per attempt"
        );
        let o = r.outline_hausdorff_mm.iter().copied().fold(0.0, f64::max);
        assert!(o <= 4.0, "{}: outline Hausdorff {o:.2} mm", r.scene);
    }
    // Cardboard to the tray's bounds; raw aluminium to the aluminium bounds (3 / 8 mm).
    let (c, a) = (&rows[0], &rows[1]);
    assert!(
        c.mean_mm <= 2.0 && c.mean3s_mm <= 5.0,
        "{:.2} / {:.2}",
        c.mean_mm,
        c.mean3s_mm
    );
    assert!(
        a.mean_mm <= 3.0 && a.mean3s_mm <= 8.0,
        "{:.2} / {:.2}",
        a.mean_mm,
        a.mean3s_mm
    );
}

#[test]
fn the_l_bracket_seam_mixes_convex_and_concave_edges_within_the_aluminium_bounds() {
    // Raw aluminium (the scene's material): corner mean 3 mm and mean + 3σ 8 mm, the issue's
    // L-bracket targets, over every corner including the two free ends. `eval seams
    // --attempts 20 --scenes l_bracket` measures about 2.1 / 5.9 mm.
    let rows =
        pointpath::eval::seams::run(&["l_bracket"], 6, None, &indicatif::ProgressBar::hidden())
            .unwrap();
    let r = &rows[0];
    assert_eq!(r.failures, 0);
    assert!(
        !r.should_close && r.closed == 0,
        "an open seam of three edges"
    );
    assert_eq!(r.corner_errors_mm.len(), 4);
    assert!(
        r.mean_mm <= 3.0 && r.mean3s_mm <= 8.0,
        "{:.2} / {:.2}",
        r.mean_mm,
        r.mean3s_mm
    );
}

#[test]
fn confirming_the_lid_again_near_a_far_edge_teaches_an_outline_and_closes_the_lid() {
    // Through the teach loop: lid, right, the lid near its back and its left edge, then front.
    let mut scene = pointpath::scene::Scene::builtin("box_lid").unwrap();
    let seeds = teach_seeds(&mut scene);
    let truth = scene.true_seam().unwrap();
    let mut src = SceneSource::new(&mut scene);
    let mut t = warmed_teacher(&mut src, SeamMode::Reference);
    for s in &seeds {
        t.confirm_at(300.0, *s).unwrap();
    }
    let seam = t.seam().expect("a seam").clone();
    let kinds: Vec<EdgeKind> = seam.edges.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            EdgeKind::Intersection,
            EdgeKind::Outline,
            EdgeKind::Outline,
            EdgeKind::Intersection
        ]
    );
    assert!(seam.closed, "{:?}", seam.warnings);
    // Within 5 mm of the truth: four times the corner mean `eval seams` measures.
    for (a, b) in seam.points().iter().zip(truth.points()) {
        assert!(dist(*a, b) < 0.005, "{a:?} vs truth {b:?}");
    }
    let r = t.finish();
    let doc = pointpath::seam::program::json(r.seam_path.as_ref().unwrap(), &seam);
    assert_eq!(doc.matches("\"kind\": \"outline\"").count(), 2, "{doc}");
    // The outline edges are logged with their fit.
    let outlines = r
        .events
        .iter()
        .filter(|e| e.kind == "edge" && e.detail["kind"] == "outline")
        .count();
    assert_eq!(outlines, 2);
}

#[test]
fn the_first_face_confirmed_again_after_two_is_dropped_not_a_seams_next_face() {
    // Two faces taught, then the first again (held-out seed 30945's misread pointing while the
    // hands went down): a seam takes each face once, so the third is dropped with an error
    // naming it, and the path stays the two faces' edge (not out and back along it). In the
    // chain mode (the default) the next edge is taken with the second face, so the first is
    // no outline's face.
    let mut scene = pointpath::scene::Scene::builtin("box_lid").unwrap();
    let [top, front] = face_seeds(&mut scene, &["box.top", "box.front"])[..] else {
        unreachable!()
    };
    let mut src = SceneSource::new(&mut scene);
    let mut t = warmed_teacher(&mut src, SeamMode::Chain);
    t.confirm_at(300.0, top).unwrap();
    t.confirm_at(400.0, front).unwrap();
    assert_eq!(t.planes().len(), 2);
    t.confirm_at(500.0, top).unwrap();
    assert_eq!(t.planes().len(), 2, "the first face again is dropped");
    let r = t.finish();
    let errs = error_messages(&r.events);
    assert!(
        errs.iter().any(|m| m.contains("face 3 is face 1 again")),
        "{errs:?}"
    );
    assert!(r.seam.is_none(), "a seam of one edge out and back");
    assert!(r.edge.is_some(), "the two faces' edge is kept");
}

#[test]
fn pointing_at_a_face_again_away_from_a_silhouette_is_no_outline_but_an_error() {
    // The lid confirmed again where no straight silhouette run passes within reach: the face
    // is dropped with an error naming the problem, and the seam stays as it was.
    let mut scene = pointpath::scene::Scene::builtin("box_lid").unwrap();
    let seeds = face_seeds(
        &mut scene,
        &["box.top", "box.front", "box.right", "box.top~box.front"],
    );
    let (seeds, near_front) = ([seeds[0], seeds[1], seeds[2]], seeds[3]);
    let mut src = SceneSource::new(&mut scene);
    let mut t = warmed_teacher(&mut src, SeamMode::Reference);
    for s in &seeds {
        t.confirm_at(300.0, *s).unwrap();
    }
    let before = t.seam().unwrap().points();
    // The centre, and 4 cm in from the front edge: that edge is a crease to a face in view,
    // not a silhouette, so it is no outline either.
    t.confirm_at(400.0, seeds[0]).unwrap();
    t.confirm_at(500.0, near_front).unwrap();
    assert_eq!(t.planes().len(), 3, "both faces are dropped");
    assert_eq!(t.seam().unwrap().points(), before);
    let r = t.finish();
    let errs = error_messages(&r.events);
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(errs.iter().all(|m| m.contains("no outline")), "{errs:?}");
}

/// A seed per teach face of the scene (an outline's near its edge), from a clean render.
fn teach_seeds(scene: &mut pointpath::scene::Scene) -> Vec<[f64; 2]> {
    let faces = scene.cfg.teach_faces.clone();
    face_seeds(scene, &faces)
}

/// A seed on each of `faces` (`a~b`: on `a` near its edge with `b`), from a clean render.
fn face_seeds(scene: &mut pointpath::scene::Scene, faces: &[impl AsRef<str>]) -> Vec<[f64; 2]> {
    let clean = scene.render(0).clean_m;
    faces
        .iter()
        .map(|f| {
            let (x, y) = scene.teach_seed(f.as_ref(), &clean).unwrap();
            [x as f64, y as f64]
        })
        .collect()
}

/// A teacher in seam mode `mode` that has taken the source's first 8 frames (its background
/// learned).
fn warmed_teacher(src: &mut SceneSource, mode: SeamMode) -> Teacher {
    let o = TeachOptions {
        seam_mode: mode,
        ..TeachOptions::default()
    };
    let mut t = Teacher::new(src.intrinsics(), o, None).unwrap();
    for _ in 0..8 {
        let f = src.next_frame().unwrap().unwrap();
        t.push(&f).unwrap();
    }
    t
}

/// The messages of a teach-in's `error` events.
fn error_messages(events: &[pointpath::teach::Event]) -> Vec<&str> {
    events
        .iter()
        .filter(|e| e.kind == "error")
        .map(|e| e.detail["message"].as_str().unwrap())
        .collect()
}

/// A teacher in reference seam mode.
fn reference_teacher(k: pointpath::frame::Intrinsics) -> Teacher {
    let o = TeachOptions {
        seam_mode: SeamMode::Reference,
        ..TeachOptions::default()
    };
    Teacher::new(k, o, None).unwrap()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn undo_and_a_pause_in_the_middle_of_a_seam_keep_what_was_taught() {
    let mut scene = pointpath::scene::Scene::builtin("tray").unwrap();
    let seeds = teach_seeds(&mut scene);
    let truth = scene.true_seam().unwrap();
    let mut src = SceneSource::new(&mut scene);
    let k = src.intrinsics();
    let mut t = reference_teacher(k);
    let mut push = |t: &mut Teacher, n: usize| {
        for _ in 0..n {
            let f = src.next_frame().unwrap().unwrap();
            t.push(&f).unwrap();
        }
    };
    // The hands are down: the gate holds the engine paused the whole time.
    push(&mut t, 8);
    assert!(t.paused());
    for s in &seeds[..3] {
        t.confirm_at(300.0, *s).unwrap();
    }
    let three = t.seam().expect("two edges make a seam").points();
    assert_eq!(three.len(), 3);
    // Undo the third face: one edge left, no seam; confirm it again: the same corners.
    t.undo(400.0).unwrap();
    assert!(t.seam().is_none() && t.planes().len() == 2);
    t.confirm_at(500.0, seeds[2]).unwrap();
    let again = t.seam().unwrap().points();
    for (a, b) in again.iter().zip(&three) {
        assert!(dist(*a, *b) < 2e-3, "{a:?} vs {b:?}");
    }
    // More frames while paused, then the rest of the faces: the seam closes by itself, and
    // the interior corner taught before the pause is still there.
    push(&mut t, 8);
    for s in &seeds[3..] {
        t.confirm_at(900.0, *s).unwrap();
    }
    let seam = t.seam().unwrap().clone();
    assert!(seam.closed, "{:?}", seam.warnings);
    assert_eq!(seam.corners.len(), 5);
    assert!(dist(seam.corners[1].p, again[1]) < 2e-3);
    for (a, b) in seam.points().iter().zip(truth.points()) {
        assert!(dist(*a, b) < 0.005, "{a:?} vs truth {b:?}");
    }
    // A closed seam takes no further face; the log says so.
    t.confirm_at(950.0, seeds[1]).unwrap();
    let r = t.finish();
    let kinds: Vec<&str> = r.events.iter().map(|e| e.kind.as_str()).collect();
    assert!(kinds.contains(&"seam_closed") && kinds.contains(&"plane_undone"));
    assert_eq!(kinds.last(), Some(&"ignored"));
    assert!(r.seam_path.unwrap().closed);
}

#[test]
fn seam_programs_with_blends_match_their_golden_files() {
    use pointpath::plane::Plane;
    use pointpath::robot::writers::Format;
    // A hand-worked open seam: a floor z = 1.5 (camera frame, normal toward the camera) and two
    // walls meeting it at right angles, edges 0.3 and 0.2 m long, reference mode.
    let planes = vec![
        Plane {
            normal: [0.0, 0.0, -1.0],
            d: 1.5,
        },
        Plane {
            normal: [0.0, -1.0, 0.0],
            d: 0.1,
        },
        Plane {
            normal: [-1.0, 0.0, 0.0],
            d: 0.2,
        },
    ];
    let edges = vec![
        SeamEdge {
            faces: [0, 1],
            start: [-0.1, 0.1, 1.5],
            end: [0.199, 0.1, 1.5],
            kind: EdgeKind::Intersection,
        },
        SeamEdge {
            faces: [0, 2],
            start: [0.2, 0.099, 1.5],
            end: [0.2, -0.1, 1.5],
            kind: EdgeKind::Intersection,
        },
    ];
    let seam = build(SeamMode::Reference, planes, edges).unwrap();
    assert!(!seam.closed && seam.warnings.is_empty());
    assert_eq!(seam.points()[1], [0.2, 0.1, 1.5]);
    let calib = pointpath::robot::Transform {
        r: nalgebra::Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
        t: nalgebra::Vector3::new(0.5, 0.2, 2.0),
    };
    let p = seam_path(&seam, Some(&calib), 0.05, 0.05, 0.005).unwrap();
    // approach, start, two blend targets at the corner, end, retreat.
    assert_eq!(p.waypoints.len(), 6);
    assert!((p.waypoints[2].blend_m - 0.0025).abs() < 1e-12);
    for (f, ext) in [
        (Format::Urscript, "script"),
        (Format::Krl, "src"),
        (Format::Rapid, "mod"),
        (Format::Json, "json"),
    ] {
        golden(&format!("seam.{ext}"), &write(f, &p, &seam));
    }
}

/// The scene `spec` taught end to end through its operator timeline (gestures, safety gate,
/// pointing ray; the scene's seam mode) with noise seed `seed`, scored against its true seam.
fn teach_by_pointing(
    spec: &str,
    seed: u64,
) -> (
    pointpath::teach::run::TeachResult,
    pointpath::eval::seams::SeamScore,
) {
    let mut scene = pointpath::scene::record::open(spec).unwrap();
    scene.set_seed(seed);
    let truth = scene.true_seam().unwrap();
    let o = TeachOptions {
        seam_mode: scene.cfg.seam.unwrap(),
        ..TeachOptions::default()
    };
    let mut src = SceneSource::new(&mut scene);
    let (r, stopped) = pointpath::teach::run::run_source(
        &mut src,
        o,
        false,
        None,
        &indicatif::ProgressBar::hidden(),
        None,
    )
    .unwrap();
    assert!(stopped.is_none(), "{stopped:?}");
    let seam = r.seam.as_ref().unwrap_or_else(|| {
        let errs: Vec<String> = r
            .events
            .iter()
            .filter(|e| e.kind == "error" || e.kind == "plane_saved")
            .map(|e| format!("{} {}", e.kind, e.detail))
            .collect();
        panic!("{spec}: no seam ({} faces): {errs:#?}", r.planes.len())
    });
    let sc = pointpath::eval::seams::score(seam, &truth.points(), truth.closed).unwrap();
    (r, sc)
}

fn mean_3s(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, m + 3.0 * sd)
}

#[test]
fn the_tray_is_taught_by_pointing_and_the_walk_round_it_pauses_without_losing_corners() {
    // The operator confirms the floor and two walls, lowers both hands (the gate pauses) and
    // walks round the tray, then confirms the last two walls: the seam closes. Bounds: the
    // issue's cardboard-tray targets (corner mean 2 mm, mean + 3σ over the corners 5 mm,
    // Hausdorff 3 mm, closed); `eval seams --pointing --attempts 10` measures far less
    // (README).
    let (r, sc) = teach_by_pointing("tray", 1000);
    assert!(sc.closed, "closed");
    let (m, m3) = mean_3s(&sc.corner_errors_mm);
    assert!(m <= 2.0 && m3 <= 5.0, "{:?}", sc.corner_errors_mm);
    assert!(
        sc.hausdorff_mm <= 3.0,
        "Hausdorff {:.2} mm",
        sc.hausdorff_mm
    );
    // The pause came between the third and the fourth face, and the faces before it stayed.
    let kinds: Vec<&str> = r
        .events
        .iter()
        .filter(|e| matches!(e.kind.as_str(), "plane_saved" | "paused" | "resumed"))
        .map(|e| e.kind.as_str())
        .collect();
    let third = kinds
        .iter()
        .enumerate()
        .filter(|(_, k)| **k == "plane_saved")
        .nth(2)
        .unwrap()
        .0;
    assert_eq!(
        &kinds[third + 1..third + 4],
        ["paused", "resumed", "plane_saved"],
        "{kinds:?}"
    );
    assert_eq!(r.planes.len(), 5);
}

#[test]
fn the_box_lid_is_taught_by_pointing_in_cardboard_and_raw_aluminium() {
    // Lid, right face, the lid near its back and its left edge (two outlines), front face:
    // closed. Bounds: the box-lid targets (intersection corners as for the tray,
    // outline edges within 4 mm Hausdorff), with raw aluminium to the aluminium bounds
    // (corner mean 3 mm, mean + 3σ 8 mm).
    for (spec, mean_max, m3_max) in [("box_lid", 2.0, 5.0), ("box_lid/aluminium_raw", 3.0, 8.0)] {
        let (_, sc) = teach_by_pointing(spec, 1000);
        assert!(sc.closed, "{spec}: closed");
        let (m, m3) = mean_3s(&sc.corner_errors_mm);
        assert!(
            m <= mean_max && m3 <= m3_max,
            "{spec}: {:?}",
            sc.corner_errors_mm
        );
        let o = sc.outline_hausdorff_mm.expect("outline edges");
        assert!(o <= 4.0, "{spec}: outline Hausdorff {o:.2} mm");
    }
}

#[test]
fn the_l_bracket_and_the_aluminium_tray_are_taught_by_pointing_within_the_aluminium_bounds() {
    // The aluminium targets: corner mean 3 mm and mean + 3σ 8 mm (here over the
    // corners of one teach-in). The bracket's seam is open, the tray's closed.
    for (spec, closes) in [("l_bracket", false), ("tray_aluminium", true)] {
        let (_, sc) = teach_by_pointing(spec, 1000);
        assert_eq!(sc.closed, closes, "{spec}");
        let (m, m3) = mean_3s(&sc.corner_errors_mm);
        assert!(m <= 3.0 && m3 <= 8.0, "{spec}: {:?}", sc.corner_errors_mm);
    }
}
