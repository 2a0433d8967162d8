//! The library's layers are real: a top-level module of `src/` refers (by any `crate::` path in
//! code, `use` or inline) only to modules listed before it in [`LAYERS`]. The same order is the
//! module list of `src/lib.rs`, which documents it.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The layers, bottom first. A module may import only modules earlier in this list.
const LAYERS: &[&str] = &[
    "exact",
    "format",
    "resources",
    "stop",
    "model",
    "structure",
    "spectral",
    "simulate",
    "covering",
    "conditions",
    "proof",
    "criteria",
    "report",
    "plot",
    "pipeline",
];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("readable source directory") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules a source file refers to through `crate::NAME`, outside comments.
fn referenced(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // `delaycrate::` or `somecrate::` are not this crate's paths.
            let before = rest[..i].chars().last();
            if !name.is_empty() && !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
                out.insert(name);
            }
            rest = after;
        }
    }
    out
}

/// The module a file under `src/` belongs to (`src/model/json.rs` -> `model`), or None for the
/// crate root and the binary.
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    (!matches!(name, "lib" | "main" | "cli")).then(|| name.to_string())
}

#[test]
fn every_module_imports_only_the_layers_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut violations = Vec::new();
    for file in &files {
        let Some(module) = module_of(&src, file) else {
            continue;
        };
        let Some(own) = rank(&module) else {
            violations.push(format!(
                "{}: module `{module}` is not in the layer table of this test",
                file.display()
            ));
            continue;
        };
        let text = fs::read_to_string(file).expect("readable source");
        for used in referenced(&text) {
            if used == module {
                continue;
            }
            match rank(&used) {
                Some(r) if r < own => {}
                Some(_) => violations.push(format!(
                    "{}: `{module}` refers to `crate::{used}`, a layer at or above it",
                    file.display()
                )),
                None => violations.push(format!(
                    "{}: refers to `crate::{used}`, which is not in the layer table",
                    file.display()
                )),
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn lib_rs_declares_the_layers_in_their_order() {
    let lib = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"))
        .expect("src/lib.rs");
    let declared: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    assert_eq!(declared, LAYERS);
}

#[test]
fn the_reader_sees_paths_in_code_and_not_in_comments() {
    let text = "use crate::model::Fleet;\n// crate::pipeline is not code\nlet x = crate::spectral::f(); // crate::plot\nuse notcrate::x;";
    let got: Vec<String> = referenced(text).into_iter().collect();
    assert_eq!(got, ["model", "spectral"]);
}
