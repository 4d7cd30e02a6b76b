//! The module graph is one-way: every `crate::` path in `src/` names a
//! module listed before its own in the module map at the top of
//! `src/lib.rs`, so the imports have no cycle and follow the pipeline.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The code of a Rust file with comments and string literals blanked.
fn code_only(src: &str) -> String {
    let b: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && next.is_some_and(|n| n != '\\') && b.get(i + 2) == Some(&'\'') {
            // A char literal such as '"'.
            i += 3;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("src").flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level modules a path after `crate::` names: `dem::X` or a
/// group `{dem::X, law::{Y, Z}}`.
fn targets(rest: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let Some(group) = rest.strip_prefix('{') else {
        return vec![ident(rest)];
    };
    let mut out = Vec::new();
    let (mut depth, mut start) = (0usize, 0usize);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                out.push(ident(&group[start..i]));
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(ident(&group[start..i]));
                start = i + 1;
            }
            _ => {}
        }
    }
    out.retain(|t| !t.is_empty());
    out
}

#[test]
fn imports_follow_the_module_map_and_have_no_cycle() {
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).expect("lib.rs");
    // "//! 7. `dem` — …"
    let order: Vec<String> = lib
        .lines()
        .filter_map(|l| {
            let l = l.strip_prefix("//! ")?;
            let (num, rest) = l.split_once(". `")?;
            num.parse::<u32>().ok()?;
            Some(rest.split('`').next()?.to_string())
        })
        .collect();
    let declared: BTreeSet<String> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    assert_eq!(
        order.iter().cloned().collect::<BTreeSet<_>>(),
        declared,
        "the module map in src/lib.rs lists exactly the declared modules"
    );
    let rank: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(k, m)| (m.as_str(), k))
        .collect();
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut wrong = Vec::new();
    for f in files {
        let rel = f.strip_prefix(root().join("src")).expect("in src");
        let first = rel.components().next().expect("a component");
        let module = first
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if module == "lib" || module == "main" {
            continue;
        }
        let code = code_only(&std::fs::read_to_string(&f).expect("read"));
        for (at, _) in code.match_indices("crate::") {
            for target in targets(&code[at + 7..]) {
                if target == module || !rank.contains_key(target.as_str()) {
                    continue;
                }
                edges
                    .entry(module.clone())
                    .or_default()
                    .insert(target.clone());
                if rank[target.as_str()] > rank[module.as_str()] {
                    wrong.push(format!(
                        "{}: `{module}` uses `crate::{target}`, listed after it",
                        rel.display()
                    ));
                }
            }
        }
    }
    for (m, t) in &edges {
        eprintln!(
            "{m} -> {}",
            t.iter().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    wrong.sort();
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "imports against the module map:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_lexer_ignores_comments_and_strings() {
    let c = code_only(
        "use crate::a; // crate::b\n/* crate::c */ let s = \"crate::d\"; let q = '\"'; crate::e",
    );
    assert!(c.contains("crate::a") && c.contains("crate::e"));
    assert!(!c.contains("crate::b") && !c.contains("crate::c") && !c.contains("crate::d"));
    assert_eq!(targets("{dem::X, law::{Y, Z}, io};"), ["dem", "law", "io"]);
    assert_eq!(targets("run::specimen"), ["run"]);
}
