//! `pointpath-stream/1`: a live depth stream (from a camera sender, a socket or standard input)
//! read frame by frame as a [`FrameSource`], and its writer.
//!
//! The format, all integers little-endian:
//!
//! ```text
//! header:  "PPSTREAM"  8 bytes (magic)
//!          u32 version = 1
//!          u32 n, then n bytes of JSON intrinsics {"width","height","fx","fy","cx","cy"}
//! frame:   "PPFR"      4 bytes (magic)
//!          u32 index
//!          f64 t_ms     (finite, milliseconds since the stream's start)
//!          u32 depth_bytes = width · height · 2
//!          u32 bodies_bytes (at most 1 MiB)
//!          depth_bytes of u16 depth, row-major, millimetres (0 = no data)
//!          bodies_bytes of JSON: an array of bodies as in session.json ([] for none)
//! end:     the end of the input at a frame boundary
//! ```
//!
//! The end of the input inside a frame, a wrong magic number, a size that does not match the
//! header, or a body with an unknown joint is an error that names the frame; the frames before
//! it were delivered and stay taught.

use super::{FrameSource, IoError};
use crate::frame::{is_joint_name, Body, Frame, Intrinsics};
use std::io::{Read, Write};
use std::path::PathBuf;

/// The stream's magic number.
pub const STREAM_MAGIC: &[u8; 8] = b"PPSTREAM";
/// Each frame's magic number.
pub const FRAME_MAGIC: &[u8; 4] = b"PPFR";
/// The format's version.
pub const STREAM_VERSION: u32 = 1;
/// The largest intrinsics header, bytes.
pub const MAX_HEADER_BYTES: u32 = 64 << 10;
/// The largest bodies block of one frame, bytes.
pub const MAX_BODIES_BYTES: u32 = 1 << 20;

/// Writes a stream: the header on creation, then one frame per call.
pub struct StreamWriter<W: Write> {
    out: W,
    k: Intrinsics,
    /// One frame's bytes, reused from frame to frame.
    buf: Vec<u8>,
}

impl<W: Write> StreamWriter<W> {
    /// Writes the header for camera `k`.
    pub fn new(mut out: W, k: Intrinsics) -> std::io::Result<Self> {
        let head = serde_json::to_vec(&k).map_err(std::io::Error::other)?;
        out.write_all(STREAM_MAGIC)?;
        out.write_all(&STREAM_VERSION.to_le_bytes())?;
        out.write_all(&(head.len() as u32).to_le_bytes())?;
        out.write_all(&head)?;
        Ok(StreamWriter {
            out,
            k,
            buf: Vec::new(),
        })
    }

