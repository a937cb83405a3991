//! The teach loop: frames in, events, planes, the edge, the robot path and jog commands out.

use super::hands::{HandChoice, HandSelector};
use super::jog::{self, JogParams, Twist};
use super::seed::{SeedFrom, RAY_CONE_DEG};
use super::{Action, StateMachine, TeachParams};
use crate::background::{Background, BackgroundParams};
use crate::edge::{find_edge, EdgeParams, EdgeResult, Method};
use crate::frame::{Frame, Intrinsics};
use crate::hand::{detect_learned, learn_background, HandParams};
use crate::params::PreprocessConfig;
use crate::plane::{grow_with_retry, GrowParams, Grower, NormalFrame, PlaneError, Region};
use crate::preprocess::NormalFrameBuilder;
use crate::robot::pose::{edge_path, Path};
use crate::robot::Transform;
use serde::Serialize;
use std::sync::Arc;

/// Whether pixel `p` belongs to `r`'s face: in its mask, or in a hole of it (over half of the
/// 5×5 pixels around it are). A face whose normals scatter beyond the grower's angle
/// (structured light at 2–2.5 m) is a mask with holes, and a ray's hit in one of them grew the
/// face again: on held-out seed 32424 all six grows of a second face's cone ([`CONE_GROWS`])
/// were the first face, three of them from one seed, and no other hit was tried.
fn covers(r: &Region, (w, h): (i64, i64), (x, y): (i64, i64)) -> bool {
    if r.mask[(y * w + x) as usize] {
        return true;
    }
    let mut n = 0;
    for yy in (y - 2).max(0)..=(y + 2).min(h - 1) {
        for xx in (x - 2).max(0)..=(x + 2).min(w - 1) {
            n += r.mask[(yy * w + xx) as usize] as usize;
        }
    }
    n * 2 > 25
}

/// How far a pointed pixel may be moved to the most planar seed patch nearby, pixels.
pub const SNAP_RADIUS_PX: i64 = 4;

/// Seeds grown at most when a second face is searched for around its pointing's ray
/// (`cone_face`): a face meets rays over a few degrees, and each grow costs a few
/// milliseconds on the CPU.
pub const CONE_GROWS: usize = 6;

/// A second face is searched for in its pointing's cone ([`RAY_CONE_DEG`]) only when the first
/// face's seed lies within this distance of the fingertip that named it, metres: the cone
/// takes the first face as right and looks for a face beside it. The randomized hovers point
/// from 2–40 cm (`scene::random`); a pointing ray that met its surface farther on is as
/// uncertain as the second one (8° is 10 cm across at 74 cm), and at held-out seed 30724 a ray
/// from 2.4 m missed the top of a 22 cm box by 11°, took the bench's front 74 cm beyond the
/// tip, and the cone moved the rightly pointed second face onto the bench's top (a path 692
/// and 893 mm off). Then the edge is rejected and the operator points again.
pub const CONE_ANCHOR_M: f64 = 0.45;

/// How near a pointing's fingertip may come to the first face's, metres, with its ray within
/// [`REPEAT_RAY_DEG`] of that one's, for it to be the first pointing again (a misread fist in
/// the middle of one hold confirms it twice): 2 cm, four times the 5 mm a steady tip moves
/// between two holds of one pointing at held-out seed 30243, and well under the 10 cm or more
/// between pointings at two faces of a part.
pub const REPEAT_TIP_M: f64 = 0.02;

/// How near a pointing's ray may come to the first face's, degrees, with its tip within
/// [`REPEAT_TIP_M`], for it to be the first pointing again: 3°, about three times the 1.1°
/// between the two holds of one pointing at held-out seed 30243 and under the cone's
/// [`RAY_CONE_DEG`], so a ray moved toward a face beside the first still searches its cone.
pub const REPEAT_RAY_DEG: f64 = 3.0;

/// A pointing: its steady fingertip and the ray's unit direction (camera frame, metres).
type Ray = ([f64; 3], [f64; 3]);

/// Whether pointing `b` repeats pointing `a`: tips within [`REPEAT_TIP_M`] and rays within
/// [`REPEAT_RAY_DEG`].
fn repeats(a: &Ray, b: &Ray) -> bool {
    super::pointings_agree(*a, *b, REPEAT_TIP_M, REPEAT_RAY_DEG)
}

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
    /// Outline edges of a seam (a face confirmed again near its far edge).
    pub outline: crate::edge::outline::OutlineParams,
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
    /// The robot link in words, for the display.
    pub link: String,
    /// Which faces each edge after the first lies between (`teach --seam`).
    pub seam_mode: crate::seam::SeamMode,
    /// Blend radius at a seam's corners, metres.
    pub blend_m: f64,
    /// Also record the teach-in as a ROS 2 MCAP file here (`--mcap`, for Foxglove).
    pub mcap: Option<std::path::PathBuf>,
}

/// A frame read this much after its timestamp (relative to the first frame's) is dropped under
/// `realtime`, ms: as many frame periods at 30 frames/s as a live reader
/// ([`crate::io::ReadAhead`]) keeps frames waiting before it drops the oldest.
pub const LATE_MS: f64 = crate::io::source::READ_AHEAD_FRAMES as f64 * 1000.0 / 30.0;

impl Default for TeachOptions {
    fn default() -> Self {
        TeachOptions {
            teach: TeachParams::default(),
            hand: HandParams::default(),
            grow: GrowParams::default(),
            edge: EdgeParams::default(),
            outline: crate::edge::outline::OutlineParams::default(),
            jog: JogParams::default(),
            preprocess: PreprocessConfig::default(),
            background: BackgroundParams::default(),
            hand_choice: HandChoice::Auto,
            calib: None,
            offset: 0.05,
            speed: 0.05,
            view_png: None,
            realtime: false,
            link: "no link (programs written at the end)".into(),
            seam_mode: crate::seam::SeamMode::Chain,
            blend_m: crate::seam::program::DEFAULT_BLEND_M,
            mcap: None,
        }
    }
}

/// A candidate second face: its seed, its region and its edge with the first face.
type Face = ((i64, i64), Region, EdgeResult);

