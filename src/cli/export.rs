//! `wmr export`: a vehicle as a model other engines load, MJCF or URDF (docs/model.md §22).

use std::path::PathBuf;

use wmr::backend::{self, Source};
use wmr::export::{self, Format};

use super::choice::ExportFormat;

use wmr::export::MARKER;

/// Arguments of `wmr export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A bundled vehicle's name (e.g. `paper`) or a vehicle file.
    pub vehicle: String,
    /// The format to write.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// The file to write; default: standard output. An existing file is replaced only when
    /// this program wrote it (its header says so) or with --force.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace the output file even when this program did not write it.
    #[arg(long)]
    pub force: bool,
}

/// Runs `wmr export`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let vehicle = backend::vehicle(&args.vehicle)?;
    let source = match backend::resolve(&args.vehicle) {
        Source::Bundled(name) => format!("vehicles/{name}.toml"),
        Source::File(path) => path.display().to_string(),
    };
    let format = Format::from(args.format);
    let text = export::export(&vehicle, &source, format);
    let Some(file) = args.out else {
        return super::print::out(&text);
    };
    if !args.force {
        refuse_foreign(&file)?;
    }
    wmr_files::write_atomic(&file, text.as_bytes())?;
    super::print::line(file.display())
}

/// An error when `file` exists and is not an earlier export of this program.
fn refuse_foreign(file: &std::path::Path) -> anyhow::Result<()> {
    let meta = match std::fs::symlink_metadata(file) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => anyhow::bail!("{}: {e}", file.display()),
    };
    let ours = meta.is_file()
        && std::fs::read(file).is_ok_and(|bytes| {
            let head = &bytes[..bytes.len().min(256)];
            String::from_utf8_lossy(head).contains(MARKER)
        });
    if ours {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "--out {}: the file exists and was not written by `wmr export`; \
             choose another name or pass --force to replace it",
            file.display()
        ))
    }
}