    /// Writes one frame (its depth must be the header's size).
    pub fn frame(&mut self, f: &Frame) -> std::io::Result<()> {
        if f.depth.len() != self.k.len() {
            return Err(std::io::Error::other(format!(
                "frame {} has {} pixels, the stream's camera {}",
                f.index,
                f.depth.len(),
                self.k.len()
            )));
        }
        let bodies = serde_json::to_vec(&f.bodies).map_err(std::io::Error::other)?;
        let buf = &mut self.buf;
        buf.clear();
        buf.extend_from_slice(FRAME_MAGIC);
        buf.extend_from_slice(&f.index.to_le_bytes());
        buf.extend_from_slice(&f.t_ms.to_le_bytes());
        buf.extend_from_slice(&((f.depth.len() * 2) as u32).to_le_bytes());
        buf.extend_from_slice(&(bodies.len() as u32).to_le_bytes());
        for d in &f.depth {
            buf.extend_from_slice(&d.to_le_bytes());
        }
        buf.extend_from_slice(&bodies);
        self.out.write_all(buf)?;
        self.out.flush()
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Reads a stream from any byte source (a TCP connection, standard input, a file).
pub struct StreamSource<R: Read> {
    input: R,
    name: String,
    k: Intrinsics,
    frames: usize,
    /// One frame's payload, reused from frame to frame.
    raw: Vec<u8>,
}

/// Reads exactly `buf.len()` bytes; `Ok(false)` when the input ends before the first byte.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<bool> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) if got == 0 => return Ok(false),
            Ok(0) => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::UnexpectedEof,
                    format!("the input ends {got} bytes into a {}-byte field", buf.len()),
                ))
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(true)
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl<R: Read> StreamSource<R> {
    /// Reads the header from `input`; `name` says where it comes from in messages.
    pub fn new(mut input: R, name: &str) -> Result<Self, IoError> {
        let path = PathBuf::from(name);
        let err = |m: String| IoError::format(&path, m);
        let mut head = [0u8; 16];
        match read_full(&mut input, &mut head) {
            Ok(true) => {}
            Ok(false) => {
                return Err(err(
                    "the stream is empty (no pointpath-stream/1 header)".into()
                ))
            }
            Err(e) => return Err(err(format!("the stream's header is cut short: {e}"))),
        }
        if &head[..8] != STREAM_MAGIC {
            return Err(err(format!(
                "not a pointpath-stream/1 stream (magic {:?}, want \"PPSTREAM\")",
                String::from_utf8_lossy(&head[..8])
            )));
        }
        let version = u32_at(&head, 8);
        if version != STREAM_VERSION {
            return Err(err(format!(
                "stream version {version}; this program reads version 1"
            )));
        }
        let n = u32_at(&head, 12);
        if n == 0 || n > MAX_HEADER_BYTES {
            return Err(err(format!(
                "intrinsics header of {n} bytes (1 to {MAX_HEADER_BYTES})"
            )));
        }
        let mut json = vec![0u8; n as usize];
        if !read_full(&mut input, &mut json).map_err(|e| err(format!("header: {e}")))? {
            return Err(err("the stream ends inside its header".into()));
        }
        let k: Intrinsics = serde_json::from_slice(&json)
            .map_err(|e| err(format!("the intrinsics header is not valid: {e}")))?;
        k.validate().map_err(|e| err(format!("intrinsics: {e}")))?;
        Ok(StreamSource {
            input,
            name: name.to_string(),
            k,
            frames: 0,
            raw: Vec::new(),
        })
    }

    /// Frames delivered so far.
    pub fn frames(&self) -> usize {
        self.frames
    }
}

