//! `fuzz`: the long mode of the reader fuzzer (docs/RELIABILITY.md).

use std::io::IsTerminal as _;
use std::path::PathBuf;

use anyhow::{Context as _, Result};
use clap::Parser;

/// How often a run whose stderr is not a terminal logs its count of inputs (s).
const LOG_EVERY_SECS: f64 = 300.0;

#[global_allocator]
static ALLOC: fuzz::CountingAlloc = fuzz::CountingAlloc;

/// Fuzzes every reader of deepmimic-rs (character TOML, DeepMimic character and controller
/// JSON, URDF and MJCF imports, clip JSON, BVH, joint map TOML, run.toml/config.toml
/// environment sections, checkpoint safetensors, metrics.jsonl) with seeded mutations of the project's own files.
/// Each input must end in Ok or an error naming it, in under 1 s, with no allocation above
/// the cap. Findings are saved under --findings and listed; the exit status is 1 when there
/// are any. The trainer's full run.toml reader is fuzzed by its own test:
/// FUZZ_SECS=600 cargo test --release -p trainer --bin trainer fuzz_run_toml -- --nocapture;
/// the training state (agent.pt) by ppo's: FUZZ_SECS=600 cargo test --release -p ppo --test
/// agent_state -- --nocapture
#[derive(Parser)]
#[command(version)]
struct Args {
    /// Readers to fuzz (default: all). Names: character_toml, deepmimic_character, urdf, mjcf,
    /// clip, bvh, joint_map, run_config_env, checkpoint, metrics.
    #[arg(long = "reader", value_name = "NAME")]
    readers: Vec<String>,
    /// Seconds per reader.
    #[arg(long, default_value_t = 600.0)]
    secs: f64,
    /// Inputs per reader at most (seeds included). Default: no limit.
    #[arg(long)]
    cases: Option<u64>,
    /// Seed of the mutations (the same seed gives the same inputs).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Folder for the inputs that showed a problem (and the input in progress, so that an
    /// abort leaves it behind).
    #[arg(long, default_value = "target/fuzz-findings")]
    findings: PathBuf,
    /// Instead of fuzzing, read these inputs (saved findings) with the one --reader given and
    /// print the time and the outcome of each.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    replay: Vec<PathBuf>,
    /// Cap on one allocation (MiB); a request above it aborts the process.
    #[arg(long, default_value_t = 1024)]
    alloc_cap_mib: usize,
}

fn main() -> Result<()> {
    let args = Args::parse();
    fuzz::alloc::set_limit(args.alloc_cap_mib << 20);
    std::fs::create_dir_all(&args.findings)
        .with_context(|| format!("creating {}", args.findings.display()))?;
    let dirs = fuzz::targets::SeedDirs::find().map_err(anyhow::Error::msg)?;
    if dirs.shared.is_none() {
        eprintln!(
            "fuzz: no shared data set beside the checkout; seeding from the project's files only"
        );
    }
    let targets = fuzz::targets::all(&dirs).map_err(anyhow::Error::msg)?;
    for r in &args.readers {
        anyhow::ensure!(
            targets.iter().any(|t| t.name == r),
            "--reader {r}: no such reader (readers: {})",
            targets
                .iter()
                .map(|t| t.name)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !args.replay.is_empty() {
        let [name] = args.readers.as_slice() else {
            anyhow::bail!("--replay needs exactly one --reader");
        };
        let t = targets
            .iter()
            .find(|t| t.name == name)
            .context("no such reader")?;
        for f in &args.replay {
            let bytes = std::fs::read(f).with_context(|| format!("reading {}", f.display()))?;
            let start = std::time::Instant::now();
            let result = (t.read)(&bytes);
            let secs = start.elapsed().as_secs_f64();
            let outcome = match result {
                Ok(()) => "accepted".to_string(),
                Err(e) => format!("rejected: {}", e.chars().take(200).collect::<String>()),
            };
            println!(
                "{}: {} bytes, {secs:.3} s, {outcome}",
                f.display(),
                bytes.len()
            );
        }
        return Ok(());
    }
    let budget = fuzz::Budget {
        secs: args.secs,
        max_cases: args.cases.unwrap_or(u64::MAX),
        slow_secs: fuzz::harness::SLOW_SECS,
    };
    let mut reports = Vec::new();
    for t in targets
        .iter()
        .filter(|t| args.readers.is_empty() || args.readers.iter().any(|r| r == t.name))
    {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.set_message(format!("{}: {} ({} seeds)", t.name, t.what, t.seeds.len()));
        // The spinner shows only on a terminal; a long run logged to a file gets a line
        // every LOG_EVERY_SECS instead, so that its log tells how far it got.
        let logged = !std::io::stderr().is_terminal();
        let start = std::time::Instant::now();
        let last_line = std::cell::Cell::new(start);
        let report = fuzz::fuzz(t, budget, args.seed, Some(&args.findings), &|n| {
            bar.set_position(n);
            bar.tick();
            if logged && last_line.get().elapsed().as_secs_f64() >= LOG_EVERY_SECS {
                last_line.set(std::time::Instant::now());
                eprintln!(
                    "fuzz: {}: {n} inputs after {:.0} s",
                    t.name,
                    start.elapsed().as_secs_f64()
                );
            }
        });
        bar.finish_and_clear();
        eprintln!(
            "fuzz: {}: {} inputs in {:.0} s, {} problems",
            t.name,
            report.cases,
            report.secs,
            report.problems()
        );
        reports.push(report);
    }
    print!("{}", fuzz::table(&reports));
    let mut problems = 0;
    for r in &reports {
        for f in &r.findings {
            problems += 1;
            println!(
                "finding: {} {:?}: {} (input {})",
                r.reader,
                f.kind,
                f.detail,
                f.saved
                    .as_ref()
                    .map_or_else(|| "not saved".to_string(), |p| p.display().to_string())
            );
        }
    }
    if problems > 0 {
        std::process::exit(1);
    }
    Ok(())
}
