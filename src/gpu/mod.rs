//! GPU side: device selection and the compute stages (WGSL in `shaders/`, one host file per stage).

pub mod average;
pub mod bilateral;
pub mod context;
pub mod grow;
pub mod normals;
pub mod pipeline;

pub use context::{GpuContext, GpuError};
pub use pipeline::FramePipeline;

/// Which compute backend a command uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The CPU references.
    Cpu,
    /// The WGSL shaders; an error when no adapter is available.
    Gpu,
    /// The GPU when an adapter is available, else the CPU with one warning line.
    #[default]
    Auto,
}

/// Resolves a backend choice to a GPU context (or `None` for the CPU).
///
/// # Errors
/// `Backend::Gpu` with no usable adapter.
pub fn select(backend: Backend) -> Result<Option<std::sync::Arc<GpuContext>>, GpuError> {
    match backend {
        Backend::Cpu => Ok(None),
        Backend::Gpu => GpuContext::new().map(|c| Some(std::sync::Arc::new(c))),
        Backend::Auto => match GpuContext::new() {
            Ok(c) => Ok(Some(std::sync::Arc::new(c))),
            Err(e) => {
                eprintln!("pointpath: warning: {e}; using the CPU backend");
                Ok(None)
            }
        },
    }
}
