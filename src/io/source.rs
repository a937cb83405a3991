//! A source of frames for the teach loop: a recording read from disk ([`super::Input`]), a
//! rendered scene, or a live stream. The loop only asks for the next frame.

use super::IoError;
use crate::frame::{Frame, Intrinsics};

/// Frames in order, with the camera they come from.
pub trait FrameSource {
    /// The camera's intrinsics.
    fn intrinsics(&self) -> Intrinsics;
    /// A name for people (file, scene or stream).
    fn name(&self) -> String;
    /// The number of frames when known in advance (for progress bars).
    fn len_hint(&self) -> Option<usize>;
    /// The next frame; `Ok(None)` at the end.
    ///
    /// # Errors
    /// A frame that cannot be read (corrupt, truncated, of the wrong size).
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError>;
    /// When the frame last returned arrived, for sources that read ahead on their own thread
    /// ([`ReadAhead`]); `None`: it arrived when it was returned.
    fn arrived(&self) -> Option<std::time::Instant> {
        None
    }
    /// For a live source that drops frames the loop is too slow for: how many it dropped once
    /// the loop had taken its first frame, and before (while the engine started). `None`: the
    /// source never drops, and `realtime` paces it by its timestamps instead.
    fn live_drops(&self) -> Option<[usize; 2]> {
        None
    }
}

/// Reads an [`super::Input`] frame by frame.
pub struct InputSource {
    pub input: super::Input,
    k: Intrinsics,
    next: usize,
}

impl InputSource {
    /// A source over `input`, which must know its intrinsics.
    pub fn new(input: super::Input) -> Result<InputSource, IoError> {
        let k = input.require_intrinsics()?;
        Ok(InputSource { input, k, next: 0 })
    }
}

impl FrameSource for InputSource {
    fn intrinsics(&self) -> Intrinsics {
        self.k
    }
    fn name(&self) -> String {
        self.input.path.display().to_string()
    }
    fn len_hint(&self) -> Option<usize> {
        Some(self.input.len())
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.next >= self.input.len() {
            return Ok(None);
        }
        let f = self.input.load(self.next)?;
        self.next += 1;
        Ok(Some(f))
    }
}

/// The most frames [`Buffered`] holds (60 s at 30 frames/s; 0.8 GB of Kinect v2 depth).
pub const MAX_BUFFERED_FRAMES: usize = 1800;

/// Every frame of another source, read before the first is delivered: a rendered scene played
/// at its timestamps behaves like a camera, whose frames cost the engine nothing to make.
pub struct Buffered {
    k: Intrinsics,
    name: String,
    frames: std::collections::VecDeque<Frame>,
}

impl Buffered {
    /// Reads all of `inner` (at most [`MAX_BUFFERED_FRAMES`]), ticking `progress` per frame.
    pub fn read_all(
        inner: &mut dyn FrameSource,
        progress: &indicatif::ProgressBar,
    ) -> Result<Buffered, IoError> {
        let mut frames = std::collections::VecDeque::new();
        while let Some(f) = inner.next_frame()? {
            if frames.len() == MAX_BUFFERED_FRAMES {
                return Err(IoError::format(
                    std::path::Path::new(&inner.name()),
                    format!("more than {MAX_BUFFERED_FRAMES} frames to hold in memory for --realtime; render it to a session first (pointpath render) and play that"),
                ));
            }
            frames.push_back(f);
            progress.inc(1);
        }
        Ok(Buffered {
            k: inner.intrinsics(),
            name: inner.name(),
            frames,
        })
    }
}

impl Buffered {
    /// The frames, in order.
    pub fn into_frames(self) -> Vec<Frame> {
        self.frames.into()
    }
}

impl FrameSource for Buffered {
    fn intrinsics(&self) -> Intrinsics {
        self.k
    }
    fn name(&self) -> String {
        self.name.clone()
    }
    fn len_hint(&self) -> Option<usize> {
        Some(self.frames.len())
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        Ok(self.frames.pop_front())
    }
}

/// How many frames a [`ReadAhead`] holds at most: 4, 133 ms at 30 frames/s, so that a
/// confirmation's work (normal frame, region growing, edge: up to ~100 ms on 2 cores) delays
/// the frames behind it instead of dropping them; the loop catches up within a few frames.
pub const READ_AHEAD_FRAMES: usize = 4;

