//! The teach-in application: safety gate, gesture menu, "Teach points" (two planes → edge →
//! path) and "Move robot" (hand displacement → tool velocity), driven frame by frame.

pub mod hands;
pub mod jog;
pub mod output;
pub mod run;
pub mod seed;

use crate::frame::{Body, Frame, TrackingState};
use crate::hand::gesture::{Debouncer, Gesture};
use crate::hand::HandDetection;
use serde::Serialize;

/// The modes of the gesture menu's tiles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    #[default]
    TeachPoints,
    MoveRobot,
}

impl Mode {
    /// Menu tiles left to right in the image.
    pub const TILES: [Mode; 2] = [Mode::TeachPoints, Mode::MoveRobot];

    /// The tile's label on the operator display.
    pub fn label(self) -> &'static str {
        match self {
            Mode::TeachPoints => "Teach points",
            Mode::MoveRobot => "Move robot",
        }
    }
}

/// Something that happened, for the operator's log and the JSON output.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    pub t_ms: f64,
    pub kind: String,
    #[serde(skip_serializing_if = "serde_json::Value::is_null")]
    pub detail: serde_json::Value,
    /// `"off"` on every event of a run without the safety gate (`--no-skeleton`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<&'static str>,
}

/// How the safety gate decides whether input counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GateMode {
    /// From the skeleton: both hands above the navel; a missing, lost or long-inferred joint
    /// pauses, as does a frame without a body (fail closed).
    Skeleton,
    /// No gate: input always counts. Only on explicit request (`--no-skeleton`), and every
    /// event says so.
    Off,
}

/// State-machine settings (defaults documented in the README).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TeachParams {
    /// Frames the hands must be up before input counts again (the safety gate's debounce).
    pub gate_frames: usize,
    /// Frames a gesture must repeat to be published.
    pub debounce: usize,
    /// The mode the engine starts in.
    pub start_mode: Mode,
    /// Skeleton gate or none.
    pub gate: GateMode,
    /// Frames a joint the gate needs may be only `inferred` before the gate pauses (the Kinect
    /// infers a briefly occluded joint; a long guess is no measurement).
    pub inferred_grace: usize,
}

impl Default for TeachParams {
    fn default() -> Self {
        TeachParams {
            gate_frames: crate::hand::gesture::DEBOUNCE_FRAMES,
            debounce: crate::hand::gesture::DEBOUNCE_FRAMES,
            start_mode: Mode::TeachPoints,
            gate: GateMode::Skeleton,
            inferred_grace: INFERRED_GRACE_FRAMES,
        }
    }
}

/// How long a pointing survives a pause that the tracker caused (a gate joint lost or inferred
/// too long, no body), from the pause to the gate opening again: 1 s. The Kinect loses a joint
/// for a fraction of a second when it is briefly occluded, and an operator who holds the point
/// and then closes the hand has done nothing wrong; without this the confirmation that follows
/// such a hiccup is lost silently. Nothing counts during the pause; the pointing's tips are
/// those seen while the gate was open, and the confirming fist must still be debounced after it
/// opens. A pause the operator causes (a hand below the navel, the display's pause) forgets the
/// pointing, as does any longer pause.
pub const KEEP_POINTING_MS: f64 = 1000.0;

/// Default grace for inferred gate joints: 10 frames, a third of a second at 30 frames/s.
pub const INFERRED_GRACE_FRAMES: usize = 10;

/// What the state machine asks its driver to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Save a plane at the last pointing: the fingertip pixel and 3D point, and where the
    /// pointing ray comes from (the palm centre); the driver picks the seed.
    SavePlane {
        tip_px: [f64; 2],
        tip_p: [f64; 3],
        ray_from: [f64; 3],
    },
    /// Forget the last saved plane.
    UndoPlane,
    /// End the seam being taught (`pistol` in Teach points): no further face is added.
    EndSeam,
    /// Start jogging from this palm position (metres, camera frame).
    JogStart { palm: [f64; 3], angle: f64 },
    /// Jog update.
    Jog { palm: [f64; 3], angle: f64 },
    /// Stop the robot at once (zero velocity).
    Stop,
}

