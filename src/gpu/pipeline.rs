//! The GPU frame pipeline: upload one u16 frame into a ring, run average → bilateral → normals in
//! one command buffer, read back only what the caller asks for. Everything is allocated once.

use super::average::AverageStage;
use super::bilateral::BilateralStage;
use super::normals::NormalsStage;
use super::GpuContext;
use crate::chain::{Outputs, PreprocessError, Want};
use crate::frame::Intrinsics;
use crate::normal_frame::Vec4;
use crate::params::PreprocessConfig;
use std::sync::Arc;

/// Which stages a [`FramePipeline::run_stages`] call dispatches (for benchmarks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stages {
    pub average: bool,
    pub bilateral: bool,
    pub normals: bool,
}

impl Stages {
    pub const ALL: Stages = Stages {
        average: true,
        bilateral: true,
        normals: true,
    };
}

/// GPU version of the CPU chain (`cpu::preprocess::CpuPreprocessor`), computing the same function.
pub struct FramePipeline {
    ctx: Arc<GpuContext>,
    k: Intrinsics,
    cfg: PreprocessConfig,
    slots: u32,
    next: u32,
    count: u32,
    slot_words: u32,
    average: AverageStage,
    bilateral: BilateralStage,
    normals: NormalsStage,
    u_avg: wgpu::Buffer,
    // Held with the bind groups that use them (written once at creation).
    _u_bil: wgpu::Buffer,
    _u_nrm: wgpu::Buffer,
    ring: wgpu::Buffer,
    avg: wgpu::Buffer,
    filt: wgpu::Buffer,
    verts: wgpu::Buffer,
    norms: wgpu::Buffer,
    st_avg: wgpu::Buffer,
    st_filt: wgpu::Buffer,
    st_verts: wgpu::Buffer,
    st_norms: wgpu::Buffer,
    bg_avg: wgpu::BindGroup,
    bg_bil: wgpu::BindGroup,
    bg_nrm: wgpu::BindGroup,
    upload: Vec<u32>,
    out_avg: Vec<f32>,
    out_filt: Vec<f32>,
    out_verts: Vec<Vec4>,
    out_norms: Vec<Vec4>,
}

impl FramePipeline {
    /// Builds the pipeline for images of `k`'s size with bounds-check-free shader modules.
    pub fn new(
        ctx: Arc<GpuContext>,
        k: Intrinsics,
        cfg: PreprocessConfig,
    ) -> Result<Self, PreprocessError> {
        Self::with_checks(ctx, k, cfg, false)
    }

    /// As [`FramePipeline::new`]; `checked` keeps wgpu's runtime bounds checks (benchmarks).
    pub fn with_checks(
        ctx: Arc<GpuContext>,
        k: Intrinsics,
        cfg: PreprocessConfig,
        checked: bool,
    ) -> Result<Self, PreprocessError> {
        cfg.validate().map_err(PreprocessError::Config)?;
        k.validate().map_err(PreprocessError::Config)?;
        let n = k.len() as u64;
        let slot_words = (k.len() as u32).div_ceil(2);
        let slots = cfg.frames;
        let average = AverageStage::new(&ctx, slots, checked)?;
        let bilateral = BilateralStage::new(&ctx, cfg.radius, checked)?;
        let normals = NormalsStage::new(&ctx, checked)?;
        let (pa, pb, pn) = cfg.shader_params(&k, 1);
        let u_avg = ctx.uniform("pointpath.average.params", &pa);
        let u_bil = ctx.uniform("pointpath.bilateral.params", &pb);
        let u_nrm = ctx.uniform("pointpath.normals.params", &pn);
        let ring = ctx.storage(
            "pointpath.average.frames",
            slots as u64 * slot_words as u64 * 4,
        );
        let avg = ctx.storage("pointpath.average.out", n * 4);
        let filt = ctx.storage("pointpath.bilateral.out", n * 4);
        let verts = ctx.storage("pointpath.normals.vertices", n * 16);
        let norms = ctx.storage("pointpath.normals.normals", n * 16);
        let bg_avg = ctx.bind("pointpath.average", &average.layout, &[&u_avg, &ring, &avg]);
        let bg_bil = ctx.bind(
            "pointpath.bilateral",
            &bilateral.layout,
            &[&u_bil, &avg, &filt],
        );
        let bg_nrm = ctx.bind(
            "pointpath.normals",
            &normals.layout,
            &[&u_nrm, &filt, &verts, &norms],
        );
        let st_avg = ctx.staging("pointpath.average.readback", n * 4);
        let st_filt = ctx.staging("pointpath.bilateral.readback", n * 4);
        let st_verts = ctx.staging("pointpath.normals.vertices.readback", n * 16);
        let st_norms = ctx.staging("pointpath.normals.normals.readback", n * 16);
        ctx.take_errors("pipeline creation")?;
        let n = n as usize;
        Ok(FramePipeline {
            ctx,
            k,
            cfg,
            slots,
            next: 0,
            count: 0,
            slot_words,
            average,
            bilateral,
            normals,
            u_avg,
            _u_bil: u_bil,
            _u_nrm: u_nrm,
            ring,
            avg,
            filt,
            verts,
            norms,
            st_avg,
            st_filt,
            st_verts,
            st_norms,
            bg_avg,
            bg_bil,
            bg_nrm,
            upload: vec![0; slot_words as usize],
            out_avg: vec![0.0; n],
            out_filt: vec![0.0; n],
            out_verts: vec![[0.0; 4]; n],
            out_norms: vec![[0.0; 4]; n],
        })
    }

