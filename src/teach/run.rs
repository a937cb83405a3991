//! The teach loop: frames in, events, planes, the edge, the robot path and jog commands out.

use super::hands::{HandChoice, HandSelector};
use super::jog::{self, JogParams, Twist};
use super::{Action, StateMachine, TeachParams};
use crate::background::{Background, BackgroundParams};
use crate::edge::{find_edge, EdgeParams, EdgeResult, Method};
use crate::frame::{Frame, Intrinsics};
use crate::hand::{detect_bg, HandParams};
use crate::params::PreprocessConfig;
use crate::plane::{grow_with_retry, GrowParams, Grower, NormalFrame, PlaneError, Region};
use crate::preprocess::NormalFrameBuilder;
use crate::robot::pose::{edge_path, Path};
use crate::robot::Transform;
use serde::Serialize;
use std::sync::Arc;

/// How far a pointed pixel may be moved to the most planar seed patch nearby, pixels.
pub const SNAP_RADIUS_PX: i64 = 4;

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
    /// The background model the hands stand in front of and the normal frame comes from.
    pub background: BackgroundParams,
    /// Which hand gives the gestures.
    pub hand_choice: HandChoice,
    /// Camera → robot base; `None`: the path stays in the camera frame and says so.
    pub calib: Option<Transform>,
    /// Approach/retreat offset back along the tool axis, metres.
    pub offset: f64,
    /// Process speed, m/s.
    pub speed: f64,
    /// Write the operator display's picture of every N-th frame, and of every frame with an
    /// event, into this folder (`teach --view-png`).
    pub view_png: Option<(std::path::PathBuf, usize)>,
    /// Play the source at its timestamps (`teach --realtime`): wait for a frame's time, and
    /// drop (and count) a frame that is already later than [`LATE_MS`] when it is read.
    pub realtime: bool,
}

/// A frame read this much after its timestamp (relative to the first frame's) is dropped under
/// `realtime`, ms: one frame period at 30 frames/s.
pub const LATE_MS: f64 = 33.4;

impl Default for TeachOptions {
    fn default() -> Self {
        TeachOptions {
            teach: TeachParams::default(),
            hand: HandParams::default(),
            grow: GrowParams::default(),
            edge: EdgeParams::default(),
            jog: JogParams::default(),
            preprocess: PreprocessConfig::default(),
            background: BackgroundParams::default(),
            hand_choice: HandChoice::Auto,
            calib: None,
            offset: 0.05,
            speed: 0.05,
            view_png: None,
            realtime: false,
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
    /// Frames dropped as late under `realtime` (they are not in `frames`).
    pub dropped: usize,
}

/// Feeds frames to the teach engine. The caller owns frame reading or rendering.
pub struct Teacher {
    k: Intrinsics,
    o: TeachOptions,
    builder: NormalFrameBuilder,
    grower: Option<crate::gpu::grow::GpuGrower>,
    sm: StateMachine,
    bg: Background,
    hands: HandSelector,
    nf: Option<NormalFrame>,
    /// Background frames the normal frame was built from (rebuilt when the background moved on).
    nf_frames: usize,
    planes: Vec<SavedPlane>,
    edge: Option<EdgeResult>,
    path: Option<Path>,
    jog: Vec<Twist>,
    jog_origin: Option<([f64; 3], f64)>,
    frames: usize,
    loop_s: f64,
    /// The hand followed in the last frame (kept for the display only).
    shown_hand: Option<crate::hand::HandDetection>,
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
        let builder = NormalFrameBuilder::new(k, o.preprocess, gpu.as_ref())?;
        Ok(Teacher {
            k,
            sm: StateMachine::new(o.teach),
            bg: Background::new(k, o.background),
            hands: HandSelector::new(o.hand_choice),
            o,
            builder,
            grower,
            nf: None,
            nf_frames: usize::MAX,
            planes: Vec::new(),
            edge: None,
            path: None,
            jog: Vec::new(),
            jog_origin: None,
            frames: 0,
            loop_s: 0.0,
            shown_hand: None,
            jog_script: Vec::new(),
        })
    }

    /// What the operator display shows now.
    pub fn display_state(&self) -> crate::viz::display::DisplayState<'_> {
        crate::viz::display::DisplayState {
            hand: self.shown_hand.as_ref(),
            gesture: self.sm.gesture().map(|g| g.name()),
            mode: self.sm.mode,
            paused: self
                .sm
                .paused
                .then(|| self.sm.pause_reason.as_deref().unwrap_or("paused")),
            menu_tile: self.sm.menu_tile(),
            planes: self
                .planes
                .iter()
                .map(|p| (p.region.mask.as_slice(), p.seed))
                .collect(),
            edge: self.edge.as_ref().map(|e| {
                let s = e.segment(Method::Accurate);
                (s.start, s.end)
            }),
            fps: if self.loop_s > 0.0 {
                self.frames as f64 / self.loop_s
            } else {
                0.0
            },
        }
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
        // The hands stand in front of the background learned so far; then this frame teaches the
        // background (a hand is an occluder and does not enter it).
        let bg = (self.bg.frames() > 0).then_some(&self.bg);
        let dets = detect_bg(f, &self.k, &self.o.hand, bg);
        let primary = self.hands.choose(&dets);
        let events_before = self.sm.events.len();
        let actions = self.sm.step(f, primary, self.k.width);
        if self.o.view_png.is_some() {
            self.shown_hand = primary.cloned();
        }
        self.bg.push_except(
            &f.depth,
            &crate::hand::occluder_pixels(&dets, &f.depth, &self.k),
        );
        for a in actions {
            self.act(f.t_ms, a)?;
        }
        self.loop_s += t0.elapsed().as_secs_f64();
        if let Some((dir, every)) = &self.o.view_png {
            if f.index as usize % (*every).max(1) == 0 || self.sm.events.len() > events_before {
                let c = crate::viz::display::draw(f, &self.k, &self.display_state())
                    .map_err(|m| crate::io::IoError::format(dir, m))?;
                crate::io::png::write_rgb(
                    &dir.join(format!("{:06}.png", f.index)),
                    c.width,
                    c.height,
                    &c.rgb,
                )?;
            }
        }
        Ok(())
    }

