//! The operator's bookmarks on a recording: a ping and a note, kept beside the recording in
//! `FILE.bookmarks.json` (so they travel with it and survive a restart), read back when the
//! recording opens again. Sources with no file of their own (the demo, the simulator, a live
//! head) keep them for the session only.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Largest bookmark file read (bytes): ten thousand bookmarks with long notes.
const MAX_BOOKMARK_BYTES: usize = 16 << 20;

/// One bookmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bookmark {
    /// Index of the ping.
    pub ping: usize,
    /// Its time since the first ping (s), for people reading the file.
    pub time_s: f64,
    /// What the operator wrote.
    pub note: String,
}

/// The file's layout.
#[derive(Debug, Serialize, Deserialize)]
struct BookmarkFile {
    /// The recording the bookmarks are on (its file name).
    recording: String,
    bookmarks: Vec<Bookmark>,
}

/// The bookmarks of one source.
#[derive(Debug, Clone, Default)]
pub struct Bookmarks {
    /// Where they are saved, if anywhere.
    path: Option<PathBuf>,
    recording: String,
    items: Vec<Bookmark>,
    /// Why the file could not be read or written, if it could not.
    pub error: Option<String>,
}

/// The bookmark file of a recording: `FILE.bookmarks.json` beside it.
pub fn file_for(recording: &Path) -> PathBuf {
    let mut name = recording.as_os_str().to_os_string();
    name.push(".bookmarks.json");
    PathBuf::from(name)
}

impl Bookmarks {
    /// Bookmarks kept for this session only.
    pub fn in_memory() -> Self {
        Self::default()
    }

    /// The bookmarks saved beside `recording` (none when there is no file yet; an unreadable
    /// file is left alone, reported in `error`, and not overwritten).
    pub fn beside(recording: &Path) -> Self {
        let path = file_for(recording);
        let name = recording
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut b = Self {
            path: Some(path.clone()),
            recording: name,
            ..Self::default()
        };
        let read = if path.exists() {
            crate::source::user_files::read_text(&path, MAX_BOOKMARK_BYTES).map(Some)
        } else {
            Ok(None)
        };
        match read {
            Ok(None) => {}
            Ok(Some(text)) => match serde_json::from_str::<BookmarkFile>(&text) {
                Ok(f) => b.items = f.bookmarks,
                Err(e) => {
                    b.error = Some(format!(
                        "{}: line {}: expected a bookmark file ({e}); it is left as it is",
                        path.display(),
                        e.line()
                    ));
                    b.path = None;
                }
            },
            Err(e) => {
                b.error = Some(e);
                b.path = None;
            }
        }
        b.items.sort_by_key(|x| x.ping);
        b
    }

    /// The bookmarks in ping order.
    pub fn items(&self) -> &[Bookmark] {
        &self.items
    }

    /// Where they are saved (`None`: this session only).
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Adds (or, at a ping already bookmarked, renotes) a bookmark and saves.
    pub fn add(&mut self, ping: usize, time_s: f64, note: &str) {
        let b = Bookmark {
            ping,
            time_s,
            note: note.trim().to_string(),
        };
        match self.items.binary_search_by_key(&ping, |x| x.ping) {
            Ok(i) => self.items[i] = b,
            Err(i) => self.items.insert(i, b),
        }
        self.save();
    }

    /// Removes the bookmark at `ping`, if any, and saves.
    pub fn remove(&mut self, ping: usize) {
        self.items.retain(|x| x.ping != ping);
        self.save();
    }

    fn save(&mut self) {
        let Some(path) = &self.path else {
            return;
        };
        let file = BookmarkFile {
            recording: self.recording.clone(),
            bookmarks: self.items.clone(),
        };
        let result = serde_json::to_string_pretty(&file)
            .map_err(|e| e.to_string())
            .and_then(|t| crate::source::user_files::replace(path, (t + "\n").as_bytes()));
        self.error = result.err();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bookmarks_are_saved_beside_the_recording_and_read_back() {
        let dir = std::env::temp_dir().join(format!("sonarwall-bookmarks-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let rec = dir.join("dive.mcap");
        let mut b = Bookmarks::beside(&rec);
        assert!(b.items().is_empty() && b.error.is_none());
        b.add(40, 2.0, " doorway ");
        b.add(10, 0.5, "start");
        b.add(40, 2.0, "doorway, left side");
        assert_eq!(b.error, None);
        let back = Bookmarks::beside(&rec);
        let notes: Vec<(usize, &str)> = back
            .items()
            .iter()
            .map(|x| (x.ping, x.note.as_str()))
            .collect();
        assert_eq!(notes, [(10, "start"), (40, "doorway, left side")]);
        assert_eq!(
            back.path(),
            Some(dir.join("dive.mcap.bookmarks.json").as_path())
        );
        // A damaged file is reported, kept, and never overwritten.
        std::fs::write(file_for(&rec), "{ not json").expect("write");
        let mut damaged = Bookmarks::beside(&rec);
        assert!(
            damaged
                .error
                .as_deref()
                .is_some_and(|e| e.contains("line 1")),
            "{:?}",
            damaged.error
        );
        damaged.add(5, 0.1, "x");
        assert_eq!(
            std::fs::read_to_string(file_for(&rec)).expect("read"),
            "{ not json"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_save_that_fails_part_way_keeps_every_bookmark_saved_before_and_says_so() {
        let dir = std::env::temp_dir().join(format!("sonarwall-bm-full-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let rec = dir.join("dive.mcap");
        let mut b = Bookmarks::beside(&rec);
        for k in 0..55 {
            b.add(10 * k, k as f64, &format!("bookmark {k}"));
        }
        assert_eq!(b.error, None);
        let saved = std::fs::read(file_for(&rec)).expect("saved");
        // The next write cannot finish (its partial file's place is taken, as a full disk
        // stops a write): the file on disk is the last whole one, and the console is told.
        std::fs::create_dir(crate::source::user_files::temporary(&file_for(&rec))).expect("block");
        b.add(999, 99.0, "the 56th");
        assert!(
            b.error
                .as_deref()
                .is_some_and(|e| e.contains("the old file is kept")),
            "{:?}",
            b.error
        );
        assert_eq!(std::fs::read(file_for(&rec)).expect("read"), saved);
        assert_eq!(Bookmarks::beside(&rec).items().len(), 55);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
