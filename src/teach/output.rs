//! What a finished teach-in writes and sends. The robot programs, the overlay picture and the
//! JSON document are written all together or not at all, after the path has passed the safety
//! check; sending the URScript to a controller comes after, and its outcome is reported apart.

use super::run::TeachResult;
use crate::edge::json::EdgeJson;
use crate::edge::Method;
use crate::io::{IoError, Outputs};
use crate::robot::send::{send_ur, Delivery, SendError};
use crate::robot::writers::{self, Format};
use crate::robot::{check_path, PathFrame, SafetyError, Workspace};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Why the outputs were not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("the taught path fails the safety check, nothing was written: {0}")]
    Safety(#[from] SafetyError),
}

/// The files written into the output folder when a path exists.
pub const PATH_FILES: [&str; 5] = [
    "path.script",
    "path.src",
    "path.mod",
    "path.json",
    "teach_overlay.png",
];

/// The JSON document of a teach-in (DESIGN.md's keys): events, planes, the edge, the path with
/// its frame, the jog commands. `name` is the input's name.
pub fn document(r: &TeachResult, name: &str) -> serde_json::Value {
    let mut doc = serde_json::json!({
        "scene": name,
        "events": r.events,
        "planes": r.planes,
        "frames": r.frames,
        "gate": r.gate,
    });
    if let (Some(e), Some(path)) = (&r.edge, &r.path) {
        let seg = e.segment(Method::Accurate);
        doc["edge"] =
            serde_json::to_value(EdgeJson::from_result(e, Method::Accurate)).unwrap_or_default();
        doc["path"] = serde_json::json!({
            "frame": path.frame,
            "calibrated": path.frame == PathFrame::RobotBase,
            "camera": {"start": seg.start, "end": seg.end},
            "robot": {"start": path.start, "end": path.end, "approach": path.approach, "retreat": path.retreat},
        });
    }
    if let (Some(seam), Some(sp)) = (&r.seam, &r.seam_path) {
        doc["seam"] = serde_json::json!({"camera": seam, "robot": sp});
    }
    if !r.jog.is_empty() {
        doc["jog"] = serde_json::to_value(&r.jog).unwrap_or_default();
    }
    doc
}

/// Writes the programs (URScript, KRL, RAPID, JSON) and `teach_overlay.png` into `out` when a
/// path exists, and `doc` to `json` when given, all together or nothing. The path must pass
/// [`check_path`] against `ws` first. Returns the files written.
pub fn write(
    r: &TeachResult,
    doc: &serde_json::Value,
    out: &Path,
    json: Option<&Path>,
    ws: &Workspace,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut o = Outputs::new();
    let mut written = Vec::new();
    if let (Some(e), Some(path)) = (&r.edge, &r.path) {
        check_path(path, ws)?;
        let seam = r.seam.as_ref().zip(r.seam_path.as_ref());
        if let Some((_, sp)) = seam {
            crate::seam::program::check_seam(sp, ws)?;
        }
        let dir = o.stage_dir(out)?;
        let seg = e.segment(Method::Accurate);
        for f in [Format::Urscript, Format::Krl, Format::Rapid, Format::Json] {
            // A seam of several edges is one program; a single edge keeps its linear move.
            let prog = match seam {
                Some((s, sp)) => crate::seam::program::write(f, sp, s),
                None => writers::write(
                    f,
                    path,
                    serde_json::json!({"camera": {"start": seg.start, "end": seg.end}, "angle_deg": e.angle_deg}),
                ),
            };
            let name = format!("path.{}", f.extension());
            crate::io::write_atomic(&dir.join(&name), prog.as_bytes())?;
            written.push(out.join(name));
        }
        if let (Some(nf), [a, b, ..]) = (&r.normal_frame, r.planes.as_slice()) {
            let mut c = crate::viz::overlay::edge_overlay(
                nf,
                &r.planes
                    .iter()
                    .map(|p| p.region.clone())
                    .collect::<Vec<_>>(),
                Some(e),
                Method::Accurate,
                [(a.seed[0], a.seed[1]), (b.seed[0], b.seed[1])],
            );
            if let Some((s, _)) = seam {
                crate::viz::overlay::polyline(&mut c, &nf.k, &s.points());
            }
            crate::io::png::write_rgb(&dir.join("teach_overlay.png"), c.width, c.height, &c.rgb)?;
            written.push(out.join("teach_overlay.png"));
        }
    }
    if let Some(p) = json {
        let text =
            serde_json::to_string_pretty(doc).map_err(|e| IoError::format(p, e.to_string()))?;
        o.file(p, text.as_bytes())?;
        written.push(p.to_path_buf());
    }
    o.commit()?;
    Ok(written)
}