/// The joints the safety gate reads: the navel (SpineMid), one more spine joint for the spine's
/// direction (SpineBase or SpineShoulder), and both hands.
pub const GATE_JOINTS: [&str; 5] = [
    "SpineMid",
    "SpineBase",
    "SpineShoulder",
    "HandRight",
    "HandLeft",
];

/// Heights of both hands above the navel (SpineMid) along the spine, metres (positive: above),
/// from tracked or inferred joints; `None` without the joints the gate needs. The spine's
/// direction is taken from SpineBase to SpineShoulder, or from the navel to whichever of the two
/// is tracked when the other is only inferred: an inferred joint is the tracker's guess,
/// centimetres off, and 4 cm across a 0.5 m spine tilts it by 5°, which moves a hand held 0.4 m
/// to the side of the navel by 3 cm in height.
pub fn hand_heights(b: &Body) -> Option<[f64; 2]> {
    let j = |n: &str| b.tracked(n).map(|j| nalgebra::Vector3::from(j.p));
    let sure = |n: &str| b.joints.get(n).map(|j| j.state) == Some(TrackingState::Tracked);
    let mid = j("SpineMid")?;
    let up = match (j("SpineBase"), j("SpineShoulder")) {
        (Some(_), Some(sh)) if sure("SpineShoulder") && !sure("SpineBase") => sh - mid,
        (Some(base), Some(_)) if sure("SpineBase") && !sure("SpineShoulder") => mid - base,
        (Some(base), Some(sh)) => sh - base,
        (None, Some(sh)) => sh - mid,
        (Some(base), None) => mid - base,
        (None, None) => return None,
    }
    .try_normalize(1e-9)?;
    let h = |n: &str| j(n).map(|p| (p - mid).dot(&up));
    Some([h("HandRight")?, h("HandLeft")?])
}

/// Height of the lower hand above the navel, metres; `None` without the joints the gate needs.
pub fn lower_hand_height(b: &Body) -> Option<f64> {
    hand_heights(b).map(|[r, l]| r.min(l))
}

/// The safety gate's test: both hands above the navel.
pub fn hands_up(b: &Body) -> Option<bool> {
    lower_hand_height(b).map(|h| h > 0.0)
}

/// The skeleton's joints jitter by centimetres; a hand counts as dropped only when it is this far
/// below the navel (hysteresis), and as up again only above it (and after the gate's debounce).
pub const GATE_HYSTERESIS_M: f64 = 0.03;

/// The gate compares each hand's height with the navel's as the median of the last this many
/// frames' readings (fewer right after a pause). A Kinect v2 hand joint jitters by centimetres
/// frame to frame (σ 1–4 cm, Otte et al., PLoS ONE 2016), so a single frame's reading would
/// pause a hand held a hand's width above the navel now and then; the median of 5 removes
/// single- and two-frame outliers at the cost of at most 2 frames (67 ms at 30 frames/s) before
/// a hand that really drops pauses the engine (a confirmation takes longer: the debounce).
/// While the robot jogs there is no median: it stops on the first frame a hand reads low.
pub const GATE_MEDIAN_FRAMES: usize = 5;

/// The skeleton side of the safety gate: which joints it can trust in this frame.
#[derive(Clone, Debug, Default)]
pub struct Gate {
    /// Consecutive frames each of [`GATE_JOINTS`] has been only inferred.
    inferred_run: [usize; 5],
    /// The last [`GATE_MEDIAN_FRAMES`] readings of both hands' heights, newest last; emptied
    /// whenever a reading fails.
    recent: std::collections::VecDeque<[f64; 2]>,
}

impl Gate {
    /// Whether the heights read are still unfiltered: fewer than [`GATE_MEDIAN_FRAMES`]
    /// readings since the last failed one (the joints just came back).
    pub fn settling(&self) -> bool {
        self.recent.len() < GATE_MEDIAN_FRAMES
    }

