//! Pictures of a vehicle and of a run: the geometry of a frame (`scene`), painting it with
//! plotters (`paint`), the top-down animation (`gif`), the vehicle drawing (`drawing`) and
//! the self-contained report page (`report`), and the figures of a run (`plot`,
//! `traction_plot`).

pub mod drawing;
pub mod gif;
pub mod paint;
mod panel;
pub mod plan_plot;
pub mod plot;
pub mod report;
pub mod scene;
pub mod torque_unit;
pub mod traction_plot;

use std::path::PathBuf;

/// Why a picture or page could not be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum ViewError {
    /// The file could not be written.
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// Painting or encoding failed.
    Draw {
        /// The file.
        file: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The file name's extension is neither `.svg` nor `.png`.
    Format {
        /// The file.
        file: PathBuf,
    },
}

impl std::fmt::Display for ViewError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ViewError::Io { file, error } => write!(f, "cannot write {}: {error}", file.display()),
            ViewError::Draw { file, reason } => {
                write!(f, "cannot draw {}: {reason}", file.display())
            }
            ViewError::Format { file } => write!(
                f,
                "cannot draw {}: the name must end in .svg or .png",
                file.display()
            ),
        }
    }
}

impl std::error::Error for ViewError {}

/// Why drawing failed inside a backend or encoder, before it is tied to a file.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawFailure(pub String);

impl std::fmt::Display for DrawFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<String> for DrawFailure {
    fn from(reason: String) -> Self {
        DrawFailure(reason)
    }
}

impl DrawFailure {
    /// A failure from any displayable error.
    pub fn of(e: impl std::fmt::Display) -> Self {
        DrawFailure(e.to_string())
    }
}

/// A file that could not be written, as a view error.
pub(crate) fn io_error(e: wmr_files::FileError) -> ViewError {
    ViewError::Io {
        file: e.file,
        error: e.error,
    }
}

/// A failure of a backend that wrote `file` by path: the system's error when its report
/// holds one (a full disk, a missing folder), else the report as a drawing failure.
pub(crate) fn render_error(file: &std::path::Path, reason: DrawFailure) -> ViewError {
    match wmr_files::io_error_in(&reason.0) {
        Some(error) => ViewError::Io {
            file: file.to_path_buf(),
            error,
        },
        None => ViewError::Draw {
            file: file.to_path_buf(),
            reason: reason.0,
        },
    }
}

/// Registers the text font (see [`super::plot::ensure_font`]).
pub(crate) fn ensure_font() -> Result<(), DrawFailure> {
    plot::ensure_font().map_err(DrawFailure::of)
}
