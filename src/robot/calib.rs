//! The camera → robot-base transform: read from a calibration file (a 4×4 row-major matrix, or
//! translation + quaternion; JSON or TOML), or solved from point pairs (Kabsch/Umeyama, no scale).

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Calibration errors, naming the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    #[error("{0}: {1}")]
    File(String, String),
    #[error("need at least 4 point pairs, got {0}")]
    TooFew(usize),
    #[error(
        "the camera points are (nearly) collinear: a rotation about their line is undetermined"
    )]
    Degenerate,
}

/// A rigid transform p_base = R · p_cam + t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub r: Matrix3<f64>,
    pub t: Vector3<f64>,
}

#[derive(Deserialize, Serialize)]
#[serde(untagged)]
enum CalibFile {
    Matrix {
        matrix: Vec<f64>,
    },
    TransQuat {
        translation: [f64; 3],
        quaternion: [f64; 4],
    },
}

impl Transform {
    /// The identity (camera frame = base frame).
    pub fn identity() -> Self {
        Transform {
            r: Matrix3::identity(),
            t: Vector3::zeros(),
        }
    }

    /// Applies the transform to a point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let q = self.r * Vector3::from(p) + self.t;
        [q.x, q.y, q.z]
    }

    /// Rotates a direction.
    pub fn rotate(&self, d: [f64; 3]) -> [f64; 3] {
        let q = self.r * Vector3::from(d);
        [q.x, q.y, q.z]
    }

    /// Reads a calibration file: `{"matrix": [16 numbers, row-major]}` or
    /// `{"translation": [x, y, z], "quaternion": [x, y, z, w]}` in JSON, or the same keys in TOML.
    pub fn load(path: &Path) -> Result<Transform, CalibError> {
        let name = path.display().to_string();
        let text = crate::limits::read_text(path)
            .map_err(|e| CalibError::File(name.clone(), e.to_string()))?;
        let is_toml = path.extension().is_some_and(|e| e == "toml");
        Transform::parse(&name, &text, is_toml)
    }

    /// Parses calibration text (JSON, or TOML when `is_toml`); `name` names it in errors.
    pub fn parse(name: &str, text: &str, is_toml: bool) -> Result<Transform, CalibError> {
        let name = name.to_string();
        let doc: CalibFile = if is_toml {
            toml::from_str(text).map_err(|e| {
                CalibError::File(name.clone(), format!("not a calibration TOML: {e}"))
            })?
        } else {
            serde_json::from_str(text).map_err(|e| {
                CalibError::File(name.clone(), format!("not a calibration JSON: {e}"))
            })?
        };
        let tr = match doc {
            CalibFile::Matrix { matrix } => {
                if matrix.len() != 16 || matrix.iter().any(|v| !v.is_finite() || v.abs() > 1000.0) {
                    return Err(CalibError::File(
                        name,
                        format!(
                            "matrix needs 16 finite numbers (metres, within ±1000), got {}",
                            matrix.len()
                        ),
                    ));
                }
                let m = Matrix4::from_row_slice(&matrix);
                let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
                if (r.transpose() * r - Matrix3::identity()).norm() > 1e-4
                    || (r.determinant() - 1.0).abs() > 1e-4
                {
                    return Err(CalibError::File(
                        name,
                        "the matrix's rotation part is not a rotation".into(),
                    ));
                }
                if (m.row(3) - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).norm() > 1e-9 {
                    return Err(CalibError::File(
                        name,
                        "the matrix's last row must be 0 0 0 1".into(),
                    ));
                }
                Transform {
                    r,
                    t: Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
                }
            }
            CalibFile::TransQuat {
                translation,
                quaternion: [x, y, z, w],
            } => {
                let q = Quaternion::new(w, x, y, z);
                if !(q.norm() > 1e-9)
                    || !q.norm().is_finite()
                    || translation
                        .iter()
                        .any(|v| !v.is_finite() || v.abs() > 1000.0)
                {
                    return Err(CalibError::File(
                        name,
                        "quaternion is zero or values are not finite".into(),
                    ));
                }
                Transform {
                    r: UnitQuaternion::from_quaternion(q)
                        .to_rotation_matrix()
                        .into_inner(),
                    t: Vector3::from(translation),
                }
            }
        };
        Ok(tr)
    }

    /// The transform as `{"matrix": [...]}` JSON (row-major), for `pointpath calibrate --out`.
    pub fn to_json(&self) -> String {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m[(0, 3)] = self.t.x;
        m[(1, 3)] = self.t.y;
        m[(2, 3)] = self.t.z;
        let v: Vec<f64> = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .collect();
        serde_json::to_string_pretty(&CalibFile::Matrix { matrix: v }).unwrap_or_default()
    }
}