    /// The hands' heights above the navel (each the median of the last
    /// [`GATE_MEDIAN_FRAMES`] readings, or this frame's alone when `raw`), or why the gate cannot
    /// tell (then it must pause): no body, a joint it needs missing or not tracked, or inferred
    /// for more than `grace` frames.
    pub fn read(
        &mut self,
        body: Option<&Body>,
        grace: usize,
        raw: bool,
    ) -> Result<[f64; 2], String> {
        let r = self.read_frame(body, grace);
        match r {
            Ok(h) if raw => {
                self.recent.clear();
                Ok(h)
            }
            Ok(h) => {
                if self.recent.len() == GATE_MEDIAN_FRAMES {
                    self.recent.pop_front();
                }
                self.recent.push_back(h);
                let med = |k: usize| {
                    let mut v = [0.0; GATE_MEDIAN_FRAMES];
                    let n = self.recent.len();
                    for (d, h) in v.iter_mut().zip(&self.recent) {
                        *d = h[k];
                    }
                    v[..n].sort_by(f64::total_cmp);
                    // The lower middle for an even count: the gate leans to pausing.
                    v[(n - 1) / 2]
                };
                Ok([med(0), med(1)])
            }
            Err(e) => {
                self.recent.clear();
                Err(e)
            }
        }
    }

    /// One frame's reading, unfiltered.
    fn read_frame(&mut self, body: Option<&Body>, grace: usize) -> Result<[f64; 2], String> {
        let Some(b) = body else {
            self.inferred_run = [0; 5];
            return Err("no body is tracked".into());
        };
        let mut lost = Vec::new();
        for (k, name) in GATE_JOINTS.iter().enumerate() {
            match b.joints.get(*name).map(|j| j.state) {
                Some(TrackingState::Tracked) => self.inferred_run[k] = 0,
                Some(TrackingState::Inferred) => {
                    self.inferred_run[k] += 1;
                    if self.inferred_run[k] > grace {
                        lost.push(format!(
                            "{name} only inferred for {} frames",
                            self.inferred_run[k]
                        ));
                    }
                }
                _ => {
                    self.inferred_run[k] = 0;
                    lost.push(format!("{name} not tracked"));
                }
            }
        }
        // One of SpineBase / SpineShoulder is enough for the spine's direction.
        let spine_ok = |n: &str| !lost.iter().any(|l| l.starts_with(n));
        if spine_ok("SpineBase") || spine_ok("SpineShoulder") {
            lost.retain(|l| !l.starts_with("SpineBase") && !l.starts_with("SpineShoulder"));
        }
        if !lost.is_empty() {
            return Err(format!("joint {}", lost.join(", ")));
        }
        hand_heights(b).ok_or_else(|| "the spine joints coincide".to_string())
    }
}

/// The engine's state between frames.
pub struct StateMachine {
    p: TeachParams,
    pub mode: Mode,
    pub paused: bool,
    /// Why the engine is paused (for the display and the log), while it is.
    pub pause_reason: Option<String>,
    /// The operator paused from the display (space): paused like a dropped hand until space again.
    pub operator_pause: bool,
    gate: Gate,
    up_run: usize,
    menu_open: bool,
    menu_tile: usize,
    deb: Debouncer,
    /// The debouncer of a hand just taken over ([`StateMachine::hand_over`]), read in place of
    /// this frame's push.
    handed: Option<Debouncer>,
    last: Option<Gesture>,
    /// The pointing tips (see [`PointingTips`]) of the frames that read `point` while `point`
    /// was published, newest last, at most [`TIP_HISTORY`].
    tips: PointingTips,
    jogging: bool,
    /// The pointing (its tips, when the pause began and how long `point` had been published,
    /// ms) that a tracking loss interrupted: restored if the gate opens again within
    /// [`KEEP_POINTING_MS`].
    kept: Option<(PointingTips, f64, f64)>,
    /// When the published `point` began (ms), or as restored after a kept pause.
    point_since: f64,
    /// The tips of a pointing whose confirmation was ignored as too short, and when (ms): the
    /// pointing that `point` publishes next may continue it ([`CONTINUE_MS`]).
    carried: Option<(PointingTips, f64)>,
    /// Those tips while the pointing just published has shown no tip yet.
    continued: Option<PointingTips>,
    /// The palm (camera frame, m) of the fist that confirmed the last plane, while the hand
    /// has not moved [`STILL_PALM_M`] from it: `point` then needs its `m` frames in a row.
    confirmed_palm: Option<[f64; 3]>,
    pub planes_saved: usize,
    pub events: Vec<Event>,
}

