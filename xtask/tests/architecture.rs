//! ARCHITECTURE.md's invariants, checked: which crate may depend on which (read from
//! `cargo metadata`), and no import cycle among the modules of a crate (read from the
//! `crate::` paths in its sources). A crate that gains a dependency its invariant forbids, or a
//! module cycle that comes back, fails here with the rule it breaks.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Normal (not dev, not build) dependencies of every workspace package, by package name.
fn dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let out = Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut map = BTreeMap::new();
    for p in meta["packages"].as_array().unwrap() {
        let deps = p["dependencies"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["kind"].is_null())
            .map(|d| d["name"].as_str().unwrap().to_string())
            .collect();
        map.insert(p["name"].as_str().unwrap().to_string(), deps);
    }
    map
}

const LAYERS: [&str; 7] = [
    "crl-body",
    "crl-reactive",
    "crl-adaptive",
    "crl-contextual",
    "crl-inhibitor",
    "crl-game",
    "crl-metrics",
];

/// The workspace crates each crate may depend on (its arrows point down only).
fn allowed_workspace_deps(name: &str) -> Option<&'static [&'static str]> {
    Some(match name {
        "crl-body" | "crl-adaptive" | "crl-game" | "crl-metrics" | "crl-sensitivity" => &[],
        "crl-reactive" => &["crl-body"],
        "crl-inhibitor" => &["crl-adaptive", "crl-reactive"],
        "crl-contextual" => &["crl-adaptive"],
        "crl-sim" => &LAYERS,
        // The registry composes the layers (the metrics and the results are not its business).
        "crl-config" => &[
            "crl-body",
            "crl-reactive",
            "crl-adaptive",
            "crl-contextual",
            "crl-inhibitor",
            "crl-game",
            "crl-sim",
        ],
        "crl-results" => &[
            "crl-adaptive",
            "crl-game",
            "crl-metrics",
            "crl-sim",
            "crl-config",
        ],
        "crl" => &[
            "crl-body",
            "crl-reactive",
            "crl-adaptive",
            "crl-contextual",
            "crl-inhibitor",
            "crl-game",
            "crl-metrics",
            "crl-sim",
            "crl-config",
            "crl-results",
        ],
        _ => return None,
    })
}

/// Crates that only a binary may depend on.
const BINARY_ONLY: [&str; 3] = ["clap", "indicatif", "tracing-subscriber"];
/// Crates that mean files, formats or threads, which the layers and the core know nothing of.
const EDGE_ONLY: [&str; 7] = [
    "toml",
    "csv",
    "serde_json",
    "rayon",
    "sha2",
    "plotters",
    "resvg",
];

#[test]
fn every_crate_depends_only_on_what_its_invariant_allows() {
    let deps = dependencies();
    let workspace: BTreeSet<&str> = deps.keys().map(String::as_str).collect();
    let mut broken = Vec::new();
    for (name, ds) in &deps {
        if let Some(allowed) = allowed_workspace_deps(name) {
            for d in ds.iter().filter(|d| workspace.contains(d.as_str())) {
                if !allowed.contains(&d.as_str()) {
                    broken.push(format!(
                        "{name} depends on {d}: its arrows may point only to {allowed:?}"
                    ));
                }
            }
        }
        let binary = name == "crl-cli" || name == "xtask";
        for d in ds {
            if !binary && BINARY_ONLY.contains(&d.as_str()) {
                broken.push(format!(
                    "{name} depends on {d}: only the binaries (crl-cli, xtask) may"
                ));
            }
            let layer_or_core = LAYERS.contains(&name.as_str()) || name == "crl-sim";
            if layer_or_core && EDGE_ONLY.contains(&d.as_str()) {
                broken.push(format!("{name} depends on {d}: the layers and the core read no files and start no threads"));
            }
            if name == "crl-sim" && d == "serde" {
                broken.push("crl-sim depends on serde: the core knows no file format".to_string());
            }
            if name == "crl-sensitivity" && d.starts_with("crl") {
                broken.push(format!(
                    "crl-sensitivity depends on {d}: it knows nothing of the model"
                ));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "dependency invariants broken:\n{}",
        broken.join("\n")
    );
}

/// The modules of a crate's `src/`, each with its file: a top-level file `m.rs` is the module
/// `m`; a directory `m/` is the module `m` (its `mod.rs`, the facade that re-exports) and one
/// module `m::s` per file `s.rs` in it.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut mods = BTreeMap::new();
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        if path.is_dir() {
            for f in std::fs::read_dir(&path).unwrap() {
                let f = f.unwrap().path();
                if f.extension().is_some_and(|e| e == "rs") {
                    let s = f.file_stem().unwrap().to_string_lossy().to_string();
                    let name = if s == "mod" {
                        stem.clone()
                    } else {
                        format!("{stem}::{s}")
                    };
                    mods.insert(name, f);
                }
            }
        } else if path.extension().is_some_and(|e| e == "rs") && stem != "lib" && stem != "main" {
            mods.insert(stem, path);
        }
    }
    mods
}

