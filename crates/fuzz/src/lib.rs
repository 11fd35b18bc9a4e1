//! Seeded mutation fuzzing of every reader of deepmimic-rs, on stable Rust: no nightly
//! toolchain, no sanitizers, no coverage feedback. Each reader is called in-process the way
//! the project calls it, on its seed files and then on mutations of them
//! ([`mutate::Mutator`]); every input must end in `Ok` or an error that names it, within
//! [`harness::SLOW_SECS`], without any allocation over the cap of [`alloc::CountingAlloc`].
//!
//! `cargo run --release -p fuzz -- --help` is the long mode; `cargo test -p fuzz` the short
//! one (docs/RELIABILITY.md).

pub mod alloc;
pub mod harness;
pub mod mutate;
pub mod targets;

pub use alloc::CountingAlloc;
pub use harness::{
    Budget, Finding, FindingKind, Report, SILENT, Target, check_report, fuzz, non_finite, table,
};
pub use mutate::Mutator;

/// Seconds per reader of the short mode: `FUZZ_SECS` when set to a number, else 8 (CI).
pub fn short_mode_secs() -> f64 {
    std::env::var("FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8.0)
}