impl StateMachine {
    pub fn new(p: TeachParams) -> Self {
        StateMachine {
            p,
            mode: p.start_mode,
            // With the gate, nothing counts until the hands are seen up; without it, at once.
            paused: p.gate == GateMode::Skeleton,
            pause_reason: (p.gate == GateMode::Skeleton)
                .then(|| "waiting for both hands above the navel".into()),
            operator_pause: false,
            gate: Gate::default(),
            up_run: 0,
            menu_open: false,
            menu_tile: 0,
            deb: Debouncer::new(p.debounce),
            handed: None,
            last: None,
            tips: std::collections::VecDeque::new(),
            jogging: false,
            kept: None,
            point_since: 0.0,
            carried: None,
            continued: None,
            confirmed_palm: None,
            planes_saved: 0,
            events: Vec::new(),
        }
    }

    /// The menu tile under the hand while the menu is open (index into [`Mode::TILES`]).
    pub fn menu_tile(&self) -> Option<usize> {
        self.menu_open.then_some(self.menu_tile)
    }

    /// How far a fist over the open menu is toward confirming its tile (0..1), while one is.
    pub fn confirm_progress(&self) -> Option<f64> {
        match self.deb.pending() {
            Some((Gesture::Fist, p)) if self.menu_open => Some(p),
            _ => None,
        }
    }

    /// The followed hand changed before this frame's [`StateMachine::step`]: `deb` is the new
    /// hand's debouncer with this frame already pushed, and the gesture history goes on from
    /// it (a pause still restarts it).
    pub fn hand_over(&mut self, deb: Debouncer) {
        self.handed = Some(deb);
    }

    /// The published (debounced) gesture.
    pub fn gesture(&self) -> Option<Gesture> {
        self.last
    }

    /// True while the hand moves the robot (Move-robot mode, jog gesture held).
    pub fn jogging(&self) -> bool {
        self.jogging
    }

    pub(crate) fn event(&mut self, t_ms: f64, kind: &str, detail: serde_json::Value) {
        self.events.push(Event {
            t_ms,
            kind: kind.into(),
            detail,
            gate: (self.p.gate == GateMode::Off).then_some("off"),
        });
    }

    /// The settings it runs with.
    pub fn params(&self) -> &TeachParams {
        &self.p
    }

