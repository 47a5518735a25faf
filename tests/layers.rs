//! The crate's layers (src/lib.rs lists them): no module of src/ names one of a higher layer
//! (`crate::<module>` in code, comments aside). The checker reads the source as text, so it
//! sees test modules inside src/ too: they keep to the layers as well.

use std::path::{Path, PathBuf};

/// src/lib.rs's layers, from the bottom up (its list, item for item).
const LAYERS: &[&[&str]] = &[
    &["simd"],
    &["scenario"],
    &["trajectory", "wind"],
    &["model"],
    &["state"],
    &["dynamics"],
    &["integrate", "events", "clearance", "extremes"],
    &["failure"],
    &["output", "replay"],
    &["recorder"],
    &["simulate"],
    &["backend"],
    &["sweep"],
    &["cli", "lib", "bin"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The top-level modules that `line` names as `crate::m` or `crate::{m, …}` outside a comment.
fn named_modules(line: &str) -> Vec<String> {
    let code = line.split("//").next().unwrap_or("");
    let mut out = vec![];
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        let names: Vec<&str> = match rest.strip_prefix('{') {
            // `crate::{a::X, b}`: the first segment of each item
            Some(group) => group
                .split('}')
                .next()
                .unwrap_or("")
                .split(',')
                .filter_map(|item| item.trim().split("::").next())
                .collect(),
            None => vec![rest],
        };
        for name in names {
            let ident: String = name
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            // `crate::Model` and the like: a re-export at the root, not a module
            if ident.starts_with(|c: char| c.is_lowercase()) {
                out.push(ident);
            }
        }
    }
    out
}

/// Every `crate::` reference of `text` (the source of a file of module `module`) that runs up
/// a layer, as "line: module -> named".
fn upward(module: &str, text: &str) -> Vec<String> {
    let own = layer_of(module).unwrap_or_else(|| panic!("module {module} is in no layer"));
    let mut bad = vec![];
    for (n, line) in text.lines().enumerate() {
        for named in named_modules(line) {
            let theirs =
                layer_of(&named).unwrap_or_else(|| panic!("module {named} is in no layer"));
            if theirs > own {
                bad.push(format!("{}: {module} -> {named}", n + 1));
            }
        }
    }
    bad
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_of_src_imports_from_a_higher_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![];
    rust_files(&src, &mut files);
    files.sort();
    // every top-level module is in a layer (a new one must be placed in src/lib.rs's list)
    assert!(files.len() > 50, "{} files under src/", files.len());
    let mut bad = vec![];
    for path in &files {
        let rel = path.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_str()
            .unwrap();
        let module = first.trim_end_matches(".rs");
        let text = std::fs::read_to_string(path).unwrap();
        for b in upward(module, &text) {
            bad.push(format!("src/{}:{b}", rel.display()));
        }
    }
    assert!(
        bad.is_empty(),
        "imports that run up a layer:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_checker_finds_an_import_that_runs_up() {
    // the forms the source uses: a path, a group, a path inside an expression
    assert_eq!(
        upward("state", "use crate::dynamics::Workspace;"),
        ["1: state -> dynamics"]
    );
    assert_eq!(
        upward("wind", "use crate::{model::Model, scenario::Wind};"),
        ["1: wind -> model"]
    );
    assert_eq!(
        upward(
            "scenario",
            "x\n    && crate::wind::WindFrame::of_mean(v).is_none()"
        ),
        ["2: scenario -> wind"]
    );
    // downward, within a layer, in a comment, or a root re-export: none
    assert!(upward("simulate", "use crate::dynamics::evaluate;").is_empty());
    assert!(upward("output", "use crate::replay::ReplayRun;").is_empty());
    assert!(upward("state", "// see crate::simulate::run").is_empty());
    assert!(upward("sweep", "use crate::{Model, RunOptions};").is_empty());
}