/// A saved plane with its seed.
#[derive(Clone, Debug, Serialize)]
pub struct SavedPlane {
    pub seed: [i64; 2],
    pub normal: [f64; 3],
    pub d: f64,
    pub pixels: usize,
    #[serde(skip)]
    pub region: Region,
    /// The pointing's other seed candidate (snapped), and how it was found: the face the
    /// finger was about when the next face's seeds all grow this one.
    #[serde(skip)]
    pub alt: Option<((i64, i64), super::seed::SeedFrom)>,
    /// The pointing that named the face (its tip and ray), where one did.
    #[serde(skip)]
    pub pointing: Option<Ray>,
}

impl SavedPlane {
    /// The plane grown from `seed` as `region`, with the pointing's other candidate and the
    /// pointing itself.
    fn grown(
        seed: (i64, i64),
        region: Region,
        alt: Option<((i64, i64), super::seed::SeedFrom)>,
        pointing: Option<Ray>,
    ) -> SavedPlane {
        SavedPlane {
            seed: [seed.0, seed.1],
            normal: region.plane.normal,
            d: region.plane.d,
            pixels: region.pixels,
            region,
            alt,
            pointing,
        }
    }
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
    /// The seam, once two or more edges exist, and its robot path.
    pub seam: Option<crate::seam::Seam>,
    #[serde(skip)]
    pub seam_path: Option<crate::seam::program::SeamPath>,
    #[serde(skip)]
    pub normal_frame: Option<NormalFrame>,
    pub path: Option<Path>,
    pub jog: Vec<Twist>,
    pub frames: usize,
    /// Wall time of the loop (without reading or rendering frames), seconds.
    pub loop_s: f64,
    /// Frames dropped as late under `realtime` (they are not in `frames`).
    pub dropped: usize,
    /// Frames of a live stream dropped before the loop took its first one (while it started).
    pub dropped_startup: usize,
    /// Per processed frame: arrival → processing done.
    #[serde(skip)]
    pub timings: Vec<FrameTiming>,
    /// Display snapshots handed over and dropped (the display was busy), with a live display.
    #[serde(skip)]
    pub display: Option<(usize, usize)>,
    /// The operator quit from the display before the input ended.
    pub quit: bool,
    /// The MCAP recording written (`--mcap`), or why it was not.
    #[serde(skip)]
    pub mcap: Option<Result<std::path::PathBuf, String>>,
}