    /// One frame: the gate state from the skeleton (or none with [`GateMode::Off`]), the
    /// primary hand's detection and the image width (menu tiles). Returns what to do.
    pub fn step(&mut self, frame: &Frame, hand: Option<&HandDetection>, width: u32) -> Vec<Action> {
        let t = frame.t_ms;
        let mut actions = Vec::new();
        // A hand taken over in a frame that does not count (paused) brings nothing.
        let handed = self.handed.take();
        // Input counts while both hands are above the navel; the gate fails closed: a skeleton
        // it cannot read pauses exactly like a dropped hand.
        // Whether the pause (if any) is the tracker's: a joint lost or long inferred, no body.
        let mut tracking_loss = false;
        let verdict: Result<(), String> = match self.p.gate {
            _ if self.operator_pause => {
                Err("paused from the display (space); space again resumes".into())
            }
            GateMode::Off => Ok(()),
            GateMode::Skeleton => self
                .gate
                // A robot in motion stops on the first frame a hand is seen below the navel.
                .read(frame.bodies.first(), self.p.inferred_grace, self.jogging)
                .inspect_err(|_| tracking_loss = true)
                .and_then(|[r, l]| {
                    let limit = if self.paused { 0.0 } else { -GATE_HYSTERESIS_M };
                    match (r > limit, l > limit) {
                        (true, true) => Ok(()),
                        (false, true) => Err("the right hand is below the navel".into()),
                        (true, false) => Err("the left hand is below the navel".into()),
                        (false, false) => Err("both hands are below the navel".into()),
                    }
                }),
        };
        if let Err(reason) = verdict {
            self.up_run = 0;
            if !self.paused {
                self.paused = true;
                if self.jogging {
                    self.jogging = false;
                    actions.push(Action::Stop);
                }
                // A pointing held when the tracker hiccups is kept for the confirmation.
                let pointing = self.last == Some(Gesture::Point)
                    && self.mode == Mode::TeachPoints
                    && !self.menu_open
                    && !self.tips.is_empty();
                let held = t - self.point_since;
                self.kept =
                    (tracking_loss && pointing).then(|| (std::mem::take(&mut self.tips), t, held));
                self.event(t, "paused", serde_json::json!({ "reason": reason }));
            }
            // A hand read below the navel by the unfiltered readings of joints just back
            // (tuning seed 188: two such frames right after the hand joint returned, the hand
            // in truth raised) does not end the tracking loss: its pointing is still kept, and
            // still restored only once the gate opens within [`KEEP_POINTING_MS`].
            let lost = tracking_loss || (self.kept.is_some() && self.gate.settling());
            if !lost
                || self
                    .kept
                    .as_ref()
                    .is_some_and(|(_, t0, _)| t - t0 > KEEP_POINTING_MS)
            {
                self.kept = None;
            }
            self.pause_reason = Some(reason);
            // Nothing counts while paused: the gesture history restarts when the hands come up.
            self.deb = Debouncer::new(self.p.debounce);
            self.last = None;
            self.tips.clear();
            (self.carried, self.continued) = (None, None);
            return actions;
        }
        if self.paused {
            self.up_run += 1;
            if self.up_run < self.p.gate_frames {
                return actions;
            }
            self.paused = false;
            self.pause_reason = None;
            match self.kept.take() {
                Some((tips, t0, held)) if t - t0 <= KEEP_POINTING_MS => {
                    self.tips = tips;
                    // The pause does not count as holding the point.
                    self.point_since = t - held;
                    self.last = Some(Gesture::Point);
                    self.deb = Debouncer::holding(self.p.debounce, Gesture::Point);
                    self.event(
                        t,
                        "resumed",
                        serde_json::json!({"mode": self.mode, "kept_pointing": true}),
                    );
                }
                _ => self.event(t, "resumed", serde_json::json!({"mode": self.mode})),
            }
        }
        // The confirming fist, held where it confirmed, is no new pointing however often it
        // is misread as one ([`STILL_PALM_M`]).
        if let Some(h) = hand {
            let v = nalgebra::Vector3::from;
            self.confirmed_palm = self
                .confirmed_palm
                .filter(|&c| (v(h.palm_p) - v(c)).norm() <= STILL_PALM_M);
        }
        let g = match handed {
            Some(d) => {
                self.confirmed_palm = None;
                self.deb = d.with_point_slack();
                self.deb.current()
            }
            None => {
                self.deb.set_point_slack(self.confirmed_palm.is_none());
                self.deb.push(hand.and_then(|h| h.raw))
            }
        };
        if g != self.last && g == Some(Gesture::Point) {
            // A new pointing: its tips alone pick the seed, from the frame that publishes it on,
            // unless it goes on with one whose confirmation came too soon.
            self.tips.clear();
            self.point_since = t;
            self.continued = self
                .carried
                .take()
                .filter(|(_, tc)| t - tc <= CONTINUE_MS)
                .map(|(c, _)| c);
        }
        if let Some(h) = hand {
            if g == Some(Gesture::Point) && h.raw == Some(Gesture::Point) {
                if let Some(tip) = h.pointing {
                    if let Some(c) = self.continued.take() {
                        if continues(&c, (tip.p, h.ray_from)) {
                            self.tips = c;
                        }
                    }
                    if self.tips.len() == TIP_HISTORY {
                        self.tips.pop_front();
                    }
                    self.tips
                        .push_back((tip.px, tip.p, h.ray_from, h.axis_fitted));
                }
            }
        }
        if g != self.last {
            self.event(t, "gesture", serde_json::json!({"gesture": g}));
            let prev = self.last;
            self.last = g;
            self.on_change(t, prev, g, hand, &mut actions);
        } else if self.jogging {
            if let Some(h) = hand {
                actions.push(Action::Jog {
                    palm: h.palm_p,
                    angle: hand_angle(h),
                });
            }
        }
        if self.menu_open {
            if let Some(h) = hand {
                let tile = ((h.palm.cx / width.max(1) as f64) * Mode::TILES.len() as f64)
                    .floor()
                    .clamp(0.0, (Mode::TILES.len() - 1) as f64) as usize;
                if tile != self.menu_tile {
                    self.menu_tile = tile;
                    self.event(
                        t,
                        "menu_tile",
                        serde_json::json!({"tile": Mode::TILES[tile]}),
                    );
                }
            }
        }
        actions
    }