/// The module a path after `crate::` names: `m::s` if that is a module, else `m`.
fn resolve(path: &str, mods: &BTreeMap<String, PathBuf>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
    if parts.len() >= 2 {
        let sub = format!("{}::{}", parts[0], parts[1]);
        if mods.contains_key(&sub) {
            return Some(sub);
        }
    }
    parts
        .first()
        .filter(|p| mods.contains_key(**p))
        .map(|p| p.to_string())
}

fn ident_path(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
        .unwrap_or(s.len());
    &s[..end]
}

/// Module `a` imports module `b` when its code outside tests and comments names `crate::b`
/// (or, inside a directory module, `super::b`).
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules(src);
    let mut graph = BTreeMap::new();
    for (m, file) in &mods {
        let text = std::fs::read_to_string(file).unwrap();
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let mut uses = BTreeSet::new();
        let mut add = |name: Option<String>| {
            if let Some(n) = name.filter(|n| n != m) {
                uses.insert(n);
            }
        };
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            if let Some(group) = rest.strip_prefix('{') {
                let group = &group[..group.find('}').unwrap_or(group.len())];
                for part in group.split(',') {
                    add(resolve(ident_path(part.trim()), &mods));
                }
            } else {
                add(resolve(ident_path(rest).trim_end_matches(':'), &mods));
            }
        }
        let dir = m.split("::").next().unwrap();
        if m.contains("::") || file.ends_with("mod.rs") {
            for (i, _) in code.match_indices("super::") {
                let name = ident_path(&code[i + "super::".len()..]);
                let name = name.split("::").next().unwrap_or("");
                let sub = format!("{dir}::{name}");
                add(Some(if mods.contains_key(&sub) {
                    sub
                } else {
                    dir.to_string()
                }));
            }
        }
        graph.insert(m.clone(), uses);
    }
    graph
}

