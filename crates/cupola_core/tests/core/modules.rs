//! Invariant: dependencies point one way. Within the core and within the app the modules'
//! imports form no cycle, of any length (outside comments and `#[cfg(test)]` items), and the
//! core never names the app.
//!
//! A module's imports are every `crate::…`, `super::…` and `self::…` path in its code, grouped
//! `use` trees (`use crate::{a::b, c::{d, e}}`) expanded, each taken to the longest prefix that
//! is a module. A module naming its own parent or child is no edge: a parent declares its
//! children, and the children use what it holds.

use super::root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Every module of a crate's `src/` by its path (`dome::zones`), with its code.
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
            out.insert(parts.join("::"), code_of(&text));
        }
    }
    out
}

/// The code of a file without its comments and without its `#[cfg(test)]` items (a test
/// module, or a test-only `use` or function), whatever follows them.
fn code_of(text: &str) -> String {
    let uncommented: String = text
        .lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n");
    let mut code = String::new();
    let mut rest = uncommented.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        code.push_str(&rest[..i]);
        rest = &rest[i + "#[cfg(test)]".len()..];
        rest = &rest[item_end(rest)..];
    }
    code.push_str(rest);
    code
}

/// Where the item that starts `text` ends: after its `;` or after the `}` that closes its
/// first `{`, whichever comes first.
fn item_end(text: &str) -> usize {
    let mut depth = 0usize;
    for (i, c) in text.char_indices() {
        match c {
            ';' if depth == 0 => return i + 1,
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
    }
    text.len()
}

/// The paths a use tree starting at `text` names, each as its segments after `base`:
/// `a::{b, c::d}` gives `a::b` and `a::c::d`.
fn use_tree(text: &str, base: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut path = base.to_vec();
    let mut i = 0;
    let bytes: Vec<char> = text.chars().collect();
    let skip_space = |i: &mut usize| {
        while *i < bytes.len() && bytes[*i].is_whitespace() {
            *i += 1;
        }
    };
    loop {
        skip_space(&mut i);
        if i < bytes.len() && bytes[i] == '{' {
            i += 1;
            loop {
                skip_space(&mut i);
                if i >= bytes.len() || bytes[i] == '}' {
                    i += 1;
                    return i;
                }
                let rest: String = bytes[i..].iter().collect();
                i += use_tree(&rest, &path, out);
                skip_space(&mut i);
                if i < bytes.len() && bytes[i] == ',' {
                    i += 1;
                }
            }
        }
        let start = i;
        while i < bytes.len() && ident(bytes[i]) {
            i += 1;
        }
        if i > start {
            let segment: String = bytes[start..i].iter().collect();
            if segment != "self" {
                path.push(segment);
            }
        }
        let rest: String = bytes[i..bytes.len().min(i + 2)].iter().collect();
        if rest == "::" {
            i += 2;
            continue;
        }
        out.push(path);
        // `x as y`: the alias names nothing.
        let mut j = i;
        skip_space(&mut j);
        let word: String = bytes[j..bytes.len().min(j + 3)].iter().collect();
        if word.starts_with("as") && !word[2..].starts_with(ident) {
            j += 2;
            skip_space(&mut j);
            while j < bytes.len() && ident(bytes[j]) {
                j += 1;
            }
            i = j;
        }
        return i;
    }
}

/// The modules each module names through `crate::…`, `super::…` or `self::…`.
fn imports(mods: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph = BTreeMap::new();
    for (name, code) in mods {
        let mut found = BTreeSet::new();
        for prefix in ["crate::", "super::", "self::"] {
            for (i, _) in code.match_indices(prefix) {
                // Only whole paths: not `my_crate::`, nor the `super::` of `super::super::`.
                if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue;
                }
                let mut base: Vec<String> = match prefix {
                    "crate::" => Vec::new(),
                    "super::" => parent(name),
                    _ => segments(name),
                };
                let mut rest = &code[i + prefix.len()..];
                while let Some(r) = rest.strip_prefix("super::") {
                    base.pop();
                    rest = r;
                }
                // A path ends by its statement's end at the latest.
                let end = rest.find(';').unwrap_or(rest.len()).min(4000);
                let mut paths = Vec::new();
                use_tree(&rest[..rest.floor_char_boundary(end)], &base, &mut paths);
                for path in paths {
                    if let Some(m) = module_of(mods, path) {
                        let inside = |a: &str, b: &str| a.starts_with(&format!("{b}::"));
                        if m != *name && !inside(name, &m) && !inside(&m, name) {
                            found.insert(m);
                        }
                    }
                }
            }
        }
        graph.insert(name.clone(), found);
    }
    graph
}

/// The longest prefix of `path` that is a module.
fn module_of(mods: &BTreeMap<String, String>, mut path: Vec<String>) -> Option<String> {
    while !path.is_empty() {
        let candidate = path.join("::");
        if mods.contains_key(&candidate) {
            return Some(candidate);
        }
        path.pop();
    }
    None
}

fn segments(module: &str) -> Vec<String> {
    module
        .split("::")
        .filter(|s| !s.is_empty())
        .map(str::to_owned)
        .collect()
}

fn parent(module: &str) -> Vec<String> {
    let mut s = segments(module);
    s.pop();
    s
}

