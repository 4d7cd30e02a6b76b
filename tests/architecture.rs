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

/// The files of one top-level module (a folder under `src/`), by their
/// path inside it without `.rs` (`cpu`, `report/area`, `mod`).
fn module_files(dir: &Path) -> BTreeMap<String, String> {
    let mut files = Vec::new();
    rust_files(dir, &mut files);
    files
        .into_iter()
        .map(|f| {
            let rel = f
                .strip_prefix(dir)
                .expect("inside")
                .to_string_lossy()
                .to_string();
            let name = rel.trim_end_matches(".rs").to_string();
            (name, code_only(&std::fs::read_to_string(&f).expect("read")))
        })
        .collect()
}

/// The names a `mod.rs` re-exports from its files: `pub use cpu::{A, B};`
/// maps A and B to `cpu`.
fn reexports(mod_code: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for stmt in mod_code.split(';') {
        let s = stmt.trim();
        let Some(rest) = s
            .strip_prefix("pub use ")
            .or_else(|| s.strip_prefix("pub(crate) use "))
            .or_else(|| s.strip_prefix("pub(super) use "))
        else {
            continue;
        };
        let rest = rest.trim_start_matches("self::");
        let Some((file, names)) = rest.split_once("::") else {
            continue;
        };
        // A name from another module or crate is no file of this one.
        let file = if ["crate", "super", "std"].contains(&file) {
            "(outside)"
        } else {
            file
        };
        let names = match names.rfind("::{") {
            Some(i) if file == "(outside)" => &names[i + 2..],
            _ => names,
        };
        let names = names.trim();
        let list: Vec<String> = match names.strip_prefix('{') {
            Some(g) => g
                .trim_end_matches('}')
                .split(',')
                .map(|n| n.split_whitespace().last().unwrap_or("").to_string())
                .collect(),
            None => vec![names.split_whitespace().last().unwrap_or("").to_string()],
        };
        for n in list.into_iter().filter(|n| !n.is_empty()) {
            out.insert(n, file.to_string());
        }
    }
    out
}

/// The file a path inside module `files` names: `cpu::X` is `cpu`; a name
/// re-exported by `mod.rs` is the file it comes from; else `mod` itself.
fn resolve(
    first: &str,
    files: &BTreeMap<String, String>,
    re: &BTreeMap<String, String>,
) -> Option<String> {
    if files.contains_key(first) {
        Some(first.to_string())
    } else if let Some(f) = re.get(first) {
        (f != "(outside)").then(|| f.clone())
    } else if first
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic())
    {
        Some("mod".to_string())
    } else {
        None
    }
}

/// The byte ranges of inline `mod name { … }` blocks in `code`: a
/// `super::` inside one names the file itself, not the module's other files.
fn inline_modules(code: &str) -> Vec<std::ops::Range<usize>> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    for (at, _) in code.match_indices("mod ") {
        if at > 0 && (b[at - 1].is_ascii_alphanumeric() || b[at - 1] == b'_') {
            continue;
        }
        let rest = &code[at + 4..];
        let name_len = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .count();
        let after = rest[name_len..].trim_start();
        if name_len == 0 || !after.starts_with('{') {
            continue;
        }
        let open = at + 4 + name_len + (rest.len() - name_len - after.len());
        let mut depth = 0usize;
        for (i, c) in code[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        out.push(open..open + i);
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// A cycle of `edges`, if there is one (depth-first search).
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
        found: &mut Vec<Vec<String>>,
    ) {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                0 => visit(m, edges, state, stack, found),
                1 => {
                    let at = stack.iter().position(|s| s == m).expect("on the stack");
                    let mut c = stack[at..].to_vec();
                    c.push(m.clone());
                    found.push(c);
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
    }
    let mut state = BTreeMap::new();
    let mut found = Vec::new();
    for n in edges.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            visit(n, edges, &mut state, &mut Vec::new(), &mut found);
        }
    }
    found
}

