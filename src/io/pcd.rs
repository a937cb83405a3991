//! Organized PCD point clouds (PCL's ascii, binary and binary_compressed encodings) in and out.

use super::{lzf, IoError};
use crate::frame::Intrinsics;
use std::path::Path;

/// PCD data encodings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Ascii,
    Binary,
    BinaryCompressed,
}

/// An organized cloud: `width × height` points in metres, row-major; invalid points are NaN.
#[derive(Clone, Debug, PartialEq)]
pub struct Cloud {
    pub width: u32,
    pub height: u32,
    pub points: Vec<[f32; 3]>,
}

#[derive(Clone, Debug)]
struct Field {
    name: String,
    size: usize,
    kind: char,
    count: usize,
}

fn field_err(path: &Path, msg: impl Into<String>) -> IoError {
    IoError::PcdField {
        path: path.to_path_buf(),
        msg: msg.into(),
    }
}

/// Reads a PCD file. Only the x, y, z fields are kept; they must be float (F4 or F8).
///
/// # Errors
/// Header lines missing or malformed, fields of an unknown type or size, no x/y/z, data shorter
/// than the header announces, or corrupt compressed data.
pub fn read(path: &Path) -> Result<Cloud, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    parse(path, &bytes)
}

fn parse(path: &Path, bytes: &[u8]) -> Result<Cloud, IoError> {
    let mut pos = 0usize;
    let mut fields: Vec<String> = Vec::new();
    let mut sizes: Vec<usize> = Vec::new();
    let mut types: Vec<char> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let (mut width, mut height, mut points) = (None, None, None);
    let encoding;
    loop {
        if pos >= bytes.len() {
            return Err(IoError::format(path, "header ends before its DATA line"));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|e| pos + e)
            .unwrap_or(bytes.len());
        let line = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| IoError::format(path, "header is not text"))?
            .trim();
        pos = (end + 1).min(bytes.len());
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_whitespace();
        let key = it.next().unwrap_or("").to_ascii_uppercase();
        let rest: Vec<&str> = it.collect();
        let num = |s: &str| -> Result<usize, IoError> {
            s.parse::<usize>()
                .map_err(|_| IoError::format(path, format!("{key}: '{s}' is not a count")))
        };
        match key.as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" => fields = rest.iter().map(|s| s.to_string()).collect(),
            "SIZE" => sizes = rest.iter().map(|s| num(s)).collect::<Result<_, _>>()?,
            "TYPE" => {
                types = rest
                    .iter()
                    .map(|s| {
                        let c = s.chars().next().unwrap_or('?').to_ascii_uppercase();
                        if s.len() == 1 {
                            Ok(c)
                        } else {
                            Err(field_err(path, format!("TYPE '{s}' is not one letter")))
                        }
                    })
                    .collect::<Result<_, _>>()?
            }
            "COUNT" => counts = rest.iter().map(|s| num(s)).collect::<Result<_, _>>()?,
            "WIDTH" => width = Some(num(rest.first().copied().unwrap_or(""))?),
            "HEIGHT" => height = Some(num(rest.first().copied().unwrap_or(""))?),
            "POINTS" => points = Some(num(rest.first().copied().unwrap_or(""))?),
            "DATA" => {
                encoding = match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary") => Encoding::Binary,
                    Some("binary_compressed") => Encoding::BinaryCompressed,
                    other => {
                        return Err(IoError::format(
                            path,
                            format!("unknown DATA encoding {other:?}"),
                        ))
                    }
                };
                break;
            }
            other => {
                return Err(IoError::format(
                    path,
                    format!("unknown header line '{other}'"),
                ))
            }
        }
    }
    if counts.is_empty() {
        counts = vec![1; fields.len()];
    }
    if fields.is_empty()
        || sizes.len() != fields.len()
        || types.len() != fields.len()
        || counts.len() != fields.len()
    {
        return Err(IoError::format(
            path,
            format!(
                "FIELDS ({}), SIZE ({}), TYPE ({}) and COUNT ({}) disagree in length",
                fields.len(),
                sizes.len(),
                types.len(),
                counts.len()
            ),
        ));
    }
    let fields: Vec<Field> = (0..fields.len())
        .map(|i| Field {
            name: fields[i].clone(),
            size: sizes[i],
            kind: types[i],
            count: counts[i],
        })
        .collect();
    for f in &fields {
        let ok = match f.kind {
            'F' => matches!(f.size, 4 | 8),
            'I' | 'U' => matches!(f.size, 1 | 2 | 4 | 8),
            _ => false,
        };
        if !ok || f.count == 0 {
            return Err(field_err(
                path,
                format!(
                    "field '{}' has TYPE {} SIZE {} COUNT {}",
                    f.name, f.kind, f.size, f.count
                ),
            ));
        }
    }
    let width = width.ok_or_else(|| IoError::format(path, "no WIDTH line"))?;
    let height = height.unwrap_or(1);
    let n = points.unwrap_or(width * height);
    if n != width * height || n == 0 {
        return Err(IoError::format(
            path,
            format!("POINTS {n} is not WIDTH×HEIGHT = {width}×{height}"),
        ));
    }
    if n > 64 << 20 {
        return Err(IoError::format(
            path,
            format!("{n} points is more than this reader accepts"),
        ));
    }
    let idx = |name: &str| -> Result<usize, IoError> {
        let i = fields.iter().position(|f| f.name == name).ok_or_else(|| {
            field_err(
                path,
                format!("no '{name}' field (fields: {})", names(&fields)),
            )
        })?;
        if fields[i].kind != 'F' || fields[i].count != 1 {
            return Err(field_err(
                path,
                format!("coordinate '{name}' must be a single float (F4 or F8)"),
            ));
        }
        Ok(i)
    };
    let xyz = [idx("x")?, idx("y")?, idx("z")?];
    let stride: usize = fields.iter().map(|f| f.size * f.count).sum();
    let offsets: Vec<usize> = fields
        .iter()
        .scan(0, |acc, f| {
            let o = *acc;
            *acc += f.size * f.count;
            Some(o)
        })
        .collect();
    let data = &bytes[pos..];
    let mut pts = vec![[f32::NAN; 3]; n];
    let read_f = |b: &[u8], size: usize| -> f32 {
        if size == 4 {
            f32::from_le_bytes([b[0], b[1], b[2], b[3]])
        } else {
            f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32
        }
    };
    match encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(data)
                .map_err(|_| IoError::format(path, "ascii data is not text"))?;
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let per_point: usize = fields.iter().map(|f| f.count).sum();
            let col: Vec<usize> = fields
                .iter()
                .scan(0, |acc, f| {
                    let o = *acc;
                    *acc += f.count;
                    Some(o)
                })
                .collect();
            for (i, p) in pts.iter_mut().enumerate() {
                let line = lines.next().ok_or_else(|| {
                    IoError::format(path, format!("data ends after {i} of {n} points"))
                })?;
                let vals: Vec<&str> = line.split_whitespace().collect();
                if vals.len() != per_point {
                    return Err(IoError::format(
                        path,
                        format!("point {i} has {} values, expected {per_point}", vals.len()),
                    ));
                }
                for (k, &fi) in xyz.iter().enumerate() {
                    let s = vals[col[fi]];
                    p[k] = if s.eq_ignore_ascii_case("nan") {
                        f32::NAN
                    } else {
                        s.parse::<f32>().map_err(|_| {
                            IoError::format(path, format!("point {i}: '{s}' is not a number"))
                        })?
                    };
                }
            }
        }
        Encoding::Binary => {
            if data.len() < n * stride {
                return Err(IoError::format(
                    path,
                    format!(
                        "binary data is {} bytes, {n} points need {}",
                        data.len(),
                        n * stride
                    ),
                ));
            }
            for (i, p) in pts.iter_mut().enumerate() {
                for (k, &fi) in xyz.iter().enumerate() {
                    let o = i * stride + offsets[fi];
                    p[k] = read_f(&data[o..], fields[fi].size);
                }
            }
        }
        Encoding::BinaryCompressed => {
            if data.len() < 8 {
                return Err(IoError::format(
                    path,
                    "binary_compressed data has no size header",
                ));
            }
            let csize = u32::from_le_bytes([data[0], data[1], data[2], data[3]]) as usize;
            let usize_ = u32::from_le_bytes([data[4], data[5], data[6], data[7]]) as usize;
            if data.len() < 8 + csize {
                return Err(IoError::format(
                    path,
                    format!(
                        "compressed data is {} bytes, header says {csize}",
                        data.len() - 8
                    ),
                ));
            }
            if usize_ != n * stride {
                return Err(IoError::format(
                    path,
                    format!("uncompressed size {usize_} is not {n} points × {stride} bytes"),
                ));
            }
            let raw = lzf::decompress(&data[8..8 + csize], usize_)
                .map_err(|m| IoError::format(path, format!("corrupt compressed data: {m}")))?;
            // Compressed PCDs store each field for all points in turn (structure of arrays).
            for (k, &fi) in xyz.iter().enumerate() {
                let base = n * offsets[fi];
                let sz = fields[fi].size;
                for (i, p) in pts.iter_mut().enumerate() {
                    p[k] = read_f(&raw[base + i * sz..], sz);
                }
            }
        }
    }
    Ok(Cloud {
        width: width as u32,
        height: height as u32,
        points: pts,
    })
}

