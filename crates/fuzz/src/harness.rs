//! Runs one reader on its seeds and then on mutations of them, within a time or case budget,
//! and reports what happened: inputs accepted and rejected, and findings (a panic, an input
//! slower than [`Budget::slow_secs`], an error that does not name its input, more than
//! [`MEMORY_FINDING_BYTES`] live at once). A case that runs past [`HANG_SECS`] ends the
//! process with the input saved, as does a request over the allocator's cap (Rust aborts).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::alloc;
use crate::mutate::Mutator;

/// An input that takes longer than this (s) is a finding in the long mode (the bar). The
/// time is the reading thread's CPU time (Linux `/proc/thread-self/schedstat`; wall-clock
/// elsewhere), so that a long run sharing the machine (under `nice`) does not report the
/// waits for the CPU. The short mode in CI uses [`Budget::slow_secs`] = 5 s; its slowest
/// input is printed either way.
pub const SLOW_SECS: f64 = 1.0;
/// An input still running after this (s) is a hang: the process ends with exit status 124.
pub const HANG_SECS: f64 = 20.0;
/// More than this many bytes live at once while reading one input is a finding.
pub const MEMORY_FINDING_BYTES: usize = 1 << 30;
/// A reader's `Err` that starts with this marks an input the reader accepted but should not
/// have (a non-finite number in a loaded config, say): a [`FindingKind::Silent`] finding.
pub const SILENT: &str = "SILENT ACCEPTANCE: ";
/// At most this many findings of each kind keep their input in the report.
const KEEP: usize = 8;

/// A reader as the fuzzer calls it: `Ok`, or the error message a user would see.
pub type ReadFn = Box<dyn Fn(&[u8]) -> Result<(), String>>;

/// A reader under test.
pub struct Target {
    /// Short name (`clip`, `bvh`, ...).
    pub name: &'static str,
    /// What it reads, for the report.
    pub what: &'static str,
    /// Valid (and some invalid) inputs the mutations start from.
    pub seeds: Vec<Vec<u8>>,
    /// Whether the format is binary (mutations concentrate on the header).
    pub binary: bool,
    /// The name the reader is given for its input; every error must contain it.
    pub source: String,
    /// Reads one input as the project's code does: `Ok` or the error message a user sees.
    pub read: ReadFn,
}

/// How long to fuzz one reader.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Stop after this many seconds.
    pub secs: f64,
    /// Stop after this many inputs (seeds included).
    pub max_cases: u64,
    /// An input slower than this (s) is a finding ([`SLOW_SECS`] in the long mode).
    pub slow_secs: f64,
}

/// What kind of problem an input showed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FindingKind {
    /// The reader panicked.
    Panic,
    /// The reader took more than [`Budget::slow_secs`].
    Slow,
    /// The error message does not name the input.
    Unnamed,
    /// More than [`MEMORY_FINDING_BYTES`] were live at once.
    Memory,
    /// The reader accepted what it should have refused (see [`SILENT`]).
    Silent,
}

/// One problem input.
#[derive(Clone, Debug)]
pub struct Finding {
    /// The kind.
    pub kind: FindingKind,
    /// The panic message, the time, the error text or the bytes.
    pub detail: String,
    /// The input (kept for the first few of each kind).
    pub input: Vec<u8>,
    /// Where the input was saved, when a findings folder was given.
    pub saved: Option<PathBuf>,
}

