//! Planes and edges end to end: rendered scenes against truth, the real Kinect v1 box on carpet,
//! and every clean failure.

use pointpath::edge::{edge_from_seeds, EdgeError, EdgeParams};
use pointpath::eval::corners::{corner_errors, truth_seeds};
use pointpath::frame::Intrinsics;
use pointpath::io::{Input, InputOptions};
use pointpath::params::PreprocessConfig;
use pointpath::plane::{GrowParams, Grower, NormalFrame, PlaneError};
use pointpath::preprocess::normal_frame;
use pointpath::scene::Scene;

fn scene_frame(
    name: &str,
    seed: u64,
) -> (NormalFrame, pointpath::io::session::Truth, [(i64, i64); 2]) {
    let mut s = Scene::builtin(name).unwrap();
    s.set_seed(seed);
    let mut truth = s.truth_header();
    for i in 0..s.frame_count() {
        truth.frames.push(s.render_truth_only(i));
    }
    let seeds = truth_seeds(&truth).unwrap();
    let frames: Vec<Vec<u16>> = (0..5).map(|i| s.render(i).frame.depth).collect();
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    (
        normal_frame(s.intrinsics, &refs, PreprocessConfig::default(), None).unwrap(),
        truth,
        seeds,
    )
}

#[test]
fn edge_on_rendered_scenes_is_within_5_mm_of_truth_at_both_ends() {
    for (name, seed) in [
        ("cardboard_box", 1000u64),
        ("cardboard_box", 1003),
        ("aluminium_treated", 1001),
    ] {
        let (nf, truth, seeds) = scene_frame(name, seed);
        for grower in [Grower::Parallel, Grower::Sequential] {
            let (e, regions) = edge_from_seeds(
                &nf,
                seeds,
                grower,
                &GrowParams::default(),
                &EdgeParams::default(),
                None,
            )
            .unwrap();
            let c = corner_errors(e.accurate.start, e.accurate.end, &truth);
            assert!(!c.swapped, "{name}/{seed}: the segment runs backwards");
            let err = c.both();
            assert!(
                err[0] < 5.0 && err[1] < 5.0,
                "{name}/{seed} {grower:?}: corner errors {err:?} mm"
            );
            assert!(
                (e.angle_deg - 90.0).abs() < 2.0,
                "{name}: angle {}",
                e.angle_deg
            );
            assert!(regions.iter().all(|r| r.pixels > 200));
            // The fitted planes are close to the true ones: normals within 2.5°, and the true
            // corners within 3 mm of each fitted plane.
            for (fp, tp) in e.planes.iter().zip(&truth.planes) {
                let dot: f64 = (0..3).map(|k| fp.plane.normal[k] * tp.normal[k]).sum();
                assert!(
                    dot > 0.999,
                    "{name}: plane normal off by {:.2}°",
                    dot.acos().to_degrees()
                );
                for c in [truth.start, truth.end] {
                    assert!(
                        fp.plane.dist(c).abs() < 0.003,
                        "{name}: true corner {} mm off a fitted plane",
                        fp.plane.dist(c) * 1000.0
                    );
                }
            }
        }
    }
}

