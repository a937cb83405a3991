//! The teach-in application: safety gate, gesture menu, "Teach points" (two planes → edge →
//! path) and "Move robot" (hand displacement → tool velocity), driven frame by frame.

pub mod jog;
pub mod run;

use crate::frame::{Body, Frame};
use crate::hand::gesture::{Debouncer, Gesture};
use crate::hand::HandDetection;
use serde::Serialize;

/// The modes of the gesture menu's tiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    TeachPoints,
    MoveRobot,
}

impl Mode {
    /// Menu tiles left to right in the image.
    pub const TILES: [Mode; 2] = [Mode::TeachPoints, Mode::MoveRobot];
}

/// Something that happened, for the operator's log and the JSON output.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    pub t_ms: f64,
    pub kind: String,
    #[serde(skip_serializing_if = "serde_json::Value::is_null")]
    pub detail: serde_json::Value,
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
}

impl Default for TeachParams {
    fn default() -> Self {
        TeachParams {
            gate_frames: crate::hand::gesture::DEBOUNCE_FRAMES,
            debounce: crate::hand::gesture::DEBOUNCE_FRAMES,
            start_mode: Mode::TeachPoints,
        }
    }
}

/// What the state machine asks its driver to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Save a plane at the last pointing: the fingertip pixel and 3D point, and the surface pixel
    /// the palm → fingertip ray meets (the driver picks the seed).
    SavePlane {
        tip_px: [f64; 2],
        tip_p: [f64; 3],
        pointed_px: Option<[f64; 2]>,
    },
    /// Forget the last saved plane.
    UndoPlane,
    /// Start jogging from this palm position (metres, camera frame).
    JogStart { palm: [f64; 3], angle: f64 },
    /// Jog update.
    Jog { palm: [f64; 3], angle: f64 },
    /// Stop the robot at once (zero velocity).
    Stop,
}

/// Height of the lower hand above the navel (SpineMid) along the spine (SpineBase →
/// SpineShoulder), metres; `None` without those joints.
pub fn lower_hand_height(b: &Body) -> Option<f64> {
    let j = |n: &str| b.tracked(n).map(|j| nalgebra::Vector3::from(j.p));
    let (base, shoulder, mid) = (j("SpineBase")?, j("SpineShoulder")?, j("SpineMid")?);
    let up = (shoulder - base).try_normalize(1e-9)?;
    let h = |n: &str| j(n).map(|p| (p - mid).dot(&up));
    Some(h("HandRight")?.min(h("HandLeft")?))
}

/// The safety gate's test: both hands above the navel.
pub fn hands_up(b: &Body) -> Option<bool> {
    lower_hand_height(b).map(|h| h > 0.0)
}

/// The skeleton's joints jitter by centimetres; a hand counts as dropped only when it is this far
/// below the navel (hysteresis), and as up again only above it (and after the gate's debounce).
pub const GATE_HYSTERESIS_M: f64 = 0.03;

/// The engine's state between frames.
pub struct StateMachine {
    p: TeachParams,
    pub mode: Mode,
    pub paused: bool,
    up_run: usize,
    menu_open: bool,
    menu_tile: usize,
    deb: Debouncer,
    last: Option<Gesture>,
    last_tip: Option<([f64; 2], [f64; 3], Option<[f64; 2]>)>,
    jogging: bool,
    pub planes_saved: usize,
    pub events: Vec<Event>,
}

impl StateMachine {
    pub fn new(p: TeachParams) -> Self {
        StateMachine {
            p,
            mode: p.start_mode,
            paused: true,
            up_run: 0,
            menu_open: false,
            menu_tile: 0,
            deb: Debouncer::new(p.debounce),
            last: None,
            last_tip: None,
            jogging: false,
            planes_saved: 0,
            events: Vec::new(),
        }
    }

    fn event(&mut self, t_ms: f64, kind: &str, detail: serde_json::Value) {
        self.events.push(Event {
            t_ms,
            kind: kind.into(),
            detail,
        });
    }

    /// One frame: the gate state from the skeleton (`None` without one: input always counts),
    /// the primary hand's detection and the image width (menu tiles). Returns what to do.
    pub fn step(&mut self, frame: &Frame, hand: Option<&HandDetection>, width: u32) -> Vec<Action> {
        let t = frame.t_ms;
        let mut actions = Vec::new();
        let height = frame.bodies.first().and_then(lower_hand_height);
        let up = match height {
            None => true,
            Some(h) if self.paused => h > 0.0,
            Some(h) => h > -GATE_HYSTERESIS_M,
        };
        if !up {
            self.up_run = 0;
            if !self.paused {
                self.paused = true;
                if self.jogging {
                    self.jogging = false;
                    actions.push(Action::Stop);
                }
                self.event(
                    t,
                    "paused",
                    serde_json::json!({"reason": "a hand is below the navel"}),
                );
            }
            // Nothing counts while paused: the gesture history restarts when the hands come up.
            self.deb = Debouncer::new(self.p.debounce);
            self.last = None;
            return actions;
        }
        if self.paused {
            self.up_run += 1;
            if self.up_run < self.p.gate_frames {
                return actions;
            }
            self.paused = false;
            self.event(t, "resumed", serde_json::json!({"mode": self.mode}));
        }
        let g = self.deb.push(hand.and_then(|h| h.raw));
        if let Some(h) = hand {
            if g == Some(Gesture::Point) && h.raw == Some(Gesture::Point) {
                if let Some(tip) = h.pointing {
                    self.last_tip = Some((tip.px, tip.p, h.pointed_px));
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
                if let Some((tip_px, tip_p, pointed_px)) = self.last_tip.take() {
                    actions.push(Action::SavePlane {
                        tip_px,
                        tip_p,
                        pointed_px,
                    });
                }
            }
            Some(Gesture::Rock) if self.mode == Mode::TeachPoints && !self.menu_open => {
                actions.push(Action::UndoPlane);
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

/// The hand's in-image direction (palm centre → pointing tip, or the wrist axis), radians.
pub fn hand_angle(h: &HandDetection) -> f64 {
    match h.pointing {
        Some(t) => (t.px[1] - h.palm.cy).atan2(t.px[0] - h.palm.cx),
        None => h.wrist_dir[1].atan2(h.wrist_dir[0]),
    }
}
