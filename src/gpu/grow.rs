//! Host side of `shaders/grow_*.wgsl`: the parallel plane grower. One submission runs up to
//! `max_iters` × (mask → merge → compress → reduce → finalize); converged iterations skip their
//! work on the GPU, so there is no per-iteration readback.

use super::{GpuContext, GpuError};
use crate::params::{GrowState, GrowUniform};
use crate::plane::NormalFrame;
use std::sync::Arc;

/// Structs shared by the grow stages, prepended to each.
pub const COMMON: &str = include_str!("../../shaders/grow_common.wgsl");
const MASK: &str = include_str!("../../shaders/grow_mask.wgsl");
const MERGE: &str = include_str!("../../shaders/grow_merge.wgsl");
const COMPRESS: &str = include_str!("../../shaders/grow_compress.wgsl");
const REDUCE: &str = include_str!("../../shaders/grow_reduce.wgsl");
const FINALIZE: &str = include_str!("../../shaders/grow_finalize.wgsl");

fn with_common(src: &str) -> String {
    format!("{COMMON}\n{src}")
}

/// The GPU grower for one image size; upload a normal frame, then grow any number of planes.
pub struct GpuGrower {
    ctx: Arc<GpuContext>,
    n: usize,
    mask: wgpu::ComputePipeline,
    merge: wgpu::ComputePipeline,
    compress: wgpu::ComputePipeline,
    reduce: wgpu::ComputePipeline,
    finalize: wgpu::ComputePipeline,
    uniform: wgpu::Buffer,
    vertices: wgpu::Buffer,
    normals: wgpu::Buffer,
    state: wgpu::Buffer,
    labels: wgpu::Buffer,
    st_labels: wgpu::Buffer,
    st_state: wgpu::Buffer,
    bg: [wgpu::BindGroup; 5],
    out_labels: Vec<u32>,
    width: u32,
    height: u32,
}

impl GpuGrower {
    /// Compiles the five stages and allocates buffers for `width × height`.
    pub fn new(ctx: Arc<GpuContext>, width: u32, height: u32) -> Result<Self, GpuError> {
        let n = width as usize * height as usize;
        let l_mask = ctx.layout("pointpath.grow_mask", &[true, true, true, false]);
        let l_merge = ctx.layout("pointpath.grow_merge", &[true, false]);
        let l_compress = ctx.layout("pointpath.grow_compress", &[true, false]);
        let l_reduce = ctx.layout("pointpath.grow_reduce", &[true, true, true, true, false]);
        let l_final = ctx.layout("pointpath.grow_finalize", &[true, false]);
        let mask =
            ctx.compute_pipeline("pointpath.grow_mask", &with_common(MASK), &l_mask, false)?;
        let merge =
            ctx.compute_pipeline("pointpath.grow_merge", &with_common(MERGE), &l_merge, false)?;
        let compress = ctx.compute_pipeline(
            "pointpath.grow_compress",
            &with_common(COMPRESS),
            &l_compress,
            false,
        )?;
        let reduce = ctx.compute_pipeline(
            "pointpath.grow_reduce",
            &with_common(REDUCE),
            &l_reduce,
            false,
        )?;
        let finalize = ctx.compute_pipeline(
            "pointpath.grow_finalize",
            &with_common(FINALIZE),
            &l_final,
            false,
        )?;
        let uniform = ctx.uniform("pointpath.grow.params", &GrowUniform::default());
        let vertices = ctx.storage("pointpath.grow.vertices", n as u64 * 16);
        let normals = ctx.storage("pointpath.grow.normals", n as u64 * 16);
        let state = ctx.storage(
            "pointpath.grow.state",
            std::mem::size_of::<GrowState>() as u64,
        );
        let labels = ctx.storage("pointpath.grow.labels", n as u64 * 4);
        let partials = ctx.storage("pointpath.grow.partials", n.div_ceil(4096) as u64 * 32);
        let st_labels = ctx.staging("pointpath.grow.labels.readback", n as u64 * 4);
        let st_state = ctx.staging(
            "pointpath.grow.state.readback",
            std::mem::size_of::<GrowState>() as u64,
        );
        let bg = [
            ctx.bind(
                "pointpath.grow_mask",
                &l_mask,
                &[&uniform, &vertices, &normals, &state, &labels],
            ),
            ctx.bind(
                "pointpath.grow_merge",
                &l_merge,
                &[&uniform, &state, &labels],
            ),
            ctx.bind(
                "pointpath.grow_compress",
                &l_compress,
                &[&uniform, &state, &labels],
            ),
            ctx.bind(
                "pointpath.grow_reduce",
                &l_reduce,
                &[&uniform, &vertices, &normals, &state, &labels, &partials],
            ),
            ctx.bind(
                "pointpath.grow_finalize",
                &l_final,
                &[&uniform, &partials, &state],
            ),
        ];
        ctx.take_errors("grow pipeline creation")?;
        Ok(GpuGrower {
            ctx,
            n,
            mask,
            merge,
            compress,
            reduce,
            finalize,
            uniform,
            vertices,
            normals,
            state,
            labels,
            st_labels,
            st_state,
            bg,
            out_labels: vec![0; n],
            width,
            height,
        })
    }

