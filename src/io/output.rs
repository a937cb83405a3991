//! Outputs that appear all together or not at all: every file and folder is first written to a
//! hidden staging place beside its destination, and moved into place only by
//! [`Outputs::commit`]; dropped uncommitted (an error on the way), everything staged is removed.

use super::IoError;
use std::path::{Path, PathBuf};

/// A set of output files and folders under construction.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(PathBuf, PathBuf)>,
    dirs: Vec<(PathBuf, PathBuf)>,
    done: bool,
}

fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

fn hidden(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    parent_of(path).join(format!(".{name}.{tag}-{}", std::process::id()))
}

/// Checks up front that `dest` can become an output file (its folder exists, it is no folder),
/// so a long job does not run only to fail at the end.
pub fn check_file(dest: &Path) -> Result<(), IoError> {
    let parent = parent_of(dest);
    if !parent.is_dir() {
        return Err(IoError::format(
            dest,
            format!(
                "cannot write here: the folder {} does not exist",
                parent.display()
            ),
        ));
    }
    if dest.is_dir() {
        return Err(IoError::format(dest, "is a folder, not a file"));
    }
    Ok(())
}

/// Checks up front that `dest` can become an output folder (it is no file).
pub fn check_dir(dest: &Path) -> Result<(), IoError> {
    if dest.exists() && !dest.is_dir() {
        return Err(IoError::format(dest, "is a file, not a folder"));
    }
    Ok(())
}

impl Outputs {
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Reserves `dest` as an output file and returns the staging path to write it at. Its folder
    /// must exist and `dest` must not be a folder.
    pub fn stage_file(&mut self, dest: &Path) -> Result<PathBuf, IoError> {
        let parent = parent_of(dest);
        if !parent.is_dir() {
            return Err(IoError::format(
                dest,
                format!(
                    "cannot write here: the folder {} does not exist",
                    parent.display()
                ),
            ));
        }
        if dest.is_dir() {
            return Err(IoError::format(dest, "is a folder, not a file"));
        }
        let tmp = hidden(dest, "partial");
        self.files.push((tmp.clone(), dest.to_path_buf()));
        Ok(tmp)
    }

    /// Stages the file `dest` with these bytes.
    pub fn file(&mut self, dest: &Path, bytes: &[u8]) -> Result<(), IoError> {
        let tmp = self.stage_file(dest)?;
        std::fs::write(&tmp, bytes).map_err(|e| IoError::os(dest, e))
    }

    /// Reserves `dest` as an output folder (created at commit if missing; files already in it
    /// that are not rewritten stay) and returns the staging folder to write its files into.
    pub fn stage_dir(&mut self, dest: &Path) -> Result<PathBuf, IoError> {
        check_dir(dest)?;
        let parent = parent_of(dest);
        if !parent.is_dir() {
            std::fs::create_dir_all(parent).map_err(|e| IoError::os(parent, e))?;
        }
        let tmp = hidden(dest, "staging");
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| IoError::os(&tmp, e))?;
        }
        std::fs::create_dir(&tmp).map_err(|e| IoError::os(dest, e))?;
        self.dirs.push((tmp.clone(), dest.to_path_buf()));
        Ok(tmp)
    }

    /// Moves everything into place. Returns the destinations.
    ///
    /// # Errors
    /// A move that fails (the destination became unwritable); what was staged is removed.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, IoError> {
        let mut out = Vec::new();
        for (tmp, dest) in std::mem::take(&mut self.dirs) {
            if !dest.exists() {
                std::fs::rename(&tmp, &dest).map_err(|e| IoError::os(&dest, e))?;
            } else {
                for e in std::fs::read_dir(&tmp).map_err(|e| IoError::os(&tmp, e))? {
                    let e = e.map_err(|e| IoError::os(&tmp, e))?;
                    let to = dest.join(e.file_name());
                    if to.is_dir() {
                        std::fs::remove_dir_all(&to).map_err(|er| IoError::os(&to, er))?;
                    }
                    std::fs::rename(e.path(), &to).map_err(|er| IoError::os(&to, er))?;
                }
                let _ = std::fs::remove_dir_all(&tmp);
            }
            out.push(dest);
        }
        for (tmp, dest) in std::mem::take(&mut self.files) {
            std::fs::rename(&tmp, &dest).map_err(|e| IoError::os(&dest, e))?;
            out.push(dest);
        }
        self.done = true;
        Ok(out)
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
        for (tmp, _) in &self.dirs {
            let _ = std::fs::remove_dir_all(tmp);
        }
    }
}
