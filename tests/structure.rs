//! The shape issues 13 and 18 set for the source tree, kept from coming
//! back: every source file has a row in the Layout table of
//! docs/architecture.md, no file holds more than 500 lines of non-test code
//! nor any fn more than 120 lines, the top-level modules of each crate
//! import each other without a cycle (Cargo itself refuses a cycle between
//! the crates), and the core crate depends on no viewer, terminal or
//! command-line crate. The two
//! size and cycle checks are the scripts a developer runs by hand
//! (`scripts/code-sizes.py`, `scripts/import-cycles.py`).

mod common;

use std::path::Path;
use std::process::Command;

fn rust_files(dir: &Path, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p.strip_prefix(common::repo()).unwrap();
            out.push(rel.to_string_lossy().replace('\\', "/"));
        }
    }
}

#[test]
fn every_source_file_has_a_row_in_the_layout() {
    let doc = std::fs::read_to_string(common::repo().join("docs/architecture.md")).unwrap();
    let layout = doc
        .split("\n## Layout\n")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("docs/architecture.md has a ## Layout section");
    let mut files = Vec::new();
    for dir in SOURCE_DIRS {
        rust_files(&common::repo().join(dir), &mut files);
    }
    assert!(files.len() > 50, "found {} files", files.len());
    let missing: Vec<_> = files
        .iter()
        .filter(|f| {
            let dir = format!("`{}/`", Path::new(f).parent().unwrap().display());
            !layout.contains(&format!("`{f}`")) && !layout.contains(&dir)
        })
        .collect();
    assert!(
        missing.is_empty(),
        "not in the Layout of docs/architecture.md: {missing:?}"
    );
}

/// The source trees: the binary's and the two library crates'.
const SOURCE_DIRS: [&str; 3] = ["src", "crates/core/src", "crates/logger/src"];

/// Runs one of the structure scripts on each source tree (in turn, until
/// one fails); None when python3 is absent locally.
fn script(name: &str) -> Option<std::process::Output> {
    let mut last = None;
    for dir in SOURCE_DIRS {
        let out = script_on(name, dir)?;
        let failed = !out.status.success();
        last = Some(out);
        if failed {
            break;
        }
    }
    last
}

fn script_on(name: &str, dir: &str) -> Option<std::process::Output> {
    let out = Command::new("python3")
        .arg(common::repo().join("scripts").join(name))
        .arg(common::repo().join(dir))
        .current_dir(common::repo())
        .output();
    match out {
        Ok(out) => Some(out),
        Err(e) => {
            assert!(
                std::env::var_os("VSKYE_REQUIRE_PYTHON").is_none(),
                "python3 is required (VSKYE_REQUIRE_PYTHON is set): {e}"
            );
            eprintln!("python3 not found ({e}): skipping {name}");
            None
        }
    }
}

#[test]
fn no_file_over_500_lines_nor_fn_over_120() {
    if let Some(out) = script("code-sizes.py") {
        assert!(
            out.status.success(),
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    if let Some(out) = script("import-cycles.py") {
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains("no import cycle"),
            "{text}"
        );
    }
}

/// The core stays terminal- and viewer-free: its manifest names none of
/// the front ends' crates (their absence from its build is what makes
/// `cargo test -p vskye-core` a small fraction of the full build).
#[test]
fn the_core_crate_depends_on_no_front_end_crate() {
    let manifest = std::fs::read_to_string(common::repo().join("crates/core/Cargo.toml")).unwrap();
    let deps: toml::Table = toml::from_str(&manifest).unwrap();
    let names: Vec<&String> = ["dependencies", "dev-dependencies"]
        .iter()
        .filter_map(|k| deps.get(*k).and_then(|d| d.as_table()))
        .flat_map(|t| t.keys())
        .collect();
    assert!(names.len() > 5, "{names:?}");
    for banned in [
        "rerun",
        "clap",
        "crossterm",
        "indicatif",
        "anyhow",
        "vskye-logger",
    ] {
        assert!(
            !names.iter().any(|n| n.as_str() == banned),
            "crates/core depends on {banned}"
        );
    }
}