/// The outcome of fuzzing one reader.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// The reader.
    pub reader: &'static str,
    /// Inputs read.
    pub cases: u64,
    /// Inputs read without error.
    pub accepted: u64,
    /// Inputs rejected with an error that names the input.
    pub rejected: u64,
    /// Panics, slow inputs, unnamed errors, memory findings (counts).
    pub panics: u64,
    /// Inputs slower than [`Budget::slow_secs`].
    pub slow: u64,
    /// Errors that do not name the input.
    pub unnamed: u64,
    /// Inputs with more than [`MEMORY_FINDING_BYTES`] live at once.
    pub memory: u64,
    /// Inputs accepted that should have been refused.
    pub silent: u64,
    /// The first findings of each kind.
    pub findings: Vec<Finding>,
    /// The slowest input (s, CPU time of the reading thread where it can be read).
    pub slowest_secs: f64,
    /// The most bytes live at once while reading one input, above what was live before it.
    pub peak_bytes: usize,
    /// The largest single allocation while reading one input.
    pub largest_request: usize,
    /// Seconds spent.
    pub secs: f64,
}

impl Report {
    /// Findings of every kind together.
    pub fn problems(&self) -> u64 {
        self.panics + self.slow + self.unnamed + self.memory + self.silent
    }
}

thread_local! {
    static PANIC_MESSAGE: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Fuzzes `target` within `budget`; `seed` picks the mutations; findings (and, before each
/// input, the input itself as `current-<reader>.bin`, so that an abort leaves it behind) go
/// to `findings_dir` when given. `progress(cases)` is called now and then.
pub fn fuzz(
    target: &Target,
    budget: Budget,
    seed: u64,
    findings_dir: Option<&Path>,
    progress: &dyn Fn(u64),
) -> Report {
    let mut report = Report {
        reader: target.name,
        ..Report::default()
    };
    if target.seeds.is_empty() {
        return report;
    }
    let current = Arc::new(Mutex::new(Vec::<u8>::new()));
    let started_nanos = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let t0 = Instant::now();
    let watchdog = spawn_watchdog(
        Watch {
            current: current.clone(),
            started_nanos: started_nanos.clone(),
            stop: stop.clone(),
            t0,
        },
        target.name,
        findings_dir.map(Path::to_path_buf),
    );
    let previous_hook = capture_panics();
    let current_file = findings_dir.map(|d| d.join(format!("current-{}.bin", target.name)));
    let mut mutator = Mutator::new(seed, target.binary);
    let n_seeds = target.seeds.len();
    let deadline = Duration::from_secs_f64(budget.secs.max(0.0));
    while report.cases < budget.max_cases
        && (report.cases < n_seeds as u64 || t0.elapsed() < deadline)
    {
        let input = if (report.cases as usize) < n_seeds {
            target.seeds[report.cases as usize].clone()
        } else {
            let a = &target.seeds[mutator.below(n_seeds)];
            let b = &target.seeds[mutator.below(n_seeds)];
            mutator.mutate(a, b)
        };
        if let Some(f) = &current_file {
            let _ = std::fs::write(f, &input);
        }
        if let Ok(mut c) = current.lock() {
            c.clone_from(&input);
        }
        let live_before = alloc::live_bytes();
        alloc::reset_peak();
        let start = Instant::now();
        let cpu_start = thread_cpu_secs();
        started_nanos.store(t0.elapsed().as_nanos().max(1) as u64, Ordering::Relaxed);
        let result =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (target.read)(&input)));
        started_nanos.store(0, Ordering::Relaxed);
        let wall_secs = start.elapsed().as_secs_f64();
        let secs = match (cpu_start, thread_cpu_secs()) {
            (Some(a), Some(b)) => b - a,
            _ => wall_secs,
        };
        let peak = alloc::peak_bytes().saturating_sub(live_before);
        report.cases += 1;
        report.slowest_secs = report.slowest_secs.max(secs);
        report.peak_bytes = report.peak_bytes.max(peak);
        report.largest_request = report.largest_request.max(alloc::largest_request());
        let found = |kind: FindingKind, detail: String, report: &mut Report| {
            record_finding(report, kind, detail, &input, target.name, findings_dir);
        };
        match result {
            Err(_) => {
                let msg = PANIC_MESSAGE
                    .with(|m| m.borrow_mut().take())
                    .unwrap_or_default();
                found(FindingKind::Panic, msg, &mut report);
            }
            Ok(Ok(())) => report.accepted += 1,
            Ok(Err(e)) if e.starts_with(SILENT) => {
                found(FindingKind::Silent, e, &mut report);
            }
            Ok(Err(e)) => {
                if e.contains(&target.source) {
                    report.rejected += 1;
                } else {
                    found(FindingKind::Unnamed, e, &mut report);
                }
            }
        }
        if secs > budget.slow_secs {
            found(FindingKind::Slow, format!("{secs:.2} s"), &mut report);
        }
        if peak > MEMORY_FINDING_BYTES {
            found(
                FindingKind::Memory,
                format!("{peak} bytes live"),
                &mut report,
            );
        }
        if report.cases.is_multiple_of(200) {
            progress(report.cases);
        }
    }
    std::panic::set_hook(previous_hook);
    stop.store(true, Ordering::Relaxed);
    if let Ok(w) = watchdog {
        let _ = w.join();
    }
    if let Some(f) = &current_file {
        let _ = std::fs::remove_file(f);
    }
    report.secs = t0.elapsed().as_secs_f64();
    report
}

