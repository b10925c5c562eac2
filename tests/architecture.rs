//! ARCHITECTURE.md stays true to the code: its module table lists every
//! top-level module of the library in layer order with the modules each
//! uses. This test reads the table and every source file and fails when a
//! module uses one that is not in its "uses" column, or one listed below it
//! (a back-edge against the one-way data flow).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// (module, declared uses) in the table's order.
fn table() -> Vec<(String, BTreeSet<String>)> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("ARCHITECTURE.md")).unwrap();
    text.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let name = l[3..].split('`').next().unwrap().to_string();
            let uses = l.trim_end_matches('|').rsplit('|').next().unwrap();
            let set = uses
                .split(',')
                .map(|u| u.trim().to_string())
                .filter(|u| !u.is_empty() && u != "—")
                .collect();
            (name, set)
        })
        .collect()
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level modules a source text names through `crate::`, including
/// grouped imports over several lines (`use crate::{a, b::c};`).
fn crate_refs(text: &str) -> BTreeSet<String> {
    let mut refs = BTreeSet::new();
    let mut rest = text;
    while let Some(k) = rest.find("crate::") {
        rest = &rest[k + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 1;
            let end = group
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '{' => 1,
                        '}' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .map_or(group.len(), |(i, _)| i);
            let inner = &group[..end];
            // Only the first segment of each top-level item of the group.
            let mut d = 0;
            let mut item = String::new();
            for c in inner.chars().chain(std::iter::once(',')) {
                match c {
                    '{' => d += 1,
                    '}' => d -= 1,
                    ',' if d == 0 => {
                        let first = item
                            .trim()
                            .split("::")
                            .next()
                            .unwrap_or("")
                            .trim()
                            .to_string();
                        if !first.is_empty() {
                            refs.insert(first);
                        }
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
        } else {
            let id: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            refs.insert(id);
        }
    }
    refs
}

#[test]
fn modules_use_only_what_architecture_md_says_and_only_downwards() {
    let table = table();
    let order: BTreeMap<&str, usize> = table
        .iter()
        .enumerate()
        .map(|(k, (m, _))| (m.as_str(), k))
        .collect();
    // Every module of lib.rs is in the table.
    let lib = std::fs::read_to_string(Path::new(ROOT).join("src/lib.rs")).unwrap();
    for l in lib.lines() {
        if let Some(m) = l.trim().strip_prefix("pub mod ") {
            let m = m.trim_end_matches(';');
            assert!(
                order.contains_key(m),
                "module `{m}` is missing from ARCHITECTURE.md"
            );
        }
    }
    let mut problems = Vec::new();
    for (k, (module, declared)) in table.iter().enumerate() {
        let src = Path::new(ROOT).join("src");
        let mut files = Vec::new();
        let single = src.join(format!("{module}.rs"));
        if single.is_file() {
            files.push(single);
        }
        if src.join(module).is_dir() {
            sources(&src.join(module), &mut files);
        }
        assert!(!files.is_empty(), "no source for `{module}`");
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for r in crate_refs(&text) {
                // The crate root re-exports the error type.
                let r = match r.as_str() {
                    "Error" | "Result" => "error".to_string(),
                    _ => r,
                };
                if r == *module || r == "self" {
                    continue;
                }
                let Some(&at) = order.get(r.as_str()) else {
                    problems.push(format!(
                        "{}: `crate::{r}` is not a module of the table",
                        f.display()
                    ));
                    continue;
                };
                if at >= k {
                    problems.push(format!(
                        "{}: `{module}` uses `{r}`, which is listed below it",
                        f.display()
                    ));
                } else if !declared.contains(&r) {
                    problems.push(format!(
                        "{}: `{module}` uses `{r}`, not in its uses column {declared:?}",
                        f.display()
                    ));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_scanner_reads_grouped_imports() {
    let r = crate_refs(
        "use crate::{\n    io::{self, Outputs},\n    law,\n};\nlet x = crate::solver::X;",
    );
    let want: BTreeSet<String> = ["io", "law", "solver"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(r, want);
}
