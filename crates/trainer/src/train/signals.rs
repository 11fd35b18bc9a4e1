//! Ctrl-C, SIGTERM and SIGHUP: a stop after the current iteration.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by Ctrl-C, SIGTERM and SIGHUP: the loop stops after the current iteration.
pub(super) fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A second handler registration (tests running several trainings) is harmless.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    stop
}
