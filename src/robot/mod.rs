//! Robot output: tool poses for a fillet path, the camera→base calibration (file or Kabsch fit),
//! program writers (URScript, KUKA KRL, ABB RAPID, JSON), the last safety check before output,
//! and the UR secondary-interface sender.

pub mod calib;
pub mod pose;
pub mod program;
pub mod safety;
pub mod send;
pub mod writers;

pub use calib::{CalibError, Transform};
pub use pose::{Path as RobotPath, PathFrame, Pose};
pub use safety::{check_path, SafetyError, Workspace};