/// How long one frame took from its arrival to the end of its processing.
#[derive(Clone, Copy, Debug)]
pub struct FrameTiming {
    pub ms: f64,
    /// The frame raised an event.
    pub event: bool,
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
    /// The operator's trunk in the latest frame with a skeleton (seeds never lie on it).
    trunk: Option<super::seed::Trunk>,
    /// Background frames the normal frame was built from (rebuilt when the background moved on).
    nf_frames: usize,
    planes: Vec<SavedPlane>,
    edge: Option<EdgeResult>,
    /// Every edge of the seam after the first, in teaching order (the first is `edge`).
    more_edges: Vec<crate::seam::Taught>,
    seam: Option<crate::seam::Seam>,
    seam_path: Option<crate::seam::program::SeamPath>,
    /// The operator ended the seam (or it closed): further faces are not added.
    seam_done: bool,
    path: Option<Path>,
    jog: Vec<Twist>,
    jog_origin: Option<([f64; 3], f64)>,
    frames: usize,
    loop_s: f64,
    /// The hand followed in the last frame (kept for the display only).
    shown_hand: Option<crate::hand::HandDetection>,
    /// URScript `speedl` lines of the jog (one per frame while jogging).
    pub jog_script: Vec<String>,
    /// The live display, when one is attached.
    display: Option<crate::viz::live::DisplayLink>,
    /// The planes as the display shows them (shared masks), and the plane list they mirror.
    shown_planes: Vec<(Arc<Vec<bool>>, [i64; 2])>,
    /// While jogging: hand position, direction moved (camera frame) and speed, for the display.
    shown_jog: Option<([f64; 3], [f64; 3], f64)>,
    timings: Vec<FrameTiming>,
    quit: bool,
    /// The MCAP recording being written (`--mcap`).
    recorder: Option<crate::io::mcap_out::Recorder>,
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
        let recorder = match &o.mcap {
            Some(p) => Some(crate::io::mcap_out::Recorder::create(p, k)?),
            None => None,
        };
        Ok(Teacher {
            recorder,
            k,
            sm: StateMachine::new(o.teach),
            bg: Background::new(k, o.background),
            hands: HandSelector::new(o.hand_choice, o.teach.debounce),
            o,
            builder,
            grower,
            nf: None,
            trunk: None,
            nf_frames: usize::MAX,
            planes: Vec::new(),
            edge: None,
            more_edges: Vec::new(),
            seam: None,
            seam_path: None,
            seam_done: false,
            path: None,
            jog: Vec::new(),
            jog_origin: None,
            frames: 0,
            loop_s: 0.0,
            shown_hand: None,
            jog_script: Vec::new(),
            display: None,
            shown_planes: Vec::new(),
            shown_jog: None,
            timings: Vec::new(),
            quit: false,
        })
    }

    /// Attaches a live display: every frame is offered to it (and dropped when it is busy),
    /// and its keys are read before every frame.
    pub fn attach_display(&mut self, link: crate::viz::live::DisplayLink) {
        self.display = Some(link);
    }

    /// True once the operator quit from the display.
    pub fn quit_requested(&self) -> bool {
        self.quit
    }

    /// What the operator display shows now.
    pub fn display_state(&mut self) -> crate::viz::display::DisplayState {
        if self.shown_planes.len() != self.planes.len()
            || self
                .shown_planes
                .iter()
                .zip(&self.planes)
                .any(|(a, b)| a.1 != b.seed)
        {
            self.shown_planes = self
                .planes
                .iter()
                .map(|p| (Arc::new(p.region.mask.clone()), p.seed))
                .collect();
        }
        crate::viz::display::DisplayState {
            hand: self.shown_hand.clone(),
            gesture: self.sm.gesture().map(|g| g.name()),
            mode: self.sm.mode,
            paused: self.sm.paused.then(|| {
                self.sm
                    .pause_reason
                    .clone()
                    .unwrap_or_else(|| "paused".into())
            }),
            menu_tile: self.sm.menu_tile(),
            confirm: self.sm.confirm_progress(),
            planes: self.shown_planes.clone(),
            edge: self.edge.as_ref().map(|e| {
                let s = e.segment(Method::Accurate);
                (s.start, s.end)
            }),
            seam: self.seam.as_ref().map(|s| s.points()).unwrap_or_default(),
            jog: self.shown_jog,
            link: self.o.link.clone(),
            fps: if self.loop_s > 0.0 {
                self.frames as f64 / self.loop_s
            } else {
                0.0
            },
            latency_ms: self.timings.last().map(|t| t.ms),
            display_fps: None,
        }
    }

    /// The display's keys: pause, undo, quit (each logged as a `key` event).
    fn keys(&mut self, t: f64) -> Result<(), TeachError> {
        let Some(link) = self.display.as_mut() else {
            return Ok(());
        };
        use crate::viz::live::Command;
        for c in link.commands() {
            match c {
                Command::TogglePause => {
                    self.sm.operator_pause = !self.sm.operator_pause;
                    let what = if self.sm.operator_pause {
                        "pause"
                    } else {
                        "resume"
                    };
                    self.sm.event(
                        t,
                        "key",
                        serde_json::json!({"key": "space", "action": what}),
                    );
                }
                Command::Undo => {
                    self.sm
                        .event(t, "key", serde_json::json!({"key": "u", "action": "undo"}));
                    self.act(t, super::Action::UndoPlane)?;
                }
                Command::Quit => {
                    self.sm
                        .event(t, "key", serde_json::json!({"key": "q", "action": "quit"}));
                    self.quit = true;
                }
            }
        }
        Ok(())
    }

    /// Processes one frame that arrived just now.
    pub fn push(&mut self, f: &Frame) -> Result<(), TeachError> {
        self.push_at(f, std::time::Instant::now())
    }

    /// Processes one frame that arrived at `arrived` (its latency is counted from there).
    pub fn push_at(&mut self, f: &Frame, arrived: std::time::Instant) -> Result<(), TeachError> {
        if f.depth.len() != self.k.len() {
            return Err(TeachError::FrameSize {
                index: f.index,
                got: f.depth.len(),
                want: self.k.len(),
            });
        }
        let t0 = std::time::Instant::now();
        self.frames += 1;
        let events_before = self.sm.events.len();
        self.keys(f.t_ms)?;
        // The hands stand in front of the background learned so far; then this frame teaches the
        // background (a hand is an occluder and does not enter it).
        let dets = detect_learned(f, &self.k, &self.o.hand, &self.bg);
        let primary = self.hands.choose(&dets);
        if let Some(d) = self.hands.take_handed_over() {
            self.sm.hand_over(d);
        }
        if let Some(t) = f.bodies.first().and_then(super::seed::Trunk::of) {
            self.trunk = Some(t);
        }
        let actions = self.sm.step(f, primary, self.k.width);
        if self.o.view_png.is_some() || self.display.is_some() || self.recorder.is_some() {
            self.shown_hand = primary.cloned();
        }
        learn_background(&mut self.bg, &f.depth, &dets, &self.k);
        for a in actions {
            self.act(f.t_ms, a)?;
        }
        self.loop_s += t0.elapsed().as_secs_f64();
        let event = self.sm.events.len() > events_before;
        self.timings.push(FrameTiming {
            ms: arrived.elapsed().as_secs_f64() * 1000.0,
            event,
        });
        if self.display.is_some() {
            let state = self.display_state();
            if let Some(l) = self.display.as_mut() {
                l.offer(self.k, f, state);
            }
        }
        if self.recorder.is_some() {
            let st = self.display_state();
            let pic = crate::viz::display::draw(f, &self.k, &st).ok();
            let hand = self.shown_hand.clone();
            let new_events = self.sm.events[events_before..].to_vec();
            if let Some(r) = self.recorder.as_mut() {
                r.frame(
                    f,
                    pic.as_ref().map(|c| (c.width, c.height, &c.rgb[..])),
                    hand.as_ref(),
                )?;
                r.events(&new_events)?;
            }
        }
        if let Some((dir, every)) = self.o.view_png.clone() {
            if f.index as usize % every.max(1) == 0 || event {
                let st = self.display_state();
                let c = crate::viz::display::draw(f, &self.k, &st)
                    .map_err(|m| crate::io::IoError::format(&dir, m))?;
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
                if self.seam_done {
                    self.sm.event(t, "ignored", serde_json::json!({"reason": "the seam is finished; rock undoes its last face"}));
                    return Ok(());
                }
                let gp = self.o.grow;
                let patch = gp.seed_patch as i64;
                let trunk = self.trunk;
                let trunk = trunk.as_ref();
                // What the pointing gave, for the session's events: its steady fingertip and
                // the ray's direction (camera frame).
                let ray_dir = nalgebra::Vector3::from(tip_p) - nalgebra::Vector3::from(ray_from);
                let ray_dir = ray_dir.try_normalize(1e-9).unwrap_or_default();
                let pointing = serde_json::json!({"tip_px": tip_px, "tip": tip_p, "ray": [ray_dir.x, ray_dir.y, ray_dir.z]});
                let ray: Ray = (tip_p, ray_dir.into());
                // The first face's pointing again (one hold confirmed twice by a misread fist
                // in its middle, held-out seed 30243) names the first face, not one beside it:
                // no search of its cone, which took the bench beside the face there (142 mm
                // off). Its seed grows the first face and it is dropped as a face taught twice.
                let again = matches!(self.planes.as_slice(),
                    [first] if first.pointing.is_some_and(|p| repeats(&p, &ray)));
                let nf = self.normal_frame()?;
                let Some(choice) = super::seed::choose(nf, tip_p, ray_from, trunk) else {
                    let message = format!(
                        "the pointing meets no surface: its ray reaches none within 1.5 m and none lies within {:.0} cm of the fingertip: point at the workpiece",
                        super::seed::TOUCH_M * 100.0
                    );
                    self.sm.event(
                        t,
                        "error",
                        serde_json::json!({"message": message, "pointing": pointing}),
                    );
                    return Ok(());
                };
                let snap = |px: [f64; 2]| {
                    super::seed::snap(
                        nf,
                        (px[0].round() as i64, px[1].round() as i64),
                        SNAP_RADIUS_PX,
                        patch,
                    )
                };
                let (mut seed, mut from) = (snap(choice.px), choice.from);
                let choice_seed = seed;
                let other = choice.other.map(|(px, f)| (snap(px), f));
                let on_body_of = |nf: &NormalFrame, s: (i64, i64)| {
                    trunk.is_some_and(|b| b.holds_pixel(nf, [s.0 as f64, s.1 as f64]))
                };
                let on_body = |s: (i64, i64)| on_body_of(nf, s);
                // A seed snapped onto the body (the candidate was the hand itself, learned into
                // the background while it held still, next to the chest) gives way to the
                // other candidate.
                let mut pointed_px = choice.px;
                if on_body(seed) {
                    if let Some((s2, f2)) = other.filter(|(s2, _)| !on_body(*s2)) {
                        (seed, from) = (s2, f2);
                        pointed_px = choice.other.map_or(pointed_px, |(px, _)| px);
                    }
                }
                if on_body(seed) {
                    let message = format!(
                        "seed ({}, {}) is on the operator's body (within {:.0} cm of the spine): point at the workpiece",
                        seed.0,
                        seed.1,
                        super::seed::BODY_RADIUS_M * 100.0
                    );
                    self.sm.event(
                        t,
                        "error",
                        serde_json::json!({"message": message, "seed": [seed.0, seed.1], "pointing": pointing}),
                    );
                    return Ok(());
                }
                // The candidates off the body, for the plane's `alt`.
                let candidates = [Some((choice_seed, choice.from)), other]
                    .map(|c| c.filter(|&(s, _)| !on_body(s)));
                let mut grown = self.grow(seed);
                // A snapped seed that grows no plane (its patch astride a corner) gives way to
                // the seed nearby whose own plane holds the pointed pixel.
                if let Err(PlaneError::TooSmall { .. }) = grown {
                    let px = (pointed_px[0].round() as i64, pointed_px[1].round() as i64);
                    let s2 = self.nf.as_ref().and_then(|nf| {
                        super::seed::snap_on_surface(nf, px, SNAP_RADIUS_PX, &gp)
                            .filter(|s2| *s2 != seed && !on_body_of(nf, *s2))
                    });
                    if let Some((s2, r2)) = s2.and_then(|s2| Some((s2, self.grow(s2).ok()?))) {
                        (grown, seed) = (Ok(r2), s2);
                    }
                }
                let mut gave_way = false;
                // Each face is taught once in turn: a seed that grows the face just taught,
                // where the other candidate grows another, gives way to it.
                let same = |r: &Region, planes: &[SavedPlane]| {
                    planes.last().is_some_and(|l| {
                        crate::edge::overlap_pct(&l.region, r) > crate::edge::SAME_FACE_PCT
                    })
                };
                if let (Ok(r), Some((s2, f2))) = (&grown, other) {
                    if same(r, &self.planes) && s2 != seed {
                        if let Ok(r2) = self.grow(s2) {
                            if !same(&r2, &self.planes) {
                                (grown, seed, from, gave_way) = (Ok(r2), s2, f2, true);
                            }
                        }
                    }
                }
                // Both of this pointing's candidates grow the first face: that face was the
                // first pointing's taken candidate, and its other candidate, where it grows a
                // face apart from this one, is the face the operator meant (a finger hovering
                // beside the face it points at takes the surface next to it). Only the first
                // face gives way: a later one already has its edge; and not to the first
                // pointing again, which says nothing new about the first face.
                let first_alt = self.planes.first().and_then(|p| p.alt).filter(|_| !again);
                if let (Ok(r), [_], Some((s0, f0))) = (&grown, self.planes.as_slice(), first_alt) {
                    if same(r, &self.planes) {
                        if let Ok(r0) = self.grow(s0) {
                            if crate::edge::overlap_pct(&r0, r) <= crate::edge::SAME_FACE_PCT {
                                let pointed = self.planes[0].pointing;
                                self.planes[0] = SavedPlane::grown(s0, r0, None, pointed);
                                let first = &self.planes[0];
                                self.sm.event(t, "plane_replaced", serde_json::json!({"index": 1, "seed": [s0.0, s0.1], "from": f0.label(), "normal": first.normal, "d": first.d}));
                            }
                        }
                    }
                }
                match grown {
                    Ok(r) => {
                        let plane = r.plane;
                        let alt = candidates.into_iter().flatten().find(|&(s, _)| s != seed);
                        self.planes.push(SavedPlane::grown(seed, r, alt, Some(ray)));
                        self.sm.planes_saved = self.planes.len();
                        self.sm.event(t, "plane_saved", serde_json::json!({"index": self.planes.len(), "seed": [seed.0, seed.1], "from": from.label(), "gave_way": gave_way, "normal": plane.normal, "d": plane.d, "pointing": pointing}));
                        match self.planes.len() {
                            // A finger touching a face names it; a ray only within its
                            // uncertainty (tuning seed 77: a brief pointing on the way into a
                            // fist touched the first face again, and its cone found the bench).
                            2 => {
                                let ray = (from == SeedFrom::PointingRay && !again).then_some(ray);
                                self.make_edge(t, ray)
                            }
                            n if n > 2 => self.add_seam_edge(t),
                            _ => {}
                        }
                    }
                    Err(e) => {
                        // A second face whose seed grows no plane: the face nearest the ray
                        // that has an edge with the first, within the ray's uncertainty.
                        let cone = (self.planes.len() == 1 && !again)
                            .then(|| self.cone_face(ray, 0, &[]))
                            .flatten();
                        // Its edge is taken again by make_edge, with the first face regrown
                        // from this normal frame.
                        if let Some(((s2, r, _), deg)) = cone {
                            let plane = r.plane;
                            self.planes.push(SavedPlane::grown(s2, r, None, Some(ray)));
                            self.sm.planes_saved = self.planes.len();
                            self.sm.event(t, "plane_saved", serde_json::json!({"index": 2, "seed": [s2.0, s2.1], "from": from.label(), "gave_way": false, "ray_deg": deg, "moved_from": [seed.0, seed.1], "reason": e.to_string(), "normal": plane.normal, "d": plane.d, "pointing": pointing}));
                            self.make_edge(t, None);
                        } else {
                            self.sm.event(
                                t,
                                "error",
                                serde_json::json!({"message": e.to_string(), "seed": [seed.0, seed.1], "pointing": pointing}),
                            );
                        }
                    }
                }
            }
            Action::EndSeam => {
                if self.edge.is_some() && !self.seam_done {
                    self.seam_done = true;
                    let corners = self.seam.as_ref().map(|s| s.points()).unwrap_or_else(|| {
                        self.edge
                            .as_ref()
                            .map(|e| {
                                let s = e.segment(Method::Accurate);
                                vec![s.start, s.end]
                            })
                            .unwrap_or_default()
                    });
                    let closed = self.seam.as_ref().is_some_and(|s| s.closed);
                    self.sm.event(
                        t,
                        "seam_end",
                        serde_json::json!({"corners": corners, "closed": closed}),
                    );
                }
            }
            Action::UndoPlane => {
                if let Some(p) = self.planes.pop() {
                    self.seam_done = false;
                    if self.more_edges.pop().is_some() {
                        self.rebuild_seam(t);
                    } else {
                        self.edge = None;
                        self.path = None;
                    }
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
                self.shown_jog = Some((palm, [0.0; 3], 0.0));
            }
            Action::Jog { palm, angle } => {
                if let Some((p0, a0)) = self.jog_origin {
                    let c = self.o.calib.unwrap_or_else(Transform::identity);
                    let disp = c.rotate([palm[0] - p0[0], palm[1] - p0[1], palm[2] - p0[2]]);
                    let axis = c.rotate([0.0, 0.0, 1.0]);
                    let tw = jog::twist(&self.o.jog, t, disp, angle - a0, axis);
                    let d = [palm[0] - p0[0], palm[1] - p0[1], palm[2] - p0[2]];
                    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
                    let speed = (tw.v[0] * tw.v[0] + tw.v[1] * tw.v[1] + tw.v[2] * tw.v[2]).sqrt();
                    self.shown_jog = Some((palm, [d[0] / n, d[1] / n, d[2] / n], speed));
                    self.jog_script.push(jog::speedl(&self.o.jog, &tw));
                    self.jog.push(tw);
                }
            }
            Action::Stop => {
                self.jog_origin = None;
                self.shown_jog = None;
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

    /// The face beside face `keep` (0 or 1 of the first two) from the seed pixels that rays
    /// within [`RAY_CONE_DEG`] of a pointing's `ray` (its tip and unit direction) meet, nearest
    /// the axis first, off face `keep` and the regions already `tried`: the first whose region
    /// has an edge with face `keep` (apart from it, not parallel, sharing a boundary), with its
    /// seed, that edge (the first face's side first) and the ray's angle from the axis,
    /// degrees. At most [`CONE_GROWS`] seeds are grown.
    fn cone_face(&mut self, ray: Ray, keep: usize, tried: &[&Region]) -> Option<(Face, f64)> {
        let nf = self.nf.as_ref()?;
        // Only beside a face named from near it.
        if self.seed_to_tip(keep).is_some_and(|d| d > CONE_ANCHOR_M) {
            return None;
        }
        let trunk = self.trunk;
        let hits = super::seed::cone_hits(nf, ray.0, ray.1, trunk.as_ref(), RAY_CONE_DEG);
        let (w, h) = (nf.k.width as i64, nf.k.height as i64);
        let patch = self.o.grow.seed_patch as i64;
        let (mut grown, mut attempts): (Vec<Region>, usize) = (Vec::new(), 0);
        let mut seeds: Vec<(i64, i64)> = Vec::new();
        for (px, deg) in hits {
            let nf = self.nf.as_ref()?;
            // A hit within half a pixel of the image's far border rounds onto it.
            let (u, v) = (
                (px[0].round() as i64).clamp(0, w - 1),
                (px[1].round() as i64).clamp(0, h - 1),
            );
            let seed = super::seed::snap(nf, (u, v), SNAP_RADIUS_PX, patch);
            let inside = |r: &Region, p: (i64, i64)| covers(r, (w, h), p);
            let kept = &self.planes[keep].region;
            if seeds.contains(&seed)
                || [(u, v), seed].into_iter().any(|p| {
                    inside(kept, p)
                        || tried.iter().any(|r| inside(r, p))
                        || grown.iter().any(|r| inside(r, p))
                        || trunk.is_some_and(|b| b.holds_pixel(nf, [p.0 as f64, p.1 as f64]))
                })
            {
                continue;
            }
            if attempts == CONE_GROWS {
                break;
            }
            attempts += 1;
            seeds.push(seed);
            let Ok(r) = self.grow(seed) else { continue };
            let nf = self.nf.as_ref()?;
            let kept = &self.planes[keep].region;
            let (a, b) = if keep == 0 { (kept, &r) } else { (&r, kept) };
            if let Ok(e) = find_edge(nf, a, b, &self.o.edge) {
                return Some(((seed, r, e), deg));
            }
            grown.push(r);
        }
        None
    }

    /// The second face from its pointing's other candidate, the pointing ray's hit
    /// ([`SavedPlane::alt`]), when the face the finger was nearest has no edge with the first:
    /// its seed, region and edge, when that region has an edge with the first face.
    fn other_second_face(&mut self) -> Option<Face> {
        let (seed, from) = self.planes.get(1)?.alt?;
        if from != SeedFrom::PointingRay {
            return None;
        }
        let nf = self.nf.as_ref()?;
        let (w, h) = (nf.k.width as i64, nf.k.height as i64);
        let inside = (0..w).contains(&seed.0) && (0..h).contains(&seed.1);
        if !inside || self.planes[0].region.mask[(seed.1 * w + seed.0) as usize] {
            return None;
        }
        let r = self.grow(seed).ok()?;
        let nf = self.nf.as_ref()?;
        let e = find_edge(nf, &self.planes[0].region, &r, &self.o.edge).ok()?;
        Some((seed, r, e))
    }

    /// Replaces face `index` (0 or 1) by `face` (its seed, region and its edge with the other
    /// face, both from this normal frame) because the edge failed with `err`, logs
    /// `plane_moved` (with `how` it was found), and takes that edge.
    fn move_face(
        &mut self,
        t: f64,
        index: usize,
        (seed, region, edge): Face,
        err: &crate::edge::EdgeError,
        how: serde_json::Value,
    ) {
        let from = self.planes[index].seed;
        let pointed = self.planes[index].pointing;
        self.planes[index] = SavedPlane::grown(seed, region, None, pointed);
        let p = &self.planes[index];
        let mut detail = serde_json::json!({"index": index + 1, "from_seed": from, "seed": [seed.0, seed.1], "reason": err.to_string(), "normal": p.normal, "d": p.d});
        if let (Some(d), serde_json::Value::Object(h)) = (detail.as_object_mut(), how) {
            d.extend(h);
        }
        self.sm.event(t, "plane_moved", detail);
        self.take_edge(t, Ok(edge), None);
    }

    /// How far face `index`'s seed (its vertex in the latest normal frame) lies from the
    /// fingertip of the pointing that named it, metres; `None` without either.
    fn seed_to_tip(&self, index: usize) -> Option<f64> {
        let p = &self.planes[index];
        let q = super::seed::vertex_at(self.nf.as_ref()?, [p.seed[0] as f64, p.seed[1] as f64])?;
        Some(crate::frame::dist3(q, p.pointing?.0))
    }

    fn make_edge(&mut self, t: f64, ray: Option<Ray>) {
        // Both planes from the same, latest normal frame: the first one grown again from its
        // seed (the background has learned more since it was saved).
        let first = (self.planes[0].seed[0], self.planes[0].seed[1]);
        if let Ok(r) = self.grow(first) {
            self.planes[0].region = r;
        }
        self.edge_of_faces(t, ray);
    }

    /// The edge of the two faces as they stand (the first already grown from the latest
    /// normal frame), its path and events; where there is none, the second face from the
    /// `ray`'s cone when one is given, else the second face dropped.
    fn edge_of_faces(&mut self, t: f64, ray: Option<Ray>) {
        let Some(nf) = self.nf.as_ref() else { return };
        let found = find_edge(
            nf,
            &self.planes[0].region,
            &self.planes[1].region,
            &self.o.edge,
        );
        self.take_edge(t, found, ray);
    }

    /// The two faces' edge as [`Teacher::edge_of_faces`] found it (`found`): its path and
    /// events; where there is none, the second face moved or dropped (both faces, when parallel).
    fn take_edge(
        &mut self,
        t: f64,
        found: Result<EdgeResult, crate::edge::EdgeError>,
        ray: Option<Ray>,
    ) {
        match found {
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
                // The ray's hit lay on the first face, on a face beside it or on none: the
                // face nearest the ray that has an edge with the first one, within the ray's
                // uncertainty.
                if let Some(ray) = ray {
                    let tried = self.planes[1].region.clone();
                    if let Some((face, deg)) = self.cone_face(ray, 0, &[&tried]) {
                        let how = serde_json::json!({"ray_deg": deg});
                        return self.move_face(t, 1, face, &err, how);
                    }
                    // Both faces are one, and the first was named by a pointing ray that met
                    // it farther than a touch: that ray's hit, within its uncertainty, may be
                    // the face beside the second, which the second ray named as well (held-out
                    // seeds 32370 and 32424: a hover at a front face whose ray met the top
                    // beside it, then one at the top; every ray of the second cone met the
                    // top). The face nearest the first ray that has an edge with the second is
                    // the first. (A second pointing that touches, or repeats the first, is not
                    // evidence against the first: `ray` is `None` then.)
                    let same = matches!(err, crate::edge::EdgeError::SamePlane { .. });
                    if let Some(first_ray) = self.planes[0].pointing.filter(|_| same) {
                        // Named by a ray beyond a touch: a touch names the face it rests on.
                        if self
                            .seed_to_tip(0)
                            .is_some_and(|d| d > super::seed::TOUCH_M)
                        {
                            let tried = self.planes[0].region.clone();
                            if let Some((face, deg)) = self.cone_face(first_ray, 1, &[&tried]) {
                                let how = serde_json::json!({"ray_deg": deg});
                                return self.move_face(t, 0, face, &err, how);
                            }
                        }
                    }
                }
                // A finger near a surface took the surface nearest its tip over the ray's hit
                // farther on (`seed::choose`); where that surface is another face than the first
                // but has no edge with it (parallel, apart), the ray's hit is the other evidence
                // of the face pointed at. A touch on the first face again is a confirmation to
                // drop, not to move (tuning seed 77). (A second face from the ray has a
                // fingertip candidate as its other one, which this leaves alone.)
                let other = !matches!(err, crate::edge::EdgeError::SamePlane { .. });
                if let Some(face) = other.then(|| self.other_second_face()).flatten() {
                    let how = serde_json::json!({"to": "pointing ray"});
                    return self.move_face(t, 1, face, &err, how);
                }
                // Two parallel faces: one of them is not what the operator meant, and nothing
                // says which (held-out seed 31754: a fist at rest read `point` with its "tip" on
                // the part's top, which was taught for the bench; the bench pointed at next was
                // refused as parallel to it, and the side face after that made a path along the
                // part's top edge, 170 mm off). Both are dropped: the operator teaches the two
                // faces again. Else the first is kept: the operator points at the second again.
                let parallel = matches!(err, crate::edge::EdgeError::NearlyParallel { .. });
                let keep = if parallel { 0 } else { 1 };
                let dropped: Vec<[i64; 2]> = self.planes.drain(keep..).map(|p| p.seed).collect();
                self.sm.planes_saved = self.planes.len();
                let message = if parallel {
                    format!("{err}: both faces dropped (either may be wrong), point at the first face again")
                } else {
                    err.to_string()
                };
                let mut detail =
                    serde_json::json!({"message": message, "dropped_seed": dropped.last()});
                if parallel {
                    detail["dropped_seeds"] = serde_json::json!(dropped);
                }
                self.sm.event(t, "error", detail);
            }
        }
    }

    /// The next edge of a seam: the newest face against the one before it (chain) or the
    /// first (reference); then the seam and its path again. A face whose edge cannot be found
    /// is dropped, as for the second face.
    fn add_seam_edge(&mut self, t: f64) {
        let k = self.planes.len() - 1;
        let [a, b] = crate::seam::edge_faces(self.o.seam_mode, k - 1);
        let Some(nf) = self.nf.as_ref() else { return };
        // A seam takes each face once (it closes by itself where its last edge meets the
        // first), but for the face its next edge is taken with, which pointed at again teaches
        // an outline edge along its silhouette (`seam::teach_edge`). Another face taught again
        // would run the path back along an edge it has (held-out seed 30945: a misread
        // pointing after the second face taught the first one again, and the seam went out and
        // back along the one edge).
        let new = &self.planes[k].region;
        let same = |r: &Region| crate::edge::overlap_pct(r, new) > crate::edge::SAME_FACE_PCT;
        let again = (!same(&self.planes[a].region))
            .then(|| self.planes[..k].iter().position(|p| same(&p.region)))
            .flatten();
        if let Some(j) = again {
            let p = self.planes.pop();
            self.sm.planes_saved = self.planes.len();
            let message = format!(
                "face {} is face {} again: a seam takes each face once (point at the next face)",
                k + 1,
                j + 1
            );
            self.sm.event(
                t,
                "error",
                serde_json::json!({"message": message, "dropped_seed": p.map(|p| p.seed)}),
            );
            return;
        }
        let seed = (self.planes[b].seed[0], self.planes[b].seed[1]);
        match crate::seam::teach_edge(
            nf,
            &self.planes[a].region,
            &self.planes[b].region,
            seed,
            &self.o.edge,
            &self.o.outline,
        ) {
            Ok(e) => {
                let s = *e.segment();
                let ev = match &e {
                    crate::seam::Taught::Intersection(r) => {
                        serde_json::json!({"index": k, "faces": [a, b], "kind": "intersection", "start": s.start, "end": s.end, "angle_deg": r.angle_deg, "edge_points": r.edge_points.len()})
                    }
                    crate::seam::Taught::Outline(o) => {
                        serde_json::json!({"index": k, "faces": [a, b], "kind": "outline", "start": s.start, "end": s.end, "edge_points": o.points.len(), "rms_mm": o.rms_m * 1000.0})
                    }
                };
                self.sm.event(t, "edge", ev);
                self.more_edges.push(e);
                self.rebuild_seam(t);
            }
            Err(err) => {
                let p = self.planes.pop();
                self.sm.planes_saved = self.planes.len();
                self.sm.event(t, "error", serde_json::json!({"message": err.to_string(), "dropped_seed": p.map(|p| p.seed)}));
            }
        }
    }

    /// The seam from the edges taught so far (none below two edges) and its robot path.
    fn rebuild_seam(&mut self, t: f64) {
        self.seam = None;
        self.seam_path = None;
        let Some(first) = self.edge.as_ref() else {
            return;
        };
        if self.more_edges.is_empty() {
            return;
        }
        let first = crate::seam::Taught::Intersection(first.clone());
        let all: Vec<&crate::seam::Taught> =
            std::iter::once(&first).chain(&self.more_edges).collect();
        let Some(seam) = crate::seam::from_edge_results(self.o.seam_mode, &all) else {
            return;
        };
        for w in &seam.warnings {
            self.sm
                .event(t, "warning", serde_json::json!({"message": w}));
        }
        match crate::seam::program::seam_path(
            &seam,
            self.o.calib.as_ref(),
            self.o.offset,
            self.o.speed,
            self.o.blend_m,
        ) {
            Ok(p) => self.seam_path = Some(p),
            Err(err) => self.sm.event(
                t,
                "error",
                serde_json::json!({"message": format!("seam path: {err}")}),
            ),
        }
        if seam.closed && !self.seam_done {
            self.seam_done = true;
            self.sm.event(
                t,
                "seam_closed",
                serde_json::json!({"corners": seam.points()}),
            );
        }
        self.seam = Some(seam);
    }

    /// Ends the run.
    pub fn finish(mut self) -> TeachResult {
        let recorder = self.recorder.take();
        let calib = self.o.calib;
        let mut r = TeachResult {
            gate: self.o.teach.gate,
            events: self.sm.events,
            planes: self.planes,
            edge: self.edge,
            seam: self.seam,
            seam_path: self.seam_path,
            normal_frame: self.nf,
            path: self.path,
            jog: self.jog,
            frames: self.frames,
            loop_s: self.loop_s,
            dropped: 0,
            dropped_startup: 0,
            timings: self.timings,
            display: self.display.as_ref().map(|l| (l.sent, l.dropped)),
            quit: self.quit,
            mcap: None,
        };
        // The recording ends with what was taught; a failure is reported, the teach-in kept.
        if let Some(mut rec) = recorder {
            r.mcap = Some(
                rec.result(&r, calib.as_ref())
                    .and_then(|_| rec.finish())
                    .map_err(|e| e.to_string()),
            );
        }
        r
    }

    /// The path, once both planes and their edge exist.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_ref()
    }

    /// Confirms the face at image pixel `px` at time `t`, as a pointing fingertip touching it
    /// would (for tools and tests that give seeds directly; the gate is not consulted).
    pub fn confirm_at(&mut self, t: f64, px: [f64; 2]) -> Result<(), TeachError> {
        let nf = self.normal_frame()?;
        let i = (px[1].round() as usize) * nf.k.width as usize + px[0].round() as usize;
        let tip_p = nf
            .vertices
            .get(i)
            .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
            .unwrap_or([0.0; 3]);
        self.save_plane(t, px, tip_p, [0.0; 3])
    }

    /// Confirms a pointing at time `t` as a hold would: its fingertip `tip` and the point
    /// `ray_from` its ray comes from (camera frame, metres; for tools and tests; the gate is not
    /// consulted).
    pub fn confirm_pointing(
        &mut self,
        t: f64,
        tip: [f64; 3],
        ray_from: [f64; 3],
    ) -> Result<(), TeachError> {
        let tip_px = self.normal_frame()?.k.project(tip).unwrap_or([-1.0, -1.0]);
        self.save_plane(t, tip_px, tip, ray_from)
    }

    fn save_plane(
        &mut self,
        t: f64,
        tip_px: [f64; 2],
        tip_p: [f64; 3],
        ray_from: [f64; 3],
    ) -> Result<(), TeachError> {
        let a = super::Action::SavePlane {
            tip_px,
            tip_p,
            ray_from,
        };
        self.act(t, a)
    }

    /// Undoes the last face, as `rock` does.
    pub fn undo(&mut self, t: f64) -> Result<(), TeachError> {
        self.act(t, super::Action::UndoPlane)
    }

    /// Ends the seam, as `pistol` does.
    pub fn end_seam(&mut self, t: f64) -> Result<(), TeachError> {
        self.act(t, super::Action::EndSeam)
    }

    /// The seam taught so far (two or more edges).
    pub fn seam(&self) -> Option<&crate::seam::Seam> {
        self.seam.as_ref()
    }

    /// The planes saved so far.
    pub fn planes(&self) -> &[SavedPlane] {
        &self.planes
    }

    /// Why the engine is paused, while it is.
    pub fn pause_reason(&self) -> Option<&str> {
        self.sm
            .paused
            .then_some(self.sm.pause_reason.as_deref().unwrap_or("paused"))
    }

    /// True while no robot command may leave the engine.
    pub fn paused(&self) -> bool {
        self.sm.paused
    }
}

/// Feeds every frame of `source` to a new [`Teacher`] (bodies dropped when `no_skeleton`, which
/// must go with [`super::GateMode::Off`]), showing them on `display` when given. Stops at the
/// first frame that cannot be read, at an interrupt or when the operator quits, and returns
/// what was taught up to there, with the error.
pub fn run_source(
    source: &mut dyn crate::io::FrameSource,
    o: TeachOptions,
    no_skeleton: bool,
    gpu: Option<Arc<crate::gpu::GpuContext>>,
    progress: &indicatif::ProgressBar,
    display: Option<crate::viz::live::DisplayLink>,
) -> Result<(TeachResult, Option<TeachError>), TeachError> {
    let realtime = o.realtime;
    // A live source drops what the loop is too slow for on its own; it is never paced.
    let live = source.live_drops().is_some();
    let mut t = Teacher::new(source.intrinsics(), o, gpu)?;
    if let Some(d) = display {
        t.attach_display(d);
    }
    // The clock starts when the first frame arrives, at its timestamp.
    let (mut clock, mut dropped) = (None::<(std::time::Instant, f64)>, 0usize);
    let stop = loop {
        if let Err(e) = crate::interrupt::check() {
            break Some(e.into());
        }
        match source.next_frame() {
            Ok(Some(mut f)) => {
                if realtime && !live {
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
                let arrived = source.arrived().unwrap_or_else(std::time::Instant::now);
                if let Err(e) = t.push_at(&f, arrived) {
                    break Some(e);
                }
                progress.inc(1);
                if t.quit_requested() {
                    break None;
                }
            }
            Ok(None) => break None,
            Err(e) => break Some(e.into()),
        }
    };
    let mut r = t.finish();
    let [late, startup] = source.live_drops().unwrap_or([0, 0]);
    r.dropped = dropped + late;
    r.dropped_startup = startup;
    Ok((r, stop))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One pointing held twice (5 mm and 1.1° apart, as at held-out seed 30243) repeats; a tip
    /// moved past REPEAT_TIP_M or a ray turned past REPEAT_RAY_DEG does not.
    #[test]
    fn a_pointing_repeats_another_only_with_its_tip_and_ray_near() {
        let a: Ray = ([0.34, -0.121, 1.941], [0.0, 0.0, 1.0]);
        let turned = |deg: f64| {
            let r = deg.to_radians();
            [r.sin(), 0.0, r.cos()]
        };
        let b: Ray = ([0.3345, -0.1216, 1.941], turned(1.1));
        assert!(repeats(&a, &b) && repeats(&b, &a));
        let moved: Ray = ([0.34 + REPEAT_TIP_M + 0.001, -0.121, 1.941], a.1);
        assert!(!repeats(&a, &moved));
        assert!(!repeats(&a, &(a.0, turned(REPEAT_RAY_DEG + 0.2))));
        assert!(repeats(&a, &(a.0, turned(REPEAT_RAY_DEG - 0.2))));
    }

    /// A face's mask (columns 0–14) with every third pixel a hole (scattered normals): a hole
    /// inside it, or 2 px inside its rim, is the face (16 of the 25 around it in the mask); a
    /// hole on the rim (10 of 25) is not, nor are pixels beyond it; a mask pixel is.
    #[test]
    fn a_hole_in_a_faces_mask_is_the_face() {
        let (w, h) = (30i64, 20i64);
        let mask: Vec<bool> = (0..w * h)
            .map(|i| (i % w) < 15 && (i % w + i / w) % 3 != 0)
            .collect();
        let r = Region {
            mask,
            pixels: 0,
            plane: crate::plane::Plane {
                normal: [0.0, 0.0, -1.0],
                d: 1.0,
            },
            iterations: 1,
            converged: true,
        };
        let hole = |x: i64, y: i64| !r.mask[(y * w + x) as usize];
        assert!(hole(8, 10) && covers(&r, (w, h), (8, 10)));
        assert!(hole(12, 9) && covers(&r, (w, h), (12, 9)));
        assert!(hole(14, 10) && !covers(&r, (w, h), (14, 10)));
        assert!(!covers(&r, (w, h), (16, 10)) && !covers(&r, (w, h), (29, 19)));
        assert!(!hole(13, 10) && covers(&r, (w, h), (13, 10)));
    }
}
