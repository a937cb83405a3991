//! The preprocessing chain's contract, shared by its CPU reference and its GPU pipeline: which
//! outputs to hand back, the outputs themselves, and the chain's errors.

use crate::normal_frame::Vec4;

/// What a run computed, borrowed from the preprocessor's own buffers; `None` for outputs not
/// asked for (the GPU version reads back only those).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs<'a> {
    /// Mean depth, mm (0 = invalid).
    pub average: Option<&'a [f32]>,
    /// Bilateral-filtered depth, mm (0 = invalid).
    pub filtered: Option<&'a [f32]>,
    /// Vertex map, metres, w = validity.
    pub vertices: Option<&'a [Vec4]>,
    /// Normals, unit, w = validity.
    pub normals: Option<&'a [Vec4]>,
}

/// Which outputs to return.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Want {
    pub average: bool,
    pub filtered: bool,
    pub vertices: bool,
    pub normals: bool,
}

impl Want {
    /// Every output.
    pub const ALL: Want = Want {
        average: true,
        filtered: true,
        vertices: true,
        normals: true,
    };
    /// Filtered depth and normals: the "normal frame".
    pub const NORMAL_FRAME: Want = Want {
        average: false,
        filtered: true,
        vertices: true,
        normals: true,
    };
}

/// Errors of the preprocessing chain (shared by the CPU and GPU versions).
#[derive(Debug, thiserror::Error)]
pub enum PreprocessError {
    #[error("frame is {got} samples, the pipeline was built for {want_w}×{want_h} = {want}")]
    WrongSize {
        got: usize,
        want: usize,
        want_w: u32,
        want_h: u32,
    },
    #[error("no frame pushed yet")]
    Empty,
    #[error("invalid preprocessing settings: {0}")]
    Config(String),
    /// A GPU failure (see [`crate::gpu::GpuError`], which converts into this).
    #[error("{0}")]
    Gpu(String),
}
