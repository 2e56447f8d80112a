//! `docs/data.md` documents every column crl writes: the column lists come from the schema types
//! that write the files (and from a `summary.json` made by the library), never from a hand list,
//! so a column added to the code and not to the page fails here, and so does a column the page
//! lists that no file has.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crl_results::schema::{self, DyadRow};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn doc() -> String {
    std::fs::read_to_string(root().join("docs/data.md")).unwrap()
}

/// The text of the section whose heading line is `heading`, up to the next `## ` heading.
fn section<'a>(doc: &'a str, heading: &str) -> &'a str {
    let start = doc
        .find(&format!("\n{heading}\n"))
        .unwrap_or_else(|| panic!("docs/data.md has no section `{heading}`"));
    let rest = &doc[start + heading.len() + 2..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

/// The names in the first cell of every table row of `text` that is one backticked name.
fn documented(text: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once("` |"))
        .map(|(name, _)| name.to_string())
        .collect()
}

fn check(heading: &str, written: &[String], exact: bool) {
    let doc = doc();
    let have = documented(section(&doc, heading));
    let missing: Vec<&String> = written.iter().filter(|c| !have.contains(*c)).collect();
    assert!(
        missing.is_empty(),
        "docs/data.md, section `{heading}`: columns written but not documented: {missing:?}"
    );
    if exact {
        let written: BTreeSet<&String> = written.iter().collect();
        let stale: Vec<&String> = have.iter().filter(|c| !written.contains(c)).collect();
        assert!(
            stale.is_empty(),
            "docs/data.md, section `{heading}`: documented columns that are not written: {stale:?}"
        );
    }
}

#[test]
fn every_column_of_every_csv_file_is_documented() {
    let files = schema::all_columns();
    assert_eq!(files.len(), 4);
    for (file, columns) in files {
        assert!(!columns.is_empty(), "{file}");
        check(&format!("## `{file}`"), &columns, true);
    }
}

#[test]
fn the_human_files_are_documented() {
    // The humans' dyads.csv is the model's schema: the same type writes it.
    let (_, dyads) = schema::all_columns()
        .into_iter()
        .find(|(f, _)| *f == "dyads.csv")
        .unwrap();
    assert_eq!(dyads, schema::columns::<DyadRow>());
    let table: Vec<String> = crl_results::humans::TABLE_HEADER
        .split(',')
        .map(String::from)
        .collect();
    check("## Human data", &table, true);
}

#[test]
fn every_key_of_summary_json_is_documented() {
    // A real summary: the committed human table's, with its conditions and tests.
    let data = crl_results::humans::read_table(
        &root().join("experiments/human/hawkins-goldstone-2016-rounds.csv"),
    )
    .unwrap();
    let (sums, accs) = crl_results::humans::summarise(&data);
    let mut s = crl_results::summary::Summary::new("humans", 0, Vec::new());
    s.add_human_tests(&[], &[], &sums, &accs);
    s.conditions = sums;
    let v = serde_json::to_value(&s).unwrap();
    let keys = |v: &serde_json::Value| -> Vec<String> {
        v.as_object().expect("an object").keys().cloned().collect()
    };
    let mut written = keys(&v);
    let condition = &v["conditions"][0];
    let test = &v["tests"][0];
    assert!(condition.is_object() && test.is_object(), "{v}");
    written.extend(keys(condition));
    written.extend(keys(test));
    written.sort();
    written.dedup();
    check("## `summary.json`", &written, false);
}

#[test]
fn the_section_reader_finds_the_tables_it_is_given() {
    let doc = "# t\n\n## `a.csv`\n\n| column | type |\n|---|---|\n| `x` | integer |\n| `y` | text |\n\n## `b.csv`\n\n| `z` | t |\n";
    assert_eq!(
        documented(section(doc, "## `a.csv`")),
        ["x", "y"].map(String::from).into()
    );
    assert_eq!(
        documented(section(doc, "## `b.csv`")),
        ["z"].map(String::from).into()
    );
}
