//! The static scene behind the operator, learned per pixel from the frames as they come: what
//! the normal frame is built from and what a hand stands in front of.
//!
//! Each pixel keeps the running mean and variance of the depths it has seen on the static
//! surface. A nearer depth is an occluder (a hand, an arm, the body moving) and leaves the model
//! alone; a farther depth that persists for [`BackgroundParams::reveal_frames`] frames means the
//! pixel was occluded when first seen (a hand raised from the first frame) and becomes the model;
//! a nearer depth that persists for [`BackgroundParams::settle_frames`] frames is a new static
//! object. So the model needs no hands-down period: every surface a hand has once left is known.
//! The foreground test is per pixel: nearer than the model by more than
//! `max(min_margin_mm, k_sigma · σ)`, with σ the pixel's own measured noise, so it adapts to
//! time-of-flight noise, structured-light quantisation steps and distance alike.
//!
//! A revealed surface is adopted only where at least half of the pixel's 8 neighbours are
//! revealed in the same frame: a hand moving away uncovers a patch, while the mixed pixels that
//! flicker along a silhouette are lines and stay out. Each pixel also keeps its last
//! [`RING`] samples that are no occluder (not nearer than the model), so the paper's averaged
//! normal frame can be built per pixel from unoccluded samples only
//! ([`Background::frames_for_chain`]); with nothing in front, that is the paper's average of the
//! last 5 frames exactly.

use crate::frame::Intrinsics;

/// Settings of the model.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BackgroundParams {
    /// Samples a pixel's mean averages at most (older ones fade out), so the model follows slow
    /// changes.
    pub max_samples: u16,
    /// A farther depth persisting this many frames replaces the model (the surface revealed).
    pub reveal_frames: u16,
    /// A nearer depth persisting this many frames replaces the model (a new static object);
    /// 10 s at 30 frames/s, longer than a hand is held still while teaching.
    pub settle_frames: u16,
    /// Smallest foreground margin, mm.
    pub min_margin_mm: f32,
    /// Foreground margin in units of the pixel's noise σ.
    pub k_sigma: f32,
    /// A depth within this many σ (at least `min_margin_mm`) of the mean updates it.
    pub match_sigma: f32,
}

impl Default for BackgroundParams {
    fn default() -> Self {
        BackgroundParams {
            max_samples: 60,
            reveal_frames: 3,
            settle_frames: 300,
            min_margin_mm: 8.0,
            k_sigma: 4.0,
            match_sigma: 4.0,
        }
    }
}

/// Background samples kept per pixel for the normal frame (the paper's 5 averaged frames).
pub const RING: usize = 5;

/// The per-pixel background model.
#[derive(Clone, Debug)]
pub struct Background {
    k: Intrinsics,
    p: BackgroundParams,
    mean: Vec<f32>,
    var: Vec<f32>,
    n: Vec<u16>,
    cand: Vec<f32>,
    cand_run: Vec<u16>,
    near_run: Vec<u16>,
    /// The last RING background samples of each pixel (0 = none), written at `ring_pos`.
    ring: Vec<[u16; RING]>,
    ring_pos: Vec<u8>,
    /// This frame's class of each pixel (for the neighbourhood test of a reveal).
    class: Vec<u8>,
    /// This frame's known occluders ([`Background::push_except`]), and for how many frames in
    /// a row each pixel has been one.
    skip: Vec<u8>,
    skip_run: Vec<u16>,
    frames: usize,
}

/// A pixel a detector calls an occluder for longer than this (3 s at 30 frames/s, over twice
/// the longest hold of a gesture) is learned anyway: a detector's mistake cannot keep a surface
/// out of the model for good.
pub const MAX_OCCLUDED_FRAMES: u16 = 90;

/// Frames a pixel stays an occluder after a detector last called it one (0.5 s at 30 frames/s).
pub const OCCLUDER_HOLD_FRAMES: u8 = 15;

const MATCH: u8 = 1;
const FARTHER: u8 = 2;
const NEARER: u8 = 3;

/// A prior noise σ (mm) for a pixel with few samples: the larger of a time-of-flight sensor's
/// (about 1.5 mm) and a structured-light sensor's depth step (z²/(8·f·b), 2.9 mm at 1 m), so
/// that a young model neither swallows a hand nor splits a quantised surface.
fn prior_sigma(mm: f32) -> f32 {
    let z = mm / 1000.0;
    (1.5f32).max(2.9 * z * z)
}

