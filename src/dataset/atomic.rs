//! Writes that never leave a half output looking complete: a file ([`write_file`]) or a
//! whole directory ([`StagedDir`]) goes to a hidden sibling first, which is renamed onto
//! the destination only when complete.

use std::path::{Path, PathBuf};

/// Why a destination cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum DestinationError {
    /// It exists and replacing it was not allowed.
    #[error("{0} already exists: pass --force to replace it")]
    Exists(PathBuf),
    /// It exists and is not a directory.
    #[error("{0} exists and is not a directory")]
    NotADirectory(PathBuf),
    /// An I/O error.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DestinationError + '_ {
    move |source| DestinationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// True if `dir` holds a manifest written by imubench.
pub fn is_imubench_output(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .is_some_and(|v| v.get("imubench_version").is_some())
}

/// Checks that `dest` may be written: absent, or `force`, or (`replace_own`) a previous
/// imubench output.
pub fn check_destination(
    dest: &Path,
    force: bool,
    replace_own: bool,
) -> Result<(), DestinationError> {
    match std::fs::metadata(dest) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() => Err(DestinationError::NotADirectory(dest.to_path_buf())),
        Ok(_) if force || (replace_own && is_imubench_output(dest)) => Ok(()),
        Ok(_) => Err(DestinationError::Exists(dest.to_path_buf())),
    }
}

/// Writes `bytes` to `path` so that a reader sees the old file or the whole new one, never
/// a part: they go to a hidden temporary file in the same directory (`.<name>.tmp-<pid>`,
/// so the rename stays on one file system), which is flushed to disk and then renamed
/// over `path`. The temporary file is removed if any step fails.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), DestinationError> {
    use std::io::Write;
    let tmp = sibling(path, "tmp");
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .map_err(io(&tmp))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(io(path)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// A directory being written; removed on drop unless committed.
#[derive(Debug)]
pub struct StagedDir {
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
    /// Kept when dropped uncommitted (a resumable staging directory).
    keep: bool,
}

/// `.<name>.<suffix>` beside `dest`.
fn beside(dest: &Path, suffix: &str) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let parent = dest
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    parent.join(format!(".{name}.{suffix}"))
}

/// A staging name of this process: `.<name>.<tag>-<pid>`.
fn sibling(dest: &Path, tag: &str) -> PathBuf {
    beside(dest, &format!("{tag}-{}", std::process::id()))
}

/// Where [`StagedDir::resumable`] stages `dest`: `.<name>.partial` beside it.
pub fn resumable_path(dest: &Path) -> PathBuf {
    beside(dest, "partial")
}

/// Removes staging directories of `dest` left by writers that were killed: those whose
/// process no longer exists (looked up in /proc; where there is no /proc, nothing is
/// removed). Failure to remove one is not an error: it never looks like a dataset.
fn remove_stale_siblings(dest: &Path) {
    let (Some(name), Some(parent)) = (dest.file_name(), dest.parent()) else {
        return;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let pid = rest
            .strip_prefix("tmp-")
            .or_else(|| rest.strip_prefix("old-"));
        if let Some(pid) = pid.and_then(|p| p.parse::<u32>().ok())
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

impl StagedDir {
    /// Creates the hidden staging directory beside `dest` (and `dest`'s parents).
    pub fn new(dest: &Path) -> Result<StagedDir, DestinationError> {
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        remove_stale_siblings(dest);
        let tmp = sibling(dest, "tmp");
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        Ok(StagedDir {
            tmp,
            dest: dest.to_path_buf(),
            done: false,
            keep: false,
        })
    }

    /// A staging directory with a fixed name, `.<name>.partial` beside `dest`, for writers
    /// that can resume (`imubench sweep`): it is created if absent and reused if present
    /// (the second value says which), it survives a failure or a kill (it is not removed
    /// on drop nor by the stale-directory clean-up, which only touches `tmp-`/`old-`
    /// siblings), and [`StagedDir::commit`] renames it onto `dest` as for [`StagedDir::new`].
    /// The writer decides whether what it finds inside is still valid.
    pub fn resumable(dest: &Path) -> Result<(StagedDir, bool), DestinationError> {
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        remove_stale_siblings(dest);
        let tmp = resumable_path(dest);
        let existed = match std::fs::metadata(&tmp) {
            Ok(m) if m.is_dir() => true,
            Ok(_) => return Err(DestinationError::NotADirectory(tmp)),
            Err(_) => {
                std::fs::create_dir(&tmp).map_err(io(&tmp))?;
                false
            }
        };
        Ok((
            StagedDir {
                tmp,
                dest: dest.to_path_buf(),
                done: false,
                keep: true,
            },
            existed,
        ))
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Moves the complete directory onto the destination, replacing what was there.
    pub fn commit(mut self) -> Result<(), DestinationError> {
        let old = sibling(&self.dest, "old");
        let had_old = self.dest.exists();
        if had_old {
            std::fs::rename(&self.dest, &old).map_err(io(&self.dest))?;
        }
        std::fs::rename(&self.tmp, &self.dest).map_err(io(&self.dest))?;
        self.done = true;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(io(&old))?;
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.done && !self.keep {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_replaced_whole_and_no_temporary_stays() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.json");
        write_file(&path, b"old").unwrap();
        write_file(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["report.json"]);
        // A missing directory fails without leaving anything behind.
        let err = write_file(&dir.path().join("absent").join("x"), b"x").unwrap_err();
        assert!(matches!(err, DestinationError::Io { .. }), "{err}");
    }
}
