//! The teach loop: frames in, events, planes, the edge, the robot path and jog commands out.

use super::jog::{self, JogParams, Twist};
use super::{Action, StateMachine, TeachParams};
use crate::edge::{find_edge, EdgeParams, EdgeResult, Method};
use crate::frame::{Frame, Intrinsics};
use crate::hand::{detect_bg, HandParams, HandSource};
use crate::params::PreprocessConfig;
use crate::plane::{grow_with_retry, GrowParams, Grower, NormalFrame, PlaneError, Region};
use crate::preprocess::NormalFrameBuilder;
use crate::robot::pose::{edge_path, Path};
use crate::robot::Transform;
use serde::Serialize;
use std::sync::Arc;

/// Teach-loop errors (bad input, no GPU when one is demanded).
#[derive(Debug, thiserror::Error)]
pub enum TeachError {
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error(transparent)]
    Preprocess(#[from] crate::cpu::preprocess::PreprocessError),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    #[error("frame {index} is {got} samples, the camera has {want}")]
    FrameSize { index: u32, got: usize, want: usize },
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
}

/// Settings of a teach run.
#[derive(Clone, Debug)]
pub struct TeachOptions {
    pub teach: TeachParams,
    pub hand: HandParams,
    pub grow: GrowParams,
    pub edge: EdgeParams,
    pub jog: JogParams,
    pub preprocess: PreprocessConfig,
    /// Camera → robot base; `None`: the path stays in the camera frame and says so.
    pub calib: Option<Transform>,
    /// Approach/retreat offset back along the tool axis, metres.
    pub offset: f64,
    /// Process speed, m/s.
    pub speed: f64,
}

impl Default for TeachOptions {
    fn default() -> Self {
        TeachOptions {
            teach: TeachParams::default(),
            hand: HandParams::default(),
            grow: GrowParams::default(),
            edge: EdgeParams::default(),
            jog: JogParams::default(),
            preprocess: PreprocessConfig::default(),
            calib: None,
            offset: 0.05,
            speed: 0.05,
        }
    }
}

/// A saved plane with its seed.
#[derive(Clone, Debug, Serialize)]
pub struct SavedPlane {
    pub seed: [i64; 2],
    pub normal: [f64; 3],
    pub d: f64,
    pub pixels: usize,
    #[serde(skip)]
    pub region: Region,
}

/// Everything a teach run produced.
#[derive(Debug, Serialize)]
pub struct TeachResult {
    /// How the safety gate ran.
    pub gate: super::GateMode,
    pub events: Vec<super::Event>,
    pub planes: Vec<SavedPlane>,
    #[serde(skip)]
    pub edge: Option<EdgeResult>,
    #[serde(skip)]
    pub normal_frame: Option<NormalFrame>,
    pub path: Option<Path>,
    pub jog: Vec<Twist>,
    pub frames: usize,
    /// Wall time of the loop (without reading or rendering frames), seconds.
    pub loop_s: f64,
}

/// Feeds frames to the teach engine. The caller owns frame reading or rendering.
pub struct Teacher {
    k: Intrinsics,
    o: TeachOptions,
    builder: NormalFrameBuilder,
    grower: Option<crate::gpu::grow::GpuGrower>,
    sm: StateMachine,
    ring: Vec<Vec<u16>>,
    staging: Vec<Vec<u16>>,
    down_run: usize,
    ring_len: usize,
    nf: Option<NormalFrame>,
    nf_stale: bool,
    planes: Vec<SavedPlane>,
    edge: Option<EdgeResult>,
    path: Option<Path>,
    jog: Vec<Twist>,
    jog_origin: Option<([f64; 3], f64)>,
    frames: usize,
    loop_s: f64,
    /// URScript `speedl` lines of the jog (one per frame while jogging).
    pub jog_script: Vec<String>,
}

impl Teacher {
    pub fn new(
        k: Intrinsics,
        o: TeachOptions,
        gpu: Option<Arc<crate::gpu::GpuContext>>,
    ) -> Result<Self, TeachError> {
        let grower = match &gpu {
            Some(c) => Some(crate::gpu::grow::GpuGrower::new(
                c.clone(),
                k.width,
                k.height,
            )?),
            None => None,
        };
        let n = o.preprocess.frames as usize;
        let builder = NormalFrameBuilder::new(k, o.preprocess, gpu.as_ref())?;
        Ok(Teacher {
            k,
            sm: StateMachine::new(o.teach),
            o,
            builder,
            grower,
            ring: vec![vec![0; k.len()]; n],
            staging: vec![vec![0; k.len()]; n],
            down_run: 0,
            ring_len: 0,
            nf: None,
            nf_stale: true,
            planes: Vec::new(),
            edge: None,
            path: None,
            jog: Vec::new(),
            jog_origin: None,
            frames: 0,
            loop_s: 0.0,
            jog_script: Vec::new(),
        })
    }