/// Sends the path's URScript program to a UR controller (HOST[:PORT]). Only a calibrated path
/// (robot base frame) that passes the safety check is sent.
pub fn send(
    r: &TeachResult,
    host: &str,
    ws: &Workspace,
    timeout: Duration,
) -> Result<Delivery, SendRefused> {
    let path = r.path.as_ref().ok_or(SendRefused::NoPath)?;
    if path.frame != PathFrame::RobotBase {
        return Err(SendRefused::NotCalibrated);
    }
    check_path(path, ws)?;
    if let Some(sp) = &r.seam_path {
        crate::seam::program::check_seam(sp, ws)?;
        return Ok(send_ur(host, &crate::seam::program::urscript(sp), timeout)?);
    }
    Ok(send_ur(host, &writers::urscript(path), timeout)?)
}

/// Why nothing (or not all) reached the robot.
#[derive(Debug, thiserror::Error)]
pub enum SendRefused {
    #[error("no path was taught, nothing to send")]
    NoPath,
    #[error("the path is in the camera frame (no --calib): it is not sent to a robot")]
    NotCalibrated,
    #[error("the path fails the safety check, not sent: {0}")]
    Safety(#[from] SafetyError),
    #[error("sending failed: {0}")]
    Send(#[from] SendError),
}

fn round3(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| (v * 1000.0).round() / 1000.0)
}

/// The teach-in as text for the terminal: rate, the gate, every event, the edge and the path
/// with its frame. Returns the text and, when no path was taught, why.
pub fn summary(r: &TeachResult, name: &str) -> (String, Option<String>) {
    use std::fmt::Write as _;
    let mut s = format!(
        "pointpath teach: {name} — {} frames, {:.1} frames/s in the teach loop\n",
        r.frames,
        r.frames as f64 / r.loop_s.max(1e-9)
    );
    if r.dropped_startup > 0 {
        let _ = writeln!(
            s,
            "live: {} frames dropped while the engine started",
            r.dropped_startup
        );
    }
    if r.dropped > 0 {
        let _ = writeln!(s, "realtime: {} late frames dropped", r.dropped);
    }
    s += match r.gate {
        super::GateMode::Skeleton => {
            "safety gate: on (input counts only while both hands are above the navel)\n"
        }
        super::GateMode::Off => {
            "safety gate: OFF (--no-skeleton): every gesture counts, wherever the hands are\n"
        }
    };
    s += "\nevents:\n";
    for e in &r.events {
        let detail = if e.detail.is_null() {
            String::new()
        } else {
            e.detail.to_string()
        };
        let gate = if e.gate.is_some() { "  [gate off]" } else { "" };
        let _ = writeln!(s, "  {:>8.1} ms  {:<12} {detail}{gate}", e.t_ms, e.kind);
    }
    let (Some(e), Some(path)) = (&r.edge, &r.path) else {
        let mut why = format!("no path was taught: {} plane(s) saved", r.planes.len());
        if r.gate == super::GateMode::Skeleton && !r.events.iter().any(|e| e.kind == "resumed") {
            why += "; the safety gate never opened (both hands must be above the navel, with the skeleton's spine and hand joints tracked)";
        }
        let _ = writeln!(s, "\n{why}");
        return (s, Some(why));
    };
    let seg = e.segment(Method::Accurate);
    let _ = writeln!(
        s,
        "\nedge ({:.1}° between the planes, {} edge points)",
        e.angle_deg,
        e.edge_points.len()
    );
    let _ = writeln!(
        s,
        "  camera frame: start {:?} end {:?} (m)",
        round3(seg.start),
        round3(seg.end)
    );
    match path.frame {
        PathFrame::RobotBase => {
            let _ = writeln!(
                s,
                "  robot frame:  start {:?} end {:?} (m), quaternion {:?}",
                round3(path.start.position),
                round3(path.end.position),
                path.start.quaternion.map(|q| (q * 1e4).round() / 1e4)
            );
        }
        PathFrame::Camera => {
            s += "  NOT CALIBRATED: the path is in the camera frame (pass --calib FILE for the robot base frame); the programs say so\n";
        }
    }
    if let Some(seam) = &r.seam {
        let kinds: Vec<&str> = seam
            .edges
            .iter()
            .map(|e| match e.kind {
                crate::seam::EdgeKind::Intersection => "intersection",
                crate::seam::EdgeKind::Outline => "outline",
            })
            .collect();
        let _ = writeln!(
            s,
            "\nseam: {} edges ({}), {}; the programs run through every corner",
            seam.edges.len(),
            kinds.join(", "),
            if seam.closed { "closed" } else { "open" }
        );
        for (i, p) in seam.points().iter().enumerate() {
            let _ = writeln!(s, "  corner {i}: {:?} (m, camera frame)", round3(*p));
        }
        for w in &seam.warnings {
            let _ = writeln!(s, "  warning: {w}");
        }
    }
    (s, None)
}
