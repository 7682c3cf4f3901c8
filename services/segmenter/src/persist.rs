//! Files that survive a crash or a full disk whole or not at all: written to a temporary file
//! beside the target, fsync'd, renamed over the target, the folder fsync'd. A reader sees the
//! old file or the new one, never a torn one; any failure is an error (and the temporary file
//! is removed), so a save that did not happen is never reported as one.

use crate::error::{Result, SegmenterError};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn werr(path: &Path) -> impl FnOnce(std::io::Error) -> SegmenterError + '_ {
    move |source| SegmenterError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically (creating the parent folder): temporary file in the same
/// folder, `fsync`, `rename`, `fsync` of the folder.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(werr(&dir))?;
    let name = path
        .file_name()
        .ok_or_else(|| SegmenterError::Write {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"),
        })?
        .to_string_lossy();
    let tmp = dir.join(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        std::fs::File::open(&dir)?.sync_all()
    })();
    if let Err(source) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(SegmenterError::Write {
            path: path.to_path_buf(),
            source,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_whole_and_fails_loudly() {
        let dir = std::env::temp_dir().join(format!("handsync-persist-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("sub/plan.json");
        write_atomically(&path, b"first").expect("write");
        write_atomically(&path, b"second").expect("replace");
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(leftovers.len(), 1, "no temporary file left: {leftovers:?}");
        // A folder that cannot exist (a regular file in the way): an error, not a silent no-op.
        let blocked = dir.join("sub/plan.json/inner.json");
        let e = write_atomically(&blocked, b"x").unwrap_err();
        assert!(matches!(e, SegmenterError::Write { .. }), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
