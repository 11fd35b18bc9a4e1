//! Every input kept in crates/fuzz/findings (each named `READER-what-N`, gzipped where
//! large) replays through its reader to a clear error: one that names the input, with at
//! most [`PEAK_BYTES`] live at once. Each file is a finding of the long mode that was mended;
//! docs/RELIABILITY.md lists them.
#![allow(clippy::unwrap_used, reason = "test code")]

use std::io::Read;

#[global_allocator]
static ALLOC: fuzz::CountingAlloc = fuzz::CountingAlloc;

/// The most bytes a kept input may hold live while it is read: 64 MiB, against the 1 GiB
/// cap of the fuzzer and the 1.94 GiB that mjcf-slow-memory-1 (a 1.9 MB input) took before
/// its mend.
const PEAK_BYTES: usize = 64 << 20;

#[test]
fn every_kept_finding_is_refused_clearly_in_bounded_memory() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("findings");
    let dirs = fuzz::targets::SeedDirs::find().unwrap();
    let targets = fuzz::targets::all(&dirs).unwrap();
    let mut replayed = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let reader = file.split('-').next().unwrap();
        let target = targets
            .iter()
            .find(|t| t.name == reader)
            .unwrap_or_else(|| panic!("{file}: no reader '{reader}' (the name starts with it)"));
        let mut input = Vec::new();
        if file.ends_with(".gz") {
            flate2::read::GzDecoder::new(std::fs::File::open(&path).unwrap())
                .read_to_end(&mut input)
                .unwrap();
        } else {
            input = std::fs::read(&path).unwrap();
        }
        let base = fuzz::alloc::live_bytes();
        fuzz::alloc::reset_peak();
        let result = (target.read)(&input);
        let peak = fuzz::alloc::peak_bytes() - base;
        let err = result.expect_err(&file);
        assert!(
            err.contains(&target.source),
            "{file}: the error does not name the input: {err}"
        );
        assert!(
            peak <= PEAK_BYTES,
            "{file}: {peak} bytes live at the peak (at most {PEAK_BYTES}): {err}"
        );
        println!("{file}: refused with {peak} bytes at the peak: {err}");
        replayed += 1;
    }
    assert!(replayed > 0, "no finding in {}", dir.display());
}
