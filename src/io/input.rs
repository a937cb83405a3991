//! One way to open every supported input: a session directory, a folder of depth PNGs, a PNG, a
//! PCD, a ROS 2 MCAP recording, a ROS 1 bag.

use super::{pcd, png, IoError, Session};
use crate::frame::{Frame, Intrinsics};
use std::path::{Path, PathBuf};

/// How to read inputs that do not describe themselves.
#[derive(Clone, Debug, Default)]
pub struct InputOptions {
    /// `fx, fy, cx, cy` for PNG inputs (sessions and PCDs carry their own).
    pub intrinsics: Option<[f64; 4]>,
    /// Millimetres per PNG depth unit (1 for Kinect/PCL, 0.2 for TUM, 0.125 for the SR305).
    pub depth_unit_mm: Option<f64>,
    /// The depth topic of a ROS recording (`--topic`; needed when it has several).
    pub topic: Option<String>,
}

#[derive(Clone, Debug)]
enum Source {
    Session(Session),
    Pngs(Vec<PathBuf>),
    Pcd(pcd::Cloud),
    Ros(std::sync::Arc<super::ros::Recording>),
}

/// An opened input: a sequence of frames with (maybe) known intrinsics.
#[derive(Clone, Debug)]
pub struct Input {
    pub path: PathBuf,
    /// What kind of input this is, for people (`session`, `png`, `png folder`, `pcd`).
    pub kind: &'static str,
    /// Camera intrinsics when known (always for sessions and PCDs).
    pub intrinsics: Option<Intrinsics>,
    /// Sensor name when known.
    pub sensor: Option<String>,
    unit_mm: f64,
    source: Source,
}

fn numeric_key(p: &Path) -> (u64, String) {
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    (stem.parse::<u64>().unwrap_or(u64::MAX), stem)
}

