//! Progress bars on stderr (a terminal only) for the library's progress
//! callbacks.

use std::io::IsTerminal;
use std::sync::Mutex;

use edgas::rule::build::BuildProgress;

/// A callback that shows a rule-table build as a spinner with the speeds
/// and the cache folder, from [`BuildProgress::Started`] to
/// [`BuildProgress::Finished`]; silent unless `enabled` and stderr is a
/// terminal.
pub fn table_build_spinner(enabled: bool) -> impl Fn(BuildProgress) + Sync {
    let show = enabled && std::io::stderr().is_terminal();
    let bar: Mutex<Option<indicatif::ProgressBar>> = Mutex::new(None);
    move |event| {
        if !show {
            return;
        }
        let mut bar = bar.lock().unwrap_or_else(|e| e.into_inner());
        match event {
            BuildProgress::Started { speeds, cache } => {
                let spinner = indicatif::ProgressBar::new_spinner();
                spinner.set_message(format!(
                    "building the rule table for {:.3e}–{:.3e} m/s (cached in {})",
                    speeds.0,
                    speeds.1,
                    cache.display()
                ));
                *bar = Some(spinner);
            }
            BuildProgress::Planned(n) => bar.iter().for_each(|b| b.inc_length(n)),
            BuildProgress::Solved => bar.iter().for_each(|b| b.inc(1)),
            BuildProgress::Finished => {
                if let Some(b) = bar.take() {
                    b.finish_and_clear();
                }
            }
        }
    }
}

/// A callback that shows `edgas table build` as a bar of solver runs.
/// Finish it with [`BuildProgress::Finished`].
pub fn table_build_bar() -> impl Fn(BuildProgress) + Sync {
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} solver runs ({eta})",
            )
            .expect("progress template")
            .progress_chars("=> "),
        );
        bar.set_message("table build");
        bar
    });
    move |event| {
        let Some(bar) = &bar else { return };
        match event {
            BuildProgress::Planned(n) => bar.inc_length(n),
            BuildProgress::Solved => bar.inc(1),
            BuildProgress::Finished => bar.finish_and_clear(),
            BuildProgress::Started { .. } => {}
        }
    }
}
