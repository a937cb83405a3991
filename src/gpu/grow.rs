//! Host side of `shaders/grow_*.wgsl`: the parallel plane grower. Each iteration (mask → merge
//! → reduce-with-compression → finalize) is one submission over a rectangle: the first around
//! the seed, then the last region's bounding box plus a margin. When a region reaches a side of
//! its rectangle the iteration is rerun on the whole image, so the result is the whole-image
//! fixed point of the CPU reference; the rectangle only saves the work (and memory traffic)
//! outside it. Only the small state is read back between iterations.

use super::{GpuContext, GpuError};
use crate::normal_frame::NormalFrame;
use crate::params::{GrowState, GrowUniform};
use std::sync::Arc;

/// Structs shared by the grow stages, prepended to each.
pub const COMMON: &str = include_str!("../../shaders/grow_common.wgsl");
const MASK: &str = include_str!("../../shaders/grow_mask.wgsl");
const MERGE: &str = include_str!("../../shaders/grow_merge.wgsl");
const COMPRESS: &str = include_str!("../../shaders/grow_compress.wgsl");
const REDUCE: &str = include_str!("../../shaders/grow_reduce.wgsl");
const FINALIZE: &str = include_str!("../../shaders/grow_finalize.wgsl");
const FIND: &str = include_str!("../../shaders/grow_find.wgsl");

/// The source a grow stage is compiled from (`grow_mask.wgsl` …): grow_common.wgsl, then
/// grow_find.wgsl for the stages that follow union–find parents, then the stage itself.
pub fn source(stage: &str) -> Option<String> {
    let (src, find) = match stage {
        "grow_mask.wgsl" => (MASK, false),
        "grow_merge.wgsl" => (MERGE, true),
        "grow_compress.wgsl" => (COMPRESS, true),
        "grow_reduce.wgsl" => (REDUCE, true),
        "grow_finalize.wgsl" => (FINALIZE, false),
        _ => return None,
    };
    Some(if find {
        format!("{COMMON}\n{FIND}\n{src}")
    } else {
        format!("{COMMON}\n{src}")
    })
}

/// Pixels per invocation of the per-pixel stages (`PX` in grow_common.wgsl).
pub const PX: u32 = 8;

/// Half the side of the first iteration's rectangle around the seed, pixels.
pub const FIRST_HALF: u32 = 96;
/// Margin around the last region's bounding box for the next rectangle, pixels.
pub const MARGIN: u32 = 12;

/// Invocations covering rectangle `r` (x0, y0, x1, y1) in runs of PX pixels of a row.
fn strips(r: [u32; 4]) -> u32 {
    r[2].saturating_sub(r[0]).div_ceil(PX) * r[3].saturating_sub(r[1])
}

