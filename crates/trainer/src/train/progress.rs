//! The progress bar over a run's sample budget.

use super::Trainer;

/// The progress bar over the run's sample budget (rank 0's; the other ranks draw none).
pub(super) fn progress_bar(t: &Trainer<'_>) -> indicatif::ProgressBar {
    if !t.comm.is_root() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(t.sample_budget());
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} samples  {msg}  ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(t.state.samples);
    bar
}
