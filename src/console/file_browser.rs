//! The state behind the console's file picker: a folder, its entries (folders first, then files
//! with their sizes, by name) and the selection. Every recording format is detected by content,
//! so every file is listed; hidden entries (dot names) only when asked.

use std::path::{Path, PathBuf};

/// One entry of the folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// File or folder name.
    pub name: String,
    /// True for a folder.
    pub is_dir: bool,
    /// Size in bytes (files).
    pub bytes: u64,
}

/// A folder being browsed.
#[derive(Debug, Clone, Default)]
pub struct FileBrowser {
    /// The folder shown.
    pub dir: PathBuf,
    /// Its entries.
    pub entries: Vec<Entry>,
    /// The entry picked (an index into `entries`).
    pub selected: Option<usize>,
    /// Why the folder could not be read, if it could not.
    pub error: Option<String>,
    /// List names starting with a dot too.
    pub show_hidden: bool,
}

impl FileBrowser {
    /// Browses `dir` (the current directory when it cannot be read).
    pub fn new(dir: &Path) -> Self {
        let mut b = Self::default();
        let start = if dir.is_dir() {
            dir.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_else(|_| PathBuf::from("/"))
        };
        b.go(&start);
        b
    }

    /// Reads `dir` and shows it.
    pub fn go(&mut self, dir: &Path) {
        let rd = match std::fs::read_dir(dir) {
            Ok(rd) => rd,
            Err(e) => {
                self.error = Some(format!("{}: {e}", dir.display()));
                return;
            }
        };
        let mut entries: Vec<Entry> = rd
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with('.') && !self.show_hidden {
                    return None;
                }
                // Follows links, so a link to a folder is a folder.
                let meta = std::fs::metadata(e.path()).ok()?;
                Some(Entry {
                    name,
                    is_dir: meta.is_dir(),
                    bytes: meta.len(),
                })
            })
            .collect();
        entries.sort_by(|a, b| {
            b.is_dir
                .cmp(&a.is_dir)
                .then_with(|| a.name.to_lowercase().cmp(&b.name.to_lowercase()))
        });
        self.dir = dir.to_path_buf();
        self.entries = entries;
        self.selected = None;
        self.error = None;
    }

    /// Reads the folder again (after a hidden-files toggle, or new files).
    pub fn refresh(&mut self) {
        let d = self.dir.clone();
        self.go(&d);
    }

    /// The parent folder.
    pub fn up(&mut self) {
        if let Some(p) = self.dir.parent().map(Path::to_path_buf) {
            self.go(&p);
        }
    }

    /// Opens entry `i`: a folder is entered (None), a file is returned.
    pub fn activate(&mut self, i: usize) -> Option<PathBuf> {
        let e = self.entries.get(i)?.clone();
        let path = self.dir.join(&e.name);
        if e.is_dir {
            self.go(&path);
            None
        } else {
            Some(path)
        }
    }

    /// The file selected, if a file is.
    pub fn selected_file(&self) -> Option<PathBuf> {
        let e = self.entries.get(self.selected?)?;
        (!e.is_dir).then(|| self.dir.join(&e.name))
    }
}

/// A size as an operator reads it.
pub fn size_text(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GB", b as f64 / f64::from(1u32 << 30)),
        b if b >= 1 << 20 => format!("{:.1} MB", b as f64 / f64::from(1u32 << 20)),
        b if b >= 1 << 10 => format!("{:.0} kB", b as f64 / 1024.0),
        b => format!("{b} B"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_come_first_and_files_open() {
        let dir = std::env::temp_dir().join(format!("sonarwall-browse-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b-folder")).expect("dir");
        std::fs::write(dir.join("a.mcap"), b"12345").expect("file");
        std::fs::write(dir.join(".hidden"), b"x").expect("file");
        let mut b = FileBrowser::new(&dir);
        let names: Vec<&str> = b.entries.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, vec!["b-folder", "a.mcap"]);
        assert_eq!(b.entries[1].bytes, 5);
        b.selected = Some(1);
        assert_eq!(b.selected_file(), Some(dir.join("a.mcap")));
        assert_eq!(b.activate(0), None, "a folder is entered");
        assert_eq!(b.dir, dir.join("b-folder"));
        b.up();
        assert_eq!(b.dir, dir);
        b.show_hidden = true;
        b.refresh();
        assert_eq!(b.entries.len(), 3);
        b.go(&dir.join("missing"));
        assert!(b.error.is_some(), "an unreadable folder says so");
        assert_eq!(b.dir, dir, "and the last one stays");
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(size_text(1_572_864), "1.5 MB");
        assert_eq!(size_text(900), "900 B");
    }
}