/// What the watchdog thread shares with the fuzzing loop.
struct Watch {
    /// The input being read.
    current: Arc<Mutex<Vec<u8>>>,
    /// When the current input started (ns since `t0`; 0 between inputs).
    started_nanos: Arc<AtomicU64>,
    /// Set when fuzzing ends.
    stop: Arc<AtomicBool>,
    t0: Instant,
}

/// A thread that ends the process (status 124, the input saved as `hang-<name>.bin` in
/// `dir` or the temporary folder) when one input runs past [`HANG_SECS`].
fn spawn_watchdog(
    watch: Watch,
    name: &'static str,
    dir: Option<PathBuf>,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    let Watch {
        current,
        started_nanos,
        stop,
        t0,
    } = watch;
    std::thread::Builder::new()
        .name("fuzz-watchdog".into())
        .spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let s = started_nanos.load(Ordering::Relaxed);
                if s == 0 {
                    continue;
                }
                let running = t0.elapsed().as_nanos() as u64 - s;
                if running as f64 * 1e-9 > HANG_SECS {
                    let input = current.lock().map(|c| c.clone()).unwrap_or_default();
                    let path = dir
                        .unwrap_or_else(std::env::temp_dir)
                        .join(format!("hang-{name}.bin"));
                    let _ = std::fs::write(&path, &input);
                    eprintln!(
                        "fuzz: {name}: an input has run for more than {HANG_SECS} s (a hang); saved to {}",
                        path.display()
                    );
                    std::process::exit(124);
                }
            }
        })
}

/// The panic hook while fuzzing: keeps the message and place in [`PANIC_MESSAGE`] instead
/// of printing. Returns the hook it replaced.
fn capture_panics() -> Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static> {
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        PANIC_MESSAGE.with(|m| *m.borrow_mut() = Some(format!("{msg}{at}")));
    }));
    previous_hook
}

/// Counts a finding of `kind` in `report`, keeping the input (and saving it in
/// `findings_dir`) for the first [`KEEP`] of each kind.
fn record_finding(
    report: &mut Report,
    kind: FindingKind,
    detail: String,
    input: &[u8],
    reader: &str,
    findings_dir: Option<&Path>,
) {
    let count = match kind {
        FindingKind::Panic => &mut report.panics,
        FindingKind::Slow => &mut report.slow,
        FindingKind::Unnamed => &mut report.unnamed,
        FindingKind::Memory => &mut report.memory,
        FindingKind::Silent => &mut report.silent,
    };
    *count += 1;
    if *count as usize <= KEEP {
        let saved = findings_dir.map(|d| {
            let p = d.join(format!("{reader}-{kind:?}-{}.bin", *count).to_lowercase());
            let _ = std::fs::write(&p, input);
            p
        });
        report.findings.push(Finding {
            kind,
            detail,
            input: input.to_vec(),
            saved,
        });
    }
}