    fn on_change(
        &mut self,
        t: f64,
        prev: Option<Gesture>,
        g: Option<Gesture>,
        hand: Option<&HandDetection>,
        actions: &mut Vec<Action>,
    ) {
        if self.jogging && g != Some(jog::JOG_GESTURE) {
            self.jogging = false;
            actions.push(Action::Stop);
            self.event(t, "jog_stop", serde_json::Value::Null);
        }
        match g {
            Some(Gesture::Open) => {
                self.menu_open = !self.menu_open;
                self.event(
                    t,
                    if self.menu_open {
                        "menu_open"
                    } else {
                        "menu_close"
                    },
                    serde_json::Value::Null,
                );
            }
            Some(Gesture::Fist) if self.menu_open => {
                self.mode = Mode::TILES[self.menu_tile];
                self.menu_open = false;
                self.event(t, "mode", serde_json::json!({"mode": self.mode}));
            }
            Some(Gesture::Fist)
                if self.mode == Mode::TeachPoints && prev == Some(Gesture::Point) =>
            {
                let steady = steady_tip(&self.tips);
                let tips = std::mem::take(&mut self.tips);
                self.continued = None;
                let held = t - self.point_since;
                if held < MIN_POINT_HOLD_MS {
                    self.carried = (!tips.is_empty()).then_some((tips, t));
                    self.event(
                        t,
                        "confirm_ignored",
                        serde_json::json!({
                            "reason": format!(
                                "the pointing was held {held:.0} ms, under the {MIN_POINT_HOLD_MS:.0} ms \
                                 a confirmation needs: point again and hold it"
                            ),
                            "held_ms": held,
                        }),
                    );
                } else if let Some((tip_px, tip_p, ray_from)) = steady {
                    self.confirmed_palm = hand.map(|h| h.palm_p);
                    actions.push(Action::SavePlane {
                        tip_px,
                        tip_p,
                        ray_from,
                    });
                } else {
                    self.event(
                        t,
                        "confirm_ignored",
                        serde_json::json!({"reason": "no frame of the pointing showed a fingertip: point again"}),
                    );
                }
            }
            Some(Gesture::Rock) if self.mode == Mode::TeachPoints && !self.menu_open => {
                actions.push(Action::UndoPlane);
            }
            Some(Gesture::Pistol) if self.mode == Mode::TeachPoints && !self.menu_open => {
                actions.push(Action::EndSeam);
            }
            Some(jg)
                if jg == jog::JOG_GESTURE && self.mode == Mode::MoveRobot && !self.menu_open =>
            {
                if let Some(h) = hand {
                    self.jogging = true;
                    actions.push(Action::JogStart {
                        palm: h.palm_p,
                        angle: hand_angle(h),
                    });
                    self.event(t, "jog_start", serde_json::Value::Null);
                }
            }
            _ => {}
        }
    }
}

/// The shortest published `point` that a fist confirms, ms: 250 (8 frames at 30 frames/s; the
/// confirming fist's own debounce takes 5 of them). An operator who points and confirms holds
/// the point for about a second: the randomized teach-ins hold it for 1.0–1.4 s, and on tuning
/// seeds 40–96 the confirmed points were published for 0.5–2.3 s but for one of 167 ms (seed
/// 40). A few frames of `point` and then a fist is no such hold: a hand passing through the
/// pointing pose, or a pointing whose finger was seen only as the hand closed. Tuning seed 296:
/// the first hold read `fist` (the hand at the top edge of the image, its palm circle found
/// toward the wrist and the tip beyond the arm circle) until, as the hand began to close,
/// `point` for 5 frames with its ray on the bench beside the part; the fist confirmed that, and
/// a path 190 mm off was written.
pub const MIN_POINT_HOLD_MS: f64 = 250.0;