    /// Processes one frame.
    pub fn push(&mut self, f: &Frame) -> Result<(), TeachError> {
        if f.depth.len() != self.k.len() {
            return Err(TeachError::FrameSize {
                index: f.index,
                got: f.depth.len(),
                want: self.k.len(),
            });
        }
        let t0 = std::time::Instant::now();
        self.frames += 1;
        // The normal frame: the first N frames of each hands-down period (before the hands come
        // up and cover the surface), committed once N are collected; without a skeleton, the
        // first N frames of the input.
        let hands_down = match f.bodies.first() {
            Some(b) => super::hands_up(b) == Some(false),
            None => self.frames <= self.ring.len(),
        };
        if hands_down {
            self.down_run += 1;
            let n = self.ring.len();
            if self.down_run <= n {
                self.staging[self.down_run - 1].copy_from_slice(&f.depth);
                if self.down_run == n {
                    std::mem::swap(&mut self.ring, &mut self.staging);
                    self.ring_len = n;
                    self.nf_stale = true;
                }
            }
        } else {
            self.down_run = 0;
        }
        // The hands-down frames are the background that keeps a hand apart from the surface it
        // points at.
        let bg = (self.ring_len > 0).then(|| self.ring[0].as_slice());
        let dets = detect_bg(f, &self.k, &self.o.hand, bg);
        let primary = dets
            .iter()
            .find(|d| d.source == HandSource::Right)
            .or_else(|| dets.iter().find(|d| d.source == HandSource::Blob));
        let actions = self.sm.step(f, primary, self.k.width);
        for a in actions {
            self.act(f.t_ms, a)?;
        }
        self.loop_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn normal_frame(&mut self) -> Result<&NormalFrame, TeachError> {
        if self.nf_stale || self.nf.is_none() {
            let frames: Vec<&[u16]> = self.ring[..self.ring_len.max(1)]
                .iter()
                .map(|v| v.as_slice())
                .collect();
            let nf = self.builder.build(&frames)?;
            if let Some(g) = self.grower.as_mut() {
                g.upload(&nf)?;
            }
            self.nf = Some(nf);
            self.nf_stale = false;
        }
        Ok(self.nf.as_ref().expect("just built"))
    }

    fn grow(&mut self, seed: (i64, i64)) -> Result<Region, PlaneError> {
        let nf = self
            .nf
            .as_ref()
            .ok_or(PlaneError::Fit("no normal frame".into()))?;
        grow_with_retry(
            nf,
            seed,
            Grower::Parallel,
            &self.o.grow,
            self.o.edge.retry_relax,
            self.grower.as_mut(),
        )
    }

    fn act(&mut self, t: f64, a: Action) -> Result<(), TeachError> {
        match a {
            Action::SavePlane {
                tip_px,
                tip_p,
                pointed_px,
            } => {
                if self.planes.len() >= 2 {
                    self.sm.event(t, "ignored", serde_json::json!({"reason": "two planes are saved already; rock undoes the last"}));
                    return Ok(());
                }
                let k = self.k;
                let nf = self.normal_frame()?;
                // The fingertip's own pixel when the finger is at the surface; the pointing ray's
                // surface pixel when it is held away from it: more than 4 cm in front of the
                // surface behind the tip, unless the ray meets a surface farther from the tip
                // than that one (a finger steeply onto a face, where the palm → tip ray skims
                // past it), up to 10 cm.
                let (u, v) = (tip_px[0].round() as i64, tip_px[1].round() as i64);
                let depth_at = |u: i64, v: i64| -> f64 {
                    if u >= 0 && v >= 0 && (u as u32) < k.width && (v as u32) < k.height {
                        nf.depth_mm[(v as u32 * k.width + u as u32) as usize] as f64 / 1000.0
                    } else {
                        0.0
                    }
                };
                let zs = depth_at(u, v);
                let behind = zs - tip_p[2];
                let ray_gap = pointed_px.and_then(|q| {
                    let z = depth_at(q[0].round() as i64, q[1].round() as i64);
                    (z > 0.0).then(|| {
                        let s = k.deproject(q[0], q[1], z);
                        let d: f64 = (0..3).map(|i| (s[i] - tip_p[i]).powi(2)).sum();
                        d.sqrt()
                    })
                });
                let away = zs == 0.0
                    || (behind > 0.04 && (behind > 0.10 || ray_gap.is_some_and(|g| g < behind)));
                let seed_px = match (away, pointed_px) {
                    (true, Some(p)) => p,
                    _ => tip_px,
                };
                let seed = (seed_px[0].round() as i64, seed_px[1].round() as i64);
                match self.grow(seed) {
                    Ok(r) => {
                        let plane = r.plane;
                        self.planes.push(SavedPlane {
                            seed: [seed.0, seed.1],
                            normal: plane.normal,
                            d: plane.d,
                            pixels: r.pixels,
                            region: r,
                        });
                        self.sm.planes_saved = self.planes.len();
                        self.sm.event(t, "plane_saved", serde_json::json!({"index": self.planes.len(), "seed": [seed.0, seed.1], "from": if away { "pointing ray" } else { "fingertip" }, "normal": plane.normal, "d": plane.d}));
                        if self.planes.len() == 2 {
                            self.make_edge(t);
                        }
                    }
                    Err(e) => self.sm.event(
                        t,
                        "error",
                        serde_json::json!({"message": e.to_string(), "seed": [seed.0, seed.1]}),
                    ),
                }
            }
            Action::UndoPlane => {
                if let Some(p) = self.planes.pop() {
                    self.edge = None;
                    self.path = None;
                    self.sm.planes_saved = self.planes.len();
                    self.sm.event(
                        t,
                        "plane_undone",
                        serde_json::json!({"seed": p.seed, "planes_left": self.planes.len()}),
                    );
                }
            }
            Action::JogStart { palm, angle } => {
                self.jog_origin = Some((palm, angle));
            }
            Action::Jog { palm, angle } => {
                if let Some((p0, a0)) = self.jog_origin {
                    let c = self.o.calib.unwrap_or_else(Transform::identity);
                    let disp = c.rotate([palm[0] - p0[0], palm[1] - p0[1], palm[2] - p0[2]]);
                    let axis = c.rotate([0.0, 0.0, 1.0]);
                    let tw = jog::twist(&self.o.jog, t, disp, angle - a0, axis);
                    self.jog_script.push(jog::speedl(&self.o.jog, &tw));
                    self.jog.push(tw);
                }
            }
            Action::Stop => {
                self.jog_origin = None;
                let tw = Twist {
                    t_ms: t,
                    v: [0.0; 3],
                    w: [0.0; 3],
                };
                self.jog_script.push(jog::speedl(&self.o.jog, &tw));
                self.jog.push(tw);
            }
        }
        Ok(())
    }

    fn make_edge(&mut self, t: f64) {
        let Some(nf) = self.nf.as_ref() else { return };
        match find_edge(
            nf,
            &self.planes[0].region,
            &self.planes[1].region,
            &self.o.edge,
        ) {
            Ok(e) => {
                let s = *e.segment(Method::Accurate);
                let n = [e.planes[0].plane.normal, e.planes[1].plane.normal];
                match edge_path(
                    n,
                    s.start,
                    s.end,
                    self.o.calib.as_ref(),
                    self.o.offset,
                    self.o.speed,
                ) {
                    Ok(p) => self.path = Some(p),
                    Err(err) => {
                        self.sm
                            .event(t, "error", serde_json::json!({"message": err.to_string()}))
                    }
                }
                self.sm.event(t, "edge", serde_json::json!({"start": s.start, "end": s.end, "angle_deg": e.angle_deg, "edge_points": e.edge_points.len()}));
                self.edge = Some(e);
            }
            Err(err) => {
                // Keep the first plane: the operator points at the second face again.
                let p = self.planes.pop();
                self.sm.planes_saved = self.planes.len();
                self.sm.event(t, "error", serde_json::json!({"message": err.to_string(), "dropped_seed": p.map(|p| p.seed)}));
            }
        }
    }

    /// Ends the run.
    pub fn finish(self) -> TeachResult {
        TeachResult {
            gate: self.o.teach.gate,
            events: self.sm.events,
            planes: self.planes,
            edge: self.edge,
            normal_frame: self.nf,
            path: self.path,
            jog: self.jog,
            frames: self.frames,
            loop_s: self.loop_s,
        }
    }

    /// The path, once both planes and their edge exist.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_ref()
    }

    /// True while no robot command may leave the engine.
    pub fn paused(&self) -> bool {
        self.sm.paused
    }
}

/// Feeds every frame of `source` to a new [`Teacher`] (bodies dropped when `no_skeleton`, which
/// must go with [`super::GateMode::Off`]). Stops at the first frame that cannot be read or at an
/// interrupt and returns what was taught up to there, with that error.
pub fn run_source(
    source: &mut dyn crate::io::FrameSource,
    o: TeachOptions,
    no_skeleton: bool,
    gpu: Option<Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
) -> Result<(TeachResult, Option<TeachError>), TeachError> {
    let mut t = Teacher::new(source.intrinsics(), o, gpu)?;
    let stop = loop {
        if let Err(e) = crate::interrupt::check() {
            break Some(e.into());
        }
        match source.next_frame() {
            Ok(Some(mut f)) => {
                if no_skeleton {
                    f.bodies.clear();
                }
                if let Err(e) = t.push(&f) {
                    break Some(e);
                }
                progress.inc(1);
            }
            Ok(None) => break None,
            Err(e) => break Some(e.into()),
        }
    };
    Ok((t.finish(), stop))
}