/// Solves the rigid transform mapping `cam[i]` to `base[i]` in the least-squares sense
/// (Kabsch/Umeyama without scale, reflection-corrected). Returns it and the RMS residual (m).
pub fn solve(cam: &[[f64; 3]], base: &[[f64; 3]]) -> Result<(Transform, f64), CalibError> {
    let n = cam.len().min(base.len());
    if n < 4 {
        return Err(CalibError::TooFew(n));
    }
    let ca = cam[..n]
        .iter()
        .fold(Vector3::zeros(), |s, p| s + Vector3::from(*p))
        / n as f64;
    let cb = base[..n]
        .iter()
        .fold(Vector3::zeros(), |s, p| s + Vector3::from(*p))
        / n as f64;
    let mut h = Matrix3::zeros();
    let mut spread = Matrix3::zeros();
    for i in 0..n {
        let a = Vector3::from(cam[i]) - ca;
        let b = Vector3::from(base[i]) - cb;
        h += a * b.transpose();
        spread += a * a.transpose();
    }
    // Collinear (or coincident) camera points leave a rotation about their line free.
    let sv = spread.svd(false, false).singular_values;
    let mut s = [sv[0], sv[1], sv[2]];
    s.sort_by(|a, b| b.total_cmp(a));
    if !(s[0] > 1e-12) || s[1] < 1e-6 * s[0] {
        return Err(CalibError::Degenerate);
    }
    let svd = h.svd(true, true);
    let (u, vt) = (
        svd.u.ok_or(CalibError::Degenerate)?,
        svd.v_t.ok_or(CalibError::Degenerate)?,
    );
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let t = cb - r * ca;
    let tr = Transform { r, t };
    let rms = (cam[..n]
        .iter()
        .zip(&base[..n])
        .map(|(a, b)| (Vector3::from(tr.apply(*a)) - Vector3::from(*b)).norm_squared())
        .sum::<f64>()
        / n as f64)
        .sqrt();
    Ok((tr, rms))
}

/// Reads point pairs from CSV: `cam_x,cam_y,cam_z,base_x,base_y,base_z` per line (metres);
/// blank lines and `#` comments are skipped anywhere, and one header line before the first pair.
pub fn read_pairs(path: &Path) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>), CalibError> {
    let name = path.display().to_string();
    let text = crate::limits::read_text(path)
        .map_err(|e| CalibError::File(name.clone(), e.to_string()))?;
    parse_pairs(&name, &text)
}

/// Parses the point-pair CSV text of [`read_pairs`]; `name` names it in errors.
pub fn parse_pairs(name: &str, text: &str) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>), CalibError> {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut header_seen = false;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Vec<Option<f64>> = fields.iter().map(|s| s.parse::<f64>().ok()).collect();
        if parsed.iter().all(|v| v.is_none()) && a.is_empty() && !header_seen {
            header_seen = true; // the column names
            continue;
        }
        let err =
            |msg: String| CalibError::File(name.to_string(), format!("line {}: {msg}", ln + 1));
        if fields.len() != 6 {
            return Err(err(format!(
                "expected 6 comma-separated numbers, got {} fields",
                fields.len()
            )));
        }
        let mut v = [0.0; 6];
        for (k, (f, p)) in fields.iter().zip(&parsed).enumerate() {
            match p {
                Some(x) if x.is_finite() => v[k] = *x,
                Some(_) => {
                    return Err(err(format!(
                        "value {} ('{f}') is not a finite number",
                        k + 1
                    )))
                }
                None => return Err(err(format!("value {} ('{f}') is not a number", k + 1))),
            }
        }
        if v.iter().any(|x| x.abs() > 1000.0) {
            return Err(err(
                "a coordinate beyond 1000 m: the pairs are in metres".into()
            ));
        }
        a.push([v[0], v[1], v[2]]);
        b.push([v[3], v[4], v[5]]);
    }
    Ok((a, b))
}
