//! Which hand the teach-in follows: the right, the left, or (by default) the one that shows an
//! intent (points, opens the menu, jogs, undoes), so that left-handed operators and mirrored
//! set-ups teach without a setting while the idle hand, held in a fist, never takes over.

use crate::hand::gesture::{Debouncer, Gesture, DEBOUNCE_FRAMES};
use crate::hand::{HandDetection, HandSource};
use serde::Serialize;

/// The hand that gives the gestures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum HandChoice {
    Right,
    Left,
    /// The hand whose debounced gesture last turned to an intent (point, pistol, rock or open)
    /// while the followed hand showed none; the right hand until one does.
    Auto,
}

/// Keeps the choice between frames, with a debouncer per hand for the choice alone.
#[derive(Clone, Debug)]
pub struct HandSelector {
    choice: HandChoice,
    active: HandSource,
    deb: [(HandSource, Debouncer); 2],
}

fn intent(g: Option<Gesture>) -> bool {
    matches!(
        g,
        Some(Gesture::Point | Gesture::Pistol | Gesture::Rock | Gesture::Open)
    )
}

impl HandSelector {
    pub fn new(choice: HandChoice) -> Self {
        let d = || Debouncer::new(DEBOUNCE_FRAMES);
        HandSelector {
            choice,
            active: match choice {
                HandChoice::Left => HandSource::Left,
                _ => HandSource::Right,
            },
            deb: [(HandSource::Right, d()), (HandSource::Left, d())],
        }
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
        if self.choice == HandChoice::Auto {
            let (cur, other) = match self.active {
                HandSource::Left => (now_l, now_r),
                _ => (now_r, now_l),
            };
            if intent(other) && !intent(cur) {
                self.active = if self.active == HandSource::Left {
                    HandSource::Right
                } else {
                    HandSource::Left
                };
            }
        }
        match self.active {
            HandSource::Left => left,
            _ => right,
        }
    }
}
