//! The edge JSON of DESIGN.md (`pointpath edge --json`, the `edge` of `teach --json`, the input
//! of `pointpath program`) as a serde type, with the checks a file from elsewhere needs.

use super::{EdgeResult, Line, Method, Segment};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One plane of the edge JSON: `normal · p + d = 0`, unit normal, camera frame, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneJson {
    pub normal: [f64; 3],
    pub d: f64,
    #[serde(default)]
    pub pixels: usize,
    #[serde(default)]
    pub rms_m: f64,
}

/// A variant's line and end points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantJson {
    pub line: Line,
    pub start: [f64; 3],
    pub end: [f64; 3],
}

/// Both variants side by side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variants {
    pub paper: VariantJson,
    pub accurate: VariantJson,
}

/// The edge JSON document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeJson {
    pub planes: Vec<PlaneJson>,
    #[serde(default)]
    pub angle_deg: f64,
    #[serde(default)]
    pub edge_points: usize,
    #[serde(default = "accurate")]
    pub method: Method,
    pub line: Option<Line>,
    pub start: [f64; 3],
    pub end: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variants: Option<Variants>,
}

fn accurate() -> Method {
    Method::Accurate
}

fn variant(s: &Segment) -> VariantJson {
    VariantJson {
        line: s.line,
        start: s.start,
        end: s.end,
    }
}

/// Why an edge JSON cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {msg}")]
pub struct EdgeJsonError {
    pub path: String,
    pub msg: String,
}

impl EdgeJson {
    /// The document for a found edge, `m` being the variant at the top level.
    pub fn from_result(e: &EdgeResult, m: Method) -> EdgeJson {
        let s = e.segment(m);
        EdgeJson {
            planes: e
                .planes
                .iter()
                .map(|p| PlaneJson {
                    normal: p.plane.normal,
                    d: p.plane.d,
                    pixels: p.pixels,
                    rms_m: p.rms_m,
                })
                .collect(),
            angle_deg: e.angle_deg,
            edge_points: e.edge_points.len(),
            method: m,
            line: Some(s.line),
            start: s.start,
            end: s.end,
            variants: Some(Variants {
                paper: variant(&e.paper),
                accurate: variant(&e.accurate),
            }),
        }
    }

    /// Parses and checks an edge JSON: two planes with finite unit normals (within 10⁻³),
    /// finite `d`, finite start and end points at most 100 m from the camera.
    pub fn parse(path: &Path, text: &str) -> Result<EdgeJson, EdgeJsonError> {
        let err = |msg: String| EdgeJsonError {
            path: path.display().to_string(),
            msg,
        };
        let doc: EdgeJson =
            serde_json::from_str(text).map_err(|e| err(format!("not an edge JSON: {e}")))?;
        if doc.planes.len() != 2 {
            return Err(err(format!("needs two planes, has {}", doc.planes.len())));
        }
        for (i, p) in doc.planes.iter().enumerate() {
            let n = p.normal;
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if !n.iter().all(|c| c.is_finite()) || !((len - 1.0).abs() <= 1e-3) {
                return Err(err(format!(
                    "planes[{i}].normal {n:?} is not a finite unit vector"
                )));
            }
            if !(p.d.is_finite() && p.d.abs() <= 100.0) {
                return Err(err(format!(
                    "planes[{i}].d = {} is not a distance in metres",
                    p.d
                )));
            }
        }
        for (what, q) in [("start", doc.start), ("end", doc.end)] {
            if !q.iter().all(|c| c.is_finite() && c.abs() <= 100.0) {
                return Err(err(format!(
                    "'{what}' {q:?} is not a point within 100 m of the camera"
                )));
            }
        }
        Ok(doc)
    }

    /// Reads and checks an edge JSON file.
    pub fn load(path: &Path) -> Result<EdgeJson, EdgeJsonError> {
        let text = crate::limits::read_text(path).map_err(|e| EdgeJsonError {
            path: path.display().to_string(),
            msg: e.to_string(),
        })?;
        EdgeJson::parse(path, &text)
    }

    /// The two plane normals.
    pub fn normals(&self) -> [[f64; 3]; 2] {
        [self.planes[0].normal, self.planes[1].normal]
    }
}
