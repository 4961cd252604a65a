//! ARCHITECTURE.md's table of crates against `cargo metadata`'s dependency graph:
//! every workspace crate is listed, and no crate depends (normal dependencies) on a
//! workspace crate its row does not allow. A new edge is a decision written there
//! first.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The table's rows: crate → the workspace crates it may depend on.
fn allowed(architecture: &str) -> BTreeMap<String, BTreeSet<String>> {
    let names = |cell: &str| -> BTreeSet<String> {
        cell.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect()
    };
    architecture
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = names(cells[1]).into_iter().next().expect("a crate name");
            (name, names(cells[2]))
        })
        .collect()
}

/// The workspace's crates and their normal dependencies on workspace crates.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(&root)
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let packages = doc["packages"].as_array().expect("packages");
    let members: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("a name").to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().expect("a name").to_string())
                .filter(|n| members.contains(n))
                .collect();
            (p["name"].as_str().expect("a name").to_string(), deps)
        })
        .collect()
}

#[test]
fn the_dependency_graph_is_the_one_architecture_md_allows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let table = allowed(&text);
    let graph = graph();
    assert!(graph.len() >= 10, "{graph:?}");
    for (name, deps) in &graph {
        let allowed = table
            .get(name)
            .unwrap_or_else(|| panic!("{name} is not in ARCHITECTURE.md's table of crates"));
        let forbidden: Vec<&String> = deps.difference(allowed).collect();
        assert!(
            forbidden.is_empty(),
            "{name} depends on {forbidden:?}, which ARCHITECTURE.md does not allow it"
        );
    }
    for name in table.keys() {
        assert!(
            graph.contains_key(name),
            "ARCHITECTURE.md lists {name}, no such crate"
        );
    }
}

/// The table's parser reads the names in backticks, and a forbidden edge is seen.
#[test]
fn the_table_is_read_as_written() {
    let table =
        allowed("| `odocab-a` | `odocab-b`, `odocab-c` | rule |\n| `odocab-b` | none | x |\n");
    assert_eq!(table["odocab-a"].len(), 2);
    assert!(table["odocab-b"].is_empty());
    assert!(!table["odocab-b"].contains("odocab-a"));
}

/// Each library file's module path (`""` for the crate root) → the file, under `src`.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut found = BTreeMap::new();
    let mut dirs = vec![src.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("a source directory") {
            let path = entry.expect("an entry").path();
            let rel = path.strip_prefix(src).expect("under src");
            if path.is_dir() {
                // src/bin/*: each a crate of its own, not a module.
                if rel != Path::new("bin") {
                    dirs.push(path);
                }
                continue;
            }
            let Some(stem) = rel.to_str().and_then(|r| r.strip_suffix(".rs")) else {
                continue;
            };
            let name = match stem.strip_suffix("/mod").unwrap_or(stem) {
                "lib" | "main" => String::new(),
                module => module.replace('/', "::"),
            };
            found.insert(name, path);
        }
    }
    found
}

/// The paths a `use` tree names, braces expanded: `a::{b, c::d}` → `a::b`, `a::c::d`.
fn use_paths(tree: &str) -> Vec<String> {
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let Some(open) = tree.find('{') else {
        return vec![tree.split(" as ").next().unwrap_or("").to_string()];
    };
    let prefix = &tree[..open];
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let (mut depth, mut start, mut parts) = (0, 0, Vec::new());
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .flat_map(use_paths)
        .map(|p| format!("{prefix}{p}"))
        .collect()
}