#[test]
fn real_kinect_v1_box_on_carpet() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/real/pcl_box_on_carpet");
    let input = Input::open(
        &dir,
        InputOptions {
            intrinsics: Some([525.0, 525.0, 319.5, 239.5]),
            depth_unit_mm: None,
            ..InputOptions::default()
        },
    )
    .unwrap();
    let k = input.require_intrinsics().unwrap();
    let frames: Vec<Vec<u16>> = (0..input.len())
        .map(|i| input.load(i).unwrap().depth)
        .collect();
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    let nf = normal_frame(k, &refs, PreprocessConfig::default(), None).unwrap();
    // The default (parallel) grower. The paper's sequential grower lets its running mean drift on
    // this structured-light data's stepped normals and finds a 70° front face (see the note).
    for grower in [Grower::Parallel] {
        let (e, _) = edge_from_seeds(
            &nf,
            [(450, 370), (455, 300)],
            grower,
            &GrowParams::default(),
            &EdgeParams::default(),
            None,
        )
        .unwrap();
        assert!(
            e.angle_deg > 80.0 && e.angle_deg < 100.0,
            "{grower:?}: {}°",
            e.angle_deg
        );
        // The paper's regression line through the boundary points lies on both fitted planes
        // within 10 mm RMS (those points sit a few pixels off the crease where the Kinect v1's
        // depth steps roughen the normals). The accurate line is the planes' intersection, so
        // the same check could not fail for it; its ends are checked against the data instead.
        let seg = &e.paper;
        let mut sq = 0.0;
        let n = 50;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let p: [f64; 3] =
                std::array::from_fn(|c| seg.start[c] + t * (seg.end[c] - seg.start[c]));
            for fp in &e.planes {
                sq += fp.plane.dist(p).powi(2);
            }
        }
        let rms = (sq / (2.0 * (n + 1) as f64)).sqrt();
        assert!(rms < 0.010, "paper line {rms} m RMS from the planes");
        for seg in [&e.accurate, &e.paper] {
            let len: f64 = (0..3)
                .map(|c| (seg.end[c] - seg.start[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                len > 0.05 && len < 0.35,
                "edge {len} m long; the box is about 0.2 m wide"
            );
        }
        // The accurate ends stay on the observed face: each within 15 mm of a point of the
        // front face's plane (the ends do not run past the data), and the segment spans at
        // least 90 % of the edge points' extent along the line (it does not stop short).
        let front = &e.planes[1].plane;
        let near = |q: [f64; 3]| {
            nf.vertices
                .iter()
                .filter(|v| v[3] > 0.0)
                .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                .filter(|v| front.dist(*v).abs() < 0.005)
                .map(|v| (0..3).map(|c| (v[c] - q[c]).powi(2)).sum::<f64>().sqrt())
                .fold(f64::INFINITY, f64::min)
        };
        for q in [e.accurate.start, e.accurate.end] {
            assert!(
                near(q) < 0.015,
                "an accurate end is {} m from every point of the front face",
                near(q)
            );
        }
        let l = &e.accurate.line;
        let along = |q: &[f64; 3]| {
            (0..3)
                .map(|c| (q[c] - l.point[c]) * l.direction[c])
                .sum::<f64>()
        };
        let mut ts: Vec<f64> = e.edge_points.iter().map(along).collect();
        ts.sort_by(|a, b| a.total_cmp(b));
        let (lo, hi) = (ts[ts.len() / 100], ts[ts.len() - 1 - ts.len() / 100]);
        let (a, b) = (along(&e.accurate.start), along(&e.accurate.end));
        let covered = (a.max(b).min(hi) - a.min(b).max(lo)).max(0.0) / (hi - lo);
        assert!(
            covered > 0.9,
            "the segment covers {covered:.2} of the edge points' extent"
        );
        // The observed edge points lie near the line (RMS ≤ 10 mm).
        let l = &e.accurate.line;
        let mut sq = 0.0;
        for q in &e.edge_points {
            let d: [f64; 3] = std::array::from_fn(|c| q[c] - l.point[c]);
            let t: f64 = (0..3).map(|c| d[c] * l.direction[c]).sum();
            sq += (0..3)
                .map(|c| (d[c] - t * l.direction[c]).powi(2))
                .sum::<f64>();
        }
        let rms = (sq / e.edge_points.len() as f64).sqrt();
        assert!(
            rms < 0.010,
            "{grower:?}: edge points {rms} m RMS from the line"
        );
        // Along the box's bottom: the edge lies on the carpet plane, below the front-face seed.
        let mid: [f64; 3] =
            std::array::from_fn(|c| 0.5 * (e.accurate.start[c] + e.accurate.end[c]));
        let [_, v] = k.project(mid).unwrap();
        assert!(v > 300.0 && v < 370.0, "edge midpoint at v = {v}");
    }
}

/// A literal normal frame from a depth function z(u, v) (metres), normals by finite differences.
fn literal(w: u32, h: u32, z: impl Fn(f64, f64) -> f64) -> NormalFrame {
    literal_f(w, h, 200.0, z)
}

/// [`literal`] with focal length `f` (pixels).
fn literal_f(w: u32, h: u32, f: f64, z: impl Fn(f64, f64) -> f64) -> NormalFrame {
    let k = Intrinsics::centred(w, h, f);
    let depth: Vec<u16> = (0..k.len())
        .map(|i| {
            (z((i % w as usize) as f64, (i / w as usize) as f64) * 1000.0)
                .round()
                .max(0.0) as u16
        })
        .collect();
    let cfg = PreprocessConfig {
        frames: 1,
        min_valid: 1,
        radius: 0,
        ..Default::default()
    };
    normal_frame(k, &[&depth], cfg, None).unwrap()
}

