//! Poses (position + rotation) and the fillet tool orientation of DESIGN.md: tool z along minus
//! the bisector of the two surface normals (into the corner), x along the edge from start to end,
//! y = z × x.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A pose in metres with a unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: [f64; 3],
    pub quaternion: [f64; 4],
}

impl Pose {
    /// From a position and a rotation matrix (columns = the tool's x, y, z axes).
    pub fn from_matrix(p: [f64; 3], r: &Matrix3<f64>) -> Pose {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
        let q = if q.w < 0.0 {
            UnitQuaternion::new_unchecked(-q.into_inner())
        } else {
            q
        };
        Pose {
            position: p,
            quaternion: [q.i, q.j, q.k, q.w],
        }
    }
    /// The rotation.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        let [x, y, z, w] = self.quaternion;
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
    }
    /// Axis–angle rotation vector (UR's rx, ry, rz), radians.
    pub fn rotvec(&self) -> [f64; 3] {
        let v = self.rotation().scaled_axis();
        [v.x, v.y, v.z]
    }
    /// KUKA A, B, C in degrees: rotations about Z, then Y, then X (R = Rz(A)·Ry(B)·Rx(C)).
    pub fn kuka_abc_deg(&self) -> [f64; 3] {
        let (roll, pitch, yaw) = self.rotation().euler_angles();
        [yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees()]
    }
    /// The pose moved by `d` metres along its own z axis.
    pub fn along_tool_z(&self, d: f64) -> Pose {
        let z = self.rotation() * Vector3::z();
        Pose {
            position: [
                self.position[0] + d * z.x,
                self.position[1] + d * z.y,
                self.position[2] + d * z.z,
            ],
            quaternion: self.quaternion,
        }
    }
}

/// Which frame a path's coordinates are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathFrame {
    /// The camera's optical frame: no calibration was applied. Not for a robot.
    Camera,
    /// The robot's base frame, through a camera → base calibration.
    RobotBase,
}

impl PathFrame {
    /// For program headers and printouts.
    pub fn describe(self) -> &'static str {
        match self {
            PathFrame::Camera => "camera frame, NOT CALIBRATED: do not run on a robot",
            PathFrame::RobotBase => "robot base frame",
        }
    }
}

/// A linear glue/weld path: approach, start, end, retreat, with speeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// The frame of every pose.
    pub frame: PathFrame,
    pub approach: Pose,
    pub start: Pose,
    pub end: Pose,
    pub retreat: Pose,
    /// Process (start → end) speed, m/s.
    pub speed: f64,
    /// Approach/retreat speed, m/s.
    pub travel_speed: f64,
    /// Tool acceleration, m/s².
    pub accel: f64,
}

/// The smallest angle between the two surfaces of a fillet, degrees: below it their
/// intersection (and the tool's bisector) is not determined well enough to move a robot on.
pub const MIN_PLANE_ANGLE_DEG: f64 = 10.0;

/// Why no tool orientation exists.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PoseError {
    #[error("the edge has zero length")]
    ZeroEdge,
    #[error("the surface normals are (anti-)parallel: no corner to point into")]
    ParallelNormals,
    #[error("{what} is not a finite, non-zero vector: {v:?}")]
    BadVector { what: &'static str, v: [f64; 3] },
    #[error(
        "the surfaces are only {angle:.1}° apart, at least {min:.0}° are needed for a fillet path"
    )]
    PlanesTooClose { angle: f64, min: f64 },
}

fn unit(what: &'static str, v: [f64; 3]) -> Result<Vector3<f64>, PoseError> {
    let x = Vector3::from(v);
    if !v.iter().all(|c| c.is_finite()) || !(x.norm() > 1e-9) || !x.norm().is_finite() {
        return Err(PoseError::BadVector { what, v });
    }
    Ok(x.normalize())
}

fn finite_point(what: &'static str, v: [f64; 3]) -> Result<Vector3<f64>, PoseError> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(PoseError::BadVector { what, v });
    }
    Ok(Vector3::from(v))
}

/// Tool rotation for a fillet between surfaces with outward normals `n1`, `n2` along the edge
/// `start → end`: z = −normalize(n1 + n2), x = edge direction made perpendicular to z, y = z × x.
///
/// # Errors
/// Non-finite or zero vectors, a zero-length edge, surfaces less than
/// [`MIN_PLANE_ANGLE_DEG`] apart (as planes, either normal sign) or anti-parallel normals.
pub fn fillet_rotation(
    n1: [f64; 3],
    n2: [f64; 3],
    start: [f64; 3],
    end: [f64; 3],
) -> Result<Matrix3<f64>, PoseError> {
    let (a, b) = (unit("normal 1", n1)?, unit("normal 2", n2)?);
    let e = finite_point("end", end)? - finite_point("start", start)?;
    if !(e.norm() >= 1e-9) {
        return Err(PoseError::ZeroEdge);
    }
    let angle = a.dot(&b).abs().min(1.0).acos().to_degrees();
    if angle < MIN_PLANE_ANGLE_DEG {
        return Err(PoseError::PlanesTooClose {
            angle,
            min: MIN_PLANE_ANGLE_DEG,
        });
    }
    let bis = a + b;
    if bis.norm() < 1e-6 {
        return Err(PoseError::ParallelNormals);
    }
    let z = -bis.normalize();
    let x = e - z * e.dot(&z);
    if x.norm() < 1e-9 {
        return Err(PoseError::ParallelNormals);
    }
    let x = x.normalize();
    let y = z.cross(&x);
    Ok(Matrix3::from_columns(&[x, y, z]))
}

