//! Ctrl-C, SIGTERM and SIGHUP: a stop after the current iteration.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use anyhow::Result;

/// The process's one stop flag, set by its one signal handler.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag that Ctrl-C, SIGTERM and SIGHUP set: the loop stops after the current
/// iteration. The handler is installed once per process (a second run in the same process,
/// as in tests, gets the same flag, cleared); a handler that cannot be installed is an
/// error, since the run could then not be stopped with its state saved.
pub(super) fn stop_flag() -> Result<Arc<AtomicBool>> {
    if let Some(flag) = STOP.get() {
        flag.store(false, Ordering::SeqCst);
        return Ok(Arc::clone(flag));
    }
    let flag = Arc::new(AtomicBool::new(false));
    let set = Arc::clone(&flag);
    ctrlc::set_handler(move || set.store(true, Ordering::SeqCst)).map_err(|e| {
        anyhow::anyhow!(
            "cannot install the Ctrl-C/SIGTERM/SIGHUP handler ({e}): the run could not be \
             stopped with its state saved"
        )
    })?;
    Ok(Arc::clone(STOP.get_or_init(|| flag)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_handler_and_one_flag_per_process() {
        let a = stop_flag().unwrap();
        a.store(true, Ordering::SeqCst);
        // A second run in the same process gets the same flag, cleared for it.
        let b = stop_flag().unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert!(!b.load(Ordering::SeqCst));
    }
}
