//! The progress hook the bar is drawn from: a first report before any dyad runs, with the
//! number of dyads to do (so the bar never starts at `0/0`), then one per batch, ending at the
//! total.

use std::path::Path;
use std::sync::{Arc, Mutex};

#[test]
fn the_first_report_comes_before_any_dyad_with_the_total_and_the_last_is_the_total() {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    let mut exp = crl::Experiment::load(&cfg, &[]).unwrap();
    exp.set_dyads(3);
    let out = std::env::temp_dir().join(format!("crl-progress-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let calls: Arc<Mutex<Vec<(u64, u64)>>> = Arc::default();
    let mut o = crl::RunOptions::new(&out);
    o.threads = 1;
    o.batch = 2;
    let c = calls.clone();
    o.progress = Some(Arc::new(move |done, total| {
        c.lock().unwrap().push((done, total))
    }));
    crl::run_experiment(&exp, &crl::Registry::builtin(), &o).unwrap();
    let calls = calls.lock().unwrap().clone();
    let conditions = exp.conditions.len() as u64;
    let total = 3 * conditions;
    // Before anything: 0 of all; then batches of 2 and 1 dyads in every condition.
    let mut expect = vec![(0, total)];
    let mut done = 0;
    for _ in 0..conditions {
        for n in [2, 1] {
            done += n;
            expect.push((done, total));
        }
    }
    assert_eq!(calls, expect);
    // The bar itself takes any report, also one of nothing to do.
    let bar = crl_cli::progress::terminal_progress("test", "dyads");
    bar(0, 0);
    bar(0, 5);
    bar(5, 5);
    let _ = std::fs::remove_dir_all(&out);
}