/// The path for an edge in `frame`: tool orientation from the normals, approach and retreat
/// `offset` metres back along the tool axis.
#[allow(clippy::too_many_arguments)]
pub fn fillet_path(
    frame: PathFrame,
    n1: [f64; 3],
    n2: [f64; 3],
    start: [f64; 3],
    end: [f64; 3],
    offset: f64,
    speed: f64,
    travel_speed: f64,
) -> Result<Path, PoseError> {
    let r = fillet_rotation(n1, n2, start, end)?;
    let s = Pose::from_matrix(start, &r);
    let e = Pose::from_matrix(end, &r);
    Ok(Path {
        frame,
        approach: s.along_tool_z(-offset),
        start: s,
        end: e,
        retreat: e.along_tool_z(-offset),
        speed,
        travel_speed,
        accel: 0.5,
    })
}

/// The path along a camera-frame edge (`start → end` between surfaces with normals `n`), put
/// into the robot base frame by `calib` when given (else it stays in the camera frame and says
/// so): the fillet orientation, `offset` metres approach and retreat, process `speed`.
pub fn edge_path(
    n: [[f64; 3]; 2],
    start: [f64; 3],
    end: [f64; 3],
    calib: Option<&super::Transform>,
    offset: f64,
    speed: f64,
) -> Result<Path, PoseError> {
    let (c, frame) = match calib {
        Some(c) => (*c, PathFrame::RobotBase),
        None => (super::Transform::identity(), PathFrame::Camera),
    };
    fillet_path(
        frame,
        c.rotate(n[0]),
        c.rotate(n[1]),
        c.apply(start),
        c.apply(end),
        offset,
        speed,
        TRAVEL_SPEED,
    )
}

/// Approach and retreat speed, m/s.
pub const TRAVEL_SPEED: f64 = 0.25;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fillet_between_floor_and_wall_points_down_into_the_corner() {
        // Floor z = 0 (normal +z), wall x = 0 (normal +x), edge along +y.
        let r = fillet_rotation(
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        )
        .unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let z = r.column(2);
        assert!((z - Vector3::new(-s, 0.0, -s)).norm() < 1e-12);
        assert!((r.column(0) - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        let p = Pose::from_matrix([0.0; 3], &r);
        let back = p.along_tool_z(-0.05);
        assert!(
            (back.position[0] - 0.05 * s).abs() < 1e-12
                && (back.position[2] - 0.05 * s).abs() < 1e-12
        );
        assert!(matches!(
            fillet_rotation([0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0; 3], [1.0, 0.0, 0.0]),
            Err(PoseError::PlanesTooClose { .. })
        ));
        // A zero normal (a corrupt edge JSON) and a non-finite end are errors, not NaN poses.
        assert!(matches!(
            fillet_rotation([0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0]),
            Err(PoseError::BadVector { .. })
        ));
        assert!(matches!(
            fillet_rotation(
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0],
                [0.0; 3],
                [f64::NAN, 1.0, 0.0]
            ),
            Err(PoseError::BadVector { .. })
        ));
        // Planes 5° apart: too close to say where they meet.
        let t = 5f64.to_radians();
        assert!(matches!(
            fillet_rotation(
                [0.0, 0.0, 1.0],
                [t.sin(), 0.0, t.cos()],
                [0.0; 3],
                [0.0, 1.0, 0.0]
            ),
            Err(PoseError::PlanesTooClose { .. })
        ));
        assert_eq!(
            fillet_rotation([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0; 3], [0.0; 3]),
            Err(PoseError::ZeroEdge)
        );
    }

    #[test]
    fn euler_and_rotvec_conventions() {
        // 90° about z: KUKA A = 90, B = C = 0; UR rotvec (0, 0, π/2).
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let p = Pose::from_matrix([0.0; 3], r.matrix());
        let abc = p.kuka_abc_deg();
        assert!((abc[0] - 90.0).abs() < 1e-9 && abc[1].abs() < 1e-9 && abc[2].abs() < 1e-9);
        let rv = p.rotvec();
        assert!((rv[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Rz(30°)·Ry(20°)·Rx(10°) gives A, B, C = 30, 20, 10.
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 20f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 10f64.to_radians());
        let abc = Pose::from_matrix([0.0; 3], r.matrix()).kuka_abc_deg();
        assert!(
            (abc[0] - 30.0).abs() < 1e-9
                && (abc[1] - 20.0).abs() < 1e-9
                && (abc[2] - 10.0).abs() < 1e-9,
            "{abc:?}"
        );
    }
}