/// Every cycle of the graph as the modules on it, sorted: its strongly connected components
/// of more than one module (Tarjan's algorithm).
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct Walk<'a> {
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        found: Vec<Vec<String>>,
    }
    impl<'a> Walk<'a> {
        fn visit(&mut self, v: &'a str) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            self.on_stack.insert(v);
            for w in self.graph.get(v).into_iter().flatten() {
                let w = w.as_str();
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let low = self.low[v].min(self.low[w]);
                    self.low.insert(v, low);
                } else if self.on_stack.contains(w) {
                    let low = self.low[v].min(self.index[w]);
                    self.low.insert(v, low);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(w);
                    component.push(w.to_owned());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.found.push(component);
                }
            }
        }
    }
    let mut walk = Walk {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !walk.index.contains_key(v.as_str()) {
            walk.visit(v);
        }
    }
    walk.found.sort();
    walk.found
}

fn fixture(files: &[(&str, &str)]) -> BTreeMap<String, String> {
    files
        .iter()
        .map(|(name, text)| ((*name).to_owned(), code_of(text)))
        .collect()
}

#[test]
fn no_cycle_of_imports_in_either_crate() {
    for src in ["crates/cupola_core/src", "src"] {
        let mods = modules(&root().join(src));
        assert!(mods.len() > 10, "{src}: {} modules", mods.len());
        let graph = imports(&mods);
        assert!(
            graph.values().map(BTreeSet::len).sum::<usize>() > mods.len(),
            "{src}: the imports were not read"
        );
        assert_eq!(cycles(&graph), Vec::<Vec<String>>::new(), "in {src}");
    }
}

#[test]
fn the_check_finds_a_pair_that_imports_each_other() {
    let mods = fixture(&[
        ("a", "use crate::b::thing;"),
        ("b", "fn f() { crate::a::g() }"),
        ("c", "use super::a;"),
    ]);
    assert_eq!(
        cycles(&imports(&mods)),
        vec![vec!["a".to_owned(), "b".into()]]
    );
}

/// The curvature modules' imports as they stood before the cycle was broken: `blocks` used
/// `directions`, `directions` used `smoothing`, and `smoothing` used `blocks::RUN`.
#[test]
fn the_check_finds_the_three_module_cycle_curvature_had() {
    let mods = fixture(&[
        (
            "dome::curvature",
            "use crate::geometry::incidence::{Incidence, rotated};\n\
             use crate::geometry::mesh::{Mesh, MeshError};",
        ),
        (
            "dome::curvature::blocks",
            "use super::Curvature;\nuse super::directions::TensorSums;\n\
             use crate::geometry::mesh::Mesh;\n\
             #[cfg(test)]\nmod tests {\n    use super::*;\n}",
        ),
        (
            "dome::curvature::directions",
            "use super::smoothing::Averaging;\n\
             use crate::geometry::incidence::{Incidence, rotated};",
        ),
        (
            "dome::curvature::smoothing",
            "use super::blocks::RUN;\nuse crate::geometry::incidence::Incidence;",
        ),
        ("geometry::incidence", ""),
        ("geometry::mesh", ""),
    ]);
    assert_eq!(
        cycles(&imports(&mods)),
        vec![vec![
            "dome::curvature::blocks".to_owned(),
            "dome::curvature::directions".into(),
            "dome::curvature::smoothing".into(),
        ]]
    );
}

#[test]
fn grouped_imports_and_code_after_the_tests_are_read() {
    let mods = fixture(&[
        (
            "a",
            "#[cfg(test)]\nuse crate::d::only_in_tests;\n\
             use crate::{b::x, c::{y as z, self}};\n\
             #[cfg(test)]\nmod tests { use crate::d; }\n\
             fn after() { super::e::f(); }",
        ),
        ("b", ""),
        ("c", "// use crate::a; a comment is no import"),
        ("d", ""),
        ("e", ""),
    ]);
    let graph = imports(&mods);
    assert_eq!(
        graph["a"],
        ["b", "c", "e"].map(str::to_owned).into_iter().collect()
    );
    assert!(graph["c"].is_empty());
}

/// The modules outside the core may name: its rooms, and within them only the sub-rooms,
/// the file format and the demos that are namespaces of their own. Everything else a room
/// offers it re-exports from its `mod.rs`.
const PUBLIC_MODULES: &[&str] = &[
    "dome",
    "dome::budget",
    "dome::cone",
    "dome::curvature",
    "dome::development",
    "dome::vault",
    "drawing",
    "generate",
    "generate::arsenal",
    "generate::dome",
    "geometry",
    "georef",
    "io",
    "io::cloud",
    "io::gltf",
    "io::imported",
    "io::model",
    "io::obj",
    "io::ply",
    "io::unpack",
    "lighting",
    "progress",
    "raster",
    "restoration",
    "scene",
    "survey",
    "survey::reconstruct",
    "visit",
];

#[test]
fn the_core_offers_its_rooms_and_their_re_exports_only() {
    let mut public = Vec::new();
    for (name, code) in modules(&root().join("crates/cupola_core/src")) {
        for line in code.lines() {
            if let Some(rest) = line.trim_start().strip_prefix("pub mod ") {
                let child = rest.trim_end_matches([';', '{', ' ']);
                let path = if name.is_empty() {
                    child.to_owned()
                } else {
                    format!("{name}::{child}")
                };
                // A module inside a private one is not reachable from outside.
                let reachable = segments(&name).iter().enumerate().all(|(i, _)| {
                    PUBLIC_MODULES.contains(&segments(&name)[..=i].join("::").as_str())
                });
                if reachable {
                    public.push(path);
                }
            }
        }
    }
    public.sort();
    assert_eq!(public, PUBLIC_MODULES);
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
