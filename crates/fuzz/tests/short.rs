//! The short mode of the reader fuzzer, as CI runs it: every reader for FUZZ_SECS seconds
//! (default 8) from seed 1. Each input must end in Ok or an error that names the input, in
//! under 5 s (the long mode's bar is 1 s; a loaded CI machine must not fail this), with
//! nothing over the 1 GiB allocation cap; any panic, slow input, unnamed error, memory
//! finding or silently accepted non-finite number fails the test and prints the input.
//! The long mode is `cargo run --release -p fuzz` (docs/RELIABILITY.md).
#![allow(clippy::unwrap_used, reason = "test code")]

#[global_allocator]
static ALLOC: fuzz::CountingAlloc = fuzz::CountingAlloc;

#[test]
fn every_reader_survives_the_short_mode() {
    let secs = fuzz::short_mode_secs();
    let dirs = fuzz::targets::SeedDirs::find().unwrap();
    let targets = fuzz::targets::all(&dirs).unwrap();
    assert_eq!(targets.len(), 10, "one target per reader");
    let mut reports = Vec::new();
    for t in &targets {
        assert!(!t.seeds.is_empty(), "{}: no seeds", t.name);
        let budget = fuzz::Budget {
            secs,
            max_cases: u64::MAX,
            slow_secs: 5.0,
        };
        reports.push(fuzz::fuzz(t, budget, 1, None, &|_| {}));
    }
    println!("{}", fuzz::table(&reports));
    let mut bad = Vec::new();
    for r in &reports {
        assert!(r.cases > 100, "{}: only {} inputs", r.reader, r.cases);
        assert!(
            r.accepted > 0,
            "{}: not even the seeds were accepted",
            r.reader
        );
        assert!(r.rejected > 0, "{}: no mutation was rejected", r.reader);
        for f in &r.findings {
            let shown: String = String::from_utf8_lossy(&f.input)
                .chars()
                .take(300)
                .collect();
            bad.push(format!(
                "{} {:?}: {}\n  input (first 300 chars): {shown:?}",
                r.reader, f.kind, f.detail
            ));
        }
    }
    assert!(bad.is_empty(), "findings:\n{}", bad.join("\n"));
}

#[test]
fn an_allocation_over_the_cap_is_refused() {
    // The cap is what makes "a 10^9-frame claim" show up as a finding instead of swapping:
    // a request above it fails. try_reserve reports the failure instead of aborting.
    let before = fuzz::alloc::limit();
    fuzz::alloc::set_limit(1 << 20);
    let mut v: Vec<u8> = Vec::new();
    let refused = v.try_reserve_exact(2 << 20).is_err();
    let ok = v.try_reserve_exact(1 << 10).is_ok();
    fuzz::alloc::set_limit(before);
    assert!(refused, "a 2 MiB request over a 1 MiB cap must fail");
    assert!(ok);
    assert_eq!(fuzz::alloc::refused_request(), 2 << 20);
}
