//! Evaluations and benchmarks that print the figures the issues ask for.

pub mod bench;
pub mod corners;
pub mod edges;
pub mod hand;
pub mod seams;
pub mod teach;

/// Attempt `a` of a scene evaluation: the scene's first frames rendered with noise seed
/// 1000 + `a`, their normal frame, uploaded to the GPU grower when there is one.
pub(crate) fn attempt_normal_frame(
    scene: &mut crate::scene::Scene,
    a: usize,
    builder: &mut crate::preprocess::NormalFrameBuilder,
    frames: usize,
    grower: Option<&mut crate::gpu::grow::GpuGrower>,
) -> Result<crate::plane::NormalFrame, String> {
    scene.set_seed(1000 + a as u64);
    let depth: Vec<Vec<u16>> = (0..frames).map(|i| scene.render(i).frame.depth).collect();
    let refs: Vec<&[u16]> = depth.iter().map(|f| f.as_slice()).collect();
    let nf = builder.build(&refs).map_err(|e| e.to_string())?;
    if let Some(g) = grower {
        g.upload(&nf).map_err(|e| e.to_string())?;
    }
    Ok(nf)
}
