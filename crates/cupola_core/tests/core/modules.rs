//! Invariant: dependencies point one way. Within the core and within the app, no two
//! modules name each other (outside comments and tests), and the core never names the app.

use super::root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Every module of a crate's `src/` by its path (`dome::zones`), with its code: comments
/// and the `#[cfg(test)]` part left out.
fn modules(src: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if matches!(
                parts.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                parts.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let text = text.split("#[cfg(test)]").next().unwrap_or("");
            let code: String = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join("\n");
            out.insert(parts.join("::"), code);
        }
    }
    out
}

/// The modules each module names through `crate::…` (or `super::…`).
fn imports(mods: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph = BTreeMap::new();
    for (name, code) in mods {
        let mut found = BTreeSet::new();
        for (prefix, base) in [("crate::", String::new()), ("super::", parent(name))] {
            for (i, _) in code.match_indices(prefix) {
                // Only whole paths: not `my_crate::` or `self::super::`.
                if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
                    continue;
                }
                let path: String = code[i + prefix.len()..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                    .collect();
                let mut parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
                if !base.is_empty() {
                    parts.insert(0, &base);
                }
                // The longest prefix that is a module.
                while !parts.is_empty() {
                    let candidate = parts.join("::");
                    if mods.contains_key(&candidate) {
                        let inside = |a: &str, b: &str| a.starts_with(&format!("{b}::"));
                        if candidate != *name
                            && !inside(name, &candidate)
                            && !inside(&candidate, name)
                        {
                            found.insert(candidate);
                        }
                        break;
                    }
                    parts.pop();
                }
            }
        }
        graph.insert(name.clone(), found);
    }
    graph
}

fn parent(module: &str) -> String {
    module
        .rsplit_once("::")
        .map_or(String::new(), |(p, _)| p.to_owned())
}

fn mutual(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<(String, String)> {
    let mut pairs = Vec::new();
    for (a, deps) in graph {
        for b in deps {
            if a < b && graph.get(b).is_some_and(|d| d.contains(a)) {
                pairs.push((a.clone(), b.clone()));
            }
        }
    }
    pairs
}

#[test]
fn no_two_modules_import_each_other() {
    for src in ["crates/cupola_core/src", "src"] {
        let mods = modules(&root().join(src));
        assert!(mods.len() > 10, "{src}: {} modules", mods.len());
        let graph = imports(&mods);
        assert_eq!(mutual(&graph), Vec::<(String, String)>::new(), "in {src}");
    }
}

#[test]
fn the_check_finds_a_pair_that_imports_each_other() {
    let mods: BTreeMap<String, String> = [
        ("a".to_owned(), "use crate::b::thing;".to_owned()),
        ("b".to_owned(), "fn f() { crate::a::g() }".to_owned()),
        ("c".to_owned(), "use super::a;".to_owned()),
    ]
    .into();
    assert_eq!(mutual(&imports(&mods)), vec![("a".into(), "b".into())]);
}

#[test]
fn the_core_never_names_the_app() {
    for (name, code) in modules(&root().join("crates/cupola_core/src")) {
        assert!(
            !code.contains("cupola::") && !code.contains("bevy::") && !code.contains("bevy_"),
            "{name} names the app or Bevy"
        );
    }
}
