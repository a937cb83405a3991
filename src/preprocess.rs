//! The preprocessing chain above its two implementations: builds normal frames on the GPU
//! ([`crate::gpu::FramePipeline`]) or the CPU ([`crate::cpu::preprocess::CpuPreprocessor`]),
//! which compute the same function.

use crate::cpu::preprocess::PreprocessError;
use crate::frame::Intrinsics;
use crate::normal_frame::NormalFrame;
use crate::params::PreprocessConfig;
use std::sync::Arc;

/// Makes normal frames from depth frames, with its preprocessor (and, on the GPU, its
/// pipelines and buffers) created once and reused for every normal frame.
pub enum NormalFrameBuilder {
    Cpu(crate::cpu::preprocess::CpuPreprocessor),
    Gpu(crate::gpu::FramePipeline),
}

impl NormalFrameBuilder {
    /// On the GPU when `gpu` is given, else on the CPU.
    pub fn new(
        k: Intrinsics,
        cfg: PreprocessConfig,
        gpu: Option<&Arc<crate::gpu::GpuContext>>,
    ) -> Result<Self, PreprocessError> {
        Ok(match gpu {
            Some(ctx) => {
                NormalFrameBuilder::Gpu(crate::gpu::FramePipeline::new(ctx.clone(), k, cfg)?)
            }
            None => NormalFrameBuilder::Cpu(crate::cpu::preprocess::CpuPreprocessor::new(k, cfg)?),
        })
    }

    /// The normal frame of `frames` (the first N of them are averaged).
    pub fn build(&mut self, frames: &[&[u16]]) -> Result<NormalFrame, PreprocessError> {
        use crate::cpu::preprocess::Want;
        if frames.is_empty() {
            return Err(PreprocessError::Empty);
        }
        let (k, n) = match self {
            NormalFrameBuilder::Cpu(p) => (p.intrinsics(), p.config().frames as usize),
            NormalFrameBuilder::Gpu(p) => (p.intrinsics(), p.config().frames as usize),
        };
        let take = frames.len().min(n);
        let o = match self {
            NormalFrameBuilder::Cpu(p) => {
                p.reset();
                for f in &frames[..take] {
                    p.push(f)?;
                }
                p.run(Want::NORMAL_FRAME)?
            }
            NormalFrameBuilder::Gpu(p) => {
                p.reset();
                for f in &frames[..take] {
                    p.push(f)?;
                }
                p.run(Want::NORMAL_FRAME)?
            }
        };
        Ok(NormalFrame {
            k,
            depth_mm: o.filtered.unwrap_or_default().to_vec(),
            vertices: o.vertices.unwrap_or_default().to_vec(),
            normals: o.normals.unwrap_or_default().to_vec(),
        })
    }
}

/// Builds one normal frame from depth frames (the first `cfg.frames` are averaged) on the GPU
/// when `gpu` is given, else on the CPU. Callers that make many keep a [`NormalFrameBuilder`].
pub fn normal_frame(
    k: Intrinsics,
    frames: &[&[u16]],
    cfg: PreprocessConfig,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
) -> Result<NormalFrame, PreprocessError> {
    NormalFrameBuilder::new(k, cfg, gpu)?.build(frames)
}

/// Writes a normal frame as pictures into `dir`: `filtered.png` (16-bit mm),
/// `filtered_preview.png` (colourised) and `normals.png` ((n + 1) / 2 as RGB).
pub fn write_pictures(nf: &NormalFrame, dir: &std::path::Path) -> Result<(), crate::io::IoError> {
    let k = nf.k;
    let mm: Vec<u16> = nf
        .depth_mm
        .iter()
        .map(|v| v.round().clamp(0.0, 65535.0) as u16)
        .collect();
    crate::io::png::write_depth(&dir.join("filtered.png"), k.width, k.height, &mm)?;
    let c = crate::viz::Canvas::from_depth(k.width, k.height, &mm);
    crate::io::png::write_rgb(&dir.join("filtered_preview.png"), k.width, k.height, &c.rgb)?;
    crate::io::png::write_rgb(
        &dir.join("normals.png"),
        k.width,
        k.height,
        &crate::viz::overlay::normal_picture(&nf.normals),
    )
}

/// Why an input gave no normal frame.
#[derive(Debug, thiserror::Error)]
pub enum FromInputError {
    #[error("no frame at index {start} (the input has {len})")]
    NoFrame { start: usize, len: usize },
    #[error("every depth sample is 0 (no data)")]
    NoData,
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error(transparent)]
    Preprocess(#[from] PreprocessError),
}

/// The normal frame of an input: its first [`PreprocessConfig::frames`] frames from `start`
/// averaged, filtered and turned into normals, on the GPU when `gpu` is given.
///
/// # Errors
/// No frame at `start`, unreadable frames, frames without any depth, unknown intrinsics.
pub fn from_input(
    input: &crate::io::Input,
    start: usize,
    gpu: Option<&Arc<crate::gpu::GpuContext>>,
) -> Result<NormalFrame, FromInputError> {
    let k = input.require_intrinsics()?;
    let cfg = PreprocessConfig::default();
    let n = input.len().saturating_sub(start).min(cfg.frames as usize);
    if n == 0 {
        return Err(FromInputError::NoFrame {
            start,
            len: input.len(),
        });
    }
    let frames: Vec<Vec<u16>> = (start..start + n)
        .map(|i| input.load(i).map(|f| f.depth))
        .collect::<Result<_, _>>()?;
    if frames.iter().all(|f| f.iter().all(|&d| d == 0)) {
        return Err(FromInputError::NoData);
    }
    let refs: Vec<&[u16]> = frames.iter().map(|f| f.as_slice()).collect();
    Ok(normal_frame(k, &refs, cfg, gpu)?)
}