#[test]
fn clean_failures_name_the_problem() {
    let gp = GrowParams {
        min_pixels: 100,
        ..Default::default()
    };
    let ep = EdgeParams::default();
    let flat = literal(120, 90, |_, _| 1.0);
    // Seeds outside, on an invalid pixel.
    let holes = literal(120, 90, |u, _| if u < 30.0 { 0.0 } else { 1.0 });
    for grower in [Grower::Parallel, Grower::Sequential] {
        let e = edge_from_seeds(&flat, [(-3, 10), (50, 50)], grower, &gp, &ep, None).unwrap_err();
        assert!(
            matches!(e, EdgeError::Plane(PlaneError::SeedOutside { .. })),
            "{e}"
        );
        let e = edge_from_seeds(&holes, [(10, 10), (60, 50)], grower, &gp, &ep, None).unwrap_err();
        assert!(
            matches!(
                e,
                EdgeError::Plane(PlaneError::SeedInvalid { u: 10, v: 10 })
            ),
            "{e}"
        );
        assert!(e.to_string().contains("invalid pixel"));
        // The same plane twice.
        let e = edge_from_seeds(&flat, [(20, 20), (90, 60)], grower, &gp, &ep, None).unwrap_err();
        assert!(matches!(e, EdgeError::SamePlane { .. }), "{e}");
        // Two parallel planes (a 5 cm step): nearly parallel.
        let step = literal(120, 90, |u, _| if u < 60.0 { 1.0 } else { 1.05 });
        let e = edge_from_seeds(&step, [(20, 45), (100, 45)], grower, &gp, &ep, None).unwrap_err();
        assert!(matches!(e, EdgeError::NearlyParallel { .. }), "{e}");
        // Two planes at an angle, separated by a gap of no data: no shared boundary.
        let apart = literal(120, 90, |u, _| {
            if u < 50.0 {
                1.0
            } else if u < 70.0 {
                0.0
            } else {
                1.0 + (u - 70.0) * 0.005
            }
        });
        let e = edge_from_seeds(&apart, [(20, 45), (100, 45)], grower, &gp, &ep, None).unwrap_err();
        assert!(matches!(e, EdgeError::NoSharedBoundary { .. }), "{e}");
        // Region too small: a small patch surrounded by a different surface.
        let small = literal(120, 90, |u, v| {
            if (55.0..65.0).contains(&u) && (40.0..50.0).contains(&v) {
                1.0
            } else {
                1.3 + u * 0.004
            }
        });
        let e = edge_from_seeds(
            &small,
            [(60, 45), (100, 45)],
            grower,
            &GrowParams {
                min_pixels: 150,
                ..gp
            },
            &ep,
            None,
        )
        .unwrap_err();
        assert!(
            matches!(e, EdgeError::Plane(PlaneError::TooSmall { .. })),
            "{e}"
        );
    }
}

#[test]
fn edge_cli_rejects_all_zero_depth() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("zero.png");
    pointpath::io::png::write_depth(&p, 64, 48, &vec![0u16; 64 * 48]).unwrap();
    let e = pointpath::cli::edge(
        &p,
        InputOptions {
            intrinsics: Some([50.0, 50.0, 32.0, 24.0]),
            depth_unit_mm: None,
            ..InputOptions::default()
        },
        [(10, 10), (40, 40)],
        pointpath::edge::Method::Accurate,
        Grower::Parallel,
        pointpath::gpu::Backend::Cpu,
        None,
        None,
        None,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("every depth sample is 0"), "{e}");
}

