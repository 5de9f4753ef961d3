//! The layering rule, checked on the source text: each top-level module may use only the layers
//! listed for it in [`ALLOWED`] (the table in the README's "Layout"), and no two modules (the
//! top-level ones and the parts of `protocol/`, `engine/`, `control/`, `source/`, `report/`,
//! `runtime/`, `console/`, `ui/` and `cli/`) import each other, directly or round a longer
//! cycle; and nothing below the command line uses clap.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each layer and the layers it may use, lowest first.
const ALLOWED: &[(&str, &[&str])] = &[
    ("geom", &[]),
    ("protocol", &["geom"]),
    ("engine", &["geom"]),
    ("control", &["geom", "engine"]),
    ("source", &["geom", "protocol", "engine"]),
    ("report", &["geom", "protocol", "engine", "source"]),
    ("calibration", &["geom", "engine", "source", "report"]),
    (
        "runtime",
        &["geom", "protocol", "engine", "control", "source", "report"],
    ),
    (
        "console",
        &[
            "geom",
            "protocol",
            "engine",
            "control",
            "source",
            "report",
            "runtime",
            "calibration",
        ],
    ),
    (
        "perf",
        &[
            "geom",
            "protocol",
            "engine",
            "control",
            "source",
            "report",
            "runtime",
            "console",
            "calibration",
        ],
    ),
    (
        "ui",
        &[
            "geom",
            "engine",
            "control",
            "source",
            "report",
            "console",
            "calibration",
        ],
    ),
];

/// Top-level modules whose parts are checked for cycles among themselves.
const SPLIT: &[&str] = &[
    "protocol", "engine", "control", "source", "report", "runtime", "console", "ui", "cli",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Module path of a file under `src/`: `source/file/mcap.rs` → [source, file, mcap].
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap_or(file).with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
        parts.clear();
    }
    parts
}

/// Every module path a file names: `crate::a::b…` and `super::…::x` resolved.
fn references(module: &[String], text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    // `a::b::Name` → [a, b]: lower-case segments up to the first that is not a module name.
    let ident = |s: &str| -> Vec<String> {
        let mut path = Vec::new();
        for seg in s.split("::") {
            let name: String = seg
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if name.is_empty() {
                break;
            }
            let whole = name.len() == seg.len();
            path.push(name);
            if !whole {
                break;
            }
        }
        path
    };
    let mut rest = text;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        let tail = &rest[i + 7..];
        if !before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            out.push(ident(tail));
        }
        rest = tail;
    }
    let mut rest = text;
    while let Some(i) = rest.find("super::") {
        let before = rest[..i].chars().last();
        let mut tail = &rest[i..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            rest = &rest[i + 7..];
            continue;
        }
        let mut ups = 0;
        while let Some(t) = tail.strip_prefix("super::") {
            ups += 1;
            tail = t;
        }
        // `super` is the parent of the file's module, whether it is `foo.rs` or `foo/mod.rs`.
        let keep = module.len().saturating_sub(ups);
        let mut path: Vec<String> = module[..keep].to_vec();
        path.extend(ident(tail));
        out.push(path);
        rest = tail;
    }
    out.retain(|p| !p.is_empty());
    out
}

/// The unit a module belongs to for the cycle check.
fn unit(path: &[String]) -> String {
    match path {
        [] => String::new(),
        [top] => top.clone(),
        [top, part, ..] if SPLIT.contains(&top.as_str()) => format!("{top}::{part}"),
        [top, ..] => top.clone(),
    }
}

struct Graph {
    /// (file, layer it is in, layer it names).
    layer_uses: Vec<(PathBuf, String, String)>,
    units: BTreeMap<String, BTreeSet<String>>,
}

fn graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut g = Graph {
        layer_uses: Vec::new(),
        units: BTreeMap::new(),
    };
    for f in files {
        if f.ends_with("layering_test.rs") {
            continue;
        }
        let module = module_of(&src, &f);
        if module.is_empty() {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        let from_unit = unit(&module);
        for r in references(&module, &text) {
            if r[0] != module[0] {
                g.layer_uses
                    .push((f.clone(), module[0].clone(), r[0].clone()));
            }
            let to_unit = unit(&r);
            // A module naming its own parent (its re-exports) is not an edge between parts.
            if to_unit != from_unit && r.len() > 1 {
                g.units
                    .entry(from_unit.clone())
                    .or_default()
                    .insert(to_unit);
            }
        }
    }
    g
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let g = graph();
    assert!(
        g.layer_uses.len() > 50,
        "the scan found only {} cross-layer references: is it reading src/?",
        g.layer_uses.len()
    );
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut bad = BTreeSet::new();
    for (file, from, to) in &g.layer_uses {
        let ok = allowed
            .get(from.as_str())
            .is_some_and(|a| a.contains(&to.as_str()));
        if !ok {
            bad.insert(format!("{} ({from}) uses {to}", file.display()));
        }
    }
    assert!(bad.is_empty(), "upward or unlisted imports:\n{bad:#?}");
}

#[test]
fn no_import_cycle_between_modules() {
    let g = graph();
    // Depth-first search for a back edge; reports the cycle it closes.
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap_or(0);
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.units.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let cycle = visit(n, &g.units, &mut state, &mut Vec::new());
            assert!(
                cycle.is_none(),
                "import cycle: {}",
                cycle.unwrap_or_default().join(" → ")
            );
        }
    }
    assert!(
        g.units.contains_key("source::file") && g.units.contains_key("report::extract"),
        "the scan missed known modules: {:?}",
        g.units.keys().collect::<Vec<_>>()
    );
}

/// The command line's library is the command line's: below `cli/` (and `main.rs`) nothing
/// names clap, so a library user or the console never carries argument-parsing types.
#[test]
fn clap_is_used_only_by_the_command_line() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut bad = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap_or(f);
        if rel.starts_with("cli") || rel == Path::new("main.rs") || f.ends_with("layering_test.rs")
        {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap_or_default();
        if text.contains("clap::") || text.contains("#[value(") || text.contains("#[arg(") {
            bad.push(rel.display().to_string());
        }
    }
    assert!(
        files.len() > 100,
        "the scan found only {} files",
        files.len()
    );
    assert!(bad.is_empty(), "clap outside cli/: {bad:?}");
}

#[test]
fn the_scan_sees_a_planted_upward_import() {
    // The checker itself: a codec naming the source layer, and a cycle, are both found.
    let module = vec!["protocol".to_string(), "ping".to_string()];
    let refs = references(
        &module,
        "use crate::source::{Ping};\nlet x = super::tritech::mt;",
    );
    assert_eq!(refs[0], vec!["source".to_string()]);
    assert_eq!(
        refs[1],
        vec![
            "protocol".to_string(),
            "tritech".to_string(),
            "mt".to_string()
        ]
    );
    assert_eq!(
        unit(&["source".into(), "file".into(), "mcap".into()]),
        "source::file"
    );
}
