//! Writing files so that a reader never sees a partial one: write to a temporary file in the same
//! directory, flush and sync it, then rename it over the target. A target that exists and is not
//! a regular file (`/dev/null`, `/dev/stdout`, a named pipe) is written in place instead: renaming
//! over it would replace the device or pipe with a regular file (as root, `-o /dev/null` turned
//! /dev/null into a file every later process wrote to and read from).

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` atomically with the bytes produced by `write`. If `write` fails, the target is left
/// as it was and the temporary file is removed.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    write_atomic_file(path, |file| {
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(path, e))
    })
}

/// Like [`write_atomic`] for writers that need to seek (LAS, LAZ, E57 rewrite their headers at the
/// end): `write` gets an owned handle on the temporary file, which it may wrap, seek in and drop.
/// The file is synced and renamed over `path` only when `write` succeeds.
pub fn write_atomic_file<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(std::fs::File) -> Result<()>,
{
    if is_special(path) {
        return write(open_special(path)?);
    }
    let tmp = temp_beside(path)?;
    let handle = tmp.as_file().try_clone().map_err(|e| Error::io(path, e))?;
    write(handle)?;
    set_final_permissions(tmp.as_file(), path)?;
    tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// True when `path` exists (through symlinks) and is neither a regular file nor a directory: a
/// character device, a named pipe or a socket, which is written in place.
fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

fn open_special(path: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| Error::io(path, e))
}

/// A temporary file in the directory of `path` (so that the rename stays on one file system);
/// refuses a `path` that is a directory.
fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if path.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "is a directory, expected a file path",
            ),
        ));
    }
    tempfile::Builder::new()
        .prefix(".wellbim-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| Error::io(path, e))
}

/// Writes several files that belong together (a `.gltf` and its `.bin`): every one is written to
/// a temporary file next to its target and synced first, and only when all of them are complete
/// are they renamed over their targets, in the order given. A failure while writing leaves every
/// target as it was and no temporary behind; what remains is the moment between two renames (a
/// crash there leaves the first new file beside the second old one), so give the file that refers
/// to the others last.
pub fn write_atomic_all(files: &[(&Path, &[u8])]) -> Result<()> {
    // special targets (see the module) get their bytes in the second pass, in place
    let mut ready = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        if is_special(path) {
            ready.push((None, *path, *bytes));
            continue;
        }
        let mut tmp = temp_beside(path)?;
        tmp.write_all(bytes).map_err(|e| Error::io(path, e))?;
        set_final_permissions(tmp.as_file(), path)?;
        tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
        ready.push((Some(tmp), *path, *bytes));
    }
    for (tmp, path, bytes) in ready {
        match tmp {
            Some(tmp) => {
                tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
            }
            None => open_special(path)?
                .write_all(bytes)
                .map_err(|e| Error::io(path, e))?,
        }
    }
    Ok(())
}

/// Temporary files are created private (0600); give the result the permissions of the file it
/// replaces, or the usual 0644 for a new one.
fn set_final_permissions(tmp: &std::fs::File, path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode() & 0o7777)
            .unwrap_or(0o644);
        tmp.set_permissions(std::fs::Permissions::from_mode(mode))
            .map_err(|e| Error::io(path, e))?;
    }
    #[cfg(not(unix))]
    {
        let _ = (tmp, path);
    }
    Ok(())
}

/// Maps an `io::Error` from a writer to our error with the path.
pub fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_written_together_are_all_replaced_or_none() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("x.bin"), d.path().join("x.gltf"));
        std::fs::write(&a, b"old bin").unwrap();
        std::fs::write(&b, b"old json").unwrap();
        // the second target cannot be written (it is a directory): neither file changes
        let sub = d.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        assert!(write_atomic_all(&[(&a, b"new bin"), (&sub, b"new json")]).is_err());
        assert_eq!(std::fs::read(&a).unwrap(), b"old bin");
        // nor when the second's directory is missing
        let gone = d.path().join("missing").join("x.gltf");
        assert!(write_atomic_all(&[(&a, b"new bin"), (&gone, b"new json")]).is_err());
        assert_eq!(std::fs::read(&a).unwrap(), b"old bin");
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            3,
            "a temporary was left"
        );
        write_atomic_all(&[(&a, b"new bin"), (&b, b"new json")]).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"new bin");
        assert_eq!(std::fs::read(&b).unwrap(), b"new json");
    }

    /// A named pipe as the target (as `/dev/null` or `/dev/stdout` would be) is written through,
    /// not replaced by a regular file.
    #[cfg(unix)]
    #[test]
    fn a_named_pipe_is_written_in_place_not_replaced() {
        use std::io::Read;
        use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("out.fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipped: mkfifo is not available");
            return;
        }
        for round in 0..2 {
            // the read end open first, non-blocking (O_NONBLOCK), so the write end opens at once
            // and a broken writer makes the test fail instead of hang
            let mut reader = std::fs::OpenOptions::new()
                .read(true)
                .custom_flags(0o4000)
                .open(&fifo)
                .unwrap();
            if round == 0 {
                write_atomic(&fifo, |w| w.write_all(b"through the pipe").map_err(io_err(&fifo))).unwrap();
            } else {
                write_atomic_all(&[(&fifo, b"through the pipe")]).unwrap();
            }
            let mut got = vec![0u8; 64];
            let n = reader.read(&mut got).unwrap_or(0);
            assert_eq!(&got[..n], b"through the pipe");
            assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        }
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            1,
            "a temporary was left"
        );
    }

    #[test]
    fn failed_write_leaves_old_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        std::fs::write(&p, b"good").unwrap();
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Invalid("boom".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"good");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        write_atomic(&p, |w| w.write_all(b"new").map_err(io_err(&p))).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let q = d.path().join("b.txt");
            write_atomic_file(&q, |mut f| f.write_all(b"x").map_err(io_err(&q))).unwrap();
            assert_eq!(std::fs::metadata(&q).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }
}
