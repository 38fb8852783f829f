//! Atomic file writes: the new text goes to a temporary file beside the target, which is
//! flushed, synced and renamed over the target once complete. A failure removes the
//! temporary and leaves the target as it was.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::cleanup;
use crate::error::FileError;
use crate::stale;

/// Where a temporary file's bytes go: a writer that can also be synced to the disk.
pub trait Sink: Write {
    /// Makes the written bytes durable (`fsync`).
    fn sync(&mut self) -> io::Result<()>;
}

impl Sink for File {
    fn sync(&mut self) -> io::Result<()> {
        self.sync_all()
    }
}

/// Temporaries made by this process so far, for unique names.
static MADE: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary name beside `target`: `.NAME.tmp-PID-N`, with `.EXT` appended when
/// `keep_extension` (for libraries that choose a format by the file's extension).
pub(crate) fn temp_beside(target: &Path, keep_extension: bool) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let n = MADE.fetch_add(1, Ordering::Relaxed);
    let mut temp = format!(".{name}.tmp-{}-{n}", std::process::id());
    if keep_extension {
        if let Some(ext) = target.extension() {
            temp.push('.');
            temp.push_str(&ext.to_string_lossy());
        }
    }
    target.with_file_name(temp)
}

/// The file to replace for `path`: the file a symbolic link points to (so the link stays a
/// link), else `path` itself.
fn resolve(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path).unwrap_or_else(|_| {
            // A dangling link: its target, relative to the link's folder.
            match std::fs::read_link(path) {
                Ok(to) => path.parent().unwrap_or(Path::new("")).join(to),
                Err(_) => path.to_path_buf(),
            }
        }),
        _ => path.to_path_buf(),
    }
}

/// A read-only file is not replaced (it would be by a rename, which needs only the
/// folder to be writable).
fn refuse_read_only(target: &Path) -> io::Result<()> {
    match std::fs::metadata(target) {
        Ok(m) if m.permissions().readonly() => Err(io::Error::new(
            io::ErrorKind::PermissionDenied,
            "the file is read-only",
        )),
        _ => Ok(()),
    }
}

/// Syncs a folder, so that a rename in it is durable (where folders can be opened).
pub(crate) fn sync_folder(dir: &Path) {
    #[cfg(unix)]
    {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Writes `bytes` to `path` atomically: all of them or, on any failure, nothing (the
/// earlier file stays byte for byte, and no temporary is left). A symbolic link at `path`
/// is followed and kept; a read-only file is refused.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    prepare(path, bytes)?.place()
}

/// [`write_atomic`] with the temporary opened by `open` (given its path), e.g. through a
/// writer that fails on purpose in a test.
pub fn write_atomic_via<S: Sink>(
    path: &Path,
    bytes: &[u8],
    open: impl FnOnce(&Path) -> io::Result<S>,
) -> Result<(), FileError> {
    prepare_via(path, bytes, open)?.place()
}

/// The first half of [`write_atomic`]: writes and syncs the temporary beside `path`, to be
/// put in place by [`Prepared::place`] (e.g. once every file of a set is written).
pub fn prepare(path: &Path, bytes: &[u8]) -> Result<Prepared, FileError> {
    prepare_via(path, bytes, |temp| {
        File::options().write(true).create_new(true).open(temp)
    })
}

/// [`prepare`] with the temporary opened by `open`.
pub fn prepare_via<S: Sink>(
    path: &Path,
    bytes: &[u8],
    open: impl FnOnce(&Path) -> io::Result<S>,
) -> Result<Prepared, FileError> {
    let prepared = Prepared::beside(path, false)?;
    let written = (|| {
        let mut sink = open(&prepared.temp)?;
        sink.write_all(bytes)?;
        sink.flush()?;
        sink.sync()
    })();
    written.map_err(|e| FileError::new(path, e))?;
    Ok(prepared)
}

/// A complete temporary file beside its target, renamed over it by [`place`](Self::place);
/// dropped unplaced, the temporary is removed.
#[derive(Debug)]
pub struct Prepared {
    /// The file as the caller named it (for errors).
    path: PathBuf,
    /// The file to replace.
    target: PathBuf,
    /// The temporary.
    temp: PathBuf,
    /// The temporary's registration for removal on a signal; `None` once placed.
    registration: Option<cleanup::Registered>,
}

impl Prepared {
    /// A fresh, registered temporary name beside `path` (not yet created).
    fn beside(path: &Path, keep_extension: bool) -> Result<Prepared, FileError> {
        let target = resolve(path);
        refuse_read_only(&target).map_err(|e| FileError::new(path, e))?;
        stale::sweep_temps(&target);
        let temp = temp_beside(&target, keep_extension);
        let registration = Some(cleanup::register(&temp));
        Ok(Prepared {
            path: path.to_path_buf(),
            target,
            temp,
            registration,
        })
    }

    /// Renames the temporary over the target (keeping the target's permissions); on an
    /// error the target is as it was and the temporary is removed.
    pub fn place(mut self) -> Result<(), FileError> {
        if let Ok(m) = std::fs::metadata(&self.target) {
            let _ = std::fs::set_permissions(&self.temp, m.permissions());
        }
        let registration = self.registration.take().expect("placed once");
        let (temp, target) = (&self.temp, &self.target);
        registration
            .settle(|| {
                std::fs::rename(temp, target).inspect_err(|_| {
                    let _ = std::fs::remove_file(temp);
                })
            })
            .map_err(|e| FileError::new(&self.path, e))?;
        sync_folder(self.target.parent().unwrap_or(Path::new("")));
        Ok(())
    }
}

impl Drop for Prepared {
    fn drop(&mut self) {
        if let Some(r) = self.registration.take() {
            let _ = std::fs::remove_file(&self.temp);
            drop(r);
        }
    }
}

/// Writes `bytes` to `path` atomically unless the file already holds exactly them (then
/// it is left untouched, its time stamp too); returns whether it wrote.
pub fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<bool, FileError> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(false);
    }
    write_atomic(path, bytes).map(|()| true)
}

