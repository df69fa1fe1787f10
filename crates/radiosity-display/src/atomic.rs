//! Whole-or-nothing file output: write beside the target under a unique temporary name,
//! flush to disk, then rename over the target. The temporary names in use are listed, so a
//! program ending abruptly (a panic hook that exits) can remove them: [`remove_unfinished`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files being written now.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files of writes still under way, so that a process ending now leaves
/// no partial file behind (the targets are untouched: a write replaces its target only when
/// complete). For a panic hook that exits the process; the writes themselves then fail.
pub fn remove_unfinished() {
    let unfinished = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    for tmp in unfinished.iter() {
        let _ = std::fs::remove_file(tmp);
    }
}

fn set_unfinished(tmp: &Path, unfinished: bool) {
    let mut list = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    if unfinished {
        list.push(tmp.to_owned());
    } else {
        list.retain(|p| p != tmp);
    }
}

/// The temporary name used while `path` is written: hidden, in the same folder (so the
/// rename cannot cross file systems), unique per process and call.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}.{unique}.tmp", std::process::id()))
}

/// Writes `path` through `write`: either the whole file appears, or nothing changes. Two
/// writers racing for one path each rename a complete file, so the survivor is complete.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temporary_path(path);
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    set_unfinished(&tmp, true);
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()?;
        drop(out);
        std::fs::rename(&tmp, path)
    })();
    set_unfinished(&tmp, false);
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../target/test-tmp")
            .join(format!("atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.bin");
        std::fs::write(&path, b"old").unwrap();
        let err = write_atomically(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert_eq!(
            std::fs::read(&path).unwrap(),
            b"old",
            "the old file is untouched"
        );
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name() != "out.bin")
            .collect();
        assert!(leftovers.is_empty(), "no temporary file remains");
        write_atomically(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
