//! Seams of several edges: the tray's closed seam within the bounds over independent
//! noise, undo and a pause in the middle of a seam through the teach loop, and golden files for
//! the four program formats with blends.

mod common;
use common::golden;

use pointpath::io::FrameSource;
use pointpath::scene::record::SceneSource;
use pointpath::seam::program::{seam_path, write};
use pointpath::seam::{build, SeamEdge, SeamMode};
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

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn undo_and_a_pause_in_the_middle_of_a_seam_keep_what_was_taught() {
    let mut scene = pointpath::scene::Scene::builtin("tray").unwrap();
    let clean = scene.render(0).clean_m;
    let faces = scene.cfg.teach_faces.clone();
    let seeds: Vec<[f64; 2]> = faces
        .iter()
        .map(|f| {
            let (x, y) = scene.face_seed(f, &clean).unwrap();
            [x as f64, y as f64]
        })
        .collect();
    let truth = scene.true_seam().unwrap();
    let mut src = SceneSource::new(&mut scene);
    let k = src.intrinsics();
    let mut o = TeachOptions::default();
    o.seam_mode = SeamMode::Reference;
    let mut t = Teacher::new(k, o, None).unwrap();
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
        },
        SeamEdge {
            faces: [0, 2],
            start: [0.2, 0.099, 1.5],
            end: [0.2, -0.1, 1.5],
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
