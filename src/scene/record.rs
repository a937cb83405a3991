//! Scenes as inputs: open one by file or built-in name, render it into a session directory
//! (with truth and previews), or feed its frames to the teach loop as a [`FrameSource`].

use super::{Scene, SceneError, BUILTIN};
use crate::frame::{Frame, Intrinsics};
use crate::io::{self, FrameSource, IoError, SessionWriter};
use crate::viz::Canvas;
use std::path::Path;

/// Opens a scene by path, or by built-in name (`cardboard_box`, …) or variant spec
/// (`box_lid/aluminium_raw`, see [`variant`]) when no such file exists.
pub fn open(spec: &str) -> Result<Scene, SceneError> {
    let p = Path::new(spec);
    if p.is_file() {
        return Scene::load(p);
    }
    let name = spec.split(['/', '@']).next().unwrap_or(spec);
    if BUILTIN.iter().any(|(n, _)| *n == name) {
        return variant(spec);
    }
    Err(SceneError::Invalid {
        path: p.into(),
        msg: format!(
            "no such scene file or built-in scene (built-in scenes: {})",
            BUILTIN.iter().map(|b| b.0).collect::<Vec<_>>().join(", ")
        ),
    })
}

/// A built-in scene by spec `NAME[/MATERIAL][@SENSOR]`: the workpiece in a material preset
/// ([`crate::scene::config::Material::presets`]) and the sensor model replaced
/// ([`crate::scene::config::SensorModel`], by its scene-file name).
pub fn variant(spec: &str) -> Result<Scene, SceneError> {
    let (rest, sensor) = match spec.split_once('@') {
        Some((a, b)) => (a, Some(b)),
        None => (spec, None),
    };
    let (name, material) = match rest.split_once('/') {
        Some((a, b)) => (a, Some(b)),
        None => (rest, None),
    };
    let invalid = |msg: String| SceneError::Invalid {
        path: spec.into(),
        msg,
    };
    let base = Scene::builtin(name)?;
    if material.is_none() && sensor.is_none() {
        return Ok(base);
    }
    let mut cfg = base.cfg.clone();
    if let Some(m) = material {
        cfg = cfg.with_workpiece_material(m).map_err(invalid)?;
    }
    if let Some(sm) = sensor {
        cfg.noise.model = crate::scene::config::SensorModel::ALL
            .into_iter()
            .find(|x| x.name() == sm)
            .ok_or_else(|| {
                invalid(format!(
                    "no sensor model '{sm}' (models: {})",
                    crate::scene::config::SensorModel::ALL
                        .map(|x| x.name())
                        .join(", ")
                ))
            })?;
        cfg.name = format!("{}@{sm}", cfg.name);
    }
    Scene::from_config(cfg, Path::new(&format!("scenes/{name}.toml")))
}

/// Options of [`render_to`].
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    pub seed: Option<u64>,
    /// Frames to render instead of the timeline's count.
    pub frames: Option<usize>,
    /// Also write `preview/NNNNNN.png`: colourised depth, skeleton, true fingertips.
    pub preview: bool,
}

/// Renders a scene into a session directory with `truth.json` (and previews). Returns the number
/// of frames written. A failure or an interrupt leaves nothing behind.
pub fn render_to(
    scene: &mut Scene,
    out: &Path,
    opts: &RenderOptions,
    progress: &indicatif::ProgressBar,
) -> Result<usize, SceneError> {
    if let Some(s) = opts.seed {
        scene.set_seed(s);
    }
    let n = opts.frames.unwrap_or_else(|| scene.frame_count());
    if n == 0 || n > crate::limits::MAX_FRAMES {
        return Err(SceneError::Invalid {
            path: out.into(),
            msg: format!(
                "--frames {n}: give 1 to {} frames",
                crate::limits::MAX_FRAMES
            ),
        });
    }
    let mut w = SessionWriter::create(out, "kinect-v2 (simulated)", scene.intrinsics)?;
    // The scene itself, so the session can be rendered again.
    io::write_atomic(
        &w.staging_dir().join("scene.toml"),
        scene.source_toml.as_bytes(),
    )?;
    let mut truth = scene.truth_header();
    let k = scene.intrinsics;
    if opts.preview {
        let dir = w.staging_dir().join("preview");
        std::fs::create_dir_all(&dir).map_err(|e| IoError::os(&out.join("preview"), e))?;
    }
    progress.set_length(n as u64);
    for i in 0..n {
        if crate::interrupt::requested() {
            return Err(SceneError::Invalid {
                path: out.into(),
                msg: "interrupted; nothing was written".into(),
            });
        }
        let rf = scene.render(i);
        w.write_frame(&rf.frame)?;
        if opts.preview {
            let mut c = Canvas::from_depth(k.width, k.height, &rf.frame.depth);
            for b in &rf.frame.bodies {
                c.skeleton(b, &k);
            }
            for h in &rf.truth.hands {
                c.circle(h.tip_px, 4.0, [0, 255, 0]);
            }
            let p = w.staging_dir().join(format!("preview/{i:06}.png"));
            io::png::write_rgb(&p, k.width, k.height, &c.rgb)?;
        }
        truth.frames.push(rf.truth);
        progress.inc(1);
    }
    w.write_truth(&truth)?;
    w.finish()?;
    Ok(n)
}

/// A scene's frames, rendered one after another, as a teach-loop input.
pub struct SceneSource<'a> {
    pub scene: &'a mut Scene,
    next: usize,
}

impl<'a> SceneSource<'a> {
    pub fn new(scene: &'a mut Scene) -> Self {
        SceneSource { scene, next: 0 }
    }
}

impl FrameSource for SceneSource<'_> {
    fn intrinsics(&self) -> Intrinsics {
        self.scene.intrinsics
    }
    fn name(&self) -> String {
        self.scene.cfg.name.clone()
    }
    fn len_hint(&self) -> Option<usize> {
        Some(self.scene.frame_count())
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.next >= self.scene.frame_count() {
            return Ok(None);
        }
        let f = self.scene.render(self.next).frame;
        self.next += 1;
        Ok(Some(f))
    }
}
