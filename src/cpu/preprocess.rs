//! CPU version of the preprocessing chain (average → bilateral → normals) with the GPU pipeline's
//! interface: frames pushed into a ring, buffers allocated once.

use super::normals::Vec4;
use crate::frame::Intrinsics;
use crate::params::PreprocessConfig;

pub use crate::chain::{Outputs, PreprocessError, Want};

/// The CPU chain.
pub struct CpuPreprocessor {
    k: Intrinsics,
    cfg: PreprocessConfig,
    ring: Vec<Vec<u16>>,
    next: usize,
    count: usize,
    avg: Vec<f32>,
    filt: Vec<f32>,
    verts: Vec<Vec4>,
    norms: Vec<Vec4>,
}

impl CpuPreprocessor {
    /// Builds the chain for images of `k`'s size.
    pub fn new(k: Intrinsics, cfg: PreprocessConfig) -> Result<Self, PreprocessError> {
        cfg.validate().map_err(PreprocessError::Config)?;
        k.validate().map_err(PreprocessError::Config)?;
        let n = k.len();
        Ok(CpuPreprocessor {
            k,
            cfg,
            ring: vec![vec![0; n]; cfg.frames as usize],
            next: 0,
            count: 0,
            avg: vec![0.0; n],
            filt: vec![0.0; n],
            verts: vec![[0.0; 4]; n],
            norms: vec![[0.0; 4]; n],
        })
    }

    /// Adds a frame (mm) to the ring of the last N.
    pub fn push(&mut self, depth: &[u16]) -> Result<(), PreprocessError> {
        if depth.len() != self.k.len() {
            return Err(PreprocessError::WrongSize {
                got: depth.len(),
                want: self.k.len(),
                want_w: self.k.width,
                want_h: self.k.height,
            });
        }
        self.ring[self.next].copy_from_slice(depth);
        self.next = (self.next + 1) % self.ring.len();
        self.count = (self.count + 1).min(self.ring.len());
        Ok(())
    }

    /// Forgets the pushed frames (the ring is zeroed: empty slots count as no measurement).
    pub fn reset(&mut self) {
        self.count = 0;
        self.next = 0;
        self.ring.iter_mut().for_each(|f| f.fill(0));
    }

    /// Runs the chain on the frames in the ring (the CPU computes every stage; `want` only
    /// selects what the returned view shows).
    pub fn run(&mut self, want: Want) -> Result<Outputs<'_>, PreprocessError> {
        if self.count == 0 {
            return Err(PreprocessError::Empty);
        }
        let (pa, pb, pn) = self.cfg.shader_params(&self.k, self.count as u32);
        let mut frames: [&[u16]; 64] = [&[]; 64];
        for (s, f) in self.ring.iter().enumerate() {
            frames[s] = f;
        }
        super::average::run(&pa, &frames[..self.ring.len()], &mut self.avg);
        super::bilateral::run(&pb, &self.avg, &mut self.filt);
        super::normals::run(&pn, &self.filt, &mut self.verts, &mut self.norms);
        Ok(Outputs {
            average: want.average.then_some(&self.avg[..]),
            filtered: want.filtered.then_some(&self.filt[..]),
            vertices: want.vertices.then_some(&self.verts[..]),
            normals: want.normals.then_some(&self.norms[..]),
        })
    }

    /// The camera the chain was built for.
    pub fn intrinsics(&self) -> Intrinsics {
        self.k
    }

    /// The settings.
    pub fn config(&self) -> &PreprocessConfig {
        &self.cfg
    }
}