impl Background {
    pub fn new(k: Intrinsics, p: BackgroundParams) -> Self {
        let n = k.len();
        Background {
            k,
            p,
            mean: vec![0.0; n],
            var: vec![0.0; n],
            n: vec![0; n],
            cand: vec![0.0; n],
            cand_run: vec![0; n],
            near_run: vec![0; n],
            ring: vec![[0; RING]; n],
            ring_pos: vec![0; n],
            class: vec![0; n],
            skip: vec![0; n],
            skip_run: vec![0; n],
            frames: 0,
        }
    }

    /// Frames seen.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The camera.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.k
    }

    /// The pixel's noise σ, mm: its measured spread once it has 10 samples, the prior before.
    pub fn sigma(&self, i: usize) -> f32 {
        if self.n[i] >= 10 {
            self.var[i].max(0.0).sqrt().max(0.5)
        } else {
            prior_sigma(self.mean[i])
        }
    }

    /// The foreground margin at pixel `i`, mm.
    pub fn margin_mm(&self, i: usize) -> f32 {
        (self.p.k_sigma * self.sigma(i)).max(self.p.min_margin_mm)
    }

    fn record(&mut self, i: usize, d: u16) {
        let pos = self.ring_pos[i] as usize;
        self.ring[i][pos] = d;
        self.ring_pos[i] = ((pos + 1) % RING) as u8;
    }

    fn reset(&mut self, i: usize, d: f32) {
        self.mean[i] = d;
        self.var[i] = 0.0;
        self.n[i] = 1;
        self.cand_run[i] = 0;
        self.near_run[i] = 0;
        self.ring[i] = [0; RING];
        self.ring_pos[i] = 0;
        self.record(i, d.round() as u16);
    }

    /// Takes one frame (mm, 0 = no data) into the model.
    pub fn push(&mut self, depth: &[u16]) {
        self.push_except(depth, &[]);
    }

    /// [`Background::push`], with the pixels (image indices) a detector knows to be an
    /// occluder left out: a hand held still, or raised before the first frame, then never enters
    /// the model, and its first sight is no background.
    pub fn push_except(&mut self, depth: &[u16], occluders: &[u32]) {
        if depth.len() != self.mean.len() {
            return;
        }
        // A detector misses a hand now and then: a pixel stays an occluder for
        // OCCLUDER_HOLD_FRAMES after it was last called one, so one missed frame does not
        // teach the model a hand.
        self.skip.iter_mut().for_each(|s| *s = s.saturating_sub(1));
        for &i in occluders {
            if let Some(s) = self.skip.get_mut(i as usize) {
                *s = OCCLUDER_HOLD_FRAMES;
            }
        }
        self.frames += 1;
        let p = self.p;
        let w = self.k.width as usize;
        let h = self.k.height as usize;
        for (i, &d) in depth.iter().enumerate() {
            self.class[i] = 0;
            if self.skip[i] > 0 && self.skip_run[i] < MAX_OCCLUDED_FRAMES {
                self.skip_run[i] += 1;
                continue;
            }
            self.skip_run[i] = 0;
            let m = self.mean[i];
            if d == 0 {
                if m == 0.0 {
                    // Known empty (beyond the range, a window): count it.
                    self.near_run[i] = 0;
                    self.cand_run[i] = self.cand_run[i].saturating_add(1);
                }
                continue;
            }
            let df = d as f32;
            if m == 0.0 {
                // A pixel seen empty for a while takes a surface only when it stays (a hand
                // moving into the empty view is no background); a pixel never seen takes the
                // first one.
                if self.cand_run[i] >= p.reveal_frames {
                    self.near_run[i] = self.near_run[i].saturating_add(1);
                    if self.near_run[i] >= p.settle_frames {
                        self.reset(i, df);
                    }
                    continue;
                }
                self.reset(i, df);
                self.class[i] = MATCH;
                continue;
            }
            let tol = (p.match_sigma * self.sigma(i)).max(p.min_margin_mm);
            if (df - m).abs() <= tol {
                // Welford's update with the count capped: an exponential forget beyond it.
                let n = (self.n[i] + 1).min(p.max_samples);
                let delta = df - m;
                let mean = m + delta / n as f32;
                self.var[i] += (delta * (df - mean) - self.var[i]) / n as f32;
                self.mean[i] = mean;
                self.n[i] = n;
                self.cand_run[i] = 0;
                self.near_run[i] = 0;
                self.record(i, d);
                self.class[i] = MATCH;
            } else if df > m {
                // Farther: the model was an occluder if this persists (and its patch agrees).
                if self.cand_run[i] > 0 && (df - self.cand[i]).abs() <= tol {
                    self.cand_run[i] = self.cand_run[i].saturating_add(1);
                } else {
                    self.cand[i] = df;
                    self.cand_run[i] = 1;
                }
                // Not an occluder: a mixed pixel at a silhouette, or the surface revealed.
                self.record(i, d);
                self.class[i] = FARTHER;
            } else {
                self.near_run[i] = self.near_run[i].saturating_add(1);
                if self.near_run[i] >= p.settle_frames {
                    self.reset(i, df);
                    self.class[i] = MATCH;
                } else {
                    self.class[i] = NEARER;
                }
            }
        }
        // An occluder is a patch: a nearer sample most of whose neighbours are nearer too. A
        // lone nearer sample (a silhouette's pixel flickering between its surfaces) is no
        // occluder, and the normal frame's samples keep it.
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if self.class[i] == NEARER && self.neighbours(x, y, NEARER) < 4 {
                    self.record(i, depth[i]);
                }
            }
        }
        // Reveals: a farther depth that persisted, where most neighbours are revealed too.
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if self.class[i] != FARTHER || self.cand_run[i] < p.reveal_frames {
                    continue;
                }
                if self.neighbours(x, y, FARTHER) >= 4 {
                    let c = self.cand[i];
                    self.reset(i, c);
                }
            }
        }
    }

    /// How many of (x, y)'s 8 neighbours are of class `c` this frame.
    fn neighbours(&self, x: usize, y: usize, c: u8) -> usize {
        let (w, h) = (self.k.width as i64, self.k.height as i64);
        let mut n = 0;
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if (dx, dy) != (0, 0)
                    && xx >= 0
                    && yy >= 0
                    && xx < w
                    && yy < h
                    && self.class[(yy * w + xx) as usize] == c
                {
                    n += 1;
                }
            }
        }
        n
    }

    /// The last background samples of every pixel as [`RING`] frames (mm, 0 = none), for the
    /// averaging normal-frame chain: each pixel's own unoccluded samples.
    pub fn frames_for_chain(&self) -> Vec<Vec<u16>> {
        (0..RING)
            .map(|j| self.ring.iter().map(|r| r[j]).collect())
            .collect()
    }

    /// True when the model holds a surface at pixel `i` (it has seen one there, unoccluded).
    pub fn knows(&self, i: usize) -> bool {
        self.mean[i] != 0.0
    }

    /// True when depth `d` (mm) at pixel `i` stands in front of the background (a pixel with no
    /// background yet counts as in front).
    pub fn in_front(&self, i: usize, d: u16) -> bool {
        d > 0 && (!self.knows(i) || (d as f32) < self.mean[i] - self.margin_mm(i))
    }

    /// The model's depth, mm (0 where unknown), rounded.
    pub fn depth_mm(&self) -> Vec<u16> {
        self.mean
            .iter()
            .map(|&m| m.round().clamp(0.0, 65535.0) as u16)
            .collect()
    }

    /// The model's depth at pixel `i`, mm (0 = unknown).
    pub fn at(&self, i: usize) -> f32 {
        self.mean[i]
    }

    /// Per-pixel foreground margins, mm (for detectors that take slices).
    pub fn margins_mm(&self) -> Vec<u16> {
        (0..self.mean.len())
            .map(|i| self.margin_mm(i).round().clamp(1.0, 65535.0) as u16)
            .collect()
    }

    /// Share of pixels with a model.
    pub fn coverage(&self) -> f64 {
        self.mean.iter().filter(|&&m| m > 0.0).count() as f64 / self.mean.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics::centred(4, 1, 100.0)
    }

    #[test]
    fn a_revealed_patch_is_adopted_and_a_flickering_line_is_not() {
        let k = Intrinsics::centred(9, 9, 100.0);
        let mut b = Background::new(k, BackgroundParams::default());
        // A hand (1.0 m) over the 3×3 centre at first, the wall at 1.5 m elsewhere.
        let frame = |hand: bool, line: bool| -> Vec<u16> {
            (0..81)
                .map(|i| {
                    let (x, y) = (i % 9, i / 9);
                    if hand && (3..6).contains(&x) && (3..6).contains(&y) {
                        1000
                    } else if line && x == 1 {
                        1800
                    } else {
                        1500
                    }
                })
                .collect()
        };
        for _ in 0..5 {
            b.push(&frame(true, false));
        }
        assert_eq!(b.at(4 * 9 + 4), 1000.0);
        for _ in 0..5 {
            b.push(&frame(false, true));
        }
        assert!(
            (b.at(4 * 9 + 4) - 1500.0).abs() < 1.0,
            "the patch is revealed"
        );
        assert!(
            (b.at(4 * 9 + 1) - 1500.0).abs() < 1.0,
            "a flickering line stays out"
        );
        let f = b.frames_for_chain();
        assert_eq!(f.len(), RING);
        assert!(f
            .iter()
            .all(|fr| fr[4 * 9 + 4] == 0 || fr[4 * 9 + 4] == 1500));
    }

    #[test]
    fn an_occluder_is_ignored_a_revealed_surface_adopted_and_a_settled_object_too() {
        let mut b = Background::new(k(), BackgroundParams::default());
        // Pixel 0: a hand at 1.0 m from the start, then the wall at 1.5 m appears.
        // Pixel 1: the wall, then a hand passes in front for 20 frames.
        // Pixel 2: the wall, then a box is put down for good.
        for _ in 0..5 {
            b.push(&[1000, 1500, 1500, 0]);
        }
        assert_eq!(b.at(0), 1000.0);
        for f in 0..20 {
            b.push(&[1500, 1100, if f < 2 { 1500 } else { 1200 }, 0]);
        }
        // A one-row image: pixel 0 has one neighbour, so no patch can agree.
        assert_eq!(b.at(0), 1000.0, "a lone pixel is not revealed");
        assert!((b.at(1) - 1500.0).abs() < 0.5, "the hand did not enter");
        assert!(b.in_front(1, 1100));
        assert!(!b.in_front(1, 1498));
        assert!(b.in_front(3, 900), "no model: in front");
        for _ in 0..400 {
            b.push(&[1500, 1500, 1200, 0]);
        }
        assert_eq!(b.at(2).round(), 1200.0, "settled after 10 s");
    }

    #[test]
    fn a_known_occluder_stays_out_until_a_detector_has_held_it_too_long() {
        let mut b = Background::new(k(), BackgroundParams::default());
        // Pixel 0: a hand raised before the first frame, called an occluder; then it leaves.
        // Pixel 1: the wall. Pixel 2: called an occluder for ever (a detector's mistake).
        for _ in 0..30 {
            b.push_except(&[1000, 1500, 1200, 0], &[0, 2]);
        }
        assert_eq!(b.at(0), 0.0, "the hand never entered");
        assert_eq!(b.at(1), 1500.0);
        // One missed detection does not teach the model the hand (the hold).
        b.push_except(&[1000, 1500, 1200, 0], &[2]);
        assert_eq!(b.at(0), 0.0, "held through a missed frame");
        for _ in 0..(OCCLUDER_HOLD_FRAMES as usize + 1) {
            b.push_except(&[1500, 1500, 1200, 0], &[2]);
        }
        assert_eq!(
            b.at(0),
            1500.0,
            "the surface behind the hand is its first sight"
        );
        for _ in 0..MAX_OCCLUDED_FRAMES {
            b.push_except(&[1500, 1500, 1200, 0], &[2]);
        }
        assert_eq!(
            b.at(2),
            1200.0,
            "an occluder called for over 3 s is learned anyway"
        );
    }

    #[test]
    fn the_margin_follows_the_measured_noise() {
        let mut b = Background::new(k(), BackgroundParams::default());
        let mut r = crate::rng::Rng::new(&[3]);
        for _ in 0..200 {
            let quiet = (1000.0 + r.normal() * 0.5) as u16;
            let noisy = (2000.0 + r.normal() * 6.0) as u16;
            b.push(&[quiet, noisy, 0, 0]);
        }
        assert!((b.margin_mm(0) - 8.0).abs() < 1e-3, "{}", b.margin_mm(0));
        let m = b.margin_mm(1);
        assert!(m > 18.0 && m < 32.0, "4σ of 6 mm, got {m}");
    }
}
