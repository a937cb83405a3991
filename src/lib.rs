//! pointpath: teach an industrial robot a glue or weld path by pointing at a depth camera.

pub mod background;
pub mod chain;
pub mod cli;
pub mod cpu;
pub mod edge;
pub mod eval;
pub mod frame;
pub mod gpu;
pub mod hand;
pub mod interrupt;
pub mod io;
pub mod limits;
pub mod normal_frame;
pub mod params;
pub mod plane;
pub mod preprocess;
pub mod rng;
pub mod robot;
pub mod scene;
pub mod seam;
pub mod sensor;
pub mod teach;
pub mod viz;

pub use frame::{Body, Frame, Intrinsics, Joint, TrackingState};