/// The rectangle holding both.
fn union(a: [u32; 4], b: [u32; 4]) -> [u32; 4] {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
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
    /// The reduce → finalize bounding box (bound in the bind groups only).
    _bbox: wgpu::Buffer,
    /// What the uniform holds (the dispatch sizes follow its rectangles).
    cur: GrowUniform,
    /// Every label outside this rectangle is NO_LABEL (the whole image until a grow has run).
    dirty: [u32; 4],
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
        let l_reduce = ctx.layout(
            "pointpath.grow_reduce",
            &[true, true, true, false, false, false],
        );
        let l_final = ctx.layout("pointpath.grow_finalize", &[true, false, false]);
        let pipe = |stage: &str, layout: &wgpu::BindGroupLayout| {
            let src = source(&format!("{stage}.wgsl")).unwrap_or_default();
            ctx.compute_pipeline(&format!("pointpath.{stage}"), &src, layout, false)
        };
        let mask = pipe("grow_mask", &l_mask)?;
        let merge = pipe("grow_merge", &l_merge)?;
        let compress = pipe("grow_compress", &l_compress)?;
        let reduce = pipe("grow_reduce", &l_reduce)?;
        let finalize = pipe("grow_finalize", &l_final)?;
        let uniform = ctx.uniform("pointpath.grow.params", &GrowUniform::default());
        let vertices = ctx.storage("pointpath.grow.vertices", n as u64 * 16);
        let normals = ctx.storage("pointpath.grow.normals", n as u64 * 16);
        let state = ctx.storage(
            "pointpath.grow.state",
            std::mem::size_of::<GrowState>() as u64,
        );
        let labels = ctx.storage("pointpath.grow.labels", n as u64 * 4);
        let bbox = ctx.storage("pointpath.grow.bbox", 16);
        ctx.queue
            .write_buffer(&bbox, 0, bytemuck::cast_slice(&[u32::MAX, u32::MAX, 0, 0]));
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
                &[
                    &uniform, &vertices, &normals, &state, &labels, &partials, &bbox,
                ],
            ),
            ctx.bind(
                "pointpath.grow_finalize",
                &l_final,
                &[&uniform, &partials, &state, &bbox],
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
            _bbox: bbox,
            cur: GrowUniform::default(),
            dirty: [0, 0, width, height],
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

    /// Records pass `k` (0 mask, 1 merge, 2 compress, 3 reduce, 4 finalize).
    fn pass(&self, pass: &mut wgpu::ComputePass<'_>, k: usize) {
        let pipes = [
            &self.mask,
            &self.merge,
            &self.compress,
            &self.reduce,
            &self.finalize,
        ];
        let u = &self.cur;
        let groups = match k {
            0 => strips(u.outer).div_ceil(256),
            3 => u.block1 - u.block0,
            4 => 1,
            _ => strips(u.rect).div_ceil(256),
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

    /// Sets the uniform to `p` over `rect`, the mask writing `outer`.
    fn set_rect(&mut self, p: &GrowUniform, rect: [u32; 4], outer: [u32; 4]) {
        let w = self.width;
        let mut u = *p;
        u.rect = rect;
        u.outer = outer;
        u.block0 = rect[1] * w / 4096;
        u.block1 = (rect[3] * w).div_ceil(4096).max(u.block0);
        self.ctx
            .queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        self.cur = u;
    }

    fn full(&self) -> [u32; 4] {
        [0, 0, self.width, self.height]
    }

    fn set_inputs(&mut self, p: &GrowUniform, init: &GrowState) {
        let full = self.full();
        self.set_rect(p, full, full);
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
        self.ctx
            .queue
            .write_buffer(&self.state, 0, bytemuck::bytes_of(&init));
        let (w, h) = (self.width, self.height);
        let full = self.full();
        let (sx, sy) = (p.seed % w.max(1), p.seed / w.max(1));
        let mut rect = [
            sx.saturating_sub(FIRST_HALF),
            sy.saturating_sub(FIRST_HALF),
            (sx + FIRST_HALF + 1).min(w),
            (sy + FIRST_HALF + 1).min(h),
        ];
        // Every label outside `rect` must be NO_LABEL: the first mask also clears what the last
        // grow left.
        let mut outer = union(rect, self.dirty);
        self.dirty = full;
        let iters = p.max_iters.clamp(1, 16);
        let mut st = init;
        // Each iteration runs once, or twice when its region reached its rectangle's side. A
        // small rectangle's submission also copies out its rows of labels (all others are
        // NO_LABEL), so the last one needs no extra round trip; a large one's are read once at
        // the end.
        for _ in 0..2 * iters {
            self.set_rect(p, rect, outer);
            let rows = (rect[1] as usize * w as usize)..(rect[3] as usize * w as usize);
            let copied = 4 * rows.len() <= self.n;
            let enc = self.record("pointpath.grow", [0, 1, 3, 4]);
            self.submit_read(enc, Some(&mut st), copied.then(|| rows.clone()))?;
            if st.done != 0 {
                self.dirty = rect;
                if !copied {
                    let enc = self.record("pointpath.grow.labels", []);
                    self.submit_read(enc, None, Some(rows.clone()))?;
                }
                self.out_labels[..rows.start].fill(crate::params::NO_LABEL);
                self.out_labels[rows.end..].fill(crate::params::NO_LABEL);
                return Ok((&self.out_labels, st));
            }
            let next = if st.retry != 0 {
                full
            } else {
                let b = st.bbox;
                [
                    b[0].saturating_sub(MARGIN),
                    b[1].saturating_sub(MARGIN),
                    (b[2] + MARGIN + 1).min(w),
                    (b[3] + MARGIN + 1).min(h),
                ]
            };
            outer = union(rect, next);
            rect = next;
        }
        Err(GpuError::Validation {
            stage: "grow".into(),
            msg: format!("no convergence flag after {} submissions", 2 * iters),
        })
    }

    /// Wall time (ms) of each pass alone — mask, merge, compress, reduce, finalize — after a grow
    /// set them up, each as 10 dispatches in one submission (benchmarks: where the time goes).
    pub fn time_passes(&mut self, p: &GrowUniform, init: GrowState) -> Result<[f64; 5], GpuError> {
        let mut out = [0.0; 5];
        self.dirty = self.full();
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
        self.dirty = self.full();
        let enc = self.record("pointpath.grow.components", [1, 2]);
        self.submit_read(enc, None, Some(0..self.n))?;
        Ok(&self.out_labels)
    }

    /// Submits `enc` with copies appended of the state (into `st`, when given) and of the label
    /// range `rows` (into the same range of the output labels), waits, and reads them back.
    fn submit_read(
        &mut self,
        mut enc: wgpu::CommandEncoder,
        st: Option<&mut GrowState>,
        rows: Option<std::ops::Range<usize>>,
    ) -> Result<(), GpuError> {
        let state_len = std::mem::size_of::<GrowState>() as u64;
        if st.is_some() {
            enc.copy_buffer_to_buffer(&self.state, 0, &self.st_state, 0, state_len);
        }
        if let Some(r) = &rows {
            let (start, len) = (r.start as u64 * 4, r.len() as u64 * 4);
            enc.copy_buffer_to_buffer(&self.labels, start, &self.st_labels, 0, len);
        }
        self.ctx.submit_and_wait(enc.finish())?;
        let mut jobs: Vec<(&wgpu::Buffer, &mut [u8])> = Vec::new();
        if let Some(st) = st {
            jobs.push((&self.st_state, bytemuck::bytes_of_mut(st)));
        }
        if let Some(r) = rows {
            jobs.push((
                &self.st_labels,
                bytemuck::cast_slice_mut(&mut self.out_labels[r]),
            ));
        }
        self.ctx.read_back(&mut jobs)
    }
}
