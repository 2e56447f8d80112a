//! The progress bar of the command-line tools, on standard error.

use std::sync::{Arc, Mutex};

use crl::run::ProgressHook;

/// A progress bar on stderr (indicatif hides it by itself when stderr is not a terminal).
///
/// The bar is made at the first report, when the number of dyads is known, so it never draws
/// `0/0 dyads`; a report of nothing to do draws nothing.
pub fn terminal_progress(prefix: &str) -> Arc<ProgressHook> {
    let prefix = prefix.to_string();
    let bar: Mutex<Option<indicatif::ProgressBar>> = Mutex::new(None);
    Arc::new(move |done, total| {
        let Ok(mut bar) = bar.lock() else { return };
        if total == 0 {
            return;
        }
        let b = bar.get_or_insert_with(|| new_bar(&prefix, total));
        b.set_length(total);
        b.set_position(done);
        if done >= total {
            b.finish_and_clear();
        }
    })
}

fn new_bar(prefix: &str, total: u64) -> indicatif::ProgressBar {
    // Hidden while it is set up, so no draw shows a half-made bar.
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} dyads ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix.to_string());
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    bar
}
