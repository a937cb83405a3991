//! Depth that pointpath did not render: the real boxes of `tests/data/real/mosd_boxes_learn`
//! against their reference edges, and randomized teach-ins (people, rooms and sensors drawn
//! from `scene::random`'s ranges) taught end to end.

use pointpath::eval::edges::{run, summarize, Reference};
use pointpath::eval::teach::{run_one, Outcome, SUCCESS_MM};
use pointpath::plane::Grower;
use std::path::PathBuf;

/// `pointpath eval edges` on the 24 real boxes: every edge found, the accurate variant within
/// bounds set about 1.5–2× above what it measures (line 0.91 / 1.61 mm, ends 3.5 / 7.7 mm,
/// overlap 0.96 median; README), so that a regression of the real-data figures fails here.
#[test]
fn real_boxes_edges_and_ends_stay_within_bounds() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/real/mosd_boxes_learn/reference.json");
    let r = Reference::load(&path).unwrap();
    let results = run(
        &r,
        path.parent().unwrap(),
        Grower::Parallel,
        None,
        &indicatif::ProgressBar::hidden(),
    )
    .unwrap();
    assert_eq!(results.len(), 24);
    let s = summarize(&results);
    let acc = s
        .iter()
        .find(|s| s.method == pointpath::edge::Method::Accurate)
        .unwrap();
    assert_eq!(
        acc.found,
        24,
        "edges found: {}",
        pointpath::eval::edges::table(&results)
    );
    assert!(
        acc.line_mm[0] < 1.5 && acc.line_mm[1] < 3.0,
        "line mm {:?}",
        acc.line_mm
    );
    assert!(
        acc.along_mm[0] < 6.0 && acc.along_mm[1] < 12.0,
        "ends mm {:?}",
        acc.along_mm
    );
    assert!(acc.overlap > 0.92, "overlap {}", acc.overlap);
    assert!(acc.normal_deg[0] < 0.5, "normals {:?}", acc.normal_deg);
}

/// Teaches the randomized scene of `seed` end to end (rendered, hands found with the learned
/// background, seeds chosen, planes grown, edge, path) and checks it against the truth.
fn teaches(seed: u64) {
    let c = run_one(seed, None).unwrap();
    assert_eq!(
        c.outcome,
        Outcome::Success,
        "seed {seed} ({} {} {}): {:?} {}",
        c.sensor,
        c.style,
        if c.concave { "concave" } else { "convex" },
        c.outcome,
        c.detail.unwrap_or_default()
    );
    let e = c.errors_mm.unwrap();
    assert!(
        e.iter().all(|e| e.is_finite() && *e < SUCCESS_MM),
        "seed {seed}: corners {e:?} mm"
    );
}

// Held-out seeds (10000 on) that `pointpath eval teach --scenes 20` teaches successfully (4 of
// 20): both sensor models that succeed there, both hands, both pointing styles, concave and
// convex. They guard what works; the success rate itself is `eval teach`'s figure (README).

#[test]
fn randomized_teach_in_flying_removed_touch_and_hover_concave() {
    teaches(10003);
}

#[test]
fn randomized_teach_in_flying_removed_left_handed_touch_and_hover_convex() {
    teaches(10007);
}

#[test]
fn randomized_teach_in_footprint_hover_raised_from_start() {
    teaches(10010);
}
