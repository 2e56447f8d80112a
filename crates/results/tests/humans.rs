//! The human benchmark: the committed table matches the raw data, and the counts are right.

use std::path::{Path, PathBuf};

use crl_results::humans::{HumanCondition, import_dir, read_table, write_table};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn table() -> PathBuf {
    root().join("experiments/human/hawkins-goldstone-2016-rounds.csv")
}

#[test]
fn committed_table_has_every_real_dyad() {
    let data = read_table(&table()).unwrap();
    let counts: Vec<usize> = HumanCondition::ALL.iter().map(|c| data[c].len()).collect();
    assert_eq!(counts, [56, 69, 52, 46]);
    assert_eq!(counts.iter().sum::<usize>(), 223);
    let lens: Vec<usize> = data.values().flatten().map(|d| d.rounds.len()).collect();
    assert_eq!(lens.iter().filter(|&&n| n == 58).count(), 1);
    for (c, dyads) in &data {
        let expect = if c.high_stakes { 50 } else { 60 };
        assert!(
            dyads
                .iter()
                .all(|d| d.rounds.len() == expect || d.rounds.len() == 58),
            "{c:?}"
        );
    }
}

#[test]
fn committed_table_is_what_the_importer_makes_from_the_raw_data() {
    let raw = root().join("../shared/data/hawkins-goldstone-2016");
    if !raw.is_dir() {
        // A fresh clone without shared/: the table is all there is to check.
        eprintln!("skipped: {} not present", raw.display());
        return;
    }
    let data = import_dir(&raw).unwrap();
    let text = write_table(&data);
    let committed = std::fs::read_to_string(table()).unwrap();
    assert!(
        text == committed,
        "the committed human table differs from the importer's output; rerun `crl humans --data ... --table ...`"
    );
}

#[test]
fn bad_bytes_and_huge_fields_are_located_and_not_echoed_whole() {
    let dir = std::env::temp_dir().join(format!("crl-humans-bytes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("t.csv");
    let mut bytes = format!(
        "{}\nhuman-high-dynamic,d1,1,top,A,A\n",
        crl_results::humans::TABLE_HEADER
    )
    .into_bytes();
    bytes.extend_from_slice(b"human-high-dynamic,d1,2,\xfe,A,A\n");
    std::fs::write(&p, &bytes).unwrap();
    let err = crl_results::humans::read_table(&p).unwrap_err().to_string();
    assert!(
        err.ends_with("t.csv:3: column 25: not UTF-8 (byte 0xfe)"),
        "{err}"
    );
    let huge = "x".repeat(1_000_000);
    let text = format!(
        "{}\nhuman-high-dynamic,d1,1,{huge},A,A\n",
        crl_results::humans::TABLE_HEADER
    );
    let err = crl_results::humans::parse_table(&p, &text)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("t.csv:2:") && err.contains("more bytes"),
        "{err}"
    );
    assert!(err.len() < 1000, "{} bytes", err.len());
    let _ = std::fs::remove_dir_all(dir);
}