    /// The normal frame of the background as it is now: the paper's average of 5 frames, taken
    /// per pixel over its last 5 unoccluded samples, filtered, with normals.
    fn normal_frame(&mut self) -> Result<&NormalFrame, TeachError> {
        if self.nf.is_none() || self.nf_frames != self.bg.frames() {
            let frames = self.bg.frames_for_chain();
            let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
            let nf = self.builder.build(&refs)?;
            if let Some(g) = self.grower.as_mut() {
                g.upload(&nf)?;
            }
            self.nf = Some(nf);
            self.nf_frames = self.bg.frames();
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
                ray_from,
            } => {
                if self.planes.len() >= 2 {
                    self.sm.event(t, "ignored", serde_json::json!({"reason": "two planes are saved already; rock undoes the last"}));
                    return Ok(());
                }
                let patch = self.o.grow.seed_patch as i64;
                let nf = self.normal_frame()?;
                let (seed_px, from) = super::seed::choose(nf, tip_px, tip_p, ray_from);
                let seed = super::seed::snap(
                    nf,
                    (seed_px[0].round() as i64, seed_px[1].round() as i64),
                    SNAP_RADIUS_PX,
                    patch,
                );
                let away = from == super::seed::SeedFrom::PointingRay;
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
        // Both planes from the same, latest normal frame: the first one grown again from its
        // seed (the background has learned more since it was saved).
        let first = (self.planes[0].seed[0], self.planes[0].seed[1]);
        if let Ok(r) = self.grow(first) {
            self.planes[0].region = r;
        }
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
            dropped: 0,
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
    let realtime = o.realtime;
    let mut t = Teacher::new(source.intrinsics(), o, gpu)?;
    // The clock starts when the first frame arrives, at its timestamp.
    let (mut clock, mut dropped) = (None::<(std::time::Instant, f64)>, 0usize);
    let stop = loop {
        if let Err(e) = crate::interrupt::check() {
            break Some(e.into());
        }
        match source.next_frame() {
            Ok(Some(mut f)) => {
                if realtime {
                    let (t0, first_ms) = *clock.get_or_insert((std::time::Instant::now(), f.t_ms));
                    let due_ms = f.t_ms - first_ms;
                    let now_ms = t0.elapsed().as_secs_f64() * 1000.0;
                    if now_ms > due_ms + LATE_MS {
                        dropped += 1;
                        progress.inc(1);
                        continue;
                    }
                    if due_ms > now_ms {
                        std::thread::sleep(std::time::Duration::from_secs_f64(
                            (due_ms - now_ms) / 1000.0,
                        ));
                    }
                }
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
    let mut r = t.finish();
    r.dropped = dropped;
    Ok((r, stop))
}