/// How far (m, 3D) the palm must move from where its fist confirmed a plane before a `point`
/// gets the debouncer's slack among fists again ([`crate::hand::gesture::FIST_SLACK_FRAMES`]).
/// A resting fist at 2 m reads `point` in about half its frames (the curled fingers' contour
/// 10–11 cm from a palm circle found toward the wrist), which the slack published for 333 ms,
/// and the fist then confirmed a face nobody pointed at (held-out seed 32060: the bench,
/// a path 170 mm off). An operator moves the hand to point at the next face (tens of
/// centimetres on the randomized teach-ins); a palm found in a resting fist wanders by up to
/// 6 px (3.5 cm at 2 m) and its depth by a centimetre or two. Where it did not move, `point`
/// is published after `m` readings in a row, as the paper debounces.
pub const STILL_PALM_M: f64 = 0.06;

/// A pointing published again within this long (ms) after a fist that came too soon to confirm
/// it ([`MIN_POINT_HOLD_MS`]) may be the same pointing, its finger lost for a moment: a hand
/// 2.2 m away read `point` and `fist` by turns, the debouncer published `fist` 233 ms into the
/// hold and `point` again 633 ms later (tuning seed 133). Its frames then keep the earlier
/// frames' tips when its first tip [`continues`] them.
pub const CONTINUE_MS: f64 = 1000.0;

/// A pointing's first tip continues earlier tips when it lies within this distance of their
/// steady tip, metres, and its ray within [`CONTINUE_RAY_DEG`] of theirs: the finger has not
/// moved to point elsewhere (pointing at another face turns the ray by tens of degrees). A
/// single frame's tip at 2.2 m lies up to 8 px along the finger from the steady one (5.4 cm at
/// seed 133), and its ray is off by 3–10°; the false tips of a closing hand lay 15–22 cm from
/// the finger's (seeds 91, 133).
pub const CONTINUE_TIP_M: f64 = 0.08;

/// See [`CONTINUE_TIP_M`], degrees.
pub const CONTINUE_RAY_DEG: f64 = 15.0;

/// Whether a pointing frame's tip and ray origin `(tip, from)` continue the pointing of `tips`
/// ([`CONTINUE_TIP_M`]).
pub fn continues(tips: &PointingTips, (tip, from): ([f64; 3], [f64; 3])) -> bool {
    let Some((_, t0, f0)) = steady_tip(tips) else {
        return false;
    };
    let v = |a: [f64; 3]| nalgebra::Vector3::from(a);
    let ray = |t: [f64; 3], f: [f64; 3]| {
        (v(t) - v(f))
            .try_normalize(1e-9)
            .map(|d| (t, [d.x, d.y, d.z]))
    };
    match (ray(tip, from), ray(t0, f0)) {
        (Some(a), Some(b)) => pointings_agree(a, b, CONTINUE_TIP_M, CONTINUE_RAY_DEG),
        _ => false,
    }
}

/// Whether two pointings (tip and unit ray direction, camera frame) have their tips within
/// `max_m` metres and their rays within `max_deg` degrees.
pub fn pointings_agree(
    (ta, da): ([f64; 3], [f64; 3]),
    (tb, db): ([f64; 3], [f64; 3]),
    max_m: f64,
    max_deg: f64,
) -> bool {
    let v = |a: [f64; 3]| nalgebra::Vector3::from(a);
    (v(ta) - v(tb)).norm() <= max_m && v(da).dot(&v(db)) >= max_deg.to_radians().cos()
}

/// A pointing's frames, oldest first: each frame's fingertip pixel, its 3D tip, the ray's
/// origin behind the tip (metres, camera frame) and whether that origin lies on the finger's
/// fitted axis (else it is the palm centre: [`crate::hand::HandDetection::axis_fitted`]).
pub type PointingTips = std::collections::VecDeque<([f64; 2], [f64; 3], [f64; 3], bool)>;

/// Pointing frames kept for the seed: the last 3 s of a hold at 30 frames/s (a hold is rarely
/// longer: the randomized teach-ins point for 1.0–1.4 s).
pub const TIP_HISTORY: usize = 90;

