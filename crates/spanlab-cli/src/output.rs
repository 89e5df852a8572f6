//! Output helpers: atomic file writes and stderr logging.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// Writes a file through a temporary in the same folder, renamed into place only when the
/// writer succeeded: a failed run never leaves a half-written file under the final name.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all().ok();
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move the output into place at {}", path.display())),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e.context(format!("writing {}", path.display())))
        }
    }
}

/// Verbosity of stderr logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// Errors only.
    Quiet,
    /// Normal progress lines.
    Normal,
    /// Detail.
    Verbose,
}

/// Logs to stderr at or below the configured verbosity.
#[derive(Debug, Clone, Copy)]
pub struct Log(pub Verbosity);

impl Log {
    /// A normal progress line.
    pub fn info(&self, msg: impl AsRef<str>) {
        if self.0 >= Verbosity::Normal {
            eprintln!("{}", msg.as_ref());
        }
    }
    /// A detail line.
    pub fn debug(&self, msg: impl AsRef<str>) {
        if self.0 >= Verbosity::Verbose {
            eprintln!("{}", msg.as_ref());
        }
    }
}
