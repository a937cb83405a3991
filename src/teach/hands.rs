//! Which hand the teach-in follows: the right, the left, or (by default) the one that shows an
//! intent (points, opens the menu, jogs, undoes), so that left-handed operators and mirrored
//! set-ups teach without a setting while the idle hand, held in a fist, never takes over.

use crate::hand::gesture::{Debouncer, Gesture};
use crate::hand::{HandDetection, HandSource};
use serde::Serialize;

/// The hand that gives the gestures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum HandChoice {
    Right,
    Left,
    /// The hand whose debounced gesture last turned to an intent (point, pistol, rock or open)
    /// while the followed hand had shown none for [`SWITCH_IDLE_FRAMES`]; the right hand until
    /// one does.
    Auto,
}

/// Frames (0.27 s at 30 frames/s) the followed hand must show no intent before the other hand
/// can take over. A confirmation is a fist right after a point: without the wait, the other
/// hand showing `open` or a false `point` in those frames (rising from the side, or a fist
/// misread) took over and the confirmation was lost (randomized seed 10029, the L-bracket
/// scene while both hands rose).
pub const SWITCH_IDLE_FRAMES: usize = 8;

/// Keeps the choice between frames, with a debouncer per hand for the choice alone.
#[derive(Clone, Debug)]
pub struct HandSelector {
    choice: HandChoice,
    active: HandSource,
    deb: [(HandSource, Debouncer); 2],
    /// Consecutive frames the followed hand has shown no intent (saturating).
    idle: usize,
    /// Set on the frame the followed hand changed: the new hand's debouncer as it stands
    /// after that frame (see [`HandSelector::take_handed_over`]).
    handed: Option<Debouncer>,
}

fn intent(g: Option<Gesture>) -> bool {
    matches!(
        g,
        Some(Gesture::Point | Gesture::Pistol | Gesture::Rock | Gesture::Open)
    )
}

impl HandSelector {
    /// `debounce`: frames a gesture must repeat (the state machine's, so that a hand handed over
    /// brings a history the state machine reads the same way).
    pub fn new(choice: HandChoice, debounce: usize) -> Self {
        let d = || Debouncer::strict(debounce);
        HandSelector {
            choice,
            active: match choice {
                HandChoice::Left => HandSource::Left,
                _ => HandSource::Right,
            },
            deb: [(HandSource::Right, d()), (HandSource::Left, d())],
            idle: SWITCH_IDLE_FRAMES,
            handed: None,
        }
    }

    /// Takes the debouncer of the hand taken over in the last [`HandSelector::choose`] (this
    /// frame included), `None` where the followed hand stayed. The new hand has already shown its
    /// intent for the debounce's frames: the state machine takes this history over instead of
    /// restarting it from the hand-over frame, where the first pointing of a left-handed
    /// operator, read `point` for 5 frames and then flickering with `fist` on a finger a few
    /// pixels wide, never repeated 5 frames more (randomized seed 80).
    pub fn take_handed_over(&mut self) -> Option<Debouncer> {
        self.handed.take()
    }

    /// The hand followed now.
    pub fn active(&self) -> HandSource {
        self.active
    }

    /// The hand to follow in this frame among the detections. Without a skeleton the hands are
    /// blobs, taken left to right in the image as the operator's right and left hand (an
    /// operator facing the camera), and chosen by the same rule.
    pub fn choose<'a>(&mut self, dets: &'a [HandDetection]) -> Option<&'a HandDetection> {
        let skeleton = dets
            .iter()
            .any(|d| matches!(d.source, HandSource::Right | HandSource::Left));
        let mut blobs: Vec<&HandDetection> = dets
            .iter()
            .filter(|d| d.source == HandSource::Blob)
            .collect();
        blobs.sort_by(|a, b| a.palm.cx.total_cmp(&b.palm.cx));
        let slot = |s: HandSource| -> Option<&'a HandDetection> {
            if skeleton {
                dets.iter().find(|d| d.source == s)
            } else {
                match (s, blobs.as_slice()) {
                    (HandSource::Right, [r, ..]) => Some(*r),
                    (HandSource::Left, [_, l, ..]) => Some(*l),
                    _ => None,
                }
            }
        };
        let (right, left) = (slot(HandSource::Right), slot(HandSource::Left));
        let now_r = self.deb[0].1.push(right.and_then(|d| d.raw));
        let now_l = self.deb[1].1.push(left.and_then(|d| d.raw));
        self.handed = None;
        if self.choice == HandChoice::Auto {
            let (cur, other) = match self.active {
                HandSource::Left => (now_l, now_r),
                _ => (now_r, now_l),
            };
            self.idle = if intent(cur) {
                0
            } else {
                (self.idle + 1).min(SWITCH_IDLE_FRAMES)
            };
            if intent(other) && self.idle >= SWITCH_IDLE_FRAMES {
                self.active = if self.active == HandSource::Left {
                    HandSource::Right
                } else {
                    HandSource::Left
                };
                self.idle = 0;
                let i = usize::from(self.active == HandSource::Left);
                self.handed = Some(self.deb[i].1.clone());
            }
        }
        match self.active {
            HandSource::Left => left,
            _ => right,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::gesture::DEBOUNCE_FRAMES;

    fn det(source: HandSource, g: Option<Gesture>) -> HandDetection {
        HandDetection::synthetic(source, g, 100.0)
    }

    /// Feeds `n` frames of (right, left) raw gestures; the source followed after the last.
    fn feed(s: &mut HandSelector, n: usize, r: Option<Gesture>, l: Option<Gesture>) -> HandSource {
        let dets = [det(HandSource::Right, r), det(HandSource::Left, l)];
        let mut got = HandSource::Right;
        for _ in 0..n {
            got = s.choose(&dets).unwrap().source;
        }
        got
    }

    #[test]
    fn a_confirming_fist_keeps_the_hand_and_an_idle_one_hands_over() {
        use Gesture::{Fist, Open, Point};
        let mut s = HandSelector::new(HandChoice::Auto, DEBOUNCE_FRAMES);
        // A left-handed operator: the right hand idle from the start, the left points.
        assert_eq!(feed(&mut s, 10, Some(Fist), Some(Point)), HandSource::Left);
        let mut s = HandSelector::new(HandChoice::Auto, DEBOUNCE_FRAMES);
        assert_eq!(feed(&mut s, 20, Some(Point), Some(Fist)), HandSource::Right);
        // The right confirms with a fist while the left, rising, shows open: kept for
        // SWITCH_IDLE_FRAMES (the fist's own debounce included), then handed over.
        let keep = SWITCH_IDLE_FRAMES + DEBOUNCE_FRAMES - 2;
        assert_eq!(
            feed(&mut s, keep, Some(Fist), Some(Open)),
            HandSource::Right
        );
        assert_eq!(feed(&mut s, 3, Some(Fist), Some(Open)), HandSource::Left);
        // The fixed choices never move.
        let mut s = HandSelector::new(HandChoice::Right, DEBOUNCE_FRAMES);
        assert_eq!(feed(&mut s, 40, None, Some(Point)), HandSource::Right);
    }
}
