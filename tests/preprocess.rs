//! The WGSL preprocessor (`src/backend/gpu/preprocess.rs`) on small in-memory files: nested
//! conditionals, `#else`, `#ifndef`, `#define`, imports inserted once, and the errors (unknown
//! symbol, unknown file, cycle, unbalanced conditionals, unknown directive). Outputs are
//! compared line by line with the code lines expected (file headers dropped).

use cablesweep::backend::gpu::preprocess::preprocess;

fn run(files: &[(&'static str, &'static str)], defines: &[&str]) -> Result<Vec<String>, String> {
    let files = files.to_vec();
    let look = move |name: &str| files.iter().find(|(n, _)| *n == name).map(|(_, s)| *s);
    preprocess("root", &look, defines, &["A", "B", "C"])
        .map(|s| {
            s.lines()
                .filter(|l| !l.starts_with("// ----"))
                .map(str::to_string)
                .collect()
        })
        .map_err(|e| e.to_string())
}

#[test]
fn nested_conditionals_with_else() {
    let root = "top\n#ifdef A\na\n#ifdef B\nab\n#else\na-not-b\n#endif\n#else\nnot-a\n#ifndef B\nnot-a-not-b\n#endif\n#endif\nend\n";
    let files = [("root", root)];
    assert_eq!(
        run(&files, &[]).unwrap(),
        ["top", "not-a", "not-a-not-b", "end"]
    );
    assert_eq!(run(&files, &["A"]).unwrap(), ["top", "a", "a-not-b", "end"]);
    assert_eq!(run(&files, &["A", "B"]).unwrap(), ["top", "a", "ab", "end"]);
    assert_eq!(run(&files, &["B"]).unwrap(), ["top", "not-a", "end"]);
}

#[test]
fn define_applies_from_its_line_on_and_into_imports() {
    let files = [
        (
            "root",
            "#ifdef C\nearly\n#endif\n#define C\n#import lib\n#ifdef C\nlate\n#endif\n",
        ),
        ("lib", "#ifdef C\nlib-sees-c\n#endif\n"),
    ];
    assert_eq!(run(&files, &[]).unwrap(), ["lib-sees-c", "late"]);
    // a symbol only #define'd in the sources is known after its #define
    let files = [("root", "#define LOCAL\n#ifdef LOCAL\nx\n#endif\n")];
    assert_eq!(run(&files, &[]).unwrap(), ["x"]);
}

#[test]
fn a_define_inside_a_false_branch_does_nothing() {
    let files = [(
        "root",
        "#ifdef A\n#define B\n#endif\n#ifdef B\nb\n#endif\nend\n",
    )];
    assert_eq!(run(&files, &[]).unwrap(), ["end"]);
}

#[test]
fn each_file_is_imported_once_in_first_import_order() {
    let files = [
        ("root", "#import b\n#import a\nroot\n#import a\n"),
        ("a", "#import common\na\n"),
        ("b", "#import common\nb\n"),
        ("common", "common\n"),
    ];
    assert_eq!(run(&files, &[]).unwrap(), ["common", "b", "a", "root"]);
}

#[test]
fn an_import_in_a_false_branch_is_skipped() {
    let files = [("root", "#ifdef A\n#import missing\n#endif\nok\n")];
    assert_eq!(run(&files, &[]).unwrap(), ["ok"]);
}

#[test]
fn headers_name_each_file() {
    let files = [("root", "#import lib\nr\n"), ("lib", "l\n")];
    let look = |name: &str| files.iter().find(|(n, _)| *n == name).map(|(_, s)| *s);
    let out = preprocess("root", &look, &[], &[]).unwrap();
    assert_eq!(
        out,
        "// ---- shaders/root.wgsl ----\n// ---- shaders/lib.wgsl ----\nl\n// ---- shaders/root.wgsl (cont.) ----\nr\n"
    );
}

fn error_of(files: &[(&'static str, &'static str)]) -> String {
    run(files, &[]).unwrap_err()
}

#[test]
fn a_misspelt_symbol_is_an_error() {
    let e = error_of(&[("root", "x\n#ifdef F46\ny\n#endif\n")]);
    assert!(e.starts_with("root.wgsl:2:"), "{e}");
    assert!(e.contains("unknown symbol `F46`"), "{e}");
}

#[test]
fn an_unknown_file_is_an_error_at_its_import() {
    let e = error_of(&[("root", "\n\n#import nowhere\n")]);
    assert!(e.starts_with("root.wgsl:3:"), "{e}");
    assert!(e.contains("no shader named `nowhere`"), "{e}");
}

#[test]
fn an_import_cycle_is_an_error() {
    let e = error_of(&[
        ("root", "#import a\n"),
        ("a", "#import b\n"),
        ("b", "#import a\n"),
    ]);
    assert!(e.contains("import cycle: root -> a -> b -> a"), "{e}");
}

#[test]
fn unbalanced_conditionals_are_errors() {
    for (src, want) in [
        ("#ifdef A\nx\n", "root.wgsl:1: #ifdef without #endif"),
        ("x\n#endif\n", "root.wgsl:2: #endif without #ifdef"),
        ("#else\n", "root.wgsl:1: #else without #ifdef"),
        (
            "#ifdef A\n#else\n#else\n#endif\n",
            "root.wgsl:3: a second #else",
        ),
        ("#ifdef\n#endif\n", "root.wgsl:1: #ifdef needs a name"),
        (
            "#ifdef A B\n#endif\n",
            "root.wgsl:1: unexpected `B` after #ifdef",
        ),
        ("#if A\n", "root.wgsl:1: unknown directive #if"),
    ] {
        let leaked: &'static str = Box::leak(src.to_string().into_boxed_str());
        assert_eq!(error_of(&[("root", leaked)]), want, "{src:?}");
    }
}
