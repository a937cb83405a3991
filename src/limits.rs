//! Hard limits on what an input may claim, checked before anything is allocated, so that a
//! corrupt or hostile file gives a clear error instead of a runaway allocation or render.

/// Largest image side accepted anywhere (depth PNG, PCD, session intrinsics, scene camera).
pub const MAX_SIDE: u32 = 4096;

/// Largest image accepted: [`MAX_SIDE`]² pixels.
pub const MAX_PIXELS: usize = MAX_SIDE as usize * MAX_SIDE as usize;

/// Most frames in one recording or render: one hour at 30 frames/s.
pub const MAX_FRAMES: usize = 108_000;

/// Longest scene timeline, seconds (one hour).
pub const MAX_DURATION_S: f64 = 3600.0;

/// Highest frame rate a scene may ask for.
pub const MAX_FPS: f64 = 120.0;

/// Largest text document read whole (session.json, scene TOML, edge and reference JSON,
/// calibration files), bytes.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Largest binary file read whole (a depth PNG or PCD), bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Checks an image size against the limits; the message names the problem.
pub fn check_size(width: u64, height: u64) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("image size {width}×{height} is empty"));
    }
    if width > MAX_SIDE as u64 || height > MAX_SIDE as u64 {
        return Err(format!(
            "image size {width}×{height} is larger than the {MAX_SIDE}×{MAX_SIDE} this program accepts"
        ));
    }
    Ok(())
}

/// Reads a file whole after checking its size against `max` bytes.
pub fn read_capped(path: &std::path::Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    if len > max {
        return Err(std::io::Error::other(format!(
            "file is {len} bytes, more than the {max} this program reads"
        )));
    }
    let mut out = Vec::with_capacity(len as usize);
    f.take(max + 1).read_to_end(&mut out)?;
    if out.len() as u64 > max {
        return Err(std::io::Error::other(format!(
            "file is more than the {max} bytes this program reads"
        )));
    }
    Ok(out)
}

/// Reads a text file whole (at most [`MAX_TEXT_BYTES`]); invalid UTF-8 is an error that says so.
pub fn read_text(path: &std::path::Path) -> std::io::Result<String> {
    let bytes = read_capped(path, MAX_TEXT_BYTES)?;
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not a text file (invalid UTF-8)",
        )
    })
}
