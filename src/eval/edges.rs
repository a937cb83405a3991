//! `pointpath eval edges REFERENCE.json`: both edge variants against a reference set in the
//! `pointpath-edge-reference/1` format (real depth frames with reference planes, edge lines and
//! edge segments; see tests/data/real/mosd_boxes_learn/README.md). Per case: the planes' normal
//! errors, the distance of the found ends from the reference line, the ends' error along the
//! line, and the overlap (intersection over union along the line) with the reference segment.

use crate::edge::{find_edge, EdgeParams, Line, Method};
use crate::frame::Intrinsics;
use crate::plane::{grow_with_retry, GrowParams, Grower};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// The format string of a reference set.
pub const REFERENCE_FORMAT: &str = "pointpath-edge-reference/1";

/// A reference plane `normal · x + d = 0` (metres, optical camera frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefPlane {
    pub normal: [f64; 3],
    pub d: f64,
}

/// One reference case: a depth frame, a seed on each surface, the reference planes, their
/// intersection line and the segment where the faces are seen to meet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    pub name: String,
    /// Depth PNG, relative to the reference file's folder.
    pub depth: String,
    pub seeds: [[i64; 2]; 2],
    pub planes: [RefPlane; 2],
    pub line: Line,
    pub start: [f64; 3],
    pub end: [f64; 3],
}

/// A reference set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    pub format: String,
    #[serde(default)]
    pub sensor: String,
    pub intrinsics: Intrinsics,
    #[serde(default = "one")]
    pub depth_unit_mm: f64,
    pub cases: Vec<Case>,
}

fn one() -> f64 {
    1.0
}

fn unit(v: [f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
        && ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-3
}

fn point(v: [f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite() && c.abs() <= 100.0)
}

impl Reference {
    /// Parses and checks a reference set; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Reference, String> {
        let at = |m: String| format!("{}: {m}", path.display());
        let r: Reference =
            serde_json::from_str(text).map_err(|e| at(format!("not an edge reference: {e}")))?;
        if r.format != REFERENCE_FORMAT {
            return Err(at(format!(
                "format is '{}', expected '{REFERENCE_FORMAT}'",
                r.format
            )));
        }
        r.intrinsics
            .validate()
            .map_err(|m| at(format!("intrinsics: {m}")))?;
        if !(r.depth_unit_mm.is_finite() && r.depth_unit_mm > 0.0 && r.depth_unit_mm <= 1000.0) {
            return Err(at(format!(
                "depth_unit_mm {} is not a unit",
                r.depth_unit_mm
            )));
        }
        if r.cases.is_empty() || r.cases.len() > 100_000 {
            return Err(at(format!("{} cases: give 1 to 100000", r.cases.len())));
        }
        let k = &r.intrinsics;
        for c in &r.cases {
            let bad = |m: &str| at(format!("case '{}': {m}", c.name));
            if c.depth.contains("..") || Path::new(&c.depth).is_absolute() {
                return Err(bad("the depth path leaves the reference's folder"));
            }
            for s in &c.seeds {
                if s[0] < 0 || s[1] < 0 || s[0] >= k.width as i64 || s[1] >= k.height as i64 {
                    return Err(bad(&format!("seed {s:?} is outside the image")));
                }
            }
            if !c
                .planes
                .iter()
                .all(|p| unit(p.normal) && p.d.is_finite() && p.d.abs() <= 100.0)
            {
                return Err(bad("a plane has no finite unit normal and distance"));
            }
            if !unit(c.line.direction) || !point(c.line.point) || !point(c.start) || !point(c.end) {
                return Err(bad("the line or the segment is not finite"));
            }
        }
        Ok(r)
    }

    /// Reads and checks a reference file.
    pub fn load(path: &Path) -> Result<Reference, String> {
        let text =
            crate::limits::read_text(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Reference::parse(path, &text)
    }
}

/// One variant's figures on one case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VariantResult {
    /// Distances of the found start and end from the reference line, mm.
    pub line_mm: [f64; 2],
    /// Errors along the line of the found ends against the reference ends (lower end against
    /// lower end, as the reference segment has no left-to-right order), mm.
    pub along_mm: [f64; 2],
    /// The same errors signed: positive where the found segment reaches beyond the reference
    /// end (too long), negative where it stops short, mm.
    pub along_signed_mm: [f64; 2],
    /// Intersection over union of the found and the reference segment along the line.
    pub overlap: f64,
}

