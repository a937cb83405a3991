//! Core data types shared by every stage: camera intrinsics, depth frames and Kinect v2 skeletons.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Pinhole intrinsics in the optical convention: x right, y down, z forward,
/// `u = fx·x/z + cx`, `v = fy·y/z + cy`; pixel centres sit at integer coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// Kinect v2 factory intrinsics of the depth camera (512×424, 70.6°×60°).
    pub const KINECT_V2: Intrinsics = Intrinsics {
        width: 512,
        height: 424,
        fx: 365.456,
        fy: 365.456,
        cx: 254.878,
        cy: 205.395,
    };

    /// A pinhole of focal length `f` pixels with the principal point at the image centre. Pixel
    /// centres sit at integer coordinates, so the centre of a `width`-pixel row is
    /// `(width − 1) / 2`.
    pub fn centred(width: u32, height: u32, f: f64) -> Intrinsics {
        Intrinsics {
            width,
            height,
            fx: f,
            fy: f,
            cx: (width as f64 - 1.0) / 2.0,
            cy: (height as f64 - 1.0) / 2.0,
        }
    }

    /// Projects a camera-frame point (metres) to a pixel (u, v). `None` behind the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        if p[2] <= 1e-9 {
            return None;
        }
        Some([
            self.fx * p[0] / p[2] + self.cx,
            self.fy * p[1] / p[2] + self.cy,
        ])
    }

    /// Back-projects pixel (u, v) at optical-axis depth `z` metres to a camera-frame point.
    pub fn deproject(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True for a zero-sized image.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks that the numbers describe a usable camera.
    pub fn validate(&self) -> Result<(), String> {
        crate::limits::check_size(self.width as u64, self.height as u64)?;
        for (name, v) in [
            ("fx", self.fx),
            ("fy", self.fy),
            ("cx", self.cx),
            ("cy", self.cy),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} is not a finite number"));
            }
        }
        if self.fx <= 0.0 || self.fy <= 0.0 || self.fx > 1e6 || self.fy > 1e6 {
            return Err(format!(
                "focal lengths must be positive and at most 10⁶ px (fx={}, fy={})",
                self.fx, self.fy
            ));
        }
        if self.cx.abs() > 1e6 || self.cy.abs() > 1e6 {
            return Err(format!(
                "principal point ({}, {}) is more than 10⁶ px from the image",
                self.cx, self.cy
            ));
        }
        Ok(())
    }
}

/// Tracking state of a skeleton joint, as the Kinect v2 SDK reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackingState {
    Tracked,
    Inferred,
    NotTracked,
}

/// One skeleton joint: position in metres in the optical camera frame, and its state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    pub p: [f64; 3],
    pub state: TrackingState,
}

/// The 25 Kinect v2 joint names, in the SDK's `JointType` order.
pub const JOINT_NAMES: [&str; 25] = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
];

/// Bones of the Kinect v2 skeleton as pairs of joint names (for drawing).
pub const BONES: [(&str, &str); 24] = [
    ("SpineBase", "SpineMid"),
    ("SpineMid", "SpineShoulder"),
    ("SpineShoulder", "Neck"),
    ("Neck", "Head"),
    ("SpineShoulder", "ShoulderLeft"),
    ("ShoulderLeft", "ElbowLeft"),
    ("ElbowLeft", "WristLeft"),
    ("WristLeft", "HandLeft"),
    ("HandLeft", "HandTipLeft"),
    ("WristLeft", "ThumbLeft"),
    ("SpineShoulder", "ShoulderRight"),
    ("ShoulderRight", "ElbowRight"),
    ("ElbowRight", "WristRight"),
    ("WristRight", "HandRight"),
    ("HandRight", "HandTipRight"),
    ("WristRight", "ThumbRight"),
    ("SpineBase", "HipLeft"),
    ("HipLeft", "KneeLeft"),
    ("KneeLeft", "AnkleLeft"),
    ("AnkleLeft", "FootLeft"),
    ("SpineBase", "HipRight"),
    ("HipRight", "KneeRight"),
    ("KneeRight", "AnkleRight"),
    ("AnkleRight", "FootRight"),
];

/// Distance between two points (any unit).
pub fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Distance of `p` from the segment `a`–`b` (any unit; a point where `a` = `b`).
pub fn segment_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let t = ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2.max(1e-18)).clamp(0.0, 1.0);
    let d = [ap[0] - ab[0] * t, ap[1] - ab[1] * t, ap[2] - ab[2] * t];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// True when `name` is one of the 25 Kinect v2 joint names.
pub fn is_joint_name(name: &str) -> bool {
    JOINT_NAMES.contains(&name)
}

/// One tracked body: an id and its joints by Kinect v2 name (sorted, so files are deterministic).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub id: u32,
    pub joints: BTreeMap<String, Joint>,
}

impl Body {
    /// The joint of that name when present and not `not_tracked`.
    pub fn tracked(&self, name: &str) -> Option<&Joint> {
        self.joints
            .get(name)
            .filter(|j| j.state != TrackingState::NotTracked)
    }
}

/// One depth frame: millimetres along the optical axis, row-major, 0 = no data.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub index: u32,
    pub t_ms: f64,
    pub width: u32,
    pub height: u32,
    pub depth: Vec<u16>,
    pub bodies: Vec<Body>,
}

impl Frame {
    /// Depth at (u, v) in millimetres (0 = no data). Caller keeps (u, v) inside the image.
    pub fn at(&self, u: u32, v: u32) -> u16 {
        self.depth[(v * self.width + u) as usize]
    }

    /// Share of pixels with a measurement, 0..1.
    pub fn valid_share(&self) -> f64 {
        if self.depth.is_empty() {
            return 0.0;
        }
        self.depth.iter().filter(|&&d| d != 0).count() as f64 / self.depth.len() as f64
    }

    /// Smallest and largest valid depth in millimetres, `None` when no pixel is valid.
    pub fn depth_range(&self) -> Option<(u16, u16)> {
        let mut it = self.depth.iter().copied().filter(|&d| d != 0);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), d| (lo.min(d), hi.max(d))))
    }
}
