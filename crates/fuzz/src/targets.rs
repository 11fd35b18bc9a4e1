//! The readers the fuzzer drives, each as the project's code calls it, with its seeds: the
//! project's own files (data/, tests/corpus/) and, when the shared data set sits beside the
//! checkout, DeepMimic's humanoid and CMU BVH takes as extra seeds.
//!
//! The trainer's full run.toml reader (`[train]` and `[ppo]` too) lives in the trainer binary;
//! its fuzz test is `crates/trainer/src/config.rs`'s `fuzz_run_toml`, on the same harness.

use std::path::{Path, PathBuf};

use crate::harness::Target;

/// Where the seeds come from.
pub struct SeedDirs {
    /// The repository root.
    pub repo: PathBuf,
    /// The shared data set beside the checkout (`test_data::shared_dir`), when present.
    pub shared: Option<PathBuf>,
}

impl SeedDirs {
    /// The repository this crate was built from, and the shared data set if present.
    pub fn find() -> Result<Self, String> {
        let repo = runspec::paths::repo_root()
            .ok_or("the repository this fuzzer was built from is gone")?;
        let shared = test_data::shared_dir();
        Ok(Self {
            shared: shared.is_dir().then_some(shared),
            repo,
        })
    }
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Files in `dir` whose names end in `suffix`, sorted.
fn files(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.to_string_lossy().ends_with(suffix))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn text(bytes: &[u8], source: &str) -> Result<String, String> {
    String::from_utf8(bytes.to_vec())
        .map_err(|e| format!("{source}: cannot read: stream did not contain valid UTF-8 ({e})"))
}

/// An MJCF or URDF character read with the default options; `<include file>` is looked up in
/// `includes`.
fn import_text(
    format: motion::import::Format,
    source: &str,
    text: &str,
    includes: &std::collections::HashMap<String, String>,
) -> motion::Result<()> {
    let mut read = |file: &str| {
        includes
            .get(file)
            .map(|t| (file.to_owned(), t.clone()))
            .ok_or_else(|| motion::Error::invalid(file, "file", "no such include"))
    };
    motion::import::import_text(
        format,
        (source.to_owned(), text.to_owned()),
        &mut read,
        &motion::import::ImportOptions::default(),
    )
    .map(|_| ())
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A text reader: the input must be UTF-8 (as `read_to_string` requires), then `parse(text,
/// source)`; `source` names the input and must appear in every error.
fn text_target<E: std::fmt::Display>(
    name: &'static str,
    what: &'static str,
    seeds: Vec<Vec<u8>>,
    source: &str,
    parse: impl Fn(&str, &str) -> Result<(), E> + 'static,
) -> Target {
    let s = source.to_string();
    Target {
        name,
        what,
        seeds,
        binary: false,
        source: source.to_string(),
        read: Box::new(move |b| parse(&text(b, &s)?, &s).map_err(err)),
    }
}

/// Every reader of the project outside the trainer binary, with its seeds.
pub fn all(dirs: &SeedDirs) -> Result<Vec<Target>, String> {
    let repo = &dirs.repo;
    let corpus = repo.join("tests/corpus");
    let humanoid =
        motion::character_toml::load(&repo.join("data/characters/humanoid3d.toml")).map_err(err)?;
    let legs_bvh =
        motion::mocap::bvh::Bvh::load(&corpus.join("joint_map/two_legs.bvh")).map_err(err)?;
    let mut targets = Vec::new();

    // Character TOML.
    let mut seeds = vec![read(&repo.join("data/characters/humanoid3d.toml"))?];
    for f in files(&corpus.join("character"), ".toml") {
        seeds.push(read(&f)?);
    }
    targets.push(text_target(
        "character_toml",
        "character TOML (data/characters/*.toml)",
        seeds,
        "fuzz/character.toml",
        |t, s| motion::character_toml::parse(t, s).map(|_| ()),
    ));

    // DeepMimic character JSON and controller JSON: one input holds both, split at the
    // first NUL byte, so that both are mutated (and spliced into each other).
    let ctrl_small = read(&corpus.join("character/ctrl_small.ctrl.json"))?;
    let mut seeds = Vec::new();
    for f in files(&corpus.join("character"), ".json") {
        let b = read(&f)?;
        if f.to_string_lossy().ends_with(".ctrl.json") {
            let mut s = read(&corpus.join("character/small_valid.json"))?;
            s.push(0);
            s.extend_from_slice(&b);
            seeds.push(s);
        } else {
            let mut s = b;
            s.push(0);
            s.extend_from_slice(&ctrl_small);
            seeds.push(s);
        }
    }
    if let Some(sh) = &dirs.shared {
        let c = sh.join("deepmimic/characters/humanoid3d.txt");
        let k = sh.join("deepmimic/controllers/humanoid3d_ctrl.txt");
        if c.is_file() && k.is_file() {
            let mut s = read(&c)?;
            s.push(0);
            s.extend_from_slice(&read(&k)?);
            seeds.push(s);
        }
    }
    let source = "fuzz/character.json".to_string();
    let s = source.clone();
    targets.push(Target {
        name: "deepmimic_character",
        what: "DeepMimic character JSON + PD-controller JSON",
        seeds,
        binary: false,
        source,
        read: Box::new(move |b| {
            let (c, k) = match b.iter().position(|x| *x == 0) {
                Some(i) => (&b[..i], &b[i + 1..]),
                None => (b, &b[b.len()..]),
            };
            motion::deepmimic::parse_character(&text(c, &s)?, &s, &text(k, &s)?, &s)
                .map(|_| ())
                .map_err(err)
        }),
    });

    // MJCF and URDF characters (`trainer import-character`), with the default options: the
    // project's corpus and, where scripts/setup-characters.sh fetched them, pybullet's
    // humanoid.urdf and dm_control's CMU humanoid. An MJCF `<include>` is served from the
    // files next to the seeds, read once here.
    let import_dir = corpus.join("import");
    let fetched = repo.join("data/characters/imported");
    let mut urdf_seeds = Vec::new();
    for f in files(&import_dir, ".urdf") {
        urdf_seeds.push(read(&f)?);
    }
    let pybullet = fetched.join("pybullet/humanoid.urdf");
    if pybullet.is_file() {
        urdf_seeds.push(read(&pybullet)?);
    }
    targets.push(text_target(
        "urdf",
        "URDF character (trainer import-character)",
        urdf_seeds,
        "fuzz/character.urdf",
        |t, s| {
            import_text(
                motion::import::Format::Urdf,
                s,
                t,
                &std::collections::HashMap::new(),
            )
        },
    ));
    let mut mjcf_seeds = Vec::new();
    for f in files(&import_dir, ".xml") {
        mjcf_seeds.push(read(&f)?);
    }
    let mut includes = std::collections::HashMap::new();
    includes.insert(
        "parts/legs.xml".to_owned(),
        text(&read(&import_dir.join("parts/legs.xml"))?, "parts/legs.xml")?,
    );
    let cmu = fetched.join("dm_control/suite/humanoid_CMU.xml");
    if cmu.is_file() {
        mjcf_seeds.push(read(&cmu)?);
        for part in ["materials", "skybox", "visual"] {
            let rel = format!("common/{part}.xml");
            let path = fetched.join("dm_control/suite").join(&rel);
            includes.insert(rel.clone(), text(&read(&path)?, &rel)?);
        }
    }
    targets.push(text_target(
        "mjcf",
        "MJCF character (trainer import-character)",
        mjcf_seeds,
        "fuzz/character.xml",
        move |t, s| import_text(motion::import::Format::Mjcf, s, t, &includes),
    ));

    // DeepMimic clip JSON.
    let mut seeds = Vec::new();
    for f in files(&repo.join("data/motions"), ".txt") {
        seeds.push(read(&f)?);
    }
    for f in files(&corpus.join("motion"), ".txt") {
        seeds.push(read(&f)?);
    }
    let h = humanoid.clone();
    targets.push(text_target(
        "clip",
        "DeepMimic clip JSON (data/motions/*.txt)",
        seeds,
        "fuzz/clip.txt",
        move |t, s| motion::deepmimic::parse_clip(t, s, &h).map(|_| ()),
    ));

    // BVH.
    let mut seeds = Vec::new();
    for f in files(&corpus.join("bvh"), ".bvh") {
        seeds.push(read(&f)?);
    }
    if let Some(sh) = &dirs.shared {
        for f in files(&sh.join("bvh"), ".bvh") {
            seeds.push(read(&f)?);
        }
    }
    targets.push(text_target(
        "bvh",
        "BVH motion capture",
        seeds,
        "fuzz/take.bvh",
        |t, s| motion::mocap::bvh::Bvh::parse(t, s).map(|_| ()),
    ));

    // Joint map TOML (onto the humanoid, from tests/corpus/joint_map/two_legs.bvh).
    let mut seeds = Vec::new();
    for f in files(&corpus.join("joint_map"), ".toml") {
        seeds.push(read(&f)?);
    }
    let h = humanoid.clone();
    targets.push(text_target(
        "joint_map",
        "BVH joint map TOML",
        seeds,
        "fuzz/map.toml",
        move |t, s| motion::mocap::retarget::JointMap::parse(t, s, &h, &legs_bvh).map(|_| ()),
    ));

    // A run folder's config.toml (and a run.toml's environment sections) as the viewer reads
    // it: parsed, paths resolved beside data/runs, the environment built.
    let mut seeds = Vec::new();
    for dir in ["data/runs", "data/runs/suite"] {
        for f in files(&repo.join(dir), ".toml") {
            seeds.push(read(&f)?);
        }
    }
    for d in files(&repo.join("data/study"), "") {
        let c = runspec::RunFolder::new(&d).config();
        if c.is_file() {
            seeds.push(read(&c)?);
        }
    }
    let runs_dir = repo.join("data/runs");
    let path = runs_dir.join("fuzz-config.toml");
    let source = path.display().to_string();
    targets.push(Target {
        name: "run_config_env",
        what: "run.toml / config.toml environment sections (viewer)",
        seeds,
        binary: false,
        source,
        read: Box::new(move |b| {
            let t = text(b, &path.display().to_string())?;
            let mut spec = runspec::EnvSpec::parse(&t, &path).map_err(err)?;
            spec.resolve_paths(&runs_dir);
            spec.validate(&path).map_err(err)?;
            spec.build_model()
                .map(|_| ())
                .map_err(|e| format!("{}: {e}", path.display()))
        }),
    });

    // Checkpoint safetensors.
    let mut seeds = Vec::new();
    for d in files(&repo.join("data/study"), "") {
        let f = runspec::RunFolder::new(&d).latest();
        if f.is_file() {
            seeds.push(read(&f)?);
        }
    }
    let path = PathBuf::from("fuzz/latest.safetensors");
    targets.push(Target {
        name: "checkpoint",
        what: "checkpoint safetensors (policy)",
        seeds,
        binary: true,
        source: path.display().to_string(),
        read: Box::new(move |b| {
            policy::Checkpoint::from_bytes(b, &path)
                .map(|_| ())
                .map_err(err)
        }),
    });

    // metrics.jsonl as the viewer and `trainer plot` read it: a bad line is reported with
    // its number and the rest kept, so an input is "rejected" when a line was reported.
    let mut seeds = Vec::new();
    for d in files(&repo.join("data/study"), "") {
        let m = runspec::RunFolder::new(&d).metrics();
        if m.is_file() {
            let all = read(&m)?;
            let head: Vec<u8> = all
                .split_inclusive(|b| *b == b'\n')
                .take(200)
                .flatten()
                .copied()
                .collect();
            seeds.push(head);
        }
    }
    targets.push(text_target(
        "metrics",
        "metrics.jsonl (viewer, trainer plot)",
        seeds,
        "fuzz/metrics.jsonl",
        |t, s| runspec::parse_metrics(t, s).1.map_or(Ok(()), Err),
    ));
    Ok(targets)
}
