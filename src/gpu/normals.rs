//! Host side of `shaders/normals.wgsl`: pipeline, bind-group layout (params, depth, vertices,
//! normals), dispatch.

use super::{GpuContext, GpuError};

/// WGSL source.
pub const SHADER: &str = include_str!("../../shaders/normals.wgsl");

/// The compiled stage.
pub struct NormalsStage {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl NormalsStage {
    /// Compiles the stage (`checked`: keep wgpu's runtime bounds checks, for comparison).
    pub fn new(ctx: &GpuContext, checked: bool) -> Result<Self, GpuError> {
        let layout = ctx.layout("pointpath.normals", &[true, false, false]);
        let pipeline = ctx.compute_pipeline("pointpath.normals", SHADER, &layout, checked)?;
        Ok(NormalsStage { layout, pipeline })
    }

    /// Records the dispatch for a `width × height` image (16×4 invocations a workgroup, each
    /// covering 4 pixels of a row).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        bg: &wgpu::BindGroup,
        width: u32,
        height: u32,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.dispatch_workgroups(width.div_ceil(16 * 4), height.div_ceil(4), 1);
    }
}
