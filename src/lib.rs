//! pointpath: teach an industrial robot a glue or weld path by pointing at a depth camera.

pub mod cli;
pub mod frame;
pub mod io;
pub mod rng;
pub mod scene;
pub mod viz;

pub use frame::{Body, Frame, Intrinsics, Joint, TrackingState};
