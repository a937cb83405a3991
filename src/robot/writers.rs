//! Robot program writers: URScript (metres, axis–angle), KUKA KRL (mm, A/B/C degrees about
//! Z/Y/X), ABB RAPID (mm, quaternion [w, x, y, z]) and JSON (metres, quaternion [x, y, z, w]).

use super::pose::{Path, Pose};

/// Program formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    Urscript,
    Krl,
    Rapid,
    Json,
}

impl Format {
    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Urscript => "script",
            Format::Krl => "src",
            Format::Rapid => "mod",
            Format::Json => "json",
        }
    }
}

fn ur_pose(p: &Pose) -> String {
    let [x, y, z] = p.position;
    let [rx, ry, rz] = p.rotvec();
    format!("p[{x:.5}, {y:.5}, {z:.5}, {rx:.5}, {ry:.5}, {rz:.5}]")
}

/// A URScript program `def pointpath_path(): … end` of four `movel`s.
pub fn urscript(path: &Path) -> String {
    let (a, vt, vp) = (path.accel, path.travel_speed, path.speed);
    format!(
        "def pointpath_path():\n  # pointpath: linear path taught by pointing ({}, m and rad)\n  movel({}, a={a:.3}, v={vt:.3})  # approach\n  movel({}, a={a:.3}, v={vt:.3})  # start\n  movel({}, a={a:.3}, v={vp:.3})  # end\n  movel({}, a={a:.3}, v={vt:.3})  # retreat\nend\n",
        path.frame.describe(),
        ur_pose(&path.approach),
        ur_pose(&path.start),
        ur_pose(&path.end),
        ur_pose(&path.retreat)
    )
}

fn krl_frame(p: &Pose) -> String {
    let [x, y, z] = p.position.map(|v| v * 1000.0);
    let [a, b, c] = p.kuka_abc_deg();
    format!("{{X {x:.2}, Y {y:.2}, Z {z:.2}, A {a:.3}, B {b:.3}, C {c:.3}}}")
}

/// A KUKA KRL `.src` program of four `LIN` moves with `$VEL.CP` in m/s.
pub fn krl(path: &Path) -> String {
    format!(
        "DEF pointpath_path()\n  ; pointpath: linear path taught by pointing ({}, mm and degrees)\n  $VEL.CP = {vt:.3}\n  LIN {}\n  LIN {}\n  $VEL.CP = {vp:.3}\n  LIN {}\n  $VEL.CP = {vt:.3}\n  LIN {}\nEND\n",
        path.frame.describe(),
        krl_frame(&path.approach),
        krl_frame(&path.start),
        krl_frame(&path.end),
        krl_frame(&path.retreat),
        vt = path.travel_speed,
        vp = path.speed
    )
}

fn robtarget(p: &Pose) -> String {
    let [x, y, z] = p.position.map(|v| v * 1000.0);
    let [qx, qy, qz, qw] = p.quaternion;
    format!("[[{x:.2},{y:.2},{z:.2}],[{qw:.6},{qx:.6},{qy:.6},{qz:.6}],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]]")
}

/// An ABB RAPID module with four robtargets and `MoveL`s (speeds in mm/s).
pub fn rapid(path: &Path) -> String {
    format!(
        "MODULE PointpathPath\n  ! pointpath: linear path taught by pointing ({}, mm, quaternion w x y z)\n  CONST robtarget pApproach := {};\n  CONST robtarget pStart := {};\n  CONST robtarget pEnd := {};\n  CONST robtarget pRetreat := {};\n  CONST speeddata vTravel := [{:.0},500,5000,1000];\n  CONST speeddata vProcess := [{:.0},500,5000,1000];\n  PROC main()\n    MoveL pApproach, vTravel, z5, tool0;\n    MoveL pStart, vTravel, fine, tool0;\n    MoveL pEnd, vProcess, fine, tool0;\n    MoveL pRetreat, vTravel, z5, tool0;\n  ENDPROC\nENDMODULE\n",
        path.frame.describe(),
        robtarget(&path.approach),
        robtarget(&path.start),
        robtarget(&path.end),
        robtarget(&path.retreat),
        path.travel_speed * 1000.0,
        path.speed * 1000.0
    )
}

/// The JSON document: poses in the base frame plus whatever `extra` the caller adds (the camera
/// edge, planes, quality figures).
pub fn json(path: &Path, extra: serde_json::Value) -> String {
    let mut v = serde_json::json!({
        "frame": path.frame,
        "calibrated": path.frame == super::pose::PathFrame::RobotBase,
        "units": {"length": "m", "quaternion": "x y z w", "speed": "m/s"},
        "approach": path.approach,
        "start": path.start,
        "end": path.end,
        "retreat": path.retreat,
        "speed": path.speed,
        "travel_speed": path.travel_speed,
        "accel": path.accel,
    });
    if let (Some(obj), serde_json::Value::Object(ex)) = (v.as_object_mut(), extra) {
        obj.extend(ex);
    }
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// The program in `format`.
pub fn write(format: Format, path: &Path, extra: serde_json::Value) -> String {
    match format {
        Format::Urscript => urscript(path),
        Format::Krl => krl(path),
        Format::Rapid => rapid(path),
        Format::Json => json(path, extra),
    }
}