/// A cycle in the graph, if there is one, as the modules along it.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path.iter().position(|p| p == m).unwrap();
                    let mut cycle = path[start..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0
            && let Some(c) = visit(n, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_crate_has_an_import_cycle_among_its_modules() {
    let mut cycles = Vec::new();
    for entry in std::fs::read_dir(root().join("crates")).unwrap() {
        let src = entry.unwrap().path().join("src");
        if src.is_dir()
            && let Some(c) = find_cycle(&module_graph(&src))
        {
            cycles.push(format!("{}: {}", src.display(), c.join(" -> ")));
        }
    }
    assert!(
        cycles.is_empty(),
        "module import cycles:\n{}",
        cycles.join("\n")
    );
    // The graph is read, not empty: composition reads the configuration, the writer the schema.
    let config = module_graph(&root().join("crates/config/src"));
    assert!(config["compose"].contains("config"), "{config:?}");
    let results = module_graph(&root().join("crates/results/src"));
    assert!(results["writer"].contains("schema"), "{results:?}");
}

#[test]
fn the_cycle_finder_finds_a_cycle_and_passes_a_tree() {
    let g = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    assert_eq!(find_cycle(&g(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
    assert_eq!(
        find_cycle(&g(&[("a", "b"), ("b", "c"), ("c", "a")])),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}

/// The paths of `code` (comments left out) that reach into a module of `crl` (`crl::m::...`, or
/// `crl::{m::...}`) instead of naming an item of its root API.
fn crl_module_paths(code: &str, crl_mods: &BTreeMap<String, PathBuf>) -> Vec<String> {
    let code: String = code
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    let mut found = Vec::new();
    let mut check = |path: &str| {
        let first = path.split("::").next().unwrap_or("");
        if path.contains("::") && crl_mods.contains_key(first) {
            found.push(format!("crl::{path}"));
        }
    };
    for (i, _) in code.match_indices("crl::") {
        // `crl::` itself, not the tail of another name (`my_crl::`).
        if code[..i]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            continue;
        }
        let rest = &code[i + "crl::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let group = &group[..group.find('}').unwrap_or(group.len())];
            for part in group.split(',') {
                check(ident_path(part.trim()));
            }
        } else {
            check(ident_path(rest).trim_end_matches(':'));
        }
    }
    found
}

/// The modules reachable as `crl::m`: `crl`'s own and those it re-exports from `crl-config` and
/// `crl-results` (`pub use crl_config::{config, ...};`, `pub use crl_results as results;`).
fn crl_modules() -> BTreeMap<String, PathBuf> {
    let mut mods = modules(&root().join("crates/crl/src"));
    let lib = std::fs::read_to_string(root().join("crates/crl/src/lib.rs")).unwrap();
    for (krate, dir) in [("crl_config", "config"), ("crl_results", "results")] {
        let theirs = modules(&root().join("crates").join(dir).join("src"));
        let src = root().join("crates").join(dir).join("src/lib.rs");
        for stmt in lib.split(';') {
            let stmt: String = stmt
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join(" ");
            let Some(rest) = stmt.trim().strip_prefix(&format!("pub use {krate}")) else {
                continue;
            };
            if let Some(alias) = rest.trim().strip_prefix("as ") {
                mods.insert(alias.trim().to_string(), src.clone());
            } else if let Some(group) = rest.strip_prefix("::") {
                for name in group.trim_matches(|c| c == '{' || c == '}').split(',') {
                    let name = name.trim();
                    if let Some(file) = theirs.get(name) {
                        mods.insert(name.to_string(), file.clone());
                    }
                }
            }
        }
    }
    mods
}

#[test]
fn crl_studies_uses_only_the_root_api_of_crl() {
    let crl_mods = crl_modules();
    // The re-exported modules are seen: a study may not reach into them either.
    for m in ["config", "results", "outdir", "summary", "run"] {
        assert!(
            crl_mods.contains_key(m),
            "crl::{m} is a module: {crl_mods:?}"
        );
    }
    // The check reads paths: a module path is found, a root item and another crate are not.
    assert_eq!(
        crl_module_paths(
            "use crl::{Experiment, run::write_all};\nlet s = crl::summary::Summary::default();\nuse crl::Registry;\nuse crl_sim::lanes::Isa;\nlet e = crl::Experiment::load(p);\n// crl::config::x in a comment\n",
            &crl_mods
        ),
        ["crl::run::write_all", "crl::summary::Summary::default"]
    );
    let mut reaching = Vec::new();
    let mut files = 0;
    for dir in ["src", "tests", "benches"] {
        let dir = root().join("crates/studies").join(dir);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "rs") {
                files += 1;
                let text = std::fs::read_to_string(&path).unwrap();
                for p in crl_module_paths(&text, &crl_mods) {
                    reaching.push(format!("{}: {p}", path.display()));
                }
            }
        }
    }
    assert!(files > 5, "the studies' files are read ({files})");
    assert!(
        reaching.is_empty(),
        "crl-studies names crl's modules instead of its root API (crates/crl/src/lib.rs):\n{}",
        reaching.join("\n")
    );
}