impl<R: Read> FrameSource for StreamSource<R> {
    fn intrinsics(&self) -> Intrinsics {
        self.k
    }
    fn name(&self) -> String {
        self.name.clone()
    }
    fn len_hint(&self) -> Option<usize> {
        None
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        let path = PathBuf::from(&self.name);
        let nth = self.frames;
        let err = |m: String| IoError::format(&path, format!("stream frame {nth}: {m}"));
        let mut head = [0u8; 24];
        match read_full(&mut self.input, &mut head) {
            Ok(true) => {}
            Ok(false) => return Ok(None),
            Err(e) => return Err(err(format!("cut short in its header: {e}"))),
        }
        if &head[..4] != FRAME_MAGIC {
            return Err(err(format!(
                "no frame magic (got {:?}, want \"PPFR\"): the stream is corrupt or out of step",
                String::from_utf8_lossy(&head[..4])
            )));
        }
        let index = u32_at(&head, 4);
        let t_ms = f64::from_le_bytes(head[8..16].try_into().expect("8 bytes"));
        let depth_bytes = u32_at(&head, 16);
        let bodies_bytes = u32_at(&head, 20);
        if !t_ms.is_finite() {
            return Err(err("its timestamp is not finite".into()));
        }
        if depth_bytes as usize != self.k.len() * 2 {
            return Err(err(format!(
                "{depth_bytes} depth bytes, but the header's {}×{} camera needs {}",
                self.k.width,
                self.k.height,
                self.k.len() * 2
            )));
        }
        if bodies_bytes > MAX_BODIES_BYTES {
            return Err(err(format!(
                "a bodies block of {bodies_bytes} bytes (at most {MAX_BODIES_BYTES})"
            )));
        }
        let raw = &mut self.raw;
        raw.resize(depth_bytes as usize + bodies_bytes as usize, 0);
        if !read_full(&mut self.input, raw).map_err(|e| err(format!("cut short: {e}")))? {
            return Err(err("the stream ends after the frame's header".into()));
        }
        let depth: Vec<u16> = raw[..depth_bytes as usize]
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        let bodies: Vec<Body> = if bodies_bytes == 0 {
            Vec::new()
        } else {
            serde_json::from_slice(&raw[depth_bytes as usize..])
                .map_err(|e| err(format!("its bodies are not valid JSON: {e}")))?
        };
        for b in &bodies {
            for (name, j) in &b.joints {
                if !is_joint_name(name) {
                    return Err(err(format!("unknown joint name '{name}'")));
                }
                if j.p.iter().any(|c| !c.is_finite()) {
                    return Err(err(format!("joint {name} has a non-finite position")));
                }
            }
        }
        self.frames += 1;
        Ok(Some(Frame {
            index,
            t_ms,
            width: self.k.width,
            height: self.k.height,
            depth,
            bodies,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics {
            width: 4,
            height: 3,
            fx: 3.0,
            fy: 3.0,
            cx: 2.0,
            cy: 1.5,
        }
    }

    fn frame(i: u32) -> Frame {
        Frame {
            index: i,
            t_ms: i as f64 * 33.3,
            width: 4,
            height: 3,
            depth: (0..12).map(|v| v * 100 + i as u16).collect(),
            bodies: Vec::new(),
        }
    }

    fn stream(n: u32) -> Vec<u8> {
        let mut w = StreamWriter::new(Vec::new(), k()).unwrap();
        for i in 0..n {
            w.frame(&frame(i)).unwrap();
        }
        w.into_inner()
    }

    #[test]
    fn frames_come_back_as_written() {
        let bytes = stream(3);
        let mut s = StreamSource::new(&bytes[..], "mem").unwrap();
        assert_eq!(s.intrinsics(), k());
        for i in 0..3 {
            assert_eq!(s.next_frame().unwrap().unwrap(), frame(i));
        }
        assert!(s.next_frame().unwrap().is_none());
        assert_eq!(s.frames(), 3);
    }

    #[test]
    fn bad_streams_name_the_problem() {
        let bytes = stream(2);
        // Cut inside the second frame: the first is delivered, then a clear error.
        let mut s = StreamSource::new(&bytes[..bytes.len() - 5], "mem").unwrap();
        assert!(s.next_frame().unwrap().is_some());
        let e = s.next_frame().unwrap_err().to_string();
        assert!(
            e.contains("stream frame 1") && e.contains("cut short"),
            "{e}"
        );
        // Wrong magic.
        let mut bad = bytes.clone();
        bad[0] = b'X';
        let e = StreamSource::new(&bad[..], "mem")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not a pointpath-stream/1"), "{e}");
        // An absurd size in a frame header.
        let mut bad = bytes.clone();
        let h = 16 + serde_json::to_vec(&k()).unwrap().len();
        bad[h + 16..h + 20].copy_from_slice(&u32::MAX.to_le_bytes());
        let mut s = StreamSource::new(&bad[..], "mem").unwrap();
        let e = s.next_frame().unwrap_err().to_string();
        assert!(e.contains("depth bytes"), "{e}");
        // Out of step: a frame that does not start with its magic.
        let mut bad = bytes.clone();
        bad[h] = b'Q';
        let mut s = StreamSource::new(&bad[..], "mem").unwrap();
        assert!(s
            .next_frame()
            .unwrap_err()
            .to_string()
            .contains("no frame magic"));
        // Empty and header-only inputs.
        assert!(StreamSource::new(&[][..], "mem")
            .err()
            .unwrap()
            .to_string()
            .contains("empty"));
        let mut s = StreamSource::new(&bytes[..h], "mem").unwrap();
        assert!(
            s.next_frame().unwrap().is_none(),
            "a header and no frames is an empty stream"
        );
    }
}
