//! The session recording directory (DESIGN.md): `session.json`, `depth/NNNNNN.png`, optional `truth.json`.

use super::{png, IoError};
use crate::frame::{is_joint_name, Body, Frame, Intrinsics};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` string every session.json carries.
pub const SESSION_FORMAT: &str = "pointpath-session/1";

/// One frame's entry in session.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameEntry {
    pub index: u32,
    pub t_ms: f64,
    /// Depth PNG path relative to the session directory.
    pub depth: String,
    #[serde(default)]
    pub bodies: Vec<Body>,
}

/// session.json as a document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionDoc {
    pub format: String,
    pub sensor: String,
    pub intrinsics: Intrinsics,
    pub frames: Vec<FrameEntry>,
}

/// A plane of the ground truth: `normal · p + d = 0`, unit normal, camera frame, metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthPlane {
    pub normal: [f64; 3],
    pub d: f64,
    /// Which face it is, for people.
    #[serde(default)]
    pub name: String,
}

/// Ground truth of one hand in one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthHand {
    /// `left` or `right`.
    pub side: String,
    /// True fingertip (tip of the most extended finger; the index finger when pointing) in pixels.
    pub tip_px: [f64; 2],
    /// The same fingertip in metres, camera frame.
    pub tip: [f64; 3],
    /// `fist`, `point`, `pistol`, `rock` or `open`.
    pub gesture: String,
    /// Number of extended fingers of that gesture (0, 1, 2, 3, 5).
    #[serde(default)]
    pub fingers: u32,
    /// Palm centre in metres, camera frame.
    #[serde(default)]
    pub palm: [f64; 3],
    /// True when the hand is raised above the navel (input counts).
    #[serde(default)]
    pub raised: bool,
    /// True when the fingertip is not hidden from the camera by other geometry.
    #[serde(default)]
    pub tip_visible: bool,
    /// True when the camera sees the hand at its palm centre (not hidden behind an object or
    /// the body); recordings from before this field count as seen.
    #[serde(default = "seen")]
    pub hand_visible: bool,
}

fn seen() -> bool {
    true
}

/// Ground truth of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthFrame {
    pub index: u32,
    pub hands: Vec<TruthHand>,
}

/// truth.json as written by the scene renderer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The two faces the operator points at, in the order they are taught.
    pub planes: Vec<TruthPlane>,
    /// True corner points of the edge between them (the paper's Table 1 points).
    pub start: [f64; 3],
    pub end: [f64; 3],
    pub frames: Vec<TruthFrame>,
    /// The true seam, for scenes that teach three or more faces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seam: Option<TruthSeam>,
}

/// The true seam of a seam scene: its corners in teaching order (a closed seam's last corner
/// repeats its first) and the kind of each edge (`intersection` or `outline`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthSeam {
    pub corners: Vec<[f64; 3]>,
    pub kinds: Vec<crate::seam::EdgeKind>,
    pub closed: bool,
}

/// An opened session: its document and where it lives.
#[derive(Clone, Debug)]
pub struct Session {
    pub dir: PathBuf,
    pub doc: SessionDoc,
}

impl Session {
    /// Opens `dir/session.json` and checks it: format string, intrinsics, joint names, frame files
    /// named inside the directory.
    pub fn open(dir: &Path) -> Result<Session, IoError> {
        let path = dir.join("session.json");
        let text = crate::limits::read_text(&path).map_err(|e| IoError::os(&path, e))?;
        let s = Session::parse(dir, &text)?;
        // The first frame's header must match the intrinsics before anything is sized by them.
        let first = dir.join(&s.doc.frames[0].depth);
        let (w, h, _) = png::probe(&first)?;
        let k = &s.doc.intrinsics;
        if (w, h) != (k.width, k.height) {
            return Err(IoError::WrongSize {
                path: first,
                got_w: w,
                got_h: h,
                want_w: k.width,
                want_h: k.height,
            });
        }
        Ok(s)
    }

    /// Parses and checks session.json text of the session at `dir` (no file is opened): format
    /// string, intrinsics, at least one frame and at most [`crate::limits::MAX_FRAMES`], frame
    /// files named inside the directory, finite times and joint positions, known joint names.
    pub fn parse(dir: &Path, text: &str) -> Result<Session, IoError> {
        let path = dir.join("session.json");
        let doc: SessionDoc = serde_json::from_str(text)
            .map_err(|e| IoError::format(&path, format!("not a valid session.json: {e}")))?;
        if doc.format != SESSION_FORMAT {
            return Err(IoError::format(
                &path,
                format!("format is '{}', expected '{SESSION_FORMAT}'", doc.format),
            ));
        }
        doc.intrinsics
            .validate()
            .map_err(|m| IoError::format(&path, format!("intrinsics: {m}")))?;
        if doc.frames.is_empty() {
            return Err(IoError::format(&path, "the session lists no frames"));
        }
        if doc.frames.len() > crate::limits::MAX_FRAMES {
            return Err(IoError::format(
                &path,
                format!(
                    "{} frames, more than the {} this program reads",
                    doc.frames.len(),
                    crate::limits::MAX_FRAMES
                ),
            ));
        }
        for f in &doc.frames {
            if f.depth.contains("..") || Path::new(&f.depth).is_absolute() {
                return Err(IoError::format(
                    &path,
                    format!(
                        "frame {}: depth path '{}' leaves the session directory",
                        f.index, f.depth
                    ),
                ));
            }
            if !f.t_ms.is_finite() {
                return Err(IoError::format(
                    &path,
                    format!("frame {}: t_ms is not finite", f.index),
                ));
            }
            for b in &f.bodies {
                for (name, j) in &b.joints {
                    if !is_joint_name(name) {
                        return Err(IoError::UnknownJoint {
                            path: path.clone(),
                            name: name.clone(),
                        });
                    }
                    if j.p.iter().any(|c| !c.is_finite()) {
                        return Err(IoError::format(
                            &path,
                            format!("frame {}: joint {name} has a non-finite position", f.index),
                        ));
                    }
                }
            }
        }
        Ok(Session {
            dir: dir.to_path_buf(),
            doc,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.doc.frames.len()
    }

    /// True when the session has no frames.
    pub fn is_empty(&self) -> bool {
        self.doc.frames.is_empty()
    }

    /// Loads frame `i` (position in the list, not its `index` field) with its depth image.
    pub fn load(&self, i: usize) -> Result<Frame, IoError> {
        let entry = self.doc.frames.get(i).ok_or_else(|| {
            IoError::format(
                &self.dir,
                format!("frame {i} requested, session has {}", self.len()),
            )
        })?;
        let path = self.dir.join(&entry.depth);
        let img = png::read_depth(&path, 1.0)?;
        let k = &self.doc.intrinsics;
        if img.width != k.width || img.height != k.height {
            return Err(IoError::WrongSize {
                path,
                got_w: img.width,
                got_h: img.height,
                want_w: k.width,
                want_h: k.height,
            });
        }
        Ok(Frame {
            index: entry.index,
            t_ms: entry.t_ms,
            width: img.width,
            height: img.height,
            depth: img.depth,
            bodies: entry.bodies.clone(),
        })
    }

    /// Reads `truth.json` when the session has one.
    pub fn truth(&self) -> Result<Option<Truth>, IoError> {
        let path = self.dir.join("truth.json");
        if !path.exists() {
            return Ok(None);
        }
        let text = crate::limits::read_text(&path).map_err(|e| IoError::os(&path, e))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| IoError::format(&path, format!("not a valid truth.json: {e}")))
    }
}

/// Writes a session into `<dir>.partial` and moves it to `dir` on [`SessionWriter::finish`]; dropped
/// unfinished (an error on the way), it removes the partial directory, so no half session is left.
pub struct SessionWriter {
    dir: PathBuf,
    tmp: PathBuf,
    doc: SessionDoc,
    finished: bool,
}

impl SessionWriter {
    /// Starts a session at `dir`. An existing `dir` is replaced only when it is empty or holds a
    /// session (a `session.json`); anything else is refused.
    pub fn create(dir: &Path, sensor: &str, intrinsics: Intrinsics) -> Result<Self, IoError> {
        intrinsics
            .validate()
            .map_err(|m| IoError::format(dir, format!("intrinsics: {m}")))?;
        if dir.exists() {
            let is_session = dir.join("session.json").exists();
            let is_empty = std::fs::read_dir(dir)
                .map(|mut r| r.next().is_none())
                .unwrap_or(false);
            if !(is_session || is_empty) {
                return Err(IoError::Overwrite {
                    path: dir.to_path_buf(),
                    msg: "it exists and is not a session directory".into(),
                });
            }
        }
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or("session".into());
        let tmp = dir.with_file_name(format!(".{name}.partial"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| IoError::os(&tmp, e))?;
        }
        std::fs::create_dir_all(tmp.join("depth")).map_err(|e| IoError::os(&tmp, e))?;
        Ok(SessionWriter {
            dir: dir.to_path_buf(),
            tmp,
            doc: SessionDoc {
                format: SESSION_FORMAT.into(),
                sensor: sensor.into(),
                intrinsics,
                frames: Vec::new(),
            },
            finished: false,
        })
    }

    /// The directory files are written to until `finish` (for extra files such as previews).
    pub fn staging_dir(&self) -> &Path {
        &self.tmp
    }

    /// Adds one frame: its depth PNG is written now, its entry at `finish`.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), IoError> {
        let k = &self.doc.intrinsics;
        let rel = format!("depth/{:06}.png", self.doc.frames.len());
        let path = self.tmp.join(&rel);
        if frame.width != k.width || frame.height != k.height {
            return Err(IoError::WrongSize {
                path,
                got_w: frame.width,
                got_h: frame.height,
                want_w: k.width,
                want_h: k.height,
            });
        }
        png::write_depth(&path, frame.width, frame.height, &frame.depth)?;
        self.doc.frames.push(FrameEntry {
            index: frame.index,
            t_ms: frame.t_ms,
            depth: rel,
            bodies: frame.bodies.clone(),
        });
        Ok(())
    }

    /// Writes `truth.json`.
    pub fn write_truth(&mut self, truth: &Truth) -> Result<(), IoError> {
        let path = self.tmp.join("truth.json");
        let text = serde_json::to_string_pretty(truth)
            .map_err(|e| IoError::format(&path, e.to_string()))?;
        super::write_atomic(&path, text.as_bytes())
    }

    /// Writes session.json and moves the finished session into place.
    pub fn finish(mut self) -> Result<PathBuf, IoError> {
        let path = self.tmp.join("session.json");
        let text = serde_json::to_string_pretty(&self.doc)
            .map_err(|e| IoError::format(&path, e.to_string()))?;
        super::write_atomic(&path, text.as_bytes())?;
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir).map_err(|e| IoError::os(&self.dir, e))?;
        }
        std::fs::rename(&self.tmp, &self.dir).map_err(|e| IoError::os(&self.dir, e))?;
        self.finished = true;
        Ok(self.dir.clone())
    }
}

impl Drop for SessionWriter {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
