//! Renderer tests: determinism, geometry against truth, the noise model, the fingertip truth.

use pointpath::cli::{render, RenderOptions};
use pointpath::scene::render::HitKind;
use pointpath::scene::{noise, Scene};
use std::path::Path;

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn same_seed_gives_identical_session_bytes_and_other_seed_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        seed: Some(7),
        frames: Some(4),
        ..Default::default()
    };
    for d in ["a", "b"] {
        let mut s = Scene::builtin("cardboard_box").unwrap();
        render(&mut s, &tmp.path().join(d), &opts, false).unwrap();
    }
    let mut s = Scene::builtin("cardboard_box").unwrap();
    render(
        &mut s,
        &tmp.path().join("c"),
        &RenderOptions {
            seed: Some(8),
            ..opts.clone()
        },
        false,
    )
    .unwrap();
    let (a, b, c) = (
        files(&tmp.path().join("a")),
        files(&tmp.path().join("b")),
        files(&tmp.path().join("c")),
    );
    assert_eq!(
        a.len(),
        7,
        "session.json, truth.json, scene.toml and 4 depth PNGs"
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
}

fn deproject(s: &Scene, u: usize, v: usize, z: f64) -> [f64; 3] {
    s.intrinsics.deproject(u as f64, v as f64, z)
}

fn plane_dist(p: [f64; 3], n: [f64; 3], d: f64) -> f64 {
    n[0] * p[0] + n[1] * p[1] + n[2] * p[2] + d
}

/// Pixels whose exact (noise-free) point lies on the plane, with their 8 neighbours too.
fn interior_face_pixels(s: &Scene, clean: &[f32], n: [f64; 3], d: f64) -> Vec<usize> {
    let (w, h) = (s.intrinsics.width as usize, s.intrinsics.height as usize);
    let on = |i: usize| {
        clean[i] > 0.0 && plane_dist(deproject(s, i % w, i / w, clean[i] as f64), n, d).abs() < 2e-4
    };
    let mut out = Vec::new();
    for v in 3..h - 3 {
        for u in 3..w - 3 {
            let i = v * w + u;
            if (-2i64..=2)
                .all(|dv| (-2i64..=2).all(|du| on((i as i64 + dv * w as i64 + du) as usize)))
            {
                out.push(i);
            }
        }
    }
    out
}