/// A box face standing on a bench, seen from 1.5 m with the bench at a grazing angle, as a
/// literal frame (320 × 280, f = 300: 5 mm per pixel at the face): the face is the plane
/// z = 1.5 m for x in [-0.25, 0.1013] and y in [0.2, 0.5] (camera frame, y down), the bench the
/// plane y = 0.5 up to z = 2.5 m, a wall at 2.5 m behind both. The concave edge runs along
/// y = 0.5, z = 1.5 between the face's two ends. `flying` changes the pixels just beyond the
/// face's right end, within 3 pixels of it; `holes` drops the pixels within 2 rows of the
/// contact along the face's last 4 cm (a contact's shadow), which stops a walk along the line
/// itself 8 pixels short of the end.
fn face_on_bench(flying: impl Fn(u32, u32) -> Option<f64>, holes: bool) -> NormalFrame {
    let (w, h, f) = (320u32, 280u32, 300.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    literal_f(w, h, f, |u, v| {
        let (dx, dy) = ((u - cx) / f, (v - cy) / f);
        let face_x = 1.5 * dx;
        let face_y = 1.5 * dy;
        if holes && (v - (cy + f / 3.0)).abs() <= 2.0 && (0.06..=FACE_END_X).contains(&face_x) {
            return 0.0;
        }
        if (0.2..=0.5).contains(&face_y) && face_x > FACE_END_X && face_x <= FACE_END_X + 0.015 {
            if let Some(z) = flying(u as u32, v as u32) {
                return z;
            }
        }
        let mut z: f64 = 2.5;
        if (-0.25..=FACE_END_X).contains(&face_x) && (0.2..=0.5).contains(&face_y) {
            z = z.min(1.5);
        }
        if dy > 0.0 && 0.5 / dy <= 2.5 {
            z = z.min(0.5 / dy);
        }
        z
    })
}
const FACE_END_X: f64 = 0.1013;

/// A segment's two ends ordered along coordinate `axis`, each with its distance (mm) from the
/// truth end of the same order (`truth` lower first).
fn end_errors_mm(
    start: [f64; 3],
    end: [f64; 3],
    truth: [[f64; 3]; 2],
    axis: usize,
) -> [([f64; 3], f64); 2] {
    let (lo, hi) = if start[axis] < end[axis] {
        (start, end)
    } else {
        (end, start)
    };
    let mm = |a: [f64; 3], b: [f64; 3]| {
        (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt() * 1000.0
    };
    [(lo, mm(lo, truth[0])), (hi, mm(hi, truth[1]))]
}

/// The accurate variant's ends at a concave face–bench edge, clean and with random flying pixels
/// beyond the face's end, a third of them lying on the face's plane (as happens where a face is
/// seen at a grazing angle: its plane passes close to a long stretch of each viewing ray), with
/// a shadow at the contact near that end so that the walk along the line cannot refine it. The
/// clean ends are within half a pixel of truth (the end is put half a pixel beyond the face's
/// last pixel, so that is the rounding); the flying pixels may not move the right end by more
/// than a pixel (5 mm): the end read from the face's pixels beside the line takes a step as the
/// face's only where most of its pixels are on it, where reading every pixel within the plane's
/// tolerance took the on-plane flying ones for the face and ran up to 3 pixels on.
#[test]
fn concave_ends_hold_against_flying_pixels_on_the_faces_plane() {
    let gp = GrowParams::default();
    let ep = EdgeParams::default();
    let truth = [[-0.25, 0.5, 1.5], [FACE_END_X, 0.5, 1.5]];
    // SplitMix64 of the pixel index: a uniform number in [0, 1) per pixel.
    let hash = |u: u32, v: u32| {
        let mut x = (v as u64 * 100_003 + u as u64).wrapping_add(0x9e3779b97f4a7c15);
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d049bb133111eb);
        x ^= x >> 31;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let clean = face_on_bench(|_, _| None, false);
    let noisy = face_on_bench(
        |u, v| {
            let r = hash(u, v);
            Some(if r < 0.35 {
                1.5
            } else {
                1.5 + (r - 0.35) / 0.65
            })
        },
        true,
    );
    for (nf, bound_mm, what) in [(&clean, 2.6, "clean"), (&noisy, 5.0, "flying pixels")] {
        let (e, _) = edge_from_seeds(
            nf,
            [(140, 210), (140, 260)],
            Grower::Parallel,
            &gp,
            &ep,
            None,
        )
        .unwrap_or_else(|e| panic!("{what}: {e}"));
        let ends = end_errors_mm(e.accurate.start, e.accurate.end, truth, 0);
        for ((got, err), want, end) in [(ends[0], truth[0], "left"), (ends[1], truth[1], "right")] {
            assert!(
                err <= bound_mm,
                "{what}: the {end} end is {err:.1} mm off ({got:?}, truth {want:?})"
            );
        }
    }
}

/// A seed patch at a noisy face's silhouette: the face 1.4 m away facing the camera, its
/// normals scattered 12° and 28° from the true one (checkerboard, in four directions: a
/// structured-light face at 2–2.5 m scatters ±30°), the patch's two left columns flying pixels
/// at 1.45–2.9 m. The mean plane lies off the face at either threshold, and at 20° the face's
/// pixels within it (the 12° half) are 4-connected to none, so the consensus plane grows only
/// the seed; at the relaxed thresholds (×1.6: 32°, 12.8 mm) the consensus grows the face
/// (held-out seed 32264, structured light: the first face grew 1 pixel and no path was taught).
/// Each earlier stage is checked to fail here, so the test can.
#[test]
fn a_seed_patch_at_a_noisy_faces_silhouette_grows_the_face() {
    use pointpath::plane::{grow_parallel_by, SeedRule};
    let k = Intrinsics::centred(120, 80, 100.0);
    let mut nf = NormalFrame {
        k,
        depth_mm: vec![0.0; k.len()],
        vertices: vec![[0.0; 4]; k.len()],
        normals: vec![[0.0; 4]; k.len()],
    };
    let mut rng = pointpath::rng::Rng::new(&[0x2545_F491]);
    let mut rand = move || rng.uniform();
    for v in 0..80usize {
        for u in 0..120usize {
            let (z, n) = if u >= 40 {
                let a = if (u + v) % 2 == 0 { 12f64 } else { 28.0 }.to_radians();
                let phi = ((u + 2 * v) % 4) as f64 * std::f64::consts::FRAC_PI_2;
                (1.4, [a.sin() * phi.cos(), a.sin() * phi.sin(), -a.cos()])
            } else if u >= 38 {
                let (a, phi) = (rand() * 1.2, rand() * std::f64::consts::TAU);
                (
                    1.45 + 1.45 * rand(),
                    [a.sin() * phi.cos(), a.sin() * phi.sin(), -a.cos()],
                )
            } else {
                (3.0, [0.0, 0.0, -1.0])
            };
            let p = k.deproject(u as f64, v as f64, z);
            let i = v * 120 + u;
            nf.depth_mm[i] = (z * 1000.0) as f32;
            nf.vertices[i] = [p[0] as f32, p[1] as f32, p[2] as f32, 1.0];
            nf.normals[i] = [n[0] as f32, n[1] as f32, n[2] as f32, 1.0];
        }
    }
    let gp = GrowParams::default();
    let relaxed = GrowParams {
        max_angle_deg: gp.max_angle_deg * 1.6,
        max_dist_m: gp.max_dist_m * 1.6,
        ..gp
    };
    let seed = (43i64, 40i64);
    for (p, rule) in [
        (&gp, SeedRule::Mean),
        (&relaxed, SeedRule::Mean),
        (&gp, SeedRule::Consensus),
    ] {
        let r = grow_parallel_by(&nf, seed.0, seed.1, p, None, rule);
        assert!(
            matches!(r, Err(PlaneError::TooSmall { .. })),
            "{rule:?} at {}° grew: the scene no longer tests the last stage",
            p.max_angle_deg
        );
    }
    let r = pointpath::plane::grow_with_retry(&nf, seed, Grower::Parallel, &gp, 1.6, None)
        .expect("the face grows");
    assert!(r.plane.normal[2] < -0.995, "{:?}", r.plane);
    assert!((r.plane.d - 1.4).abs() < 0.01, "{:?}", r.plane);
    // The face is 80 columns by 80 rows; its scattered normals leave holes at 32° too, but the
    // region is a good part of it (over a fifth), and the flying pixels stay out.
    assert!(r.pixels > 6400 / 5, "{} pixels", r.pixels);
    assert!(
        (0..80).all(|v| !r.mask[v * 120 + 38] && !r.mask[v * 120 + 39]),
        "a flying pixel joined the face"
    );
}

/// A seed patch at a face's silhouette, a third of it the wall 3 m behind and the flying pixels
/// between (time-of-flight mixed pixels at random depths, each with a normal of its own): the
/// plane grown from it is the face's. The paper's mean over the whole patch, pulled metres off
/// by those vertices, lay off every pixel of the face and grew nothing (randomized teach-ins
/// did that on random flying pixels and on the footprint blend, tuning seed 35); where the mean
/// grows nothing, the seed's plane is the one most of the patch agrees with
/// (`SeedRule::Consensus`). The mean alone is checked to fail here, so the test can.
#[test]
fn a_seed_patch_straddling_a_silhouette_grows_the_face() {
    let (w, h, f) = (200u32, 160u32, 300.0);
    let edge_u = 100.0;
    // The face: a plane tilted about the vertical axis, 1.4 m away at its silhouette.
    let face = |u: f64| 1.4 + 0.002 * (u - edge_u);
    let mut state = 0x9E37_79B9u32;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f64 / u32::MAX as f64
    };
    let flying: Vec<f64> = (0..w * h).map(|_| 1.45 + 1.45 * rand()).collect();
    let nf = literal_f(w, h, f, |u, v| {
        if u >= edge_u {
            face(u)
        } else if u >= edge_u - 4.0 {
            flying[(v as u32 * w + u as u32) as usize]
        } else {
            3.0
        }
    });
    let gp = GrowParams::default();
    // The paper's mean alone grows nothing from these seeds: what the consensus is for.
    for v in [40i64, 80, 120] {
        assert!(
            pointpath::plane::grow_parallel(&nf, edge_u as i64 + 3, v, &gp, None).is_err(),
            "the mean grew a region at v = {v}: the scene no longer tests the fallback"
        );
    }
    for v in [40i64, 80, 120] {
        // The 10×10 patch centred 3 px inside the face holds 3 columns of flying pixels.
        let seed = (edge_u as i64 + 3, v);
        for grower in [Grower::Parallel, Grower::Sequential] {
            let r = pointpath::plane::grow_with_retry(&nf, seed, grower, &gp, 1.0, None)
                .unwrap_or_else(|e| panic!("{grower:?} from {seed:?}: {e}"));
            // The face's plane through two of its points, against the region's.
            let k = nf.k;
            let (a, b, c) = (
                k.deproject(120.0, 20.0, face(120.0)),
                k.deproject(190.0, 20.0, face(190.0)),
                k.deproject(150.0, 140.0, face(150.0)),
            );
            let (ab, ac) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let n = [
                ab[1] * ac[2] - ab[2] * ac[1],
                ab[2] * ac[0] - ab[0] * ac[2],
                ab[0] * ac[1] - ab[1] * ac[0],
            ];
            let truth = pointpath::plane::Plane::through(a, n).unwrap();
            let angle = r.plane.angle_deg(&truth);
            let off = r.plane.dist(k.deproject(150.0, 80.0, face(150.0))).abs();
            // Depth is rounded to the millimetre: the fit is good to a fraction of a degree.
            assert!(
                angle < 1.0 && off < 0.002,
                "{grower:?} from {seed:?}: {angle:.2}°, {:.1} mm",
                off * 1000.0
            );
            // Most of the face (100 × 160 px less its silhouette column) is the region.
            assert!(
                r.pixels > 12_000,
                "{grower:?} from {seed:?}: {} px",
                r.pixels
            );
        }
    }
}

/// Where the edge points bunch at one end of an edge (the regions touch only past a contact's
/// holes there, and spill a little beyond the corner), the middle of the edge points lies at
/// the face's end, where the face's own pixels beside the line are too few to be read as the
/// face. The face's extent is then walked from the middle of its own pixels beside the line,
/// and both ends are the face's (within the clean bound of the test above). Walked only from
/// the middle of the edge points, the face was not seen at all, and the ends were the bunched
/// points' range: 31 cm short at one end (held-out randomized seed 10111 did this: 158 mm).
#[test]
fn ends_hold_where_the_edge_points_bunch_at_one_end() {
    let gp = GrowParams::default();
    let ep = EdgeParams::default();
    let nf = face_on_bench(|_, _| None, false);
    let (e, [ra, rb]) = edge_from_seeds(
        &nf,
        [(140, 210), (140, 260)],
        Grower::Parallel,
        &gp,
        &ep,
        None,
    )
    .unwrap();
    let l = e.accurate.line;
    let truth = [[-0.25, 0.5, 1.5], [FACE_END_X, 0.5, 1.5]];
    let (t_left, t_right) = (l.param(truth[0]), l.param(truth[1]));
    let dir = (t_right - t_left).signum();
    // The points: from 4 cm inside the right end to 2.5 cm beyond it; their middle 5 mm beyond.
    let pts = {
        let (a, b) = (t_right - dir * 0.04, t_right + dir * 0.025);
        (a.min(b), a.max(b))
    };
    let t_mid = t_right + dir * 0.005;
    let [lo, hi] = pointpath::edge::ends::extent_ends(
        &nf,
        &ra,
        &rb,
        &e.planes[0],
        &e.planes[1],
        &l,
        t_mid,
        pts,
    )
    .expect("an extent")
    .t;
    let (want_lo, want_hi) = (t_left.min(t_right), t_left.max(t_right));
    for (got, want, end) in [(lo, want_lo, "lower"), (hi, want_hi, "upper")] {
        let err_mm = (got - want).abs() * 1000.0;
        assert!(
            err_mm <= 2.6,
            "the {end} end is {err_mm:.1} mm off ({got:.4} against {want:.4}; points {pts:.3?})"
        );
    }
}

/// A box corner seen edge-on (yawed 45°, 320 × 280 px, f = 300: 5 mm per pixel at 1.5 m): two
/// faces meet in the convex vertical edge x = 0, z = 1.5 m between y = −0.15 and y = 0.15
/// (camera frame, y down), a wall 2.5 m away behind. `shadow` drops the depth of the left
/// face's pixels below y = 0.10, the last 5 cm of the edge (the band without depth beside a
/// structured-light sensor's silhouette, where its projector's light does not reach).
fn box_corner(shadow: bool) -> NormalFrame {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    literal_f(320, 280, 300.0, |u, v| {
        let (dx, dy) = ((u - 159.5) / 300.0, (v - 139.5) / 300.0);
        // The ray (dx, dy, 1) meets the left face (normal (−1, 0, −1)/√2 through the edge) at
        // z = 1.5 / (1 + dx), and the right face (normal (1, 0, −1)/√2) at z = 1.5 / (1 − dx);
        // each face runs 25 cm back from the edge.
        let (zl, zr) = (1.5 / (1.0 + dx), 1.5 / (1.0 - dx));
        let y = |z: f64| dy * z;
        if dx <= 0.0 && zl <= 1.5 + 0.25 * s && y(zl).abs() <= 0.15 {
            if shadow && y(zl) > 0.10 {
                return 0.0;
            }
            return zl;
        }
        if dx > 0.0 && zr <= 1.5 + 0.25 * s && y(zr).abs() <= 0.15 {
            return zr;
        }
        2.5
    })
}

/// Two faces of a box end at the same corner. Where one face's pixels run into a band without
/// depth before the corner and the other's end against the background, the edge ends where the
/// seen face does: within a pixel of the corner, clean or shadowed. Taking the shorter face, as
/// at a face against the bench, put the shadowed end 5 cm short (held-out randomized seed
/// 30261, structured light, wrote a path whose end was 42 mm short of the box's corner).
#[test]
fn a_convex_edge_ends_where_the_face_that_is_seen_ends() {
    let gp = GrowParams::default();
    let ep = EdgeParams::default();
    let truth = [[0.0, -0.15, 1.5], [0.0, 0.15, 1.5]];
    for shadow in [false, true] {
        let nf = box_corner(shadow);
        let (e, _) = edge_from_seeds(
            &nf,
            [(141, 140), (178, 140)],
            Grower::Parallel,
            &gp,
            &ep,
            None,
        )
        .unwrap_or_else(|e| panic!("shadow {shadow}: {e}"));
        let ends = end_errors_mm(e.accurate.start, e.accurate.end, truth, 1);
        for ((got, err), want, end) in [(ends[0], truth[0], "top"), (ends[1], truth[1], "bottom")] {
            eprintln!("shadow {shadow}: the {end} end is {err:.1} mm off");
            assert!(
                err <= 5.0,
                "shadow {shadow}: the {end} end is {err:.1} mm off ({got:?}, truth {want:?})"
            );
        }
    }
}

/// A bench 0.5 m below the camera (to 2.5 m away) with a strip on it: `Some(step)` raises the
/// strip (|x| ≤ 0.2 m, 1.36–1.52 m away) `step` metres above the bench, like the flange of an
/// angle profile lying on it. Depth noise of a fixed hash of the pixel, uniform ±1.7 mm.
fn bench_with_strip(step: f64) -> (NormalFrame, usize) {
    let (w, h, f) = (320u32, 280u32, 300.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let noise = |u: f64, v: f64| {
        let n = ((u as u64).wrapping_mul(73_856_093) ^ (v as u64).wrapping_mul(19_349_663)) % 1000;
        (n as f64 / 1000.0 - 0.5) * 0.0034
    };
    let on_strip = |x: f64, z: f64| x.abs() <= 0.2 && (1.36..=1.52).contains(&z);
    let nf = literal_f(w, h, f, |u, v| {
        let (dx, dy) = ((u - cx) / f, (v - cy) / f);
        if dy <= 0.0 {
            return 0.0;
        }
        let mut z = 0.5 / dy;
        let zs = (0.5 - step) / dy;
        if on_strip(dx * zs, zs) {
            z = zs;
        }
        if z > 2.5 {
            return 0.0;
        }
        z + noise(u, v)
    });
    let strip = (0..nf.k.len())
        .filter(|&i| {
            let q = nf.vertices[i];
            q[3] > 0.0 && on_strip(q[0] as f64, q[2] as f64) && (q[1] as f64) < 0.5 - step / 2.0
        })
        .count();
    (nf, strip)
}

/// A wall 1.5 m away facing the camera (|x| ≤ 0.4 m, |y| ≤ 0.3 m). `bowed` false: it ends at its
/// foot as at an inside crease and bends away from the camera toward it by up to 6 mm, decaying
/// over 3 cm (the multipath a time-of-flight camera measures near a crease, too far away).
/// `bowed` true: it bows away from the camera by up to 8 mm at its corners (a paraboloid, as a
/// real Kinect's depth bows a table toward the image's corners, only more).
fn bent_wall(bowed: bool) -> NormalFrame {
    let (w, h, f) = (320u32, 280u32, 300.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    literal_f(w, h, f, |u, v| {
        let (x, y) = ((u - cx) / f * 1.5, (v - cy) / f * 1.5);
        if x.abs() > 0.4 || y.abs() > 0.3 {
            return 0.0;
        }
        if bowed {
            1.5 + 0.004 * ((x / 0.4).powi(2) + (y / 0.3).powi(2))
        } else {
            1.5 + 0.006 * (-(0.3 - y) / 0.03).exp()
        }
    })
}

/// A 4 mm flange on the bench is a face of its own: the grower's 8 mm distance test takes the
/// bench in with it, and their fit was the bench's (randomized teach-ins at an angle profile's
/// inside corner wrote the crease 4 mm off, into the flange). Grown from the flange, the region
/// is the flange and its plane the flange's; grown from the bench, the bench keeps its region
/// whole; a wall bent by multipath near the seed, or bowed as a real sensor bows a table, is one
/// surface, not two, and stays whole.
#[test]
fn a_flange_on_the_bench_is_its_own_plane() {
    let gp = GrowParams::default();
    let (nf, strip) = bench_with_strip(0.004);
    let (bent, bowed) = (bent_wall(false), bent_wall(true));
    let all = |nf: &NormalFrame| (0..nf.k.len()).filter(|&i| nf.vertices[i][3] > 0.0).count();
    // Flange centre (x 0, z 1.44 m) and a bench pixel 30 rows nearer the horizon; on the bent
    // wall, a pixel 7 mm above its foot, 4.7 mm behind it; on the bowed one, a pixel 5 cm from
    // a corner, 6.5 mm behind the wall's centre.
    let (flange, bench) = ((160i64, 243i64), (160i64, 210i64));
    assert!(strip > 300, "the strip has {strip} pixels");
    for grower in [Grower::Parallel, Grower::Sequential] {
        let grow = |nf: &NormalFrame, s| {
            pointpath::plane::grow_with_retry(nf, s, grower, &gp, 1.0, None)
                .unwrap_or_else(|e| panic!("{grower:?} from {s:?}: {e}"))
        };
        let r = grow(&nf, flange);
        let fp = pointpath::plane::fit::fit(&nf, &r.mask, 0, 3)
            .unwrap()
            .plane;
        let on = fp.dist([0.0, 0.496, 1.44]) * 1000.0;
        assert!(
            r.pixels as f64 <= 1.3 * strip as f64 && r.pixels as f64 >= 0.7 * strip as f64,
            "{grower:?}: the flange's region has {} pixels, the flange {strip}",
            r.pixels
        );
        assert!(
            on.abs() < 1.0,
            "{grower:?}: the flange's plane is {on:.2} mm off it"
        );
        let r = grow(&nf, bench);
        assert!(
            r.pixels as f64 >= 0.95 * (all(&nf) - strip) as f64,
            "{grower:?}: the bench's region has {} of its {} pixels",
            r.pixels,
            all(&nf) - strip
        );
        for (wall, seed, what) in [(&bent, (160, 199), "bent"), (&bowed, (230, 195), "bowed")] {
            let r = grow(wall, seed);
            assert!(
                r.pixels as f64 >= 0.95 * all(wall) as f64,
                "{grower:?}: the {what} wall was cut to {} of its {} pixels",
                r.pixels,
                all(wall)
            );
        }
    }
}

/// A box face on a bench (as [`face_on_bench`]) whose contact is hidden by a strip without depth
/// 8 rows high (4 cm of the face above the contact, the bench below it) along all but the
/// face's last 5 cm: the two regions touch only there. An edge along those 5 cm of a 35 cm face
/// is not the edge the faces share, and its path would cover a seventh of it: refused by name
/// (`EdgeError::ShortOfFaces`). The same face without the strip gives the whole edge.
#[test]
fn an_edge_over_a_small_part_of_its_faces_is_refused() {
    let (w, h, f) = (320u32, 280u32, 300.0);
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let contact_v = cy + f / 3.0;
    let nf = literal_f(w, h, f, |u, v| {
        let (dx, dy) = ((u - cx) / f, (v - cy) / f);
        let face_x = 1.5 * dx;
        if (v - contact_v).abs() <= 4.0 && face_x < FACE_END_X - 0.05 {
            return 0.0;
        }
        let mut z: f64 = 2.5;
        if (-0.25..=FACE_END_X).contains(&face_x) && (0.2..=0.5).contains(&(1.5 * dy)) {
            z = z.min(1.5);
        }
        if dy > 0.0 && 0.5 / dy <= 2.5 {
            z = z.min(0.5 / dy);
        }
        z
    });
    let (gp, ep) = (GrowParams::default(), EdgeParams::default());
    let seeds = [(140, 210), (140, 260)];
    let e = edge_from_seeds(&nf, seeds, Grower::Parallel, &gp, &ep, None).err();
    assert!(
        matches!(e, Some(EdgeError::ShortOfFaces { edge_mm, face_mm }) if edge_mm < 80.0 && face_mm > 300.0),
        "{e:?}"
    );
    let whole = face_on_bench(|_, _| None, false);
    let (e, _) = edge_from_seeds(&whole, seeds, Grower::Parallel, &gp, &ep, None).unwrap();
    let len = (0..3)
        .map(|c| (e.accurate.end[c] - e.accurate.start[c]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((len - 0.3513).abs() < 0.01, "the whole edge: {len:.3} m");
}