/// One case's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseResult {
    pub name: String,
    /// Why no edge was found (the grower's or the edge finder's error), if so.
    pub error: Option<String>,
    /// Angles between the fitted and the reference normals, degrees (each plane).
    pub normal_deg: [f64; 2],
    pub paper: Option<VariantResult>,
    pub accurate: Option<VariantResult>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Distance of `p` from line `l` and its parameter along it.
fn on_line(l: &Line, p: [f64; 3]) -> (f64, f64) {
    let d = sub(p, l.point);
    let t = dot(d, l.direction);
    let perp = sub(d, l.direction.map(|c| c * t));
    (dot(perp, perp).sqrt(), t)
}

/// The figures of a found segment against a case's reference.
pub fn measure(c: &Case, start: [f64; 3], end: [f64; 3]) -> VariantResult {
    let (ds, ts) = on_line(&c.line, start);
    let (de, te) = on_line(&c.line, end);
    let (rs, re) = (on_line(&c.line, c.start).1, on_line(&c.line, c.end).1);
    let (f0, f1) = (ts.min(te), ts.max(te));
    let (r0, r1) = (rs.min(re), rs.max(re));
    let inter = (f1.min(r1) - f0.max(r0)).max(0.0);
    let union = f1.max(r1) - f0.min(r0);
    VariantResult {
        line_mm: [ds * 1000.0, de * 1000.0],
        along_mm: [(f0 - r0).abs() * 1000.0, (f1 - r1).abs() * 1000.0],
        along_signed_mm: [(r0 - f0) * 1000.0, (f1 - r1) * 1000.0],
        overlap: if union > 0.0 { inter / union } else { 0.0 },
    }
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b).abs().min(1.0).acos().to_degrees()
}

/// Runs every case of `r` (depth files under `dir`): normal frame of the single frame, both
/// regions grown from the reference seeds, the edge, both variants measured.
pub fn run(
    r: &Reference,
    dir: &Path,
    grower: Grower,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<CaseResult>, String> {
    let k = r.intrinsics;
    let cfg = crate::params::PreprocessConfig::default();
    let mut builder =
        crate::preprocess::NormalFrameBuilder::new(k, cfg, gpu).map_err(|e| e.to_string())?;
    let mut g = match (gpu, grower) {
        (Some(c), Grower::Parallel) => Some(
            crate::gpu::grow::GpuGrower::new(c.clone(), k.width, k.height)
                .map_err(|e| e.to_string())?,
        ),
        _ => None,
    };
    let gp = GrowParams::default();
    let ep = EdgeParams::default();
    let mut out = Vec::new();
    for c in &r.cases {
        crate::interrupt::check().map_err(|e| e.to_string())?;
        let p = dir.join(&c.depth);
        let img = crate::io::png::read_depth(&p, r.depth_unit_mm).map_err(|e| e.to_string())?;
        if (img.width, img.height) != (k.width, k.height) {
            return Err(format!(
                "{}: {}×{}, the reference says {}×{}",
                p.display(),
                img.width,
                img.height,
                k.width,
                k.height
            ));
        }
        let nf = builder.build(&[&img.depth]).map_err(|e| e.to_string())?;
        if let Some(g) = g.as_mut() {
            g.upload(&nf).map_err(|e| e.to_string())?;
        }
        let mut res = CaseResult {
            name: c.name.clone(),
            error: None,
            normal_deg: [f64::NAN; 2],
            paper: None,
            accurate: None,
        };
        let grown: Result<Vec<_>, _> = c
            .seeds
            .iter()
            .map(|s| grow_with_retry(&nf, (s[0], s[1]), grower, &gp, ep.retry_relax, g.as_mut()))
            .collect();
        match grown
            .map_err(|e| e.to_string())
            .and_then(|reg| find_edge(&nf, &reg[0], &reg[1], &ep).map_err(|e| e.to_string()))
        {
            Ok(e) => {
                res.normal_deg = [
                    angle_deg(e.planes[0].plane.normal, c.planes[0].normal),
                    angle_deg(e.planes[1].plane.normal, c.planes[1].normal),
                ];
                for m in [Method::Paper, Method::Accurate] {
                    let s = e.segment(m);
                    let v = Some(measure(c, s.start, s.end));
                    match m {
                        Method::Paper => res.paper = v,
                        Method::Accurate => res.accurate = v,
                    }
                }
            }
            Err(msg) => res.error = Some(msg),
        }
        out.push(res);
        progress.inc(1);
    }
    Ok(out)
}

/// Median and 90th percentile of a list (NaN when empty).
pub fn median_p90(v: &[f64]) -> [f64; 2] {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return [f64::NAN; 2];
    }
    s.sort_by(|a, b| a.total_cmp(b));
    let q = |q: f64| s[((s.len() - 1) as f64 * q).round() as usize];
    [q(0.5), q(0.9)]
}

