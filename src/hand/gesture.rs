//! Gestures from finger counts (the paper's §3: fist 0, point 1, pistol 2, rock 3, open 4–6)
//! and the debouncer that publishes a gesture after M agreeing frames (a fist: M of the last M + 2).

/// Hand gestures of the paper's §3, by number of extended fingers.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Gesture {
    Fist,
    Point,
    Pistol,
    Rock,
    Open,
}

impl Gesture {
    pub const ALL: [Gesture; 5] = [
        Gesture::Fist,
        Gesture::Point,
        Gesture::Pistol,
        Gesture::Rock,
        Gesture::Open,
    ];

    /// Lower-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Gesture::Fist => "fist",
            Gesture::Point => "point",
            Gesture::Pistol => "pistol",
            Gesture::Rock => "rock",
            Gesture::Open => "open",
        }
    }

    /// Parses a lower-case name.
    pub fn parse(s: &str) -> Result<Gesture, String> {
        Gesture::ALL
            .into_iter()
            .find(|g| g.name() == s)
            .ok_or_else(|| {
                format!("unknown gesture '{s}' (expected fist, point, pistol, rock or open)")
            })
    }

    /// Extended fingers: thumb, index, middle, ring, little.
    pub fn extended(self) -> [bool; 5] {
        match self {
            Gesture::Fist => [false; 5],
            Gesture::Point => [false, true, false, false, false],
            Gesture::Pistol => [true, true, false, false, false],
            Gesture::Rock => [true, true, false, false, true],
            Gesture::Open => [true; 5],
        }
    }

    /// Number of extended fingers.
    pub fn fingers(self) -> u32 {
        self.extended().iter().filter(|&&e| e).count() as u32
    }
}

/// Gesture of a finger count: 0 fist, 1 point, 2 pistol, 3 rock, 4–6 open, more: none.
pub fn from_count(n: usize) -> Option<Gesture> {
    match n {
        0 => Some(Gesture::Fist),
        1 => Some(Gesture::Point),
        2 => Some(Gesture::Pistol),
        3 => Some(Gesture::Rock),
        4..=6 => Some(Gesture::Open),
        _ => None,
    }
}

/// Frames a new raw gesture must repeat before it is published (5 frames = 1/6 s at the Kinect's
/// 30 fps; the paper debounces over consecutive frames, §3).
pub const DEBOUNCE_FRAMES: usize = 5;

/// Frames of other readings a confirming fist's run may hold ([`Debouncer`]): `fist` is
/// published once it is `m` of the last `m` + 2 frames, every other reading after `m`
/// consecutive frames. With `m` consecutive frames only, one misread in every five restarted a
/// fist's count: on randomized teach-ins a confirming fist read `point` in 10 of 40 frames, never
/// 5 fists in a row, and was never published (tuning seed 264), so the pointing ran on into the
/// next hold. The fist is what confirms a plane and stops a jog, so it may come a frame early;
/// a `point` that may (the same slack for every reading) was published on the open hands of an
/// operator lowering them without a skeleton (the built-in aluminium angle: point, pistol and
/// point mixed) and saved a third plane. From `m` = 4 on (the default is 5), a hand alternating
/// between fist and another reading publishes no fist. A thin finger pointing from 2 m or more
/// (its flying pixels cut it) reads `point` and `fist` in turn, never five points in a row
/// (tuning seeds 96, 182, 296): `point` gets the same slack where the other readings are `fist`
/// only (never pistol, open or no hand; not for the hand selector's [`Debouncer::strict`]; and
/// not while the fist that confirmed a plane rests where it did, [`crate::teach::STILL_PALM_M`]),
/// and a point it publishes on a fist's misreads is held
/// for under [`crate::teach::MIN_POINT_HOLD_MS`] before the fist comes back, too short to
/// confirm.
pub const FIST_SLACK_FRAMES: usize = 2;

/// Publishes a reading once `m` consecutive frames agree on it (`fist`: once it is `m` of the
/// last `m` + [`FIST_SLACK_FRAMES`] frames, the newest among them; `point` likewise where every
/// other reading among those frames is `fist`); keeps it (hysteresis) until
/// another reading is published. A frame without a detection is a reading of its own (`None`):
/// it counts against the candidate, and clears the published gesture after `m` such frames.
#[derive(Clone, Debug)]
pub struct Debouncer {
    m: usize,
    /// The last `m` + [`FIST_SLACK_FRAMES`] readings, newest last.
    recent: std::collections::VecDeque<Option<Gesture>>,
    /// How many of the newest readings are the same.
    run: usize,
    published: Option<Gesture>,
    /// Whether `point` gets the fist's slack among fists ([`FIST_SLACK_FRAMES`]).
    point_slack: bool,
}

impl Debouncer {
    pub fn new(m: usize) -> Self {
        Debouncer {
            m: m.max(1),
            recent: std::collections::VecDeque::new(),
            run: 0,
            published: None,
            point_slack: true,
        }
    }

    /// As [`Debouncer::new`], with `point` published only after `m` in a row: the other hand's
    /// debouncer that decides whether it takes over ([`crate::teach::hands`]). An idle hand's
    /// fist misread as `point` now and then, under the slack, took over from the pointing hand
    /// mid-confirmation (tuning seed 273).
    pub fn strict(m: usize) -> Self {
        Debouncer {
            point_slack: false,
            ..Debouncer::new(m)
        }
    }

    /// This debouncer, its history kept, with `point`'s slack as [`Debouncer::new`] gives it.
    pub fn with_point_slack(self) -> Self {
        Debouncer {
            point_slack: true,
            ..self
        }
    }

