//! What an input holds, for people (`pointpath info`): kind, frames, size, intrinsics, depth
//! range, valid share, bodies and truth; files that are no depth input are described too.

use super::{png, Input, InputOptions, IoError};
use std::fmt::Write as _;
use std::path::Path;

/// `pointpath info`: a summary of any supported input, as text. A file that is no depth input
/// (a readme beside the captures, an RGB picture) is described, not refused.
pub fn summary(path: &Path, opts: InputOptions) -> Result<String, IoError> {
    let mut s = String::new();
    if path.is_file()
        && path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        if let (w, h, png::PngKind::Other(color)) = png::probe(path)? {
            let _ = writeln!(
                s,
                "{}: PNG image, {w}×{h}, {color}: a colour/8-bit image, no depth data",
                path.display()
            );
            return Ok(s);
        }
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if path.is_file() && !matches!(ext.as_str(), "png" | "pcd" | "mcap" | "bag") {
        // Not a depth input: say what it is rather than fail (a capture folder holds readmes too).
        let bytes = crate::limits::read_capped(path, crate::limits::MAX_TEXT_BYTES)
            .map_err(|e| IoError::os(path, e))?;
        let head = &bytes[..bytes.len().min(4096)];
        let kind = if !head.contains(&0) && std::str::from_utf8(head).is_ok() {
            format!(
                "text, {} lines",
                String::from_utf8_lossy(&bytes).lines().count()
            )
        } else {
            "binary".to_string()
        };
        let _ = writeln!(s, "{}: not a depth input ({kind}, {} bytes); depth inputs are session directories, folders of 16-bit PNGs, .png, .pcd, ROS 2 .mcap and ROS 1 .bag", path.display(), bytes.len());
        return Ok(s);
    }
    let input = Input::open(path, opts.clone())?;
    let _ = writeln!(s, "{}: {}", path.display(), input.kind);
    if let Some(sensor) = &input.sensor {
        let _ = writeln!(s, "  sensor:      {sensor}");
    }
    if let Some(r) = input.recording() {
        let _ = writeln!(s, "  topics:");
        for t in &r.topics {
            let role = if t.topic == r.depth_topic {
                "  ← depth"
            } else if Some(&t.topic) == r.info_topic.as_ref() {
                "  ← intrinsics"
            } else if Some(&t.topic) == r.body_topic.as_ref() {
                "  ← skeletons"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "    {} ({}, {}): {} messages{role}",
                t.topic, t.schema, t.encoding, t.messages
            );
        }
        for n in &r.notes {
            let _ = writeln!(s, "  note:        {n}");
        }
    }
    let first = input.load(0)?;
    let _ = writeln!(s, "  frames:      {}", input.len());
    let _ = writeln!(s, "  resolution:  {}×{}", first.width, first.height);
    match &input.intrinsics {
        Some(k) => {
            let _ = writeln!(
                s,
                "  intrinsics:  fx={:.3} fy={:.3} cx={:.3} cy={:.3}{}",
                k.fx,
                k.fy,
                k.cx,
                k.cy,
                if input.kind == "pcd" && opts.intrinsics.is_none() {
                    " (estimated from the points)"
                } else {
                    ""
                }
            );
        }
        None => {
            let _ = writeln!(s, "  intrinsics:  unknown (pass --intrinsics fx,fy,cx,cy)");
        }
    }
    let unit = opts.depth_unit_mm.unwrap_or(1.0);
    if !matches!(input.kind, "session" | "pcd" | "mcap" | "rosbag") {
        let _ = writeln!(
            s,
            "  depth unit:  {unit} mm per PNG unit{}",
            if opts.depth_unit_mm.is_none() {
                " (assumed; --depth-unit to change)"
            } else {
                ""
            }
        );
    }
    let (mut lo, mut hi, mut valid, mut with_bodies) = (u16::MAX, 0u16, 0.0, 0usize);
    let n = input.len();
    for i in 0..n {
        let f = if i == 0 {
            first.clone()
        } else {
            input.load(i)?
        };
        if let Some((a, b)) = f.depth_range() {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        valid += f.valid_share();
        if !f.bodies.is_empty() {
            with_bodies += 1;
        }
    }
    if hi == 0 {
        let _ = writeln!(s, "  depth range: no valid pixel");
    } else {
        let _ = writeln!(
            s,
            "  depth range: {:.3}–{:.3} m",
            lo as f64 / 1000.0,
            hi as f64 / 1000.0
        );
    }
    let _ = writeln!(s, "  valid share: {:.1} %", 100.0 * valid / n as f64);
    let _ = writeln!(
        s,
        "  bodies:      {}",
        if with_bodies == 0 {
            "none (skeleton-free input)".to_string()
        } else {
            format!("in {with_bodies} of {n} frames")
        }
    );
    if let Some(sess) = input.session() {
        match sess.truth()? {
            Some(t) => {
                let _ = writeln!(
                    s,
                    "  truth:       {} planes, edge {:.1} mm long, {} frames",
                    t.planes.len(),
                    1000.0
                        * ((t.end[0] - t.start[0]).powi(2)
                            + (t.end[1] - t.start[1]).powi(2)
                            + (t.end[2] - t.start[2]).powi(2))
                        .sqrt(),
                    t.frames.len()
                );
            }
            None => {
                let _ = writeln!(s, "  truth:       none");
            }
        }
    }
    Ok(s)
}
