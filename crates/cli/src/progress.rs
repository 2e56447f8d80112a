//! The progress bar of the command-line tools, on standard error.

use std::sync::{Arc, Mutex};

use crl::run::ProgressHook;

/// A progress bar on stderr (indicatif hides it by itself when stderr is not a terminal).
///
/// The bar is made at the first report, when the number of dyads is known, so it never draws
/// `0/0 dyads`; a report of nothing to do draws nothing.
pub fn terminal_progress(prefix: &str, unit: &str) -> Arc<ProgressHook> {
    let prefix = prefix.to_string();
    let unit = unit.to_string();
    let bar: Mutex<Option<indicatif::ProgressBar>> = Mutex::new(None);
    Arc::new(move |done, total| {
        let Ok(mut bar) = bar.lock() else { return };
        if total == 0 {
            return;
        }
        let b = bar.get_or_insert_with(|| new_bar(&prefix, &unit, total));
        b.set_length(total);
        b.set_position(done);
        if done >= total {
            b.finish_and_clear();
        }
    })
}

fn new_bar(prefix: &str, unit: &str, total: u64) -> indicatif::ProgressBar {
    // Hidden while it is set up, so no draw shows a half-made bar.
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(total);
    let template =
        format!("{{prefix}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{elapsed}}, ETA {{eta}})");
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix.to_string());
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    bar
}

/// A study estimated to take longer than this many seconds says so before it starts.
pub const NOTICE_SECONDS: f64 = 60.0;

/// The notice of a study's expected cost, when it is over [`NOTICE_SECONDS`].
pub fn estimate_notice(e: &crl_studies::Estimate) -> Option<String> {
    (e.seconds > NOTICE_SECONDS).then(|| {
        format!(
            "this study runs {} runs ({} dyads, {} rounds) on {} threads: about {} expected ({} rounds/s per thread; --quiet hides this)\n",
            e.runs,
            e.dyad_runs,
            e.rounds,
            e.threads,
            duration(e.seconds),
            crl_studies::ROUNDS_PER_SECOND
        )
    })
}

/// Seconds as a readable duration: `45 s`, `12 min`, `3.4 h`.
pub fn duration(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_study_is_announced_with_its_duration() {
        let e = crl_studies::Estimate::new(30, 1500, 150_000_000, 2);
        let n = estimate_notice(&e).unwrap();
        let s = 150e6 / (crl_studies::ROUNDS_PER_SECOND * 2.0);
        assert!(n.contains(&duration(s)) && n.contains("30 runs"), "{n}");
        assert!(estimate_notice(&crl_studies::Estimate::new(1, 50, 2500, 2)).is_none());
        assert_eq!(duration(45.0), "45 s");
        assert_eq!(duration(720.0), "12 min");
        assert_eq!(duration(3.4 * 3600.0), "3.4 h");
    }
}
