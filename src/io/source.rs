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
