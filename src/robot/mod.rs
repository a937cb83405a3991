//! Robot output: tool poses for a fillet path, the camera→base calibration (file or Kabsch fit),
//! program writers (URScript, KUKA KRL, ABB RAPID, JSON) and the UR secondary-interface sender.

pub mod calib;
pub mod pose;
pub mod send;
pub mod writers;

pub use calib::{CalibError, Transform};
pub use pose::{Path as RobotPath, Pose};