type Item = Result<(Frame, std::time::Instant), IoError>;

/// What the reader thread and the loop share.
#[derive(Default)]
struct Queue {
    items: std::collections::VecDeque<Item>,
    ended: bool,
    /// The loop went away: the reader stops.
    abandoned: bool,
    /// The loop has taken a frame (drops before that are the start-up's).
    taken: bool,
    dropped: usize,
    dropped_startup: usize,
}

/// Reads another source on its own thread, so that a live stream is taken off the socket as it
/// arrives and each frame carries its arrival time. At most [`READ_AHEAD_FRAMES`] wait. With
/// `latest`, the reader never waits: a new frame pushes the oldest waiting one out (dropped and
/// counted), as a camera driver keeps only fresh frames; without it the reader waits for the
/// loop (and the sender with it), and nothing is lost.
pub struct ReadAhead {
    k: Intrinsics,
    name: String,
    shared: std::sync::Arc<(std::sync::Mutex<Queue>, std::sync::Condvar)>,
    last: Option<std::time::Instant>,
    done: bool,
}

impl ReadAhead {
    /// Starts reading `inner` on a new thread.
    pub fn new(mut inner: Box<dyn FrameSource + Send>, latest: bool) -> ReadAhead {
        let (k, name) = (inner.intrinsics(), inner.name());
        let shared = std::sync::Arc::new((
            std::sync::Mutex::new(Queue::default()),
            std::sync::Condvar::new(),
        ));
        let sh = shared.clone();
        std::thread::spawn(move || loop {
            let item = match inner.next_frame() {
                Ok(Some(f)) => Some(Ok((f, std::time::Instant::now()))),
                Ok(None) => None,
                Err(e) => Some(Err(e)),
            };
            let (lock, cv) = &*sh;
            let Ok(mut q) = lock.lock() else { break };
            let Some(item) = item else {
                q.ended = true;
                cv.notify_all();
                break;
            };
            let stop = item.is_err();
            if latest {
                if q.items.len() >= READ_AHEAD_FRAMES && q.items.front().is_some_and(|i| i.is_ok())
                {
                    q.items.pop_front();
                    if q.taken {
                        q.dropped += 1;
                    } else {
                        q.dropped_startup += 1;
                    }
                }
            } else {
                while q.items.len() >= READ_AHEAD_FRAMES && !q.abandoned {
                    q = match cv.wait(q) {
                        Ok(q) => q,
                        Err(_) => return,
                    };
                }
            }
            if q.abandoned {
                break;
            }
            q.items.push_back(item);
            if stop {
                q.ended = true;
            }
            cv.notify_all();
            if stop {
                break;
            }
        });
        ReadAhead {
            k,
            name,
            shared,
            last: None,
            done: false,
        }
    }
}

impl Drop for ReadAhead {
    fn drop(&mut self) {
        let (lock, cv) = &*self.shared;
        if let Ok(mut q) = lock.lock() {
            q.abandoned = true;
        }
        cv.notify_all();
    }
}

impl FrameSource for ReadAhead {
    fn intrinsics(&self) -> Intrinsics {
        self.k
    }
    fn name(&self) -> String {
        self.name.clone()
    }
    fn len_hint(&self) -> Option<usize> {
        None
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.done {
            return Ok(None);
        }
        let (lock, cv) = &*self.shared;
        let mut q = lock
            .lock()
            .map_err(|_| IoError::format(std::path::Path::new(&self.name), "the reader stopped"))?;
        loop {
            if let Some(item) = q.items.pop_front() {
                q.taken = true;
                cv.notify_all();
                return match item {
                    Ok((f, at)) => {
                        self.last = Some(at);
                        Ok(Some(f))
                    }
                    Err(e) => {
                        self.done = true;
                        Err(e)
                    }
                };
            }
            if q.ended {
                self.done = true;
                return Ok(None);
            }
            q = cv.wait(q).map_err(|_| {
                IoError::format(std::path::Path::new(&self.name), "the reader stopped")
            })?;
        }
    }
    fn arrived(&self) -> Option<std::time::Instant> {
        self.last
    }
    fn live_drops(&self) -> Option<[usize; 2]> {
        let q = self.shared.0.lock().ok()?;
        Some([q.dropped, q.dropped_startup])
    }
}
