//! Output files: everything is computed first, then each file is written to a temporary
//! sibling and renamed into place, so an error never leaves a half-written file.

use anyhow::{Context, Result};
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// The files a command was asked to write, and their staged contents.
#[derive(Default)]
pub struct Outputs {
    pub csv: Option<PathBuf>,
    pub svg: Option<PathBuf>,
    staged: RefCell<Vec<(PathBuf, String)>>,
}

impl Outputs {
    pub fn new(csv: Option<PathBuf>, svg: Option<PathBuf>) -> Self {
        Self { csv, svg, staged: RefCell::new(Vec::new()) }
    }

    /// Keeps `text` for `path` until [`Outputs::commit`].
    pub fn stage(&self, path: &Path, text: String) {
        self.staged.borrow_mut().push((path.to_path_buf(), text));
    }

    /// Writes every staged file: all temporaries first, then the renames.
    pub fn commit(&self) -> Result<()> {
        let staged = std::mem::take(&mut *self.staged.borrow_mut());
        let mut temporaries = Vec::new();
        for (path, text) in &staged {
            let mut tmp = path.as_os_str().to_owned();
            tmp.push(format!(".{}.tmp", std::process::id()));
            let tmp = PathBuf::from(tmp);
            if let Err(e) = std::fs::write(&tmp, text) {
                let _ = std::fs::remove_file(&tmp);
                for t in &temporaries {
                    let _ = std::fs::remove_file(t);
                }
                return Err(e).with_context(|| format!("writing {}", path.display()));
            }
            temporaries.push(tmp);
        }
        for ((path, _), tmp) in staged.iter().zip(&temporaries) {
            std::fs::rename(tmp, path).with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(())
    }
}