/// The steady tip of a pointing: the medoid (the tip with the least summed 3D distance to the
/// others) of the hold's pointing frames (its last [`TIP_HISTORY`]). The frames as the hand
/// closes into the confirming fist still read `point` now and then with the tip on a curling
/// finger, a knuckle or the other arm, until the debouncer publishes `fist`; the medoid is one
/// of the steady frames while they are the majority of the hold. (Over the last 15 frames
/// only, they were not: tuning seed 91's closed hand read `point` in 11 of the 29 frames before
/// `fist` was published, 15–20 cm from the finger, and the seed fell on the wall.)
///
/// Its ray (`ray_from`, behind the tip) runs along the mean of the frames' pointing directions
/// within [`RAY_AGREE_DEG`] of their medoid direction, not along that one frame's: a finger's
/// axis fitted to one frame's pixels is off by 3–5° (median on randomized teach-ins; the noise of
/// a few dozen finger pixels), the mean of a hold's frames by about 1°, and hovering 20 cm from a
/// face seen at a grazing angle, 4° moves the ray's hit by centimetres along the face. Where
/// [`AXIS_FRAMES_MIN`] frames or more fitted the finger's axis, only those count, for the tip
/// and the ray: the others' palm → tip direction is off the finger's by 10–15° all the same
/// way, and where they are the majority their medoid is one of them (tuning seeds 149 and 154,
/// hovering at 1.5 m: 12 and 21° median off, the seed on the wrong face and on the operator's
/// body); and a fist's false tips (a knuckle, the torso behind it), which fit no finger's axis,
/// were the majority of seed 154's first hold as the hand closed for a second before `fist`
/// was published.
pub fn steady_tip(tips: &PointingTips) -> Option<([f64; 2], [f64; 3], [f64; 3])> {
    let v = |a: [f64; 3]| nalgebra::Vector3::from(a);
    let fitted = tips.iter().filter(|t| t.3).count() >= AXIS_FRAMES_MIN;
    let pool = || tips.iter().filter(move |t| t.3 || !fitted);
    // The medoid of the pool: the fallback frames' tips stay out of its cost too.
    let cost = |t: &([f64; 2], [f64; 3], [f64; 3], bool)| {
        pool().map(|u| (v(t.1) - v(u.1)).norm()).sum::<f64>()
    };
    let (px, tip, from, _) = pool().copied().min_by(|a, b| cost(a).total_cmp(&cost(b)))?;
    let len = (v(tip) - v(from)).norm();
    let dirs: Vec<nalgebra::Vector3<f64>> = pool()
        .filter_map(|t| (v(t.1) - v(t.2)).try_normalize(1e-4))
        .collect();
    let spread = |d: &nalgebra::Vector3<f64>| dirs.iter().map(|e| 1.0 - d.dot(e)).sum::<f64>();
    let Some(mid) = dirs.iter().min_by(|a, b| spread(a).total_cmp(&spread(b))) else {
        return Some((px, tip, from));
    };
    let agree = RAY_AGREE_DEG.to_radians().cos();
    let mean = dirs
        .iter()
        .filter(|d| d.dot(mid) >= agree)
        .sum::<nalgebra::Vector3<f64>>()
        .try_normalize(1e-9)
        .unwrap_or(*mid);
    let from = v(tip) - mean * len;
    Some((px, tip, [from.x, from.y, from.z]))
}

/// A hold's frames whose finger axis fitted set its ray when there are at least this many
/// ([`steady_tip`]): a sixth of a second at 30 frames/s, whose mean is still within about 2° of
/// the finger's (3–5° per frame).
pub const AXIS_FRAMES_MIN: usize = 5;

/// Pointing directions further than this from a hold's medoid direction are outliers (a frame
/// whose finger axis did not fit and fell back to the palm centre, 10–15° off; a curling
/// finger) and stay out of its mean, degrees.
pub const RAY_AGREE_DEG: f64 = 8.0;

/// The hand's in-image direction (palm centre → pointing tip, or the wrist axis), radians.
pub fn hand_angle(h: &HandDetection) -> f64 {
    match h.pointing {
        Some(t) => (t.px[1] - h.palm.cy).atan2(t.px[0] - h.palm.cx),
        None => h.wrist_dir[1].atan2(h.wrist_dir[0]),
    }
}