/// One variant's summary over the cases.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub method: Method,
    pub cases: usize,
    pub found: usize,
    /// Normal error over both planes of every found case, degrees: median, p90.
    pub normal_deg: [f64; 2],
    /// Distance of the ends from the reference line, mm: median, p90.
    pub line_mm: [f64; 2],
    /// End error along the line, mm: median, p90.
    pub along_mm: [f64; 2],
    /// Median overlap with the reference segment.
    pub overlap: f64,
    /// Median signed end error (positive: too long), mm.
    pub along_signed_median_mm: f64,
}

/// Summaries of both variants.
pub fn summarize(results: &[CaseResult]) -> Vec<Summary> {
    [Method::Paper, Method::Accurate]
        .into_iter()
        .map(|m| {
            let vs: Vec<&VariantResult> = results
                .iter()
                .filter_map(|r| match m {
                    Method::Paper => r.paper.as_ref(),
                    Method::Accurate => r.accurate.as_ref(),
                })
                .collect();
            let normals: Vec<f64> = results
                .iter()
                .filter(|r| r.error.is_none())
                .flat_map(|r| r.normal_deg)
                .collect();
            let line: Vec<f64> = vs.iter().flat_map(|v| v.line_mm).collect();
            let along: Vec<f64> = vs.iter().flat_map(|v| v.along_mm).collect();
            let ov: Vec<f64> = vs.iter().map(|v| v.overlap).collect();
            let signed: Vec<f64> = vs.iter().flat_map(|v| v.along_signed_mm).collect();
            Summary {
                method: m,
                cases: results.len(),
                found: vs.len(),
                normal_deg: median_p90(&normals),
                line_mm: median_p90(&line),
                along_mm: median_p90(&along),
                overlap: median_p90(&ov)[0],
                along_signed_median_mm: median_p90(&signed)[0],
            }
        })
        .collect()
}

/// The summary table, both variants side by side, and the failed cases.
pub fn table(results: &[CaseResult]) -> String {
    let mut s = format!(
        "{:<9} {:>7} {:>17} {:>19} {:>19} {:>8} {:>12}\n",
        "method",
        "found",
        "normal ° med/p90",
        "line mm med/p90",
        "ends mm med/p90",
        "overlap",
        "ends signed"
    );
    for m in summarize(results) {
        s += &format!(
            "{:<9} {:>3}/{:<3} {:>8.2} / {:<6.2} {:>8.2} / {:<8.2} {:>8.2} / {:<8.2} {:>8.3} {:>+12.2}\n",
            format!("{:?}", m.method).to_lowercase(),
            m.found,
            m.cases,
            m.normal_deg[0],
            m.normal_deg[1],
            m.line_mm[0],
            m.line_mm[1],
            m.along_mm[0],
            m.along_mm[1],
            m.overlap,
            m.along_signed_median_mm
        );
    }
    for r in results.iter().filter(|r| r.error.is_some()) {
        s += &format!("  {}: {}\n", r.name, r.error.as_deref().unwrap_or(""));
    }
    s
}
