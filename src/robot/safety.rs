//! The last check before anything reaches a robot: every pose of a path finite, with a unit
//! quaternion, inside the workspace box; speeds positive and within a process limit.

use super::pose::{Path, Pose};
use serde::{Deserialize, Serialize};

/// The box the tool may move in, metres, in the path's frame (the robot base frame once
/// calibrated). The default is ±2 m about the origin: the reach of a large industrial arm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace::cube(2.0)
    }
}

/// Fastest tool speed a path may ask for, m/s (a robot's process speeds are far below).
pub const MAX_SPEED: f64 = 1.0;

impl Workspace {
    /// ±`half` metres on every axis.
    pub fn cube(half: f64) -> Workspace {
        Workspace {
            min: [-half; 3],
            max: [half; 3],
        }
    }

    /// Parses `H` (±H metres) or `XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX`.
    pub fn parse(s: &str) -> Result<Workspace, String> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("'{x}' is not a number"))
            })
            .collect::<Result<_, _>>()?;
        let ws = match v.as_slice() {
            [h] => Workspace::cube(*h),
            [a, b, c, d, e, f] => Workspace {
                min: [*a, *b, *c],
                max: [*d, *e, *f],
            },
            _ => return Err("expected H or XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (metres)".into()),
        };
        if ws
            .min
            .iter()
            .chain(&ws.max)
            .any(|x| !x.is_finite() || x.abs() > 100.0)
            || (0..3).any(|i| ws.min[i] >= ws.max[i])
        {
            return Err(format!(
                "workspace {:?} to {:?} is not a box within ±100 m with min < max",
                ws.min, ws.max
            ));
        }
        Ok(ws)
    }

    /// True when `p` lies inside the box.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }
}

/// Why a path may not leave the program.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SafetyError {
    #[error("the {what} pose is not finite: position {position:?}, quaternion {quaternion:?}")]
    NonFinite {
        what: &'static str,
        position: [f64; 3],
        quaternion: [f64; 4],
    },
    #[error("the {what} pose's quaternion has length {norm}, not 1")]
    NotUnit { what: &'static str, norm: f64 },
    #[error("the {what} pose {position:?} m is outside the workspace {min:?} to {max:?} m (--workspace changes it)")]
    Outside {
        what: &'static str,
        position: [f64; 3],
        min: [f64; 3],
        max: [f64; 3],
    },
    #[error("{what} {v} m/s is not a speed in (0, {MAX_SPEED}]")]
    Speed { what: &'static str, v: f64 },
}

/// Checks one pose: finite, unit quaternion, inside `ws`.
pub fn check_pose(what: &'static str, p: &Pose, ws: &Workspace) -> Result<(), SafetyError> {
    if !p
        .position
        .iter()
        .chain(&p.quaternion)
        .all(|v| v.is_finite())
    {
        return Err(SafetyError::NonFinite {
            what,
            position: p.position,
            quaternion: p.quaternion,
        });
    }
    let norm = p.quaternion.iter().map(|q| q * q).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-6 {
        return Err(SafetyError::NotUnit { what, norm });
    }
    if !ws.contains(p.position) {
        return Err(SafetyError::Outside {
            what,
            position: p.position,
            min: ws.min,
            max: ws.max,
        });
    }
    Ok(())
}

/// Checks a path before it is written or sent.
///
/// # Errors
/// The first pose (approach, start, end, retreat) that is not finite, has no unit quaternion or
/// lies outside `ws`, or a speed or acceleration that is not positive and at most
/// [`MAX_SPEED`] (acceleration at most 10 m/s²).
pub fn check_path(p: &Path, ws: &Workspace) -> Result<(), SafetyError> {
    for (what, pose) in [
        ("approach", &p.approach),
        ("start", &p.start),
        ("end", &p.end),
        ("retreat", &p.retreat),
    ] {
        check_pose(what, pose, ws)?;
    }
    check_speeds(p.speed, p.travel_speed, p.accel)
}

/// Checks the process and travel speeds (at most [`MAX_SPEED`]) and the acceleration (at most
/// 10 m/s²): each positive and finite.
pub fn check_speeds(speed: f64, travel: f64, accel: f64) -> Result<(), SafetyError> {
    for (what, v, max) in [
        ("process speed", speed, MAX_SPEED),
        ("travel speed", travel, MAX_SPEED),
        ("acceleration", accel, 10.0),
    ] {
        if !(v > 0.0 && v <= max) {
            return Err(SafetyError::Speed { what, v });
        }
    }
    Ok(())
}
