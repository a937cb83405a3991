//! 16-bit grayscale depth PNGs: read with a unit conversion to millimetres, write in millimetres.

use super::IoError;
use std::path::Path;

/// Depth units per millimetre of common sources: Kinect/PCL files are in mm, the TUM RGB-D
/// benchmark stores 5000 units per metre (0.2 mm), the RealSense SR305 0.125 mm.
pub const TUM_UNIT_MM: f64 = 0.2;

/// A decoded depth image in millimetres (0 = no data).
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    pub width: u32,
    pub height: u32,
    pub depth: Vec<u16>,
}

/// What a PNG file holds, for `pointpath info`.
#[derive(Clone, Debug, PartialEq)]
pub enum PngKind {
    /// 16-bit single channel: a depth image.
    Depth16,
    /// Anything else (8-bit grey, RGB, …), with the colour type's name.
    Other(String),
}

/// Decoding limits: images above [`crate::limits::MAX_SIDE`] on a side are refused from their
/// header, before any pixel memory is allocated.
fn limits() -> image::Limits {
    let mut l = image::Limits::default();
    l.max_image_width = Some(crate::limits::MAX_SIDE);
    l.max_image_height = Some(crate::limits::MAX_SIDE);
    l.max_alloc = Some(crate::limits::MAX_PIXELS as u64 * 8);
    l
}

/// Reads the PNG header only and says what it holds.
pub fn probe(path: &Path) -> Result<(u32, u32, PngKind), IoError> {
    let f = std::fs::File::open(path).map_err(|e| IoError::os(path, e))?;
    let reader =
        image::ImageReader::with_format(std::io::BufReader::new(f), image::ImageFormat::Png);
    let dec = reader.into_decoder().map_err(|e| png_err(path, e))?;
    use image::ImageDecoder;
    let (w, h) = dec.dimensions();
    let kind = match dec.color_type() {
        image::ColorType::L16 => PngKind::Depth16,
        other => PngKind::Other(format!("{other:?}")),
    };
    Ok((w, h, kind))
}

fn png_err(path: &Path, e: image::ImageError) -> IoError {
    IoError::Png {
        path: path.to_path_buf(),
        msg: e.to_string(),
    }
}

/// Reads a 16-bit grayscale PNG whose values are in units of `unit_mm` millimetres and converts
/// them to whole millimetres (rounded; 0 stays 0, values beyond 65535 mm become 0).
///
/// # Errors
/// Missing, corrupt or truncated files, and images that are not 16-bit single-channel.
pub fn read_depth(path: &Path, unit_mm: f64) -> Result<DepthImage, IoError> {
    let bytes = crate::limits::read_capped(path, crate::limits::MAX_FILE_BYTES)
        .map_err(|e| IoError::os(path, e))?;
    decode_depth(path, &bytes, unit_mm)
}

/// Decodes 16-bit grayscale PNG bytes in units of `unit_mm` millimetres to whole millimetres;
/// `path` names the source in errors. Never panics, whatever the bytes.
///
/// # Errors
/// Bytes that are not a PNG, a truncated or corrupt stream, an image larger than
/// [`crate::limits::MAX_SIDE`] on a side, and images that are not 16-bit single-channel.
pub fn decode_depth(path: &Path, bytes: &[u8], unit_mm: f64) -> Result<DepthImage, IoError> {
    if !(unit_mm.is_finite() && unit_mm > 0.0) {
        return Err(IoError::format(
            path,
            format!("depth unit {unit_mm} mm is not a positive number"),
        ));
    }
    let mut reader =
        image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png);
    reader.limits(limits());
    let img = reader.decode().map_err(|e| png_err(path, e))?;
    let (w, h) = (img.width(), img.height());
    let raw = match img {
        image::DynamicImage::ImageLuma16(buf) => buf.into_raw(),
        other => {
            return Err(IoError::format(
                path,
                format!(
                    "expected a 16-bit grayscale depth PNG, found {:?}",
                    other.color()
                ),
            ))
        }
    };
    let depth = if unit_mm == 1.0 {
        raw
    } else {
        raw.iter()
            .map(|&d| {
                let mm = (d as f64 * unit_mm).round();
                if mm > 65535.0 {
                    0
                } else {
                    mm as u16
                }
            })
            .collect()
    };
    Ok(DepthImage {
        width: w,
        height: h,
        depth,
    })
}

/// Encodes a depth image in millimetres as 16-bit grayscale PNG bytes.
pub fn encode_depth(width: u32, height: u32, depth: &[u16]) -> Result<Vec<u8>, String> {
    if depth.len() != width as usize * height as usize {
        return Err(format!(
            "{} samples for a {width}×{height} image",
            depth.len()
        ));
    }
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Paeth,
    );
    // The encoder takes 16-bit samples in native byte order and writes them big-endian.
    let bytes: &[u8] = bytemuck::cast_slice(depth);
    use image::ImageEncoder;
    enc.write_image(bytes, width, height, image::ExtendedColorType::L16)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Writes a depth image in millimetres as a 16-bit grayscale PNG (atomically).
pub fn write_depth(path: &Path, width: u32, height: u32, depth: &[u16]) -> Result<(), IoError> {
    let bytes = encode_depth(width, height, depth).map_err(|m| IoError::format(path, m))?;
    super::write_atomic(path, &bytes)
}

/// Encodes an 8-bit RGB image as PNG bytes.
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    use image::ImageEncoder;
    enc.write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Writes an 8-bit RGB image (for previews and overlays), atomically.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), IoError> {
    let out = encode_rgb(width, height, rgb).map_err(|m| IoError::format(path, m))?;
    super::write_atomic(path, &out)
}