#[test]
fn exact_geometry_lies_on_the_true_planes_and_corners_on_the_crease() {
    let mut s = Scene::builtin("cardboard_box").unwrap();
    s.set_noise_disabled(true);
    let truth = s.truth_header();
    assert_eq!(truth.planes.len(), 2);
    let rf = s.render(0);
    for p in &truth.planes {
        let px = interior_face_pixels(&s, &rf.clean_m, p.normal, p.d);
        assert!(
            px.len() > 300,
            "face {} shows {} interior pixels",
            p.name,
            px.len()
        );
        let w = s.intrinsics.width as usize;
        // Exact depth rounds to millimetres: within 0.5 mm along the ray of the plane.
        for &i in &px {
            let z = rf.frame.depth[i] as f64 / 1000.0;
            let dist = plane_dist(deproject(&s, i % w, i / w, z), p.normal, p.d).abs();
            assert!(
                dist < 0.0006,
                "{}: pixel {i} is {dist} m off its plane",
                p.name
            );
        }
    }
    let len = (0..3)
        .map(|k| (truth.end[k] - truth.start[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        (len - 0.40).abs() < 1e-6,
        "the box's top-front edge is 0.40 m long, got {len}"
    );
    for c in [truth.start, truth.end] {
        for p in &truth.planes {
            assert!(
                plane_dist(c, p.normal, p.d).abs() < 1e-9,
                "corner {c:?} off plane {}",
                p.name
            );
        }
    }
    // The crease is visible: pixels along it show the box at the crease's depth.
    for t in [0.25, 0.5, 0.75] {
        let c: [f64; 3] =
            std::array::from_fn(|k| truth.start[k] + t * (truth.end[k] - truth.start[k]));
        let [u, v] = s.intrinsics.project(c).unwrap();
        let i = v.round() as usize * s.intrinsics.width as usize + u.round() as usize;
        assert!(
            (rf.clean_m[i] as f64 - c[2]).abs() < 0.02,
            "crease pixel depth {} vs crease z {}",
            rf.clean_m[i],
            c[2]
        );
    }
}

const FLAT_WALL: &str = r#"
name = "flat_wall"
duration_s = 0.1
[camera]
position = [0.0, 0.0, 1.0]
look_at = [0.0, 1.0, 1.0]
[noise]
lateral_px = LAT
flying_prob = 0.0
[materials.m]
dropout = 0.0
[[objects]]
kind = "wall"
name = "wall"
y = 1.0
material = "m"
"#;

#[test]
fn axial_noise_on_a_facing_wall_at_one_metre_matches_the_model() {
    let mut s = Scene::from_toml(
        &FLAT_WALL.replace("LAT", "0.5"),
        Path::new("flat_wall.toml"),
    )
    .unwrap();
    let (w, h) = (s.intrinsics.width as usize, s.intrinsics.height as usize);
    let (mut sum, mut sum2, mut n) = (0.0, 0.0, 0.0);
    for f in 0..3 {
        let rf = s.render(f);
        for v in h / 2 - 40..h / 2 + 40 {
            for u in w / 2 - 40..w / 2 + 40 {
                let i = v * w + u;
                let e = rf.frame.depth[i] as f64 - rf.clean_m[i] as f64 * 1000.0;
                sum += e;
                sum2 += e * e;
                n += 1.0;
            }
        }
    }
    let mean = sum / n;
    let sigma = (sum2 / n - mean * mean).sqrt();
    let model = noise::axial_sigma_mm(1.0, 0.0);
    assert!(mean.abs() < 0.1, "bias {mean} mm");
    assert!(
        (sigma - model).abs() < 0.2 * model,
        "measured σ {sigma:.3} mm, model {model:.3} mm"
    );
}

#[test]
fn noisy_face_points_fit_the_true_plane_within_the_noise_model() {
    let mut s = Scene::builtin("cardboard_box").unwrap();
    let truth = s.truth_header();
    // Face pixels come from an exact render of the same frame (noisy rays are jittered).
    s.set_noise_disabled(true);
    let exact = s.render(0);
    s.set_noise_disabled(false);
    let rf = s.render(0);
    let w = s.intrinsics.width as usize;
    for p in &truth.planes {
        let px = interior_face_pixels(&s, &exact.clean_m, p.normal, p.d);
        let (mut z2, mut n) = (0.0, 0.0);
        for &i in &px {
            let d = rf.frame.depth[i];
            if d == 0 {
                continue;
            }
            let (u, v) = (i % w, i / w);
            let q = deproject(&s, u, v, d as f64 / 1000.0);
            let ray = deproject(&s, u, v, 1.0);
            let rl = (ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]).sqrt();
            let cos =
                (p.normal[0] * ray[0] + p.normal[1] * ray[1] + p.normal[2] * ray[2]).abs() / rl;
            let z = exact.clean_m[i] as f64;
            let sig = noise::axial_sigma_mm(z, cos.acos()) / 1000.0;
            // Distance to the plane of a depth error e is e·cos/ray_z-ish; normalise by the
            // model's σ projected the same way, plus the 1 mm quantisation.
            let proj = sig * cos * rl;
            let q_mm = 0.001 / 12f64.sqrt() * cos * rl;
            let r = plane_dist(q, p.normal, p.d);
            z2 += r * r / (proj * proj + q_mm * q_mm);
            n += 1.0;
        }
        let rms = (z2 / n).sqrt();
        // Lateral jitter on a slanted face adds to the axial noise, so allow up to 2× the model.
        assert!(
            n > 300.0 && rms > 0.8 && rms < 2.0,
            "{}: normalised residual RMS {rms:.2} over {n} pixels",
            p.name
        );
    }
}

#[test]
fn true_fingertip_pixel_lies_on_the_rendered_hand_when_pointing() {
    for name in ["cardboard_box", "aluminium_angle", "aluminium_treated"] {
        let mut s = Scene::builtin(name).unwrap();
        s.set_noise_disabled(true);
        let w = s.intrinsics.width as usize;
        let mut pointing = 0;
        for i in (0..s.frame_count()).step_by(5) {
            let rf = s.render(i);
            let hand = rf.truth.hands.iter().find(|h| h.side == "right").unwrap();
            if hand.gesture != "point" {
                continue;
            }
            pointing += 1;
            let (u, v) = (
                hand.tip_px[0].round() as usize,
                hand.tip_px[1].round() as usize,
            );
            let idx = v * w + u;
            assert!(
                matches!(rf.kinds[idx], HitKind::Hand(_)),
                "{name} frame {i}: tip pixel does not show the hand"
            );
            assert!(
                (rf.clean_m[idx] as f64 - hand.tip[2]).abs() < 0.015,
                "{name} frame {i}: tip depth off"
            );
            assert!(
                hand.tip_visible && hand.raised,
                "{name} frame {i}: {hand:?}"
            );
        }
        assert!(
            pointing >= 4,
            "{name}: only {pointing} sampled pointing frames"
        );
    }
}

#[test]
fn teach_scenes_have_edges_and_enough_frames() {
    for name in ["cardboard_box", "aluminium_angle", "aluminium_treated"] {
        let s = Scene::builtin(name).unwrap();
        assert!(s.frame_count() >= 90, "{name}");
        let t = s.truth_header();
        let len = (0..3)
            .map(|k| (t.end[k] - t.start[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(len > 0.3, "{name}: edge {len} m");
    }
    let g = Scene::builtin("gestures").unwrap();
    assert!(g.frame_count() > 300);
}

#[test]
fn a_seam_scene_session_carries_its_true_seam_and_a_variant_spec_its_material() {
    // `render box_lid/aluminium_raw`: the truth.json of a seam scene holds the true seam (five
    // corners, the first repeated, closed; the lid's two outline edges), read back as written;
    // a two-face scene has none.
    let tmp = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        frames: Some(1),
        ..Default::default()
    };
    let mut s = pointpath::scene::record::open("box_lid/aluminium_raw").unwrap();
    assert!(s
        .cfg
        .objects
        .iter()
        .any(|o| o.material() == "aluminium_raw"));
    render(&mut s, &tmp.path().join("lid"), &opts, false).unwrap();
    let session = pointpath::io::session::Session::open(&tmp.path().join("lid")).unwrap();
    let seam = session.truth().unwrap().unwrap().seam.expect("a true seam");
    let want = s.true_seam().unwrap();
    assert_eq!(seam.corners, want.points());
    assert!(seam.closed && seam.corners.len() == 5);
    assert_eq!(seam.corners[0], seam.corners[4]);
    use pointpath::seam::EdgeKind::{Intersection, Outline};
    assert_eq!(seam.kinds, [Intersection, Outline, Outline, Intersection]);
    let mut c = Scene::builtin("cardboard_box").unwrap();
    render(&mut c, &tmp.path().join("box"), &opts, false).unwrap();
    let s2 = pointpath::io::session::Session::open(&tmp.path().join("box")).unwrap();
    assert!(s2.truth().unwrap().unwrap().seam.is_none());
    assert!(pointpath::scene::record::open("box_lid/nosuch").is_err());
}

/// A scene file whose pointing hand points back at the operator (the hand beyond its target,
/// fingers toward the body): no elbow lets a wrist hold that, the renderer draws the wrist bent
/// anyway, and `pointpath render` says so on a `warning:` line (the randomizer redraws such a
/// draw instead). The draw as generated renders without one.
#[test]
fn render_warns_of_a_pose_no_wrist_can_hold() {
    let r = pointpath::scene::random::generate(0);
    let dir = std::env::temp_dir().join(format!("pp_wrist_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bad = r.cfg.clone();
    let op = bad.operator.as_mut().unwrap();
    let mut turned = 0;
    for key in &mut op.keys {
        for hk in [&mut key.right, &mut key.left] {
            if hk.point_at.is_some() {
                hk.dir = hk.dir.map(|c| -c);
                turned += 1;
            }
        }
    }
    assert!(turned > 0, "the draw has a pointing key");
    let scene = Scene::from_config(bad.clone(), Path::new("bad")).unwrap();
    let problems = scene.pose_problems();
    assert!(
        problems.iter().any(|p| p.contains("wrist")),
        "{problems:?} (bend {:.0}°)",
        scene.max_wrist_bend_deg()
    );
    let ok = Scene::from_config(r.cfg.clone(), Path::new("ok")).unwrap();
    assert!(ok.pose_problems().is_empty(), "{:?}", ok.pose_problems());
    for (cfg, name, warns) in [(&bad, "bad", true), (&r.cfg, "ok", false)] {
        let toml_path = dir.join(format!("{name}.toml"));
        std::fs::write(&toml_path, toml::to_string(cfg).unwrap()).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_pointpath"))
            .args([
                "render",
                &toml_path.display().to_string(),
                "--frames",
                "1",
                "--out",
            ])
            .arg(dir.join(format!("{name}_session")))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{name}: {err}");
        let warned = err
            .lines()
            .any(|l| l.starts_with("warning:") && l.contains("wrist"));
        assert_eq!(warned, warns, "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
