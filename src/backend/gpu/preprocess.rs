//! A small WGSL preprocessor: imports, `#define` and `#ifdef`/`#ifndef`/`#else`/`#endif`.
//!
//! Why not `naga_oil`: its 0.23 does resolve against naga 30, but it composes *modules* (each
//! file must parse on its own, imported items are name-mangled and the result is naga's
//! re-emitted WGSL), while these shaders share one flat namespace written to read as one file.
//! Textual composition keeps the composed source exactly what a reader of the files expects,
//! and it can be dumped (`CABLESWEEP_DUMP_WGSL=DIR`, see `shader.rs`).
//!
//! Directives are lines whose first non-blank character is `#` (WGSL itself has none):
//! - `#import NAME`: the file `NAME` (looked up by the caller, e.g. `math` → `shaders/math.wgsl`)
//!   is inserted here unless it was already inserted in this composition (imports once, so
//!   the order of the declarations is the order of first import; WGSL does not care);
//!   an import cycle is an error.
//! - `#define SYM`: defines SYM from here on (for this composition).
//! - `#ifdef SYM` / `#ifndef SYM` … [`#else` …] `#endif`: nestable. SYM must be a *known*
//!   symbol (one the caller may define, or one `#define`d earlier), so that a misspelt symbol
//!   is an error rather than a silently false branch.
//!
//! Directive lines and excluded lines are dropped; every inserted file is headed by a
//! `// ---- shaders/NAME.wgsl ----` comment so that naga's line numbers can be traced back.

use std::collections::HashSet;
use std::fmt;

/// What went wrong, with the file and line (1-based) of the directive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PreprocessError {
    pub file: String,
    pub line: usize,
    pub message: String,
}

impl fmt::Display for PreprocessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)
    }
}

impl std::error::Error for PreprocessError {}

/// One composition: the files it may import, the symbols it may test, those defined.
pub struct Preprocessor<'a> {
    files: &'a dyn Fn(&str) -> Option<&'a str>,
    known: HashSet<String>,
    defined: HashSet<String>,
    included: HashSet<String>,
    stack: Vec<String>,
    out: String,
}

/// Composes `root` (a name `files` resolves) with `defines` set; `known` lists every symbol a
/// conditional may test besides those `#define`d in the sources (the defines are known too).
pub fn preprocess<'a>(
    root: &str,
    files: &'a dyn Fn(&str) -> Option<&'a str>,
    defines: &[&str],
    known: &[&str],
) -> Result<String, PreprocessError> {
    let mut p = Preprocessor {
        files,
        known: known.iter().chain(defines).map(|s| s.to_string()).collect(),
        defined: defines.iter().map(|s| s.to_string()).collect(),
        included: HashSet::new(),
        stack: vec![],
        out: String::new(),
    };
    p.import(root, "(root)", 0)?;
    Ok(p.out)
}

/// One open conditional: whether its current branch is taken, whether it has seen `#else`.
struct Cond {
    taken: bool,
    seen_else: bool,
    line: usize,
}

impl Preprocessor<'_> {
    /// Inserts `name` unless already inserted; says whether it did.
    fn import(
        &mut self,
        name: &str,
        from: &str,
        from_line: usize,
    ) -> Result<bool, PreprocessError> {
        if self.stack.iter().any(|s| s == name) {
            return Err(PreprocessError {
                file: from.to_string(),
                line: from_line,
                message: format!("import cycle: {} -> {name}", self.stack.join(" -> ")),
            });
        }
        if !self.included.insert(name.to_string()) {
            return Ok(false);
        }
        let source = (self.files)(name).ok_or_else(|| PreprocessError {
            file: from.to_string(),
            line: from_line,
            message: format!("no shader named `{name}` to import"),
        })?;
        self.stack.push(name.to_string());
        self.out
            .push_str(&format!("// ---- shaders/{name}.wgsl ----\n"));
        let mut conds: Vec<Cond> = vec![];
        for (i, line) in source.lines().enumerate() {
            let n = i + 1;
            let err = |message: String| PreprocessError {
                file: format!("{name}.wgsl"),
                line: n,
                message,
            };
            let active = conds.iter().all(|c| c.taken);
            let trimmed = line.trim_start();
            let Some(directive) = trimmed.strip_prefix('#') else {
                if active {
                    self.out.push_str(line);
                    self.out.push('\n');
                }
                continue;
            };
            let mut words = directive.split_whitespace();
            let keyword = words.next().unwrap_or("");
            let arg = words.next();
            if let Some(extra) = words.next() {
                return Err(err(format!("unexpected `{extra}` after #{keyword}")));
            }
            let symbol = |what: &str| arg.ok_or_else(|| err(format!("#{what} needs a name")));
            match keyword {
                "import" => {
                    let target = symbol("import")?;
                    if active && self.import(target, &format!("{name}.wgsl"), n)? {
                        // the rest of this file continues after the inserted one
                        self.out
                            .push_str(&format!("// ---- shaders/{name}.wgsl (cont.) ----\n"));
                    }
                }
                "define" => {
                    let s = symbol("define")?;
                    if active {
                        self.known.insert(s.to_string());
                        self.defined.insert(s.to_string());
                    }
                }
                "ifdef" | "ifndef" => {
                    let s = symbol(keyword)?;
                    if !self.known.contains(s) {
                        return Err(err(format!(
                            "#{keyword} of an unknown symbol `{s}` (known: {})",
                            sorted(&self.known)
                        )));
                    }
                    let is_defined = self.defined.contains(s);
                    conds.push(Cond {
                        taken: if keyword == "ifdef" {
                            is_defined
                        } else {
                            !is_defined
                        },
                        seen_else: false,
                        line: n,
                    });
                }
                "else" | "endif" if arg.is_some() => {
                    return Err(err(format!("#{keyword} takes no argument")));
                }
                "else" => {
                    let c = conds
                        .last_mut()
                        .ok_or_else(|| err("#else without #ifdef".into()))?;
                    if c.seen_else {
                        return Err(err("a second #else".into()));
                    }
                    c.seen_else = true;
                    c.taken = !c.taken;
                }
                "endif" => {
                    conds
                        .pop()
                        .ok_or_else(|| err("#endif without #ifdef".into()))?;
                }
                other => return Err(err(format!("unknown directive #{other}"))),
            }
        }
        if let Some(c) = conds.last() {
            return Err(PreprocessError {
                file: format!("{name}.wgsl"),
                line: c.line,
                message: "#ifdef without #endif".into(),
            });
        }
        self.stack.pop();
        Ok(true)
    }
}

fn sorted(set: &HashSet<String>) -> String {
    let mut v: Vec<&str> = set.iter().map(|s| s.as_str()).collect();
    v.sort();
    v.join(", ")
}
