//! A seam as one robot program: approach, every corner in order, retreat; each segment with the
//! fillet orientation of its two faces, turned at each corner within the blend; constant
//! process speed. Writers for URScript (`movel(..., r=)`), KRL (`C_DIS`), RAPID (zonedata) and
//! JSON.

use super::Seam;
use crate::robot::pose::{fillet_rotation, PathFrame, Pose, PoseError, TRAVEL_SPEED};
use crate::robot::safety::{SafetyError, Workspace};
use crate::robot::Transform;
use serde::Serialize;

/// The default blend radius at corners, metres.
pub const DEFAULT_BLEND_M: f64 = 0.005;

/// One target of the program.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Waypoint {
    pub pose: Pose,
    /// Blend radius at this target, metres (0: stop exactly here).
    pub blend_m: f64,
    /// Reached at the process speed (along the seam) rather than the travel speed.
    pub process: bool,
}

/// The robot path of a seam.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeamPath {
    pub frame: PathFrame,
    /// Approach, the seam's targets, retreat.
    pub waypoints: Vec<Waypoint>,
    pub speed: f64,
    pub travel_speed: f64,
    pub accel: f64,
    pub blend_m: f64,
    pub closed: bool,
}

/// The seam's path in the robot base frame through `calib` (else the camera frame, and it says
/// so). At an interior corner the tool leaves segment i−1 `blend` before the corner in that
/// segment's orientation and joins segment i `blend` after it in the new one (both targets
/// blended by half that), so the orientation turns within the blend; the blend shrinks to 40 %
/// of a shorter neighbouring segment. With `blend` 0 the tool stops at the corner and turns
/// there.
pub fn seam_path(
    seam: &Seam,
    calib: Option<&Transform>,
    offset: f64,
    speed: f64,
    blend: f64,
) -> Result<SeamPath, PoseError> {
    let (c, frame) = match calib {
        Some(c) => (*c, PathFrame::RobotBase),
        None => (Transform::identity(), PathFrame::Camera),
    };
    let pts: Vec<[f64; 3]> = seam.points().iter().map(|p| c.apply(*p)).collect();
    let n = pts.len() - 1;
    let mut rots = Vec::with_capacity(n);
    for i in 0..n {
        let [a, b] = seam.segment_faces(i);
        let (na, nb) = (
            c.rotate(seam.planes[a].normal),
            c.rotate(seam.planes[b].normal),
        );
        rots.push(fillet_rotation(na, nb, pts[i], pts[i + 1])?);
    }
    let len = |i: usize| {
        let (a, b) = (pts[i], pts[i + 1]);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let at = |p: [f64; 3], d: [f64; 3], s: f64| [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]];
    let dir = |i: usize| {
        let l = len(i).max(1e-12);
        [
            (pts[i + 1][0] - pts[i][0]) / l,
            (pts[i + 1][1] - pts[i][1]) / l,
            (pts[i + 1][2] - pts[i][2]) / l,
        ]
    };
    let start = Pose::from_matrix(pts[0], &rots[0]);
    let mut w = vec![
        Waypoint {
            pose: start.along_tool_z(-offset),
            blend_m: 0.0,
            process: false,
        },
        Waypoint {
            pose: start,
            blend_m: 0.0,
            process: false,
        },
    ];
    for i in 1..n {
        let b = blend.min(0.4 * len(i - 1)).min(0.4 * len(i)).max(0.0);
        if b > 0.0 {
            let pin = Pose::from_matrix(at(pts[i], dir(i - 1), -b), &rots[i - 1]);
            let pout = Pose::from_matrix(at(pts[i], dir(i), b), &rots[i]);
            w.push(Waypoint {
                pose: pin,
                blend_m: b / 2.0,
                process: true,
            });
            w.push(Waypoint {
                pose: pout,
                blend_m: b / 2.0,
                process: true,
            });
        } else {
            w.push(Waypoint {
                pose: Pose::from_matrix(pts[i], &rots[i - 1]),
                blend_m: 0.0,
                process: true,
            });
            w.push(Waypoint {
                pose: Pose::from_matrix(pts[i], &rots[i]),
                blend_m: 0.0,
                process: true,
            });
        }
    }
    let end = Pose::from_matrix(pts[n], &rots[n - 1]);
    w.push(Waypoint {
        pose: end,
        blend_m: 0.0,
        process: true,
    });
    w.push(Waypoint {
        pose: end.along_tool_z(-offset),
        blend_m: 0.0,
        process: false,
    });
    Ok(SeamPath {
        frame,
        waypoints: w,
        speed,
        travel_speed: TRAVEL_SPEED,
        accel: 0.5,
        blend_m: blend,
        closed: seam.closed,
    })
}

/// Checks every target against the workspace and the speeds against their limits.
pub fn check_seam(p: &SeamPath, ws: &Workspace) -> Result<(), SafetyError> {
    for wp in &p.waypoints {
        crate::robot::safety::check_pose("seam target", &wp.pose, ws)?;
    }
    crate::robot::safety::check_speeds(p.speed, p.travel_speed, p.accel)
}

fn label(i: usize, n: usize) -> &'static str {
    match i {
        0 => "approach",
        1 => "seam start",
        _ if i == n - 1 => "retreat",
        _ if i == n - 2 => "seam end",
        _ => "seam",
    }
}

