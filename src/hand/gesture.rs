//! Gestures from finger counts (the paper's §3: fist 0, point 1, pistol 2, rock 3, open 4–6)
//! and the debouncer that publishes a gesture only after M agreeing frames.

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

/// Publishes a gesture once `m` consecutive frames agree; keeps it (hysteresis) until another
/// gesture has been seen `m` times in a row. A frame without a detection counts against the
/// candidate but does not clear the published gesture until `m` such frames.
#[derive(Clone, Debug)]
pub struct Debouncer {
    m: usize,
    candidate: Option<Gesture>,
    run: usize,
    published: Option<Gesture>,
}

impl Debouncer {
    pub fn new(m: usize) -> Self {
        Debouncer {
            m: m.max(1),
            candidate: None,
            run: 0,
            published: None,
        }
    }

    /// A debouncer that already publishes `g`, as if it had seen `m` frames of it.
    pub fn holding(m: usize, g: Gesture) -> Self {
        Debouncer {
            m: m.max(1),
            candidate: Some(g),
            run: m.max(1),
            published: Some(g),
        }
    }

    /// Feeds one frame's raw gesture (`None`: no hand); returns the published gesture.
    pub fn push(&mut self, raw: Option<Gesture>) -> Option<Gesture> {
        if raw == self.candidate {
            self.run += 1;
        } else {
            self.candidate = raw;
            self.run = 1;
        }
        if self.run >= self.m {
            self.published = self.candidate;
        }
        self.published
    }

    /// The published gesture.
    pub fn current(&self) -> Option<Gesture> {
        self.published
    }

    /// The gesture on its way to being published and how far it is (0..1), while there is one.
    pub fn pending(&self) -> Option<(Gesture, f64)> {
        match self.candidate {
            Some(g) if self.candidate != self.published => {
                Some((g, self.run as f64 / self.m as f64))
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
        let (p, f) = (Some(Gesture::Point), Some(Gesture::Fist));
        assert_eq!(d.push(p), None);
        assert_eq!(d.push(p), None);
        assert_eq!(d.push(p), p);
        assert_eq!(d.push(f), p, "one glitch frame does not switch");
        assert_eq!(d.push(p), p);
        assert_eq!(d.push(f), p);
        assert_eq!(d.push(f), p);
        assert_eq!(d.push(f), f);
        assert_eq!(d.push(None), f);
        assert_eq!(d.push(None), f);
        assert_eq!(d.push(None), None);
        assert_eq!(from_count(5), Some(Gesture::Open));
        assert_eq!(from_count(7), None);
    }
}