    /// The context it runs on.
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }

    /// Uploads a frame (mm) into the ring of the last N.
    pub fn push(&mut self, depth: &[u16]) -> Result<(), PreprocessError> {
        if depth.len() != self.k.len() {
            return Err(PreprocessError::WrongSize {
                got: depth.len(),
                want: self.k.len(),
                want_w: self.k.width,
                want_h: self.k.height,
            });
        }
        for (w, pair) in self.upload.iter_mut().zip(depth.chunks(2)) {
            *w = pair[0] as u32 | (pair.get(1).copied().unwrap_or(0) as u32) << 16;
        }
        let off = self.next as u64 * self.slot_words as u64 * 4;
        self.ctx
            .queue
            .write_buffer(&self.ring, off, bytemuck::cast_slice(&self.upload));
        self.next = (self.next + 1) % self.slots;
        let before = self.count;
        self.count = (self.count + 1).min(self.slots);
        if self.count != before {
            let (pa, _, _) = self.cfg.shader_params(&self.k, self.count);
            self.ctx
                .queue
                .write_buffer(&self.u_avg, 0, bytemuck::bytes_of(&pa));
        }
        Ok(())
    }

    /// Forgets the pushed frames (the ring is zeroed: empty slots count as no measurement).
    pub fn reset(&mut self) {
        self.next = 0;
        self.count = 0;
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("pointpath.average.reset"),
            });
        enc.clear_buffer(&self.ring, 0, None);
        self.ctx.queue.submit([enc.finish()]);
    }

    /// Records `repeats` dispatches of the chosen stages in one pass and waits: the kernels' own
    /// cost without the per-submission round trip (benchmarks). Returns the wall time in ms.
    pub fn time_in_one_pass(
        &mut self,
        stages: Stages,
        repeats: u32,
    ) -> Result<f64, PreprocessError> {
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("pointpath.bench"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("pointpath.bench"),
                timestamp_writes: None,
            });
            for _ in 0..repeats {
                self.encode_stages(&mut pass, stages);
            }
        }
        let t0 = std::time::Instant::now();
        self.ctx.submit_and_wait(enc.finish())?;
        Ok(t0.elapsed().as_secs_f64() * 1000.0)
    }

    /// Records the chosen stages' dispatches into `pass`, in chain order.
    fn encode_stages(&self, pass: &mut wgpu::ComputePass<'_>, stages: Stages) {
        let px = self.k.len() as u32;
        if stages.average {
            self.average.encode(pass, &self.bg_avg, px);
        }
        if stages.bilateral {
            self.bilateral
                .encode(pass, &self.bg_bil, self.k.width, self.k.height);
        }
        if stages.normals {
            self.normals
                .encode(pass, &self.bg_nrm, self.k.width, self.k.height);
        }
    }

    /// Runs the whole chain and reads back what `want` names.
    pub fn run(&mut self, want: Want) -> Result<Outputs<'_>, PreprocessError> {
        self.run_stages(Stages::ALL, want)
    }

    /// Runs the chosen stages in one command buffer (one compute pass) and reads back `want`.
    pub fn run_stages(
        &mut self,
        stages: Stages,
        want: Want,
    ) -> Result<Outputs<'_>, PreprocessError> {
        if self.count == 0 {
            return Err(PreprocessError::Empty);
        }
        let ctx = &self.ctx;
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("pointpath.preprocess"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("pointpath.preprocess"),
                timestamp_writes: None,
            });
            self.encode_stages(&mut pass, stages);
        }
        let n = self.k.len() as u64;
        if want.average {
            enc.copy_buffer_to_buffer(&self.avg, 0, &self.st_avg, 0, n * 4);
        }
        if want.filtered {
            enc.copy_buffer_to_buffer(&self.filt, 0, &self.st_filt, 0, n * 4);
        }
        if want.vertices {
            enc.copy_buffer_to_buffer(&self.verts, 0, &self.st_verts, 0, n * 16);
        }
        if want.normals {
            enc.copy_buffer_to_buffer(&self.norms, 0, &self.st_norms, 0, n * 16);
        }
        ctx.submit_and_wait(enc.finish())?;
        let mut jobs: Vec<(&wgpu::Buffer, &mut [u8])> = Vec::with_capacity(4);
        if want.average {
            jobs.push((&self.st_avg, bytemuck::cast_slice_mut(&mut self.out_avg)));
        }
        if want.filtered {
            jobs.push((&self.st_filt, bytemuck::cast_slice_mut(&mut self.out_filt)));
        }
        if want.vertices {
            jobs.push((
                &self.st_verts,
                bytemuck::cast_slice_mut(&mut self.out_verts),
            ));
        }
        if want.normals {
            jobs.push((
                &self.st_norms,
                bytemuck::cast_slice_mut(&mut self.out_norms),
            ));
        }
        if !jobs.is_empty() {
            ctx.read_back(&mut jobs)?;
        }
        Ok(Outputs {
            average: want.average.then_some(&self.out_avg[..]),
            filtered: want.filtered.then_some(&self.out_filt[..]),
            vertices: want.vertices.then_some(&self.out_verts[..]),
            normals: want.normals.then_some(&self.out_norms[..]),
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
