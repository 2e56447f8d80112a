//! What belongs at the edge stays there: argument parsing, progress bars and the tracing
//! subscriber are dependencies of crl-cli (and xtask, through it), never of a library crate.

use std::path::Path;

const EDGE_ONLY: [&str; 3] = ["clap", "indicatif", "tracing-subscriber"];

fn dependencies(manifest: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let t: toml::Table = text.parse().unwrap();
    ["dependencies", "build-dependencies"]
        .iter()
        .filter_map(|k| t.get(*k).and_then(|d| d.as_table()))
        .flat_map(|d| d.keys().cloned())
        .collect()
}

#[test]
fn no_library_crate_depends_on_clap_indicatif_or_tracing_subscriber() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    for e in std::fs::read_dir(&crates).unwrap() {
        let dir = e.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if dir.file_name().unwrap() == "cli" || !manifest.exists() {
            continue;
        }
        let deps = dependencies(&manifest);
        for d in EDGE_ONLY {
            assert!(
                !deps.iter().any(|x| x == d),
                "{}: `{d}` belongs to crates/cli only",
                manifest.display()
            );
        }
        checked += 1;
    }
    assert!(
        checked >= 9,
        "only {checked} crates found in {}",
        crates.display()
    );
    // And the edge does have them (the check above looks at the right key).
    let own = dependencies(&crates.join("cli/Cargo.toml"));
    for d in EDGE_ONLY {
        assert!(own.iter().any(|x| x == d), "crl-cli lacks {d}");
    }
}