fn names(f: &[Field]) -> String {
    f.iter()
        .map(|f| f.name.as_str())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Writes an organized x y z float cloud (atomically).
pub fn write(path: &Path, cloud: &Cloud, enc: Encoding) -> Result<(), IoError> {
    let n = cloud.points.len();
    if n != cloud.width as usize * cloud.height as usize {
        return Err(IoError::format(path, "point count is not width × height"));
    }
    let enc_name = match enc {
        Encoding::Ascii => "ascii",
        Encoding::Binary => "binary",
        Encoding::BinaryCompressed => "binary_compressed",
    };
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format (written by pointpath)\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {}\nHEIGHT {}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {enc_name}\n",
        cloud.width, cloud.height
    )
    .into_bytes();
    match enc {
        Encoding::Ascii => {
            for p in &cloud.points {
                let s = |v: f32| {
                    if v.is_nan() {
                        "nan".to_string()
                    } else {
                        format!("{v:?}")
                    }
                };
                out.extend_from_slice(format!("{} {} {}\n", s(p[0]), s(p[1]), s(p[2])).as_bytes());
            }
        }
        Encoding::Binary => {
            for p in &cloud.points {
                for v in p {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        Encoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(n * 12);
            for k in 0..3 {
                for p in &cloud.points {
                    raw.extend_from_slice(&p[k].to_le_bytes());
                }
            }
            let c = lzf::compress(&raw);
            out.extend_from_slice(&(c.len() as u32).to_le_bytes());
            out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
            out.extend_from_slice(&c);
        }
    }
    super::write_atomic(path, &out)
}

impl Cloud {
    /// Depth along the optical axis in millimetres (0 where the point is invalid or z ≤ 0).
    pub fn depth_mm(&self) -> Vec<u16> {
        self.points
            .iter()
            .map(|p| {
                let z = p[2] as f64 * 1000.0;
                if z.is_finite() && z > 0.5 && z < 65535.0 && p[0].is_finite() && p[1].is_finite() {
                    z.round() as u16
                } else {
                    0
                }
            })
            .collect()
    }

    /// Estimates pinhole intrinsics from the organized points by least squares on
    /// `u = fx·x/z + cx` and `v = fy·y/z + cy`.
    ///
    /// # Errors
    /// Fewer than 10 valid points, or points that do not spread over the image.
    pub fn estimate_intrinsics(&self) -> Result<Intrinsics, String> {
        let (mut su, mut sv) = ([0f64; 5], [0f64; 5]);
        let mut count = 0usize;
        for (i, p) in self.points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) || p[2] <= 0.0 {
                continue;
            }
            let (u, v) = (
                (i % self.width as usize) as f64,
                (i / self.width as usize) as f64,
            );
            let (a, b) = (p[0] as f64 / p[2] as f64, p[1] as f64 / p[2] as f64);
            for (s, x, y) in [(&mut su, a, u), (&mut sv, b, v)] {
                s[0] += x;
                s[1] += x * x;
                s[2] += y;
                s[3] += x * y;
                s[4] += 1.0;
            }
            count += 1;
        }
        if count < 10 {
            return Err(format!(
                "only {count} valid points, too few to estimate intrinsics"
            ));
        }
        let fit = |s: [f64; 5]| -> Option<(f64, f64)> {
            let det = s[4] * s[1] - s[0] * s[0];
            if det.abs() < 1e-12 * s[4] * s[4] {
                return None;
            }
            let f = (s[4] * s[3] - s[0] * s[2]) / det;
            let c = (s[2] - f * s[0]) / s[4];
            Some((f, c))
        };
        let (fx, cx) = fit(su).ok_or("points do not spread horizontally")?;
        let (fy, cy) = fit(sv).ok_or("points do not spread vertically")?;
        let k = Intrinsics {
            width: self.width,
            height: self.height,
            fx,
            fy,
            cx,
            cy,
        };
        k.validate()?;
        Ok(k)
    }
}
