//! Host side of `shaders/bilateral.wgsl`: pipeline, bind-group layout (params, src, dst), dispatch.

use super::{GpuContext, GpuError};

/// Pixels per invocation along a row (the shader's `STRIP`).
pub const STRIP: u32 = 4;

/// WGSL source.
pub const SHADER: &str = include_str!("../../shaders/bilateral.wgsl");

/// The compiled stage.
pub struct BilateralStage {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl BilateralStage {
    /// Compiles the stage (`checked`: keep wgpu's runtime bounds checks, for comparison).
    /// The window radius is compiled in (pipeline constant `RADIUS`) so the loops unroll.
    pub fn new(ctx: &GpuContext, radius: u32, checked: bool) -> Result<Self, GpuError> {
        let layout = ctx.layout("pointpath.bilateral", &[true, false]);
        let constants = [("RADIUS", radius as f64)];
        let pipeline =
            ctx.compute_pipeline_with("pointpath.bilateral", SHADER, &layout, checked, &constants)?;
        Ok(BilateralStage { layout, pipeline })
    }

    /// Records the dispatch for a `width × height` image (workgroups of 16×4 invocations, each
    /// filtering [`STRIP`] pixels of a row).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        bg: &wgpu::BindGroup,
        width: u32,
        height: u32,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.dispatch_workgroups(width.div_ceil(16 * STRIP), height.div_ceil(4), 1);
    }
}