/// URScript: `movel` per target, `r=` the blend in metres.
pub fn urscript(p: &SeamPath) -> String {
    let mut s = format!(
        "def pointpath_seam():\n  # pointpath: seam taught by pointing, {} targets ({}, m and rad; blend {:.1} mm){}\n",
        p.waypoints.len(),
        p.frame.describe(),
        p.blend_m * 1000.0,
        if p.closed { ", closed" } else { "" }
    );
    let n = p.waypoints.len();
    for (i, w) in p.waypoints.iter().enumerate() {
        let [x, y, z] = w.pose.position;
        let [rx, ry, rz] = w.pose.rotvec();
        let v = if w.process { p.speed } else { p.travel_speed };
        s += &format!(
            "  movel(p[{x:.5}, {y:.5}, {z:.5}, {rx:.5}, {ry:.5}, {rz:.5}], a={:.3}, v={v:.3}, r={:.4})  # {}\n",
            p.accel,
            w.blend_m,
            label(i, n)
        );
    }
    s + "end\n"
}

/// KUKA KRL: `LIN` per target, `C_DIS` with `$APO.CDIS` (mm) where a target is blended.
pub fn krl(p: &SeamPath) -> String {
    let mut s = format!(
        "DEF pointpath_seam()\n  ; pointpath: seam taught by pointing ({}, mm and degrees; blend {:.1} mm){}\n",
        p.frame.describe(),
        p.blend_m * 1000.0,
        if p.closed { ", closed" } else { "" }
    );
    let n = p.waypoints.len();
    let mut vel = None;
    for (i, w) in p.waypoints.iter().enumerate() {
        let v = if w.process { p.speed } else { p.travel_speed };
        if vel != Some(v) {
            s += &format!("  $VEL.CP = {v:.3}\n");
            vel = Some(v);
        }
        let [x, y, z] = w.pose.position.map(|c| c * 1000.0);
        let [a, b, c] = w.pose.kuka_abc_deg();
        let f = format!("{{X {x:.2}, Y {y:.2}, Z {z:.2}, A {a:.3}, B {b:.3}, C {c:.3}}}");
        if w.blend_m > 0.0 {
            s += &format!(
                "  $APO.CDIS = {:.2}\n  LIN {f} C_DIS ; {}\n",
                w.blend_m * 1000.0,
                label(i, n)
            );
        } else {
            s += &format!("  LIN {f} ; {}\n", label(i, n));
        }
    }
    s + "END\n"
}

/// ABB RAPID: a robtarget array walked by `MoveL`, with a zone of the blend radius (mm) at the
/// blended targets and `fine` elsewhere.
pub fn rapid(p: &SeamPath) -> String {
    let r = p.blend_m * 1000.0 / 2.0;
    let mut s = format!(
        "MODULE PointpathSeam\n  ! pointpath: seam taught by pointing ({}, mm, quaternion w x y z; blend {:.1} mm){}\n  CONST speeddata vTravel := [{:.0},500,5000,1000];\n  CONST speeddata vProcess := [{:.0},500,5000,1000];\n  CONST zonedata zSeam := [FALSE,{r:.2},{:.2},{:.2},{:.3},{:.2},{:.3}];\n",
        p.frame.describe(),
        p.blend_m * 1000.0,
        if p.closed { ", closed" } else { "" },
        p.travel_speed * 1000.0,
        p.speed * 1000.0,
        1.5 * r,
        1.5 * r,
        0.15 * r,
        1.5 * r,
        0.15 * r
    );
    for (i, w) in p.waypoints.iter().enumerate() {
        let [x, y, z] = w.pose.position.map(|c| c * 1000.0);
        let [qx, qy, qz, qw] = w.pose.quaternion;
        s += &format!("  CONST robtarget p{i} := [[{x:.2},{y:.2},{z:.2}],[{qw:.6},{qx:.6},{qy:.6},{qz:.6}],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n");
    }
    s += "  PROC main()\n";
    let n = p.waypoints.len();
    for (i, w) in p.waypoints.iter().enumerate() {
        let v = if w.process { "vProcess" } else { "vTravel" };
        let z = if w.blend_m > 0.0 { "zSeam" } else { "fine" };
        s += &format!("    MoveL p{i}, {v}, {z}, tool0; ! {}\n", label(i, n));
    }
    s + "  ENDPROC\nENDMODULE\n"
}

/// The JSON document: the targets, the seam's corners, segments and planes (camera frame).
pub fn json(p: &SeamPath, seam: &Seam) -> String {
    let segments: Vec<serde_json::Value> = (0..seam.corners.len() - 1)
        .map(|i| serde_json::json!({"from": seam.corners[i].p, "to": seam.corners[i + 1].p, "faces": seam.segment_faces(i), "kind": seam.edges[i.min(seam.edges.len() - 1)].kind}))
        .collect();
    let v = serde_json::json!({
        "frame": p.frame,
        "calibrated": p.frame == PathFrame::RobotBase,
        "units": {"length": "m", "quaternion": "x y z w", "speed": "m/s"},
        "waypoints": p.waypoints,
        "speed": p.speed,
        "travel_speed": p.travel_speed,
        "accel": p.accel,
        "blend_m": p.blend_m,
        "closed": p.closed,
        "camera": {"corners": seam.corners, "segments": segments, "planes": seam.planes, "mode": seam.mode, "warnings": seam.warnings},
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// The program in `format`.
pub fn write(format: crate::robot::writers::Format, p: &SeamPath, seam: &Seam) -> String {
    use crate::robot::writers::Format;
    match format {
        Format::Urscript => urscript(p),
        Format::Krl => krl(p),
        Format::Rapid => rapid(p),
        Format::Json => json(p, seam),
    }
}
