//! Host side of `shaders/average.wgsl`: pipeline, bind-group layout (params, frames, avg), dispatch.

use super::{GpuContext, GpuError};

/// WGSL source.
pub const SHADER: &str = include_str!("../../shaders/average.wgsl");

/// The compiled stage.
pub struct AverageStage {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl AverageStage {
    /// Compiles the stage (`checked`: keep wgpu's runtime bounds checks, for comparison).
    /// `slots` (ring length) is compiled in as the pipeline constant `SLOTS`.
    pub fn new(ctx: &GpuContext, slots: u32, checked: bool) -> Result<Self, GpuError> {
        let layout = ctx.layout("pointpath.average", &[true, false]);
        let pipeline = ctx.compute_pipeline_with(
            "pointpath.average",
            SHADER,
            &layout,
            checked,
            &[("SLOTS", slots as f64)],
        )?;
        Ok(AverageStage { layout, pipeline })
    }

    /// Records the dispatch for `pixels` pixels (one invocation per two).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, pixels: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.dispatch_workgroups(pixels.div_ceil(2).div_ceil(64), 1, 1);
    }
}