    /// Uploads the normal frame's vertices and normals.
    pub fn upload(&mut self, nf: &NormalFrame) -> Result<(), GpuError> {
        if nf.vertices.len() != self.n || nf.normals.len() != self.n {
            return Err(GpuError::Validation {
                stage: "grow upload".into(),
                msg: format!(
                    "normal frame has {} pixels, grower was built for {}",
                    nf.vertices.len(),
                    self.n
                ),
            });
        }
        self.ctx
            .queue
            .write_buffer(&self.vertices, 0, bytemuck::cast_slice(&nf.vertices));
        self.ctx
            .queue
            .write_buffer(&self.normals, 0, bytemuck::cast_slice(&nf.normals));
        Ok(())
    }

    /// Records pass `k` (0 mask, 1 merge, 2 compress, 3 reduce, 4 finalize) with its workgroup
    /// count: 256 pixels a group, 4096 for the reduce, one group for the finalize.
    fn pass(&self, pass: &mut wgpu::ComputePass<'_>, k: usize) {
        let pipes = [
            &self.mask,
            &self.merge,
            &self.compress,
            &self.reduce,
            &self.finalize,
        ];
        let groups = match k {
            3 => (self.n as u32).div_ceil(4096),
            4 => 1,
            _ => (self.n as u32).div_ceil(256),
        };
        pass.set_pipeline(pipes[k]);
        pass.set_bind_group(0, &self.bg[k], &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }

    /// An encoder holding one compute pass that runs `passes` in order.
    fn record(&self, label: &str, passes: impl IntoIterator<Item = usize>) -> wgpu::CommandEncoder {
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        {
            let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            for k in passes {
                self.pass(&mut cp, k);
            }
        }
        enc
    }

    fn set_inputs(&self, p: &GrowUniform, init: &GrowState) {
        self.ctx
            .queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(p));
        self.ctx
            .queue
            .write_buffer(&self.state, 0, bytemuck::bytes_of(init));
    }

    /// Grows from `init` (its plane, done = 0) with `p`; returns the final labels and state.
    pub fn grow(
        &mut self,
        p: &GrowUniform,
        init: GrowState,
    ) -> Result<(&[u32], GrowState), GpuError> {
        self.set_inputs(p, &init);
        let iters = p.max_iters.clamp(1, 16) as usize;
        let enc = self.record("pointpath.grow", (0..iters).flat_map(|_| 0..5));
        self.read(enc)
    }

    /// Wall time (ms) of each pass alone — mask, merge, compress, reduce, finalize — after a grow
    /// set them up, each as 10 dispatches in one submission (benchmarks: where the time goes).
    pub fn time_passes(&mut self, p: &GrowUniform, init: GrowState) -> Result<[f64; 5], GpuError> {
        let mut out = [0.0; 5];
        for (k, out_k) in out.iter_mut().enumerate() {
            self.set_inputs(p, &init);
            // Put the labels into their post-merge state first, so every pass sees real data.
            self.ctx
                .submit_and_wait(self.record("pointpath.grow.time", 0..3).finish())?;
            let enc = self.record("pointpath.grow.time", std::iter::repeat_n(k, 10));
            let t0 = std::time::Instant::now();
            self.ctx.submit_and_wait(enc.finish())?;
            *out_k = t0.elapsed().as_secs_f64() * 100.0;
        }
        Ok(out)
    }

    /// Connected components of a given candidate mask (merge + compress only), for parity tests.
    pub fn label_components(&mut self, mask: &[bool]) -> Result<&[u32], GpuError> {
        let labels: Vec<u32> = mask
            .iter()
            .enumerate()
            .map(|(i, &m)| if m { i as u32 } else { crate::params::NO_LABEL })
            .collect();
        let p = GrowUniform {
            width: self.width,
            height: self.height,
            max_iters: 1,
            ..Default::default()
        };
        self.set_inputs(&p, &GrowState::default());
        self.ctx
            .queue
            .write_buffer(&self.labels, 0, bytemuck::cast_slice(&labels));
        let enc = self.record("pointpath.grow.components", [1, 2]);
        Ok(self.read(enc)?.0)
    }

    fn read(&mut self, mut enc: wgpu::CommandEncoder) -> Result<(&[u32], GrowState), GpuError> {
        enc.copy_buffer_to_buffer(&self.labels, 0, &self.st_labels, 0, self.n as u64 * 4);
        enc.copy_buffer_to_buffer(
            &self.state,
            0,
            &self.st_state,
            0,
            std::mem::size_of::<GrowState>() as u64,
        );
        self.ctx.submit_and_wait(enc.finish())?;
        let mut st = GrowState::default();
        self.ctx.read_back(&mut [
            (
                &self.st_labels,
                bytemuck::cast_slice_mut(&mut self.out_labels),
            ),
            (&self.st_state, bytemuck::bytes_of_mut(&mut st)),
        ])?;
        Ok((&self.out_labels, st))
    }
}