    /// A debouncer that already publishes `g`, as if it had seen `m` frames of it.
    pub fn holding(m: usize, g: Gesture) -> Self {
        let mut d = Debouncer::new(m);
        for _ in 0..d.m {
            d.push(Some(g));
        }
        d
    }

    /// How far `g` is toward being published, in frames.
    fn support(&self, g: Option<Gesture>) -> usize {
        if g == Some(Gesture::Fist) {
            self.recent.iter().filter(|&&r| r == g).count()
        } else if g == Some(Gesture::Point)
            && self.point_slack
            && self.recent.back() == Some(&g)
            && self
                .recent
                .iter()
                .all(|&r| r == g || r == Some(Gesture::Fist))
        {
            self.recent.iter().filter(|&&r| r == g).count()
        } else if self.recent.back() == Some(&g) {
            self.run
        } else {
            0
        }
    }

    /// Feeds one frame's raw gesture (`None`: no hand); returns the published gesture.
    pub fn push(&mut self, raw: Option<Gesture>) -> Option<Gesture> {
        self.run = if self.recent.back() == Some(&raw) {
            self.run + 1
        } else {
            1
        };
        if self.recent.len() == self.m + FIST_SLACK_FRAMES {
            self.recent.pop_front();
        }
        self.recent.push_back(raw);
        if raw != self.published && self.support(raw) >= self.m {
            self.published = raw;
        }
        self.published
    }

    /// Gives `point` the fist's slack, or takes it away (as [`Debouncer::strict`]), its
    /// history kept.
    pub fn set_point_slack(&mut self, on: bool) {
        self.point_slack = on;
    }

    /// The published gesture.
    pub fn current(&self) -> Option<Gesture> {
        self.published
    }

    /// The gesture on its way to being published and how far it is (0..1), while there is one:
    /// the newest reading, where it differs from the published one.
    pub fn pending(&self) -> Option<(Gesture, f64)> {
        match self.recent.back().copied().flatten() {
            Some(g) if Some(g) != self.published => {
                Some((g, self.support(Some(g)) as f64 / self.m as f64))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn publishes_after_m_frames_and_holds_through_glitches() {
        let mut d = Debouncer::new(3);
        let (p, f, o) = (
            Some(Gesture::Point),
            Some(Gesture::Fist),
            Some(Gesture::Open),
        );
        assert_eq!(d.push(p), None);
        assert_eq!(d.push(p), None);
        assert_eq!(d.push(p), p);
        assert_eq!(d.push(f), p, "one glitch frame does not switch");
        assert_eq!(d.push(p), p);
        assert_eq!(d.push(f), p);
        // Fist is now 3 of the last 5 (p p f p f f): published, the glitch inside its run kept.
        assert_eq!(d.push(f), f);
        assert_eq!(d.push(None), f);
        assert_eq!(d.push(None), f);
        assert_eq!(d.push(None), None);
        // Every other reading needs m in a row: o o p o o p never publishes open.
        for _ in 0..4 {
            assert_eq!(d.push(o), None);
            assert_eq!(d.push(o), None);
            assert_eq!(d.push(p), None);
        }
        assert_eq!(from_count(5), Some(Gesture::Open));
        assert_eq!(from_count(7), None);
    }

    #[test]
    fn a_fist_alternating_with_a_point_is_not_published() {
        let mut d = Debouncer::holding(DEBOUNCE_FRAMES, Gesture::Point);
        let (p, f) = (Some(Gesture::Point), Some(Gesture::Fist));
        for _ in 0..10 {
            assert_eq!(d.push(f), p);
            assert_eq!(d.push(p), p);
        }
        // After a steady point, 4 fists, a misread, one more fist: 5 of the last 7.
        for g in [p, p, p, f, f, f, f] {
            assert_eq!(d.push(g), p);
        }
        assert_eq!(d.push(p), p);
        assert_eq!(d.push(f), f);
    }

    #[test]
    fn a_point_broken_by_fists_alone_is_published() {
        let (p, f, o) = (
            Some(Gesture::Point),
            Some(Gesture::Fist),
            Some(Gesture::Open),
        );
        // A thin finger's point, read fist now and then: 5 of the last 7, the rest fists.
        let mut d = Debouncer::holding(DEBOUNCE_FRAMES, Gesture::Fist);
        for g in [p, f, p, p, f, p] {
            assert_eq!(d.push(g), f);
        }
        assert_eq!(d.push(p), p);
        // Five points of the last seven with an open hand or no hand among the others wait for
        // five in a row; with fists alone they do not.
        for (other, published) in [(o, f), (None, f), (f, p)] {
            let mut d = Debouncer::holding(DEBOUNCE_FRAMES, Gesture::Fist);
            for g in [other, p, p, f, p, p] {
                assert_eq!(d.push(g), f, "{other:?}");
            }
            assert_eq!(d.push(p), published, "{other:?}");
        }
        // The other hand's debouncer, which decides a hand-over, waits for five in a row.
        let mut d = Debouncer::strict(DEBOUNCE_FRAMES).with_point_slack();
        let mut strict = Debouncer::strict(DEBOUNCE_FRAMES);
        for g in [f, f, f, f, f, p, f, p, p, f, p] {
            assert_eq!(d.push(g), strict.push(g));
        }
        assert_eq!(d.push(p), p);
        assert_eq!(strict.push(p), f);
        // Points alternating with fists never make 5 of 7.
        let mut d = Debouncer::holding(DEBOUNCE_FRAMES, Gesture::Fist);
        for _ in 0..10 {
            assert_eq!(d.push(p), f);
            assert_eq!(d.push(f), f);
        }
    }
}
