//! `pointpath program`'s library side: an edge (from an edge JSON) to a checked robot program in
//! one of the four formats, in the robot base frame when a calibration is given.

use super::pose::{edge_path, Path, PathFrame, PoseError};
use super::safety::{check_path, SafetyError, Workspace, MAX_SPEED};
use super::writers::{self, Format};
use super::Transform;
use crate::edge::json::EdgeJson;

/// Why no program was made.
#[derive(Debug, thiserror::Error)]
pub enum ProgramError {
    #[error("the approach distance {0} m must be 0 to 1 m")]
    Offset(f64),
    #[error("the process speed {0} m/s must be above 0 and at most {MAX_SPEED} m/s")]
    Speed(f64),
    #[error(transparent)]
    Pose(#[from] PoseError),
    #[error(transparent)]
    Safety(#[from] SafetyError),
}

/// A program and the path it moves along.
#[derive(Clone, Debug)]
pub struct Program {
    pub path: Path,
    pub text: String,
}

/// The program for `edge`: tool poses by the fillet rule, `offset` metres approach and retreat,
/// process `speed`, through `calib` when given, checked against `ws` before it is written.
pub fn from_edge(
    edge: &EdgeJson,
    calib: Option<&Transform>,
    format: Format,
    offset: f64,
    speed: f64,
    ws: &Workspace,
) -> Result<Program, ProgramError> {
    if !(0.0..1.0).contains(&offset) {
        return Err(ProgramError::Offset(offset));
    }
    if !(speed > 0.0 && speed <= MAX_SPEED) {
        return Err(ProgramError::Speed(speed));
    }
    let path = edge_path(edge.normals(), edge.start, edge.end, calib, offset, speed)?;
    check_path(&path, ws)?;
    let extra = serde_json::json!({"camera": {"start": edge.start, "end": edge.end, "planes": edge.planes}});
    Ok(Program {
        text: writers::write(format, &path, extra),
        path,
    })
}

impl Program {
    /// True when the program is in the robot base frame.
    pub fn calibrated(&self) -> bool {
        self.path.frame == PathFrame::RobotBase
    }
}