/// CPU time of the calling thread (s), from `/proc/thread-self/schedstat` (its first field
/// is the time on the CPU in nanoseconds); `None` where that file does not exist.
pub fn thread_cpu_secs() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// What a short-mode test requires of one reader's report: more than 100 inputs, some
/// accepted and some rejected, and no finding; `Err` lists the findings with their inputs
/// (the first 300 characters).
pub fn check_report(r: &Report) -> Result<(), String> {
    if !(r.cases > 100 && r.accepted > 0 && r.rejected > 0) {
        return Err(format!(
            "{}: {} inputs, {} accepted, {} rejected",
            r.reader, r.cases, r.accepted, r.rejected
        ));
    }
    if r.findings.is_empty() {
        return Ok(());
    }
    let shown: Vec<String> = r
        .findings
        .iter()
        .map(|f| {
            let input: String = String::from_utf8_lossy(&f.input)
                .chars()
                .take(300)
                .collect();
            format!("{:?}: {}\n  input: {input:?}", f.kind, f.detail)
        })
        .collect();
    Err(format!("{}: findings:\n{}", r.reader, shown.join("\n")))
}

/// One line per report: cases, accepted, rejected, problems, slowest input, peak memory.
pub fn table(reports: &[Report]) -> String {
    let mut s = String::from(
        "| reader | inputs | accepted | rejected | panics | slow | unnamed errors | memory | silently accepted | slowest, CPU (ms) | peak live (MiB) | largest allocation (MiB) | secs |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in reports {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.0} |\n",
            r.reader,
            r.cases,
            r.accepted,
            r.rejected,
            r.panics,
            r.slow,
            r.unnamed,
            r.memory,
            r.silent,
            r.slowest_secs * 1e3,
            r.peak_bytes as f64 / 1048576.0,
            r.largest_request as f64 / 1048576.0,
            r.secs
        ));
    }
    s
}

/// Whether TOML text (a config written back out) holds a non-finite number (`nan`, `inf`)
/// as a value, alone or in an array, outside the keys in `allowed` (where `inf` has a
/// documented meaning, as `time_limit_secs = inf`: no limit).
pub fn non_finite(toml_text: &str, allowed: &[&str]) -> bool {
    toml_text.lines().any(|line| {
        let Some((key, value)) = line.split_once('=') else {
            return false;
        };
        !allowed.contains(&key.trim())
            && value
                .split(|c: char| c.is_whitespace() || matches!(c, ',' | '[' | ']'))
                .any(|t| matches!(t, "nan" | "+nan" | "-nan" | "inf" | "+inf" | "-inf"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_cpu_time_counts_work_and_not_sleep() {
        let Some(a) = thread_cpu_secs() else {
            println!(
                "SKIP thread_cpu_time_counts_work_and_not_sleep: no /proc/thread-self/schedstat \
                 (not Linux): the fuzzer times inputs by the wall-clock here"
            );
            return;
        };
        std::thread::sleep(std::time::Duration::from_millis(300));
        let b = thread_cpu_secs().unwrap_or(a);
        assert!(b - a < 0.1, "sleeping 0.3 s cost {} s of CPU", b - a);
        let mut x = 0u64;
        while thread_cpu_secs().unwrap_or(b) - b < 0.05 {
            x = x.wrapping_add(1);
        }
        assert!(x > 0);
    }

    #[test]
    fn non_finite_values_are_seen_in_toml_text_and_names_are_not() {
        assert!(non_finite("a = nan\n", &[]));
        assert!(non_finite("a = [1.0, -inf]\n", &[]));
        assert!(!non_finite("name = \"inference\"\nx = 1e308\n", &[]));
        assert!(!non_finite("time_limit_secs = inf\n", &["time_limit_secs"]));
    }
}
