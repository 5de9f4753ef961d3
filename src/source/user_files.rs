//! The operator's own files (bookmarks, parameter sets, truth, a tuned set). They are written
//! whole or not at all: the text goes to a new file beside the target, is flushed to the disk,
//! and only then takes the target's name, so a full disk, a crash or a pulled cable in the
//! middle leaves the old file as it was, and the error says so. They are read up to a bound
//! counted in bytes actually read, never by what the file system says of the file (a pipe or
//! `/dev/zero` has no honest size).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The temporary file beside `path` that a write goes through (a test blocks it to make a
/// write fail part way, as a full disk does).
pub fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Writes `bytes` to a new file beside `path` and flushes it; the new file's path. The
/// partial file is removed when any step fails.
fn write_beside(path: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let tmp = temporary(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    match written {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Replaces `path` with `bytes`, all or nothing: on failure the old file (if any) is whole,
/// and the error names the file and says it was kept.
pub fn replace(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let fail = |e: std::io::Error| {
        let kept = if path.exists() {
            " (the old file is kept)"
        } else {
            ""
        };
        format!("{}: {e}{kept}", path.display())
    };
    let tmp = write_beside(path, bytes).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}

/// Writes `bytes` to `path`, which must not exist, all or nothing: never over a file (one
/// created meanwhile included), and on failure no file of that name is left behind.
pub fn create_new(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("{}: {e}", path.display());
    if path.exists() {
        return Err(format!("{}: exists, not written over", path.display()));
    }
    let tmp = write_beside(path, bytes).map_err(fail)?;
    // A hard link takes the name only if nobody holds it; the partial file then goes.
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    linked.map_err(|e| match e.kind() {
        std::io::ErrorKind::AlreadyExists => {
            format!("{}: exists, not written over", path.display())
        }
        _ => fail(e),
    })
}

/// Reads `path` as text, at most `max` bytes: a file longer than that (or endless: a pipe,
/// `/dev/zero`) is refused after reading `max + 1` bytes, naming the file and the bound.
pub fn read_text(path: &Path, max: usize) -> Result<String, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut bytes = Vec::new();
    f.take(max as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() > max {
        return Err(format!(
            "{}: longer than {max} bytes, more than such a file holds: not read",
            path.display()
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{}: byte {}: not UTF-8 text",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sonarwall-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("dir");
        d
    }

    #[test]
    fn a_replace_that_cannot_write_keeps_the_old_file_whole() {
        let d = dir("replace");
        let p = d.join("bookmarks.json");
        replace(&p, b"{\"a\": 1}\n").expect("first");
        replace(&p, b"{\"a\": 2}\n").expect("second");
        assert_eq!(std::fs::read(&p).expect("read"), b"{\"a\": 2}\n");
        // A write that fails part way (here: the partial file's place is a directory, as a
        // full disk fails the write): the old file stays, and the error says so.
        std::fs::create_dir(temporary(&p)).expect("block the partial file");
        let e = replace(&p, b"{\"a\": 3}\n").expect_err("cannot write");
        assert!(
            e.contains("bookmarks.json") && e.contains("the old file is kept"),
            "{e}"
        );
        assert_eq!(std::fs::read(&p).expect("read"), b"{\"a\": 2}\n");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_endless_file_is_refused_after_the_bound_not_read_to_its_end() {
        let e = read_text(Path::new("/dev/zero"), 1 << 20).expect_err("endless");
        assert!(
            e.contains("/dev/zero") && e.contains("longer than 1048576 bytes"),
            "{e}"
        );
        let d = dir("read");
        let p = d.join("p.toml");
        std::fs::write(&p, "x = 1\n").expect("write");
        assert_eq!(read_text(&p, 6).as_deref(), Ok("x = 1\n"));
        assert!(read_text(&p, 5).is_err());
        std::fs::write(&p, b"ab\xffcd").expect("write");
        assert!(read_text(&p, 100).expect_err("binary").contains("byte 2"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn create_new_never_writes_over_a_file_and_leaves_nothing_when_it_fails() {
        let d = dir("create");
        let p = d.join("best.toml");
        create_new(&p, b"x = 1\n").expect("new");
        let e = create_new(&p, b"x = 2\n").expect_err("exists");
        assert!(e.contains("not written over"), "{e}");
        assert_eq!(std::fs::read(&p).expect("read"), b"x = 1\n");
        let q = d.join("other.toml");
        std::fs::create_dir(temporary(&q)).expect("block the partial file");
        assert!(create_new(&q, b"x = 3\n").is_err());
        assert!(!q.exists(), "no empty file left to block the name");
        let _ = std::fs::remove_dir_all(&d);
    }
}
