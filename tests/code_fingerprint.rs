//! The code fingerprint (issue 17, item 4): derived from the source tree,
//! not from a hand list, so every file a stage compiles is hashed.
//!
//! - the compiled-in fingerprint is the one `code_fingerprint` computes
//!   for this tree (build.rs uses the same function);
//! - in a scratch copy of the tree, a byte edited in any hashed file (or a
//!   new file) changes the fingerprint — so every cached stage misses —
//!   while an edit of a figure, analysis or CLI file leaves it (hits);
//! - no hashed file uses a non-simulating module (a stage importing
//!   `analysis`, as `grow` did with `analysis::pores`, fails here).

mod common;

use clathrate::code_fingerprint::{fingerprint, hashed_files, is_non_simulating};
use clathrate::pipeline::CODE_FINGERPRINT;
use std::fs;
use std::path::{Path, PathBuf};

fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap().path();
        let dest = to.join(e.file_name().unwrap());
        if e.is_dir() {
            copy_tree(&e, &dest);
        } else {
            fs::copy(&e, &dest).unwrap();
        }
    }
}

fn flip_a_byte(path: &Path) {
    let mut b = fs::read(path).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x01;
    fs::write(path, b).unwrap();
}

#[test]
fn the_compiled_fingerprint_is_the_trees() {
    assert_eq!(fingerprint(&common::root()).unwrap(), CODE_FINGERPRINT);
}

#[test]
fn hashed_edits_miss_and_figure_edits_hit() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path();
    copy_tree(&common::root().join("src"), &root.join("src"));
    fs::copy(common::root().join("Cargo.lock"), root.join("Cargo.lock")).unwrap();
    let base = fingerprint(root).unwrap();
    assert_eq!(base, CODE_FINGERPRINT, "the copy is the tree");
    let files = hashed_files(root).unwrap();
    for must in [
        "src/engine/step.rs",
        "src/engine/pores.rs",
        "src/stages/grow/mod.rs",
        "src/stages/grow/nucleation.rs",
        "src/registry.rs",
        "src/pipeline/spec.rs",
        "src/pipeline/runner.rs",
        "Cargo.lock",
    ] {
        assert!(files.iter().any(|f| f == must), "{must} is not hashed");
    }
    for rel in [
        "src/engine/pores.rs",
        "src/registry.rs",
        "src/pipeline/spec.rs",
        "src/model/interactions.rs",
        "Cargo.lock",
    ] {
        let path = root.join(rel);
        let keep = fs::read(&path).unwrap();
        flip_a_byte(&path);
        assert_ne!(fingerprint(root).unwrap(), base, "editing {rel} must miss");
        fs::write(&path, keep).unwrap();
    }
    assert_eq!(fingerprint(root).unwrap(), base);
    for rel in [
        "src/figures/plot.rs",
        "src/analysis/fabric.rs",
        "src/main.rs",
        "src/pipeline/diff.rs",
    ] {
        flip_a_byte(&root.join(rel));
        assert_eq!(fingerprint(root).unwrap(), base, "editing {rel} must hit");
    }
    // A module added to a simulating folder is hashed without anyone
    // listing it.
    fs::write(root.join("src/engine/new_law.rs"), "// a new law\n").unwrap();
    assert_ne!(
        fingerprint(root).unwrap(),
        base,
        "a new engine file must miss"
    );
}

/// The module paths a source file names: `crate::a::b…` (with `{…}`
/// groups expanded) and `super::…`, as segment lists from the crate root.
fn referenced_paths(rel: &str, text: &str) -> Vec<Vec<String>> {
    // The module a `super::` is relative to: the file's parent module.
    let mut module: Vec<String> = rel
        .trim_start_matches("src/")
        .trim_end_matches(".rs")
        .split('/')
        .map(str::to_string)
        .collect();
    if module.last().is_some_and(|m| m == "mod" || m == "lib") {
        module.pop();
    }
    let parent: Vec<String> = module[..module.len().saturating_sub(1)].to_vec();
    let mut out = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (prefix, base) in [("crate::", Vec::new()), ("super::", parent.clone())] {
            let mut rest = code;
            while let Some(k) = rest.find(prefix) {
                let before = rest[..k].chars().last();
                rest = &rest[k + prefix.len()..];
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                    continue;
                }
                expand(rest, base.clone(), &mut out);
            }
        }
    }
    out
}

/// Push the path(s) at the start of `s` (after `crate::` or `super::`).
fn expand(s: &str, base: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut path = base;
    let mut rest = s;
    loop {
        if let Some(group) = rest.strip_prefix('{') {
            // Split the group at top-level commas.
            let (mut depth, mut start) = (0, 0);
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        expand(&group[start..i], path.clone(), out);
                        return;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        expand(&group[start..i], path.clone(), out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            return;
        }
        let rest_trim = rest.trim_start();
        let seg: String = rest_trim
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if seg.is_empty() {
            break;
        }
        path.push(seg.clone());
        rest = &rest_trim[seg.len()..];
        match rest.strip_prefix("::") {
            Some(r) => rest = r,
            None => break,
        }
    }
    if !path.is_empty() {
        out.push(path);
    }
}

/// The source file that defines the longest prefix of `path` that is a
/// module; the crate root when none is.
fn file_of(root: &Path, path: &[String]) -> String {
    for n in (1..=path.len()).rev() {
        let dir: PathBuf = path[..n].iter().collect();
        for cand in [
            Path::new("src").join(&dir).with_extension("rs"),
            Path::new("src").join(&dir).join("mod.rs"),
        ] {
            if root.join(&cand).is_file() {
                return cand.to_string_lossy().replace('\\', "/");
            }
        }
    }
    "src/lib.rs".to_string()
}

#[test]
fn no_hashed_file_uses_a_non_simulating_module() {
    let root = common::root();
    let mut bad = Vec::new();
    for rel in hashed_files(&root).unwrap() {
        if !rel.ends_with(".rs") {
            continue;
        }
        let text = fs::read_to_string(root.join(&rel)).unwrap();
        for path in referenced_paths(&rel, &text) {
            let used = file_of(&root, &path);
            if is_non_simulating(&used) {
                bad.push(format!("{rel} uses {} ({used})", path.join("::")));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "simulating code must not depend on unhashed modules:\n{}",
        bad.join("\n")
    );
    // The check does find such a use.
    let found = referenced_paths(
        "src/stages/grow/nucleation.rs",
        "use crate::analysis::pores::largest_pore_near;\nuse crate::{model::Scene, figures::plot};",
    );
    let files: Vec<String> = found.iter().map(|p| file_of(&root, p)).collect();
    assert!(
        files.contains(&"src/figures/plot.rs".to_string()),
        "{files:?}"
    );
    assert!(
        files.contains(&"src/analysis/mod.rs".to_string()),
        "{files:?}"
    );
    assert!(files.iter().any(|f| is_non_simulating(f)));
}