/// Why [`write_by_path`] failed: the renderer's error or the file's, and nothing else (so
/// a caller matches both without a catch-all).
#[derive(Debug)]
pub enum ByPathError<E> {
    /// The renderer failed (the temporary is removed).
    Render(E),
    /// The rendered file could not be synced or put in place.
    File(FileError),
}

/// Atomically writes a file that a library writes by path: `render` is given a temporary
/// path beside `path` (ending in the same extension) to write; once it succeeds the file is
/// synced and renamed over `path`. A failure removes the temporary and leaves `path` as it was.
pub fn write_by_path<E>(
    path: &Path,
    render: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), ByPathError<E>> {
    let prepared = Prepared::beside(path, true).map_err(ByPathError::File)?;
    render(&prepared.temp).map_err(ByPathError::Render)?;
    File::open(&prepared.temp)
        .and_then(|f| f.sync_all())
        .map_err(|e| ByPathError::File(FileError::new(path, e)))?;
    prepared.place().map_err(ByPathError::File)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder of its own under the system's temporary folder.
    fn folder(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wmr-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The names in a folder, sorted.
    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    /// A file that accepts `room` bytes, then fails as a full disk does; or fails to sync.
    struct FullDisk {
        file: File,
        room: usize,
        sync_fails: bool,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.room == 0 {
                return Err(io::Error::from_raw_os_error(28));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            self.file.write(&buf[..n])
        }
        fn flush(&mut self) -> io::Result<()> {
            self.file.flush()
        }
    }

    impl Sink for FullDisk {
        fn sync(&mut self) -> io::Result<()> {
            if self.sync_fails {
                Err(io::Error::from_raw_os_error(5))
            } else {
                self.file.sync_all()
            }
        }
    }

    fn full_disk(room: usize, sync_fails: bool) -> impl FnOnce(&Path) -> io::Result<FullDisk> {
        move |p| {
            Ok(FullDisk {
                file: File::create(p)?,
                room,
                sync_fails,
            })
        }
    }

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = folder("replace");
        let file = dir.join("a.h");
        std::fs::write(&file, b"old").unwrap();
        write_atomic(&file, b"new text").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new text");
        assert_eq!(listing(&dir), ["a.h"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_full_disk_midway_leaves_the_earlier_file_byte_identical_and_no_temporary() {
        let dir = folder("full");
        let file = dir.join("paper.c");
        let earlier: Vec<u8> = (0..5000u32).map(|k| (k % 251) as u8).collect();
        std::fs::write(&file, &earlier).unwrap();
        for room in [0, 1, 4096, 9999] {
            let e = write_atomic_via(&file, &[7u8; 10_000], full_disk(room, false)).unwrap_err();
            assert_eq!(e.error.raw_os_error(), Some(28), "{e}");
            assert_eq!(e.file, file);
            assert!(e.to_string().starts_with("cannot write "), "{e}");
            assert_eq!(std::fs::read(&file).unwrap(), earlier, "room {room}");
            assert_eq!(listing(&dir), ["paper.c"], "room {room}");
        }
        // A failed sync is a failure too.
        let e = write_atomic_via(&file, b"x", full_disk(10, true)).unwrap_err();
        assert_eq!(e.error.raw_os_error(), Some(5));
        assert_eq!(std::fs::read(&file).unwrap(), earlier);
        assert_eq!(listing(&dir), ["paper.c"]);
        // No temporary stays registered for removal.
        assert!(!crate::cleanup::registered()
            .iter()
            .any(|p| p.starts_with(&dir)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn prepared_files_are_placed_together_or_not_at_all() {
        let dir = folder("prepared");
        let (h, c) = (dir.join("v.h"), dir.join("v.c"));
        std::fs::write(&h, b"old h").unwrap();
        std::fs::write(&c, b"old c").unwrap();
        let ph = prepare(&h, b"new h").unwrap();
        // The second file fails: the first is dropped unplaced, and both stay as they were.
        let pc = prepare_via(&c, b"new c", full_disk(2, false));
        assert!(pc.is_err());
        drop(ph);
        assert_eq!(std::fs::read(&h).unwrap(), b"old h");
        assert_eq!(std::fs::read(&c).unwrap(), b"old c");
        assert_eq!(listing(&dir), ["v.c", "v.h"]);
        let (ph, pc) = (
            prepare(&h, b"new h").unwrap(),
            prepare(&c, b"new c").unwrap(),
        );
        ph.place().unwrap();
        pc.place().unwrap();
        assert_eq!(std::fs::read(&h).unwrap(), b"new h");
        assert_eq!(std::fs::read(&c).unwrap(), b"new c");
        assert_eq!(listing(&dir), ["v.c", "v.h"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failure_to_open_the_temporary_leaves_nothing() {
        let dir = folder("open");
        let file = dir.join("x.txt");
        std::fs::write(&file, b"kept").unwrap();
        let e = write_atomic_via(&file, b"new", |_| -> io::Result<File> {
            Err(io::Error::from_raw_os_error(13))
        })
        .unwrap_err();
        assert_eq!(e.error.raw_os_error(), Some(13));
        assert_eq!(std::fs::read(&file).unwrap(), b"kept");
        assert_eq!(listing(&dir), ["x.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let dir = folder("missing");
        let file = dir.join("no/such/folder/x.txt");
        let e = write_atomic(&file, b"x").unwrap_err();
        assert_eq!(e.error.kind(), io::ErrorKind::NotFound);
        assert!(e.to_string().contains("no/such/folder/x.txt"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_is_written_through_and_a_read_only_file_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let dir = folder("link");
        std::fs::write(dir.join("real.txt"), b"old").unwrap();
        std::os::unix::fs::symlink("real.txt", dir.join("link.txt")).unwrap();
        write_atomic(&dir.join("link.txt"), b"through").unwrap();
        assert!(std::fs::symlink_metadata(dir.join("link.txt"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(dir.join("real.txt")).unwrap(), b"through");
        let ro = dir.join("ro.txt");
        std::fs::write(&ro, b"mine").unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
        let e = write_atomic(&ro, b"theirs").unwrap_err();
        assert_eq!(e.error.kind(), io::ErrorKind::PermissionDenied);
        assert_eq!(std::fs::read(&ro).unwrap(), b"mine");
        // Permissions of a replaced file are kept.
        let x = dir.join("x.sh");
        std::fs::write(&x, b"old").unwrap();
        std::fs::set_permissions(&x, std::fs::Permissions::from_mode(0o751)).unwrap();
        write_atomic(&x, b"new").unwrap();
        let mode = std::fs::metadata(&x).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o751);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unchanged_file_is_not_rewritten() {
        let dir = folder("unchanged");
        let file = dir.join("m.rs");
        assert!(write_if_changed(&file, b"fn f() {}").unwrap());
        let before = std::fs::metadata(&file).unwrap().modified().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert!(!write_if_changed(&file, b"fn f() {}").unwrap());
        assert_eq!(
            std::fs::metadata(&file).unwrap().modified().unwrap(),
            before
        );
        assert!(write_if_changed(&file, b"fn g() {}").unwrap());
        assert_eq!(std::fs::read(&file).unwrap(), b"fn g() {}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_renderer_by_path_gets_a_temporary_with_the_extension_and_a_failure_leaves_the_file() {
        let dir = folder("bypath");
        let file = dir.join("pic.png");
        std::fs::write(&file, b"earlier picture").unwrap();
        let r: Result<(), ByPathError<String>> = write_by_path(&file, |temp| {
            assert_eq!(temp.extension().unwrap(), "png");
            assert_eq!(temp.parent(), file.parent());
            std::fs::write(temp, b"half a pic").unwrap();
            Err("disk full".to_string())
        });
        assert!(matches!(r, Err(ByPathError::Render(ref e)) if e == "disk full"));
        assert_eq!(std::fs::read(&file).unwrap(), b"earlier picture");
        assert_eq!(listing(&dir), ["pic.png"]);
        write_by_path(&file, |temp| std::fs::write(temp, b"new picture")).unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new picture");
        assert_eq!(listing(&dir), ["pic.png"]);
        // A renderer that says it succeeded but wrote nothing is an error, not a lost file.
        let r = write_by_path(&file, |_| Ok::<(), ()>(()));
        assert!(matches!(r, Err(ByPathError::File(_))));
        assert_eq!(std::fs::read(&file).unwrap(), b"new picture");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn temporaries_of_dead_processes_are_removed_and_live_ones_kept() {
        let dir = folder("stale");
        let file = dir.join("a.h");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let mine = std::process::id();
        std::fs::write(dir.join(format!(".a.h.tmp-{dead}-0")), b"x").unwrap();
        std::fs::write(dir.join(format!(".a.h.tmp-{mine}-999999")), b"x").unwrap();
        std::fs::write(dir.join(format!(".b.h.tmp-{dead}-0")), b"x").unwrap();
        write_atomic(&file, b"y").unwrap();
        let mut expected = vec![
            format!(".a.h.tmp-{mine}-999999"),
            format!(".b.h.tmp-{dead}-0"),
            "a.h".to_string(),
        ];
        expected.sort();
        assert_eq!(listing(&dir), expected);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
