//! File formats: the session recording directory, 16-bit depth PNGs (mm, TUM, any unit), organized PCD.

pub mod bag_out;
pub mod info;
pub mod input;
pub mod lzf;
pub mod mcap_out;
pub mod output;
pub mod pcd;
pub mod png;
pub mod ros;
pub mod ros_msg;
pub mod session;
pub mod source;
pub mod stream;

pub use input::{Input, InputOptions};
pub use output::Outputs;
pub use session::{Session, SessionWriter, SESSION_FORMAT};
pub use source::{Buffered, FrameSource, InputSource, ReadAhead};
pub use stream::{StreamSource, StreamWriter};

use std::path::{Path, PathBuf};

/// Every error of the I/O layer names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{path}: {source}")]
    Os {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable PNG image: {msg}")]
    Png { path: PathBuf, msg: String },
    #[error("{path}: {msg}")]
    Format { path: PathBuf, msg: String },
    #[error(
        "{path}: frame is {got_w}×{got_h}, but the session's intrinsics say {want_w}×{want_h}"
    )]
    WrongSize {
        path: PathBuf,
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
    #[error("{path}: unknown joint name '{name}' (expected one of the 25 Kinect v2 names such as HandRight)")]
    UnknownJoint { path: PathBuf, name: String },
    #[error("{path}: unsupported PCD field: {msg}")]
    PcdField { path: PathBuf, msg: String },
    #[error("{path}: refusing to overwrite: {msg}")]
    Overwrite { path: PathBuf, msg: String },
}

impl IoError {
    pub(crate) fn os(path: &Path, source: std::io::Error) -> Self {
        IoError::Os {
            path: path.to_path_buf(),
            source,
        }
    }
    pub(crate) fn format(path: &Path, msg: impl Into<String>) -> Self {
        IoError::Format {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a reader
/// never sees a half-written file and a failure leaves nothing behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.partial-{}", std::process::id()));
    let res = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(IoError::os(path, e));
    }
    Ok(())
}
