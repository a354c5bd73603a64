//! The repository stands on its own: no file refers to a path outside it.
//!
//! A clone of the repository must pass its own tests with nothing beside it. This test walks every
//! tracked-looking text file (everything but `target/`, `runs/` and `.git/`) and fails if
//!
//! - a file names a folder beside the repository (the word "shared" followed by a slash), or an
//!   absolute path on a developer's machine (under `/work`, `/root` or `/home`);
//! - a string literal in Rust code that climbs with `..`, or one joined onto
//!   `env!("CARGO_MANIFEST_DIR")`, resolves outside the repository, or to a file that is not there;
//! - a `path = "…"` in a `Cargo.toml` points outside the repository.
//!
//! The checks themselves are tested on made-up input below, so a scanner that stopped finding
//! anything would fail too.

use std::path::{Component, Path, PathBuf};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Private or machine-specific path fragments; spelt in pieces so this file does not match itself.
fn forbidden_fragments() -> Vec<String> {
    vec![
        format!("{}/", "shared"),
        format!("/{}/", "work"),
        format!("/{}/", "root"),
        format!("/{}/", "home"),
    ]
}

const TEXT_EXTENSIONS: &[&str] = &["rs", "md", "toml", "json", "yml", "yaml", "sh", "py", "txt"];
const TEXT_NAMES: &[&str] = &["justfile", "run", ".gitignore"];

/// Every text file of the repository, skipping build output, run directories and git's store.
fn repo_files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("readable directory") {
            let path = entry.expect("directory entry").path();
            let name = path
                .file_name()
                .expect("entry has a name")
                .to_string_lossy()
                .into_owned();
            if path.is_dir() {
                if !matches!(name.as_str(), "target" | "runs" | ".git") {
                    stack.push(path);
                }
            } else {
                let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
                if ext.is_some_and(|e| TEXT_EXTENSIONS.contains(&e.as_str()))
                    || TEXT_NAMES.contains(&name.as_str())
                {
                    out.push(path);
                }
            }
        }
    }
    out.sort();
    out
}

/// `base` joined with `rel`, `..` and `.` resolved lexically (no file system access).
fn resolve(base: &Path, rel: &str) -> PathBuf {
    let mut out = base.to_path_buf();
    for c in Path::new(rel.trim_start_matches('/')).components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(s) => out.push(s),
            _ => {}
        }
    }
    out
}

/// The directory of the package a file belongs to (the nearest ancestor with a Cargo.toml that
/// declares a `[package]`): what `CARGO_MANIFEST_DIR` and a test's working directory are.
fn package_dir(file: &Path, root: &Path) -> PathBuf {
    let mut dir = file.parent().expect("file has a parent").to_path_buf();
    while dir.starts_with(root) {
        let manifest = dir.join("Cargo.toml");
        if std::fs::read_to_string(&manifest).is_ok_and(|t| t.contains("[package]")) {
            return dir;
        }
        if !dir.pop() {
            break;
        }
    }
    root.to_path_buf()
}

/// The string literals of a Rust source (plain `"…"` only; escapes kept as written), each with
/// the text just before it.
fn string_literals(src: &str) -> Vec<(usize, String)> {
    let bytes = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'\'' => {
                // A char literal ('"' or '\"') or a lifetime; skip a char literal whole.
                if bytes.get(i + 2) == Some(&b'\'') {
                    i += 3;
                    continue;
                }
                if bytes.get(i + 1) == Some(&b'\\') && bytes.get(i + 3) == Some(&b'\'') {
                    i += 4;
                    continue;
                }
                i += 1;
            }
            b'"' => {
                let start = i;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                out.push((start, src[start + 1..i.min(src.len())].to_string()));
                i += 1;
            }
            _ => i += 1,
        }
    }
    out
}

/// Problems with the paths a Rust file builds. `package` is the file's package directory (the base
/// of `CARGO_MANIFEST_DIR` and of a test's working directory), `dir` the file's own directory (the
/// base of `#[path = …]`, `include_str!` and `include_bytes!`).
fn rust_path_problems(src: &str, package: &Path, dir: &Path, root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    for (at, lit) in string_literals(src) {
        let mut from = at.saturating_sub(60);
        while !src.is_char_boundary(from) {
            from += 1;
        }
        let before = &src[from..at];
        let from_manifest = before.contains("CARGO_MANIFEST_DIR\"")
            && (before.trim_end().ends_with(',') || before.trim_end().ends_with(".join("));
        // A path that climbs: `../x`, `a/../../b` (a bare ".." is the range syntax of `--levels`).
        let climbs = lit.contains('/') && lit.split('/').any(|seg| seg == "..");
        if !(from_manifest || climbs) || lit.contains('\\') {
            continue;
        }
        // A formatted path is checked up to its first placeholder.
        let fixed = lit.split('{').next().unwrap_or_default();
        let before = before.trim_end();
        let from_file = before.ends_with("#[path =")
            || before.ends_with("include_str!(")
            || before.ends_with("include_bytes!(");
        let target = resolve(if from_file { dir } else { package }, fixed);
        if !target.starts_with(root) {
            problems.push(format!("\"{lit}\" resolves outside the repository"));
        } else if !target.exists() {
            problems.push(format!(
                "\"{lit}\" names {} which does not exist",
                target.display()
            ));
        }
    }
    problems
}

