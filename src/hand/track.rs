//! Hands over a sequence: detection per frame with a debouncer per hand, the way `pointpath
//! hand` reports them. Frames go in one at a time, so nothing grows with the recording.

use super::gesture::{Debouncer, Gesture};
use super::{detect_bg, HandDetection, HandParams, HandSource};
use crate::frame::{Frame, Intrinsics};
use serde::Serialize;

/// One hand of one frame: which it is, what was detected, the debounced gesture.
#[derive(Clone, Debug, Serialize)]
pub struct TrackedHand {
    /// `right`, `left` (from the skeleton), or `blob`, `blob2` (without one, left to right).
    pub side: &'static str,
    pub detection: HandDetection,
    pub debounced: Option<Gesture>,
}

/// The hands of one frame.
#[derive(Clone, Debug, Serialize)]
pub struct FrameHands {
    pub index: u32,
    pub t_ms: f64,
    pub hands: Vec<TrackedHand>,
}

/// Detects and debounces the hands of successive frames.
pub struct HandTracker {
    k: Intrinsics,
    p: HandParams,
    bg: Option<crate::background::Background>,
    deb: [(&'static str, Debouncer); 4],
}

impl HandTracker {
    /// `learn_background`: learn the static scene behind the hands frame by frame, keeping the
    /// detected hands out of it, as the teach loop does; else no background.
    pub fn new(k: Intrinsics, p: HandParams, learn_background: bool) -> Self {
        let bg =
            learn_background.then(|| crate::background::Background::new(k, Default::default()));
        let d = || Debouncer::new(p.debounce);
        HandTracker {
            k,
            p,
            bg,
            deb: [("right", d()), ("left", d()), ("blob", d()), ("blob2", d())],
        }
    }

    /// The settings.
    pub fn params(&self) -> &HandParams {
        &self.p
    }

    /// Detects the hands of `f` and advances each hand's debouncer.
    pub fn push(&mut self, f: &Frame) -> FrameHands {
        let dets = match &self.bg {
            Some(b) => super::detect_learned(f, &self.k, &self.p, b),
            None => detect_bg(f, &self.k, &self.p, None),
        };
        if let Some(b) = self.bg.as_mut() {
            super::learn_background(b, &f.depth, &dets, &self.k);
        }
        let mut blobs = 0;
        let hands = dets
            .into_iter()
            .map(|d| {
                // Skeleton-free blobs come left to right: the first is the operator's right hand.
                let side = match d.source {
                    HandSource::Right => "right",
                    HandSource::Left => "left",
                    HandSource::Blob => {
                        blobs += 1;
                        if blobs == 1 {
                            "blob"
                        } else {
                            "blob2"
                        }
                    }
                };
                let deb = self
                    .deb
                    .iter_mut()
                    .find(|(s, _)| *s == side)
                    .map(|(_, d)| d)
                    .expect("every side has a debouncer");
                let debounced = deb.push(d.raw);
                TrackedHand {
                    side,
                    detection: d,
                    debounced,
                }
            })
            .collect();
        FrameHands {
            index: f.index,
            t_ms: f.t_ms,
            hands,
        }
    }
}

impl FrameHands {
    /// One line per hand (or "no hand") for the terminal.
    pub fn summary(&self) -> String {
        if self.hands.is_empty() {
            return format!("frame {:>5}: no hand\n", self.index);
        }
        let mut s = String::new();
        for h in &self.hands {
            let d = &h.detection;
            s += &format!(
                "frame {:>5} {:>5}: palm ({:.0}, {:.0}) r {:.1} px, {} tips, raw {:?}, debounced {:?}{}\n",
                self.index,
                h.side,
                d.palm.cx,
                d.palm.cy,
                d.palm.r,
                d.tips.len(),
                d.raw,
                h.debounced,
                d.pointing
                    .map(|t| format!(", tip ({:.0}, {:.0}) at {:.3} m", t.px[0], t.px[1], t.p[2]))
                    .unwrap_or_default()
            );
        }
        s
    }
}

/// Streams the hands of successive frames as one JSON document,
/// `{"params": {…}, "frames": [{…}, …]}`, without holding the frames.
pub struct JsonStream<W: std::io::Write> {
    w: W,
    first: bool,
}

impl<W: std::io::Write> JsonStream<W> {
    /// Writes the document's head.
    pub fn begin(mut w: W, p: &HandParams) -> std::io::Result<Self> {
        let head = serde_json::to_string(p).map_err(std::io::Error::other)?;
        write!(w, "{{\"params\": {head}, \"frames\": [")?;
        Ok(JsonStream { w, first: true })
    }

    /// Appends one frame.
    pub fn push(&mut self, f: &FrameHands) -> std::io::Result<()> {
        let s = serde_json::to_string(f).map_err(std::io::Error::other)?;
        write!(self.w, "{}\n{s}", if self.first { "" } else { "," })?;
        self.first = false;
        Ok(())
    }

    /// Closes the document and flushes; returns the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        write!(self.w, "\n]}}\n")?;
        self.w.flush()?;
        Ok(self.w)
    }
}