impl Input {
    /// Opens `path`, deciding by what it is.
    ///
    /// # Errors
    /// A missing path, an unsupported file type, a folder without depth images, and every format
    /// error of the readers.
    pub fn open(path: &Path, opts: InputOptions) -> Result<Input, IoError> {
        let unit_mm = opts.depth_unit_mm.unwrap_or(1.0);
        if !(unit_mm.is_finite() && unit_mm > 0.0 && unit_mm <= 1000.0) {
            return Err(IoError::format(
                path,
                format!(
                    "--depth-unit {unit_mm}: millimetres per unit must be above 0 and at most 1000"
                ),
            ));
        }
        if let Some([fx, fy, cx, cy]) = opts.intrinsics {
            Intrinsics {
                width: 1,
                height: 1,
                fx,
                fy,
                cx,
                cy,
            }
            .validate()
            .map_err(|m| IoError::format(path, format!("--intrinsics: {m}")))?;
        }
        let md = std::fs::metadata(path).map_err(|e| IoError::os(path, e))?;
        if md.is_dir() {
            if path.join("session.json").exists() {
                let s = Session::open(path)?;
                return Ok(Input {
                    path: path.into(),
                    kind: "session",
                    intrinsics: Some(s.doc.intrinsics),
                    sensor: Some(s.doc.sensor.clone()),
                    unit_mm: 1.0,
                    source: Source::Session(s),
                });
            }
            let mut pngs = Vec::new();
            for e in std::fs::read_dir(path).map_err(|e| IoError::os(path, e))? {
                let p = e.map_err(|e| IoError::os(path, e))?.path();
                if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png"))
                    && matches!(png::probe(&p), Ok((_, _, png::PngKind::Depth16)))
                {
                    pngs.push(p);
                }
            }
            if pngs.is_empty() {
                return Err(IoError::format(
                    path,
                    "folder holds no session.json and no 16-bit depth PNG",
                ));
            }
            pngs.sort_by_key(|p| numeric_key(p));
            let first = png::read_depth(&pngs[0], unit_mm)?;
            return Ok(Input {
                path: path.into(),
                kind: "png folder",
                intrinsics: Self::png_intrinsics(opts, first.width, first.height),
                sensor: None,
                unit_mm,
                source: Source::Pngs(pngs),
            });
        }
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "mcap" | "bag" => {
                let (r, kind, ros) = if ext == "mcap" {
                    (super::ros::Recording::open_mcap(path, opts.topic.as_deref(), opts.intrinsics)?, "mcap", "ROS 2")
                } else {
                    (super::ros::Recording::open_bag(path, opts.topic.as_deref(), opts.intrinsics)?, "rosbag", "ROS 1")
                };
                Ok(Input {
                    path: path.into(),
                    kind,
                    intrinsics: Some(r.intrinsics),
                    sensor: Some(format!("{ros} topic {}", r.depth_topic)),
                    unit_mm: 1.0,
                    source: Source::Ros(std::sync::Arc::new(r)),
                })
            }
            "png" => {
                let (w, h, kind) = png::probe(path)?;
                if kind != png::PngKind::Depth16 {
                    if let png::PngKind::Other(c) = kind {
                        return Err(IoError::format(path, format!("a {c} image, not a 16-bit depth PNG")));
                    }
                }
                Ok(Input {
                    path: path.into(),
                    kind: "png",
                    intrinsics: Self::png_intrinsics(opts, w, h),
                    sensor: None,
                    unit_mm,
                    source: Source::Pngs(vec![path.into()]),
                })
            }
            "pcd" => {
                let cloud = pcd::read(path)?;
                if cloud.height < 2 {
                    return Err(IoError::format(
                        path,
                        "an unorganized cloud (HEIGHT 1); pointpath needs an organized depth image",
                    ));
                }
                let k = match opts.intrinsics {
                    Some([fx, fy, cx, cy]) => Intrinsics { width: cloud.width, height: cloud.height, fx, fy, cx, cy },
                    None => cloud.estimate_intrinsics().map_err(|m| IoError::format(path, m))?,
                };
                Ok(Input {
                    path: path.into(),
                    kind: "pcd",
                    intrinsics: Some(k),
                    sensor: None,
                    unit_mm: 1.0,
                    source: Source::Pcd(cloud),
                })
            }
            _ => Err(IoError::format(
                path,
                "unsupported input: expected a session directory, a folder of depth PNGs, a .png, a .pcd, a ROS 2 .mcap or a ROS 1 .bag",
            )),
        }
    }

    fn png_intrinsics(opts: InputOptions, width: u32, height: u32) -> Option<Intrinsics> {
        opts.intrinsics.map(|[fx, fy, cx, cy]| Intrinsics {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
        })
    }

    /// Intrinsics, or an error telling the user how to give them.
    pub fn require_intrinsics(&self) -> Result<Intrinsics, IoError> {
        let k = self.intrinsics.ok_or_else(|| {
            IoError::format(
                &self.path,
                "no intrinsics known for this input: pass --intrinsics fx,fy,cx,cy",
            )
        })?;
        k.validate()
            .map_err(|m| IoError::format(&self.path, format!("intrinsics: {m}")))?;
        Ok(k)
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        match &self.source {
            Source::Session(s) => s.len(),
            Source::Pngs(p) => p.len(),
            Source::Pcd(_) => 1,
            Source::Ros(r) => r.len(),
        }
    }

    /// True when there is no frame.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when some frame carries a skeleton (sessions and ROS recordings with body
    /// tracking can).
    pub fn has_bodies(&self) -> bool {
        match &self.source {
            Source::Ros(r) => r.has_bodies(),
            _ => self
                .session()
                .is_some_and(|s| s.doc.frames.iter().any(|f| !f.bodies.is_empty())),
        }
    }

    /// The ROS recording when the input is one.
    pub fn recording(&self) -> Option<&super::ros::Recording> {
        match &self.source {
            Source::Ros(r) => Some(r),
            _ => None,
        }
    }

    /// The session when the input is one.
    pub fn session(&self) -> Option<&Session> {
        match &self.source {
            Source::Session(s) => Some(s),
            _ => None,
        }
    }

    /// Loads frame `i` as millimetre depth (bodies only for sessions).
    pub fn load(&self, i: usize) -> Result<Frame, IoError> {
        match &self.source {
            Source::Session(s) => s.load(i),
            Source::Pngs(paths) => {
                let p = paths
                    .get(i)
                    .ok_or_else(|| IoError::format(&self.path, format!("no frame {i}")))?;
                let img = png::read_depth(p, self.unit_mm)?;
                if let Some(k) = &self.intrinsics {
                    if (img.width, img.height) != (k.width, k.height) {
                        return Err(IoError::WrongSize {
                            path: p.clone(),
                            got_w: img.width,
                            got_h: img.height,
                            want_w: k.width,
                            want_h: k.height,
                        });
                    }
                }
                Ok(Frame {
                    index: i as u32,
                    t_ms: i as f64 * 1000.0 / 30.0,
                    width: img.width,
                    height: img.height,
                    depth: img.depth,
                    bodies: Vec::new(),
                })
            }
            Source::Ros(r) => r.load(i),
            Source::Pcd(c) => Ok(Frame {
                index: 0,
                t_ms: 0.0,
                width: c.width,
                height: c.height,
                depth: c.depth_mm(),
                bodies: Vec::new(),
            }),
        }
    }
}