/// The `crate::`, `super::` and `self::` paths in a line of code outside `use`.
fn code_paths(line: &str) -> Vec<String> {
    let mut paths = Vec::new();
    let ident = |c: char| c.is_alphanumeric() || c == '_' || c == ':';
    for start in ["crate::", "super::", "self::"] {
        for (i, _) in line.match_indices(start) {
            let before = line[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let end = line[i..]
                .find(|c: char| !ident(c))
                .map_or(line.len(), |e| i + e);
            paths.push(line[i..end].trim_end_matches(':').to_string());
        }
    }
    paths
}

/// A path a file names: the module it is named from (an inline `mod tests { … }` is a
/// module of its own: its `super` is the file's), the path, and whether it is a
/// `pub use` (a re-export).
type NamedPath = (Vec<String>, String, bool);

/// The paths one file names.
fn named_paths(text: &str, own: &[String]) -> Vec<NamedPath> {
    let mut named = Vec::new();
    let mut inline: Vec<(String, i64)> = Vec::new();
    let mut depth = 0i64;
    let mut pending_use = String::new();
    for line in text.lines() {
        let code = line.trim();
        let mut here = own.to_vec();
        here.extend(inline.iter().map(|(n, _)| n.clone()));
        let is_use = ["use ", "pub use ", "pub(crate) use ", "pub(super) use "]
            .iter()
            .any(|p| code.starts_with(p));
        if is_use || !pending_use.is_empty() {
            pending_use.push_str(code);
            pending_use.push(' ');
            if code.ends_with(';') {
                let statement = pending_use.trim().trim_end_matches(';').to_string();
                let at = statement.find("use ").expect("a use");
                let export = statement.starts_with("pub");
                for path in use_paths(&statement[at + 4..]) {
                    named.push((here.clone(), path, export));
                }
                pending_use.clear();
            }
        } else if !code.starts_with("//") {
            // Code, not comments: a doc link is no import.
            for path in code_paths(code) {
                named.push((here.clone(), path, false));
            }
        }
        if let Some(name) = ["mod ", "pub mod ", "pub(crate) mod ", "pub(super) mod "]
            .iter()
            .find_map(|p| code.strip_prefix(p))
            .and_then(|r| r.strip_suffix(" {"))
        {
            inline.push((name.to_string(), depth));
        }
        depth += code.matches('{').count() as i64 - code.matches('}').count() as i64;
        while inline.last().is_some_and(|(_, d)| depth <= *d) {
            inline.pop();
        }
    }
    named
}

/// `path` named from module `here`, as a module and the segments after it (`None`:
/// another crate's).
fn resolve(
    modules: &BTreeMap<String, PathBuf>,
    here: &[String],
    path: &str,
) -> Option<(String, Vec<String>)> {
    let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let (mut base, mut rest) = (here.to_vec(), &segs[..]);
    match *rest.first()? {
        "crate" => {
            base.clear();
            rest = &rest[1..];
        }
        "self" => rest = &rest[1..],
        "super" => {
            while rest.first() == Some(&"super") {
                base.pop();
                rest = &rest[1..];
            }
        }
        first => {
            // A child module named without `self::` (2018 paths).
            let mut child = base.clone();
            child.push(first.to_string());
            if !modules.contains_key(&child.join("::")) {
                return None;
            }
        }
    }
    // The deepest module of the path.
    let mut best = (base.join("::"), 0);
    for k in 1..=rest.len() {
        let mut m = base.clone();
        m.extend(rest[..k].iter().map(|s| s.to_string()));
        if modules.contains_key(&m.join("::")) {
            best = (m.join("::"), k);
        }
    }
    Some((
        best.0,
        rest[best.1..].iter().map(|s| s.to_string()).collect(),
    ))
}

/// The files of one crate each file's paths lead to (itself excluded). A name that a
/// module re-exports (`pub use geometry::Vehicle` in lib.rs) leads to the file that
/// defines it, as a reader following it would go.
fn file_edges(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let modules = modules(src);
    let named: BTreeMap<&String, Vec<NamedPath>> = modules
        .iter()
        .map(|(module, file)| {
            let text = std::fs::read_to_string(file).expect("a source file");
            let own: Vec<String> = module
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            (module, named_paths(&text, &own))
        })
        .collect();
    // module → (name it re-exports → the module and segments it comes from).
    let mut exports: BTreeMap<String, BTreeMap<String, (String, Vec<String>)>> = BTreeMap::new();
    for (module, paths) in &named {
        for (here, path, export) in paths {
            let name = path.rsplit(" as ").next().unwrap_or(path);
            let name = name.rsplit("::").next().unwrap_or(name).to_string();
            let path = path.split(" as ").next().unwrap_or(path);
            if *export && name != "*" {
                if let Some(target) = resolve(&modules, here, path) {
                    exports
                        .entry((*module).clone())
                        .or_default()
                        .insert(name, target);
                }
            }
        }
    }
    let defining = |(mut module, mut rest): (String, Vec<String>)| -> String {
        // Follow re-exports (a few hops at most; a loop stops).
        for _ in 0..8 {
            let Some(next) = rest
                .first()
                .and_then(|n| exports.get(&module).and_then(|e| e.get(n)))
            else {
                break;
            };
            let mut after = next.1.clone();
            after.extend(rest.iter().skip(1).cloned());
            (module, rest) = (next.0.clone(), after);
        }
        module
    };
    let mut edges = BTreeMap::new();
    for (module, paths) in &named {
        let file = &modules[*module];
        let targets: BTreeSet<PathBuf> = paths
            .iter()
            .filter_map(|(here, path, _)| {
                let path = path.split(" as ").next().unwrap_or(path);
                resolve(&modules, here, path)
            })
            .map(|target| modules[&defining(target)].clone())
            .filter(|t| t != file)
            .collect();
        edges.insert(file.clone(), targets);
    }
    edges
}

/// The circles of a graph: each group of two or more files that reach each other.
fn circles(edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<BTreeSet<PathBuf>> {
    let reach = |from: &PathBuf| -> BTreeSet<PathBuf> {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&PathBuf> = edges[from].iter().collect();
        while let Some(n) = stack.pop() {
            if seen.insert(n.clone()) {
                stack.extend(edges.get(n).into_iter().flatten());
            }
        }
        seen
    };
    let reaches: BTreeMap<&PathBuf, BTreeSet<PathBuf>> =
        edges.keys().map(|k| (k, reach(k))).collect();
    let mut groups: BTreeSet<BTreeSet<PathBuf>> = BTreeSet::new();
    for (a, from_a) in &reaches {
        let group: BTreeSet<PathBuf> = from_a
            .iter()
            .filter(|b| reaches.get(b).is_some_and(|r| r.contains(*a)))
            .cloned()
            .collect();
        if !group.is_empty() {
            groups.insert(group);
        }
    }
    groups.into_iter().collect()
}

/// No file of any crate reaches itself through the paths its code names (`use crate::…`,
/// `super::…`, a child's re-export): each file's ideas lean one way.
#[test]
fn no_import_circle_between_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut found = Vec::new();
    let mut crates = 0;
    for entry in std::fs::read_dir(root.join("crates")).expect("crates/") {
        let src = entry.expect("an entry").path().join("src");
        if !src.is_dir() {
            continue;
        }
        crates += 1;
        for group in circles(&file_edges(&src)) {
            let names: Vec<String> = group
                .iter()
                .map(|p| p.strip_prefix(&root).unwrap_or(p).display().to_string())
                .collect();
            found.push(names.join(" ↔ "));
        }
    }
    assert!(crates >= 10, "{crates} crates");
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

/// The edge finder sees a circle through a `super` path and a re-export, and through
/// a path in code; none through a doc link or `mod tests { use super::*; }` (nor a
/// `pub(crate) mod tests` that siblings' tests share).
#[test]
fn the_circle_finder_sees_what_it_says() {
    let dir = std::env::temp_dir().join(format!("odocab-circles-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).expect("a dir");
    let write = |p: &str, t: &str| std::fs::write(src.join(p), t).expect("written");
    write("lib.rs", "mod a;\nmod b;\nmod c;\nmod d;\nmod e;\n");
    // A test module shared with its siblings is still the file's own.
    write(
        "e.rs",
        "use crate::d::d;\n#[cfg(test)]\npub(crate) mod tests {\n    use super::*;\n}\n",
    );
    write("a/mod.rs", "mod x;\npub use x::{f, g as h};\n");
    write("a/x.rs", "use super::T;\n");
    write(
        "b.rs",
        "/// See [`c`](crate::c::c).\npub fn b() { crate::c::c() }\n",
    );
    write("d.rs", "/// See [`b`](crate::b::b).\npub fn d() {}\n");
    write(
        "c.rs",
        "pub fn c() { crate::b::b() }\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
    );
    let edges = file_edges(&src);
    let found = circles(&edges);
    std::fs::remove_dir_all(&dir).expect("removed");
    let name = |p: &str| src.join(p);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found.contains(&[name("a/mod.rs"), name("a/x.rs")].into_iter().collect()));
    assert!(found.contains(&[name("b.rs"), name("c.rs")].into_iter().collect()));
    assert!(edges[&name("lib.rs")].is_empty(), "{edges:?}");
    assert!(edges[&name("d.rs")].is_empty(), "{edges:?}");
    assert_eq!(edges[&name("e.rs")], [name("d.rs")].into_iter().collect());
    assert_eq!(
        edges[&name("a/mod.rs")],
        [name("a/x.rs")].into_iter().collect()
    );
}