/// Inside each module the files import one another one way too: every
/// `super::`, `self::` and `crate::<module>::` path is an edge from its
/// file to the file that defines the name (through `mod.rs`'s
/// re-exports), and the graph has no cycle. `mod.rs`'s own `mod` and
/// `pub use` lines are declarations, not imports.
#[test]
fn the_files_inside_each_module_import_one_way() {
    let mut cycles = Vec::new();
    let mut globs = Vec::new();
    for e in std::fs::read_dir(root().join("src"))
        .expect("src")
        .flatten()
    {
        let dir = e.path();
        if !dir.is_dir() {
            continue;
        }
        let module = dir.file_name().expect("name").to_string_lossy().to_string();
        let files = module_files(&dir);
        let re = files.get("mod").map(|c| reexports(c)).unwrap_or_default();
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (name, code) in &files {
            // mod.rs without its declarations.
            let code: String = if name == "mod" {
                code.split(';')
                    .filter(|s| {
                        let t = s.trim_start();
                        !(t.starts_with("pub use ")
                            || t.starts_with("pub(crate) use ")
                            || t.starts_with("mod ")
                            || t.starts_with("pub mod ")
                            || t.starts_with("pub(crate) mod "))
                    })
                    .collect::<Vec<_>>()
                    .join(";")
            } else {
                code.clone()
            };
            if name == "mod" {
                // mod.rs names its files directly (`cpu::X`) and uses what it
                // re-exports by its bare name.
                let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
                let words: BTreeSet<&str> =
                    code.split(|c: char| !is_ident(c) && c != ':').collect();
                for w in &words {
                    let head = w.split("::").next().unwrap_or("");
                    let f = if w.contains("::") && files.contains_key(head) {
                        Some(head.to_string())
                    } else {
                        re.get(*w).cloned()
                    };
                    if let Some(f) = f {
                        edges.entry(name.clone()).or_default().insert(f);
                    }
                }
            }
            let own = format!("crate::{module}::");
            let prefixes = [
                if name == "mod" { "self::" } else { "super::" },
                own.as_str(),
            ];
            // Test modules (`mod tests { … }`) are left out: what a test
            // imports is not part of the library's graph.
            let code: String = {
                let mut c = code.clone();
                for r in inline_modules(&code).into_iter().rev() {
                    let head = code[..r.start].trim_end();
                    if head.ends_with("mod tests") {
                        c.replace_range(r, "{}");
                    }
                }
                c
            };
            let inline = inline_modules(&code);
            // A glob import of the module's own names would hide the edges.
            for pat in ["super::*", &format!("crate::{module}::*")] {
                for (at, _) in code.match_indices(pat) {
                    if !inline.iter().any(|r| r.contains(&at)) {
                        globs.push(format!("src/{module}/{name}.rs: `{pat}`"));
                    }
                }
            }
            for p in prefixes {
                for (at, _) in code.match_indices(p) {
                    // A nested file's or an inline module's super: not ours.
                    let nested = name.contains('/') || inline.iter().any(|r| r.contains(&at));
                    if nested && p != own {
                        continue;
                    }
                    let before = code[..at].chars().last();
                    if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
                        continue;
                    }
                    for t in targets(&code[at + p.len()..]) {
                        if let Some(f) = resolve(&t, &files, &re) {
                            if &f != name {
                                edges.entry(name.clone()).or_default().insert(f);
                            }
                        }
                    }
                }
            }
        }
        for c in find_cycle(&edges) {
            cycles.push(format!("{module}: {}", c.join(" -> ")));
        }
    }
    for c in &cycles {
        eprintln!("cycle: {c}");
    }
    assert!(
        cycles.is_empty(),
        "import circles between files:\n{}",
        cycles.join("\n")
    );
    assert!(
        globs.is_empty(),
        "glob imports of a module's own names outside test modules (they hide the graph):\n{}",
        globs.join("\n")
    );
}
