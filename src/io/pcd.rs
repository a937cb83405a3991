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
/// than the header announces, sizes beyond [`crate::limits`], or corrupt compressed data.
pub fn read(path: &Path) -> Result<Cloud, IoError> {
    let bytes = crate::limits::read_capped(path, crate::limits::MAX_FILE_BYTES)
        .map_err(|e| IoError::os(path, e))?;
    parse(path, &bytes)
}

/// Largest size of one point's record, bytes (far beyond any real PCD's fields).
const MAX_STRIDE: usize = 4096;

/// Largest decompressed `binary_compressed` payload, bytes.
const MAX_DECOMPRESSED: usize = 2 << 30;

/// Parses PCD bytes; `path` names the source in errors. Every header number is checked before
/// it sizes anything, so no input panics or allocates more than its data can fill.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Cloud, IoError> {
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
        if rest.len() > 4096 {
            return Err(IoError::format(
                path,
                format!("{key}: more than 4096 entries"),
            ));
        }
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
        if !ok || f.count == 0 || f.count > MAX_STRIDE {
            return Err(field_err(
                path,
                format!(
                    "field '{}' has TYPE {} SIZE {} COUNT {}",
                    f.name, f.kind, f.size, f.count
                ),
            ));
        }
    }
    // Sizes: every product and sum checked, the image within the limits.
    let width = width.ok_or_else(|| IoError::format(path, "no WIDTH line"))?;
    let height = height.unwrap_or(1);
    crate::limits::check_size(width as u64, height as u64)
        .map_err(|m| IoError::format(path, format!("WIDTH {width} HEIGHT {height}: {m}")))?;
    let n = width * height; // both ≤ MAX_SIDE: no overflow
    if points.is_some_and(|p| p != n) {
        return Err(IoError::format(
            path,
            format!(
                "POINTS {} is not WIDTH×HEIGHT = {width}×{height}",
                points.unwrap_or(0)
            ),
        ));
    }
    let mut offsets = Vec::with_capacity(fields.len());
    let mut stride = 0usize;
    for f in &fields {
        offsets.push(stride);
        stride = f
            .size
            .checked_mul(f.count)
            .and_then(|b| stride.checked_add(b))
            .filter(|&s| s <= MAX_STRIDE)
            .ok_or_else(|| {
                IoError::format(path, format!("a point's fields exceed {MAX_STRIDE} bytes"))
            })?;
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
    let data = &bytes[pos..];
    let need = n * stride; // ≤ MAX_PIXELS · MAX_STRIDE: fits in usize on 64-bit
    let read_f = |b: &[u8], size: usize| -> f32 {
        if size == 4 {
            f32::from_le_bytes([b[0], b[1], b[2], b[3]])
        } else {
            f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32
        }
    };
    let pts = match encoding {
        Encoding::Ascii => {
            let per_point: usize = fields.iter().map(|f| f.count).sum();
            // Every value takes at least two bytes (a digit and a separator): a header claiming
            // more points than the data can hold is refused before the points are allocated.
            if data.len() / 2 < n.saturating_mul(per_point) {
                return Err(IoError::format(
                    path,
                    format!(
                        "ascii data is {} bytes, too short for {n} points",
                        data.len()
                    ),
                ));
            }
            let text = std::str::from_utf8(data)
                .map_err(|_| IoError::format(path, "ascii data is not text"))?;
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let col: Vec<usize> = fields
                .iter()
                .scan(0, |acc, f| {
                    let o = *acc;
                    *acc += f.count;
                    Some(o)
                })
                .collect();
            let mut pts = vec![[f32::NAN; 3]; n];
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
            pts
        }
        Encoding::Binary => {
            if data.len() < need {
                return Err(IoError::format(
                    path,
                    format!(
                        "binary data is {} bytes, {n} points need {need}",
                        data.len()
                    ),
                ));
            }
            (0..n)
                .map(|i| {
                    std::array::from_fn(|k| {
                        let fi = xyz[k];
                        read_f(&data[i * stride + offsets[fi]..], fields[fi].size)
                    })
                })
                .collect()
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
            if data.len() - 8 < csize {
                return Err(IoError::format(
                    path,
                    format!(
                        "compressed data is {} bytes, header says {csize}",
                        data.len() - 8
                    ),
                ));
            }
            if usize_ != need {
                return Err(IoError::format(
                    path,
                    format!("uncompressed size {usize_} is not {n} points × {stride} bytes"),
                ));
            }
            // LZF expands at most about 132-fold (a 2-byte back reference yields ≤ 264 bytes).
            if usize_ > csize.saturating_mul(lzf::MAX_RATIO) + 64 || usize_ > MAX_DECOMPRESSED {
                return Err(IoError::format(
                    path,
                    format!("{csize} compressed bytes cannot hold {usize_} bytes of points"),
                ));
            }
            let raw = lzf::decompress(&data[8..8 + csize], usize_)
                .map_err(|m| IoError::format(path, format!("corrupt compressed data: {m}")))?;
            // Compressed PCDs store each field for all points in turn (structure of arrays).
            (0..n)
                .map(|i| {
                    std::array::from_fn(|k| {
                        let fi = xyz[k];
                        let sz = fields[fi].size;
                        read_f(&raw[n * offsets[fi] + i * sz..], sz)
                    })
                })
                .collect()
        }
    };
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