/// Problems with `path = "…"` entries of a Cargo.toml in `dir`.
fn manifest_path_problems(toml: &str, dir: &Path, root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    for line in toml.lines() {
        let Some(rest) = line.split("path = \"").nth(1) else {
            continue;
        };
        let Some(rel) = rest.split('"').next() else {
            continue;
        };
        if !resolve(dir, rel).starts_with(root) {
            problems.push(format!("path = \"{rel}\" points outside the repository"));
        }
    }
    problems
}

#[test]
fn no_file_refers_to_a_path_outside_the_repository() {
    let root = repo_root();
    let fragments = forbidden_fragments();
    let this_file = root.join("tests/self_contained.rs");
    let files = repo_files(&root);
    assert!(
        files.len() > 50,
        "the walk found only {} files: is the root right?",
        files.len()
    );
    let mut problems = Vec::new();
    for file in &files {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue;
        };
        let rel = file.strip_prefix(&root).expect("inside the root").display();
        for (n, line) in text.lines().enumerate() {
            for f in &fragments {
                if line.contains(f.as_str()) {
                    problems.push(format!("{rel}:{}: mentions `{f}`", n + 1));
                }
            }
        }
        if file.extension().is_some_and(|e| e == "rs") && *file != this_file {
            let package = package_dir(file, &root);
            problems.extend(
                rust_path_problems(&text, &package, file.parent().expect("parent"), &root)
                    .into_iter()
                    .map(|p| format!("{rel}: {p}")),
            );
        }
        if file.file_name().is_some_and(|n| n == "Cargo.toml") {
            let dir = file.parent().expect("parent");
            problems.extend(
                manifest_path_problems(&text, dir, &root)
                    .into_iter()
                    .map(|p| format!("{rel}: {p}")),
            );
        }
    }
    assert!(
        problems.is_empty(),
        "files refer to paths outside the repository:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_scanner_catches_paths_that_leave_the_repository() {
    let root = repo_root();
    let package = root.join("crates/hra-core");
    let outside = format!(
        "const F: &str = concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/../../../{}/x.json\");",
        "elsewhere"
    );
    assert_eq!(
        rust_path_problems(&outside, &package, &package, &root).len(),
        1
    );
    let joined = format!(
        "let p = PathBuf::from(env!(\"CARGO_MANIFEST_DIR\")).join(\"../{}/minigrid\");",
        "elsewhere"
    );
    assert_eq!(rust_path_problems(&joined, &root, &root, &root).len(), 1);
    let missing =
        "const F: &str = concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/tests/data/nope.json\");";
    assert_eq!(
        rust_path_problems(missing, &package, &package, &root).len(),
        1
    );
    let inside = "const F: &str = concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/tests/data/advantage-cases.json\");";
    assert!(rust_path_problems(inside, &package, &package, &root).is_empty());
    // `#[path]` is relative to the file: benches/x.rs may name ../src/allocator.rs, and a crate's
    // bench may not climb out of the repository.
    let bench_dir = root.join("benches");
    let module = "#[path = \"../src/allocator.rs\"]\nmod allocator;";
    assert!(rust_path_problems(module, &root, &bench_dir, &root).is_empty());
    let escaping = "#[path = \"../../../../x.rs\"]\nmod x;";
    assert_eq!(
        rust_path_problems(escaping, &root, &bench_dir, &root).len(),
        1
    );
    let formatted = "let p = root.join(\"crates/hra-envs/tests/data/minigrid/{name}\");";
    assert!(rust_path_problems(formatted, &root, &root, &root).is_empty());
    assert_eq!(
        manifest_path_problems("x = { path = \"../../other\" }", &root, &root).len(),
        1
    );
    assert!(manifest_path_problems("x = { path = \"crates/hra-core\" }", &root, &root).is_empty());
    // The text check: the private folder's name with a slash, built in pieces.
    let line = format!("see ../{}docs/x.md", forbidden_fragments()[0]);
    assert!(
        forbidden_fragments()
            .iter()
            .any(|f| line.contains(f.as_str()))
    );
}
