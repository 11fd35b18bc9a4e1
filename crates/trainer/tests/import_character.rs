//! `trainer import-character` and imported characters in run.toml, run as a user would.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use common::{repo, temp_dir, trainer};

#[test]
fn the_pybullet_humanoid_imports_into_a_character_that_loads() {
    let test = "the_pybullet_humanoid_imports_into_a_character_that_loads";
    let Some(urdf) = test_data::imported_character(test, "pybullet/humanoid.urdf") else {
        return;
    };
    let dir = temp_dir(test);
    let out = dir.join("humanoid.toml");
    let (ok, stdout, stderr) = trainer(&[
        "import-character",
        urdf.to_str().unwrap(),
        "--scale",
        "0.25",
        "--up",
        "y",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    // DeepMimic's humanoid: 15 bodies (8 spherical, 4 revolute, 2 fixed), 34 DoF, 45 kg.
    assert!(
        stdout.contains("15 bodies (8 spherical, 4 revolute, 2 fixed joints), 34 DoF, 45.000 kg"),
        "{stdout}"
    );
    assert!(
        stdout.contains("dropped the placeholder base link 'base'"),
        "{stdout}"
    );
    let c = motion::character_toml::load(&out).unwrap();
    assert_eq!(c.dof(), 34);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("# Imported by `trainer import-character"),
        "{text}"
    );
}

#[test]
fn an_mjcf_with_a_tendon_is_refused_by_its_line_and_writes_nothing() {
    let dir = temp_dir("an_mjcf_with_a_tendon_is_refused_by_its_line_and_writes_nothing");
    let xml = dir.join("t.xml");
    std::fs::write(
        &xml,
        "<mujoco>\n  <worldbody>\n    <body name=\"a\"><freejoint/><geom size=\"0.1\"/></body>\n  </worldbody>\n  <tendon>\n    <fixed name=\"t\"/>\n  </tendon>\n</mujoco>\n",
    )
    .unwrap();
    let out = dir.join("t.toml");
    let (ok, _, stderr) = trainer(&[
        "import-character",
        xml.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    let first = stderr.lines().next().unwrap_or("");
    assert!(
        first.starts_with("error: ") && first.contains("t.xml:5: <tendon>: tendons couple joints"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.exists());
    let (ok, _, stderr) = trainer(&[
        "import-character",
        xml.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--up",
        "w",
    ]);
    assert!(!ok && stderr.contains("'w' is not an axis"), "{stderr}");
}

/// The shipped walk policy on pybullet's copy of its humanoid, imported in run.toml with the
/// control taken from humanoid3d.toml: the body is the same to 1e-6 (import_urdf.rs), so the
/// test protocol's normalized return must be the policy's own, within 0.01.
#[test]
fn the_walk_policy_walks_the_imported_humanoid() {
    let test = "the_walk_policy_walks_the_imported_humanoid";
    let Some(urdf) = test_data::imported_character(test, "pybullet/humanoid.urdf") else {
        return;
    };
    if test_data::deepmimic_clip(test, "humanoid3d_walk.txt").is_none() {
        return;
    }
    let walk = repo().join("data/study/walk");
    let dir = temp_dir(test);
    std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
    std::fs::copy(
        walk.join("checkpoints/latest.safetensors"),
        dir.join("checkpoints/latest.safetensors"),
    )
    .unwrap();
    let config = std::fs::read_to_string(walk.join("config.toml")).unwrap();
    let ours = "[character]\nfile = \"data/characters/humanoid3d.toml\"\n";
    assert!(config.contains(ours), "{config}");
    let imported = format!(
        "[character]\nfile = \"{}\"\nimport = {{ scale = 0.25, up = \"y\", forward = \"x\" }}\ncontrol_from = \"{}\"\nname = \"humanoid3d\"\n",
        urdf.display(),
        test_data::humanoid_file().display()
    );
    std::fs::write(dir.join("config.toml"), config.replace(ours, &imported)).unwrap();
    let eval = |run: &std::path::Path| {
        let (ok, stdout, stderr) = trainer(&["eval", run.to_str().unwrap(), "--json"]);
        assert!(ok, "{stderr}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        v["normalized_return"].as_f64().unwrap()
    };
    let own = eval(&walk);
    let on_imported = eval(&dir);
    println!(
        "test NR: {own:.4} on humanoid3d.toml, {on_imported:.4} on the imported humanoid.urdf"
    );
    assert!(
        (own - on_imported).abs() <= 0.01,
        "NR {on_imported} on the imported humanoid, {own} on its own"
    );
}

/// The shipped CMU humanoid is what the import gives today (but its name and the header), and
/// it goes through the whole pipeline as a user would: `data/runs/humanoid_cmu_walk.toml`
/// trains (one iteration), the policy exports a BVH take that reads back, and evaluates.
#[test]
fn the_cmu_humanoid_is_the_import_and_trains_exports_and_evaluates() {
    let test = "the_cmu_humanoid_is_the_import_and_trains_exports_and_evaluates";
    let Some(xml) = test_data::imported_character(test, "dm_control/suite/humanoid_CMU.xml") else {
        return;
    };
    let dir = temp_dir(test);
    let fresh = dir.join("cmu.toml");
    let (ok, _, stderr) = trainer(&[
        "import-character",
        xml.to_str().unwrap(),
        "--forward",
        "-y",
        "--out",
        fresh.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let mut imported = motion::character_toml::load(&fresh).unwrap();
    let shipped =
        motion::character_toml::load(&repo().join("data/characters/humanoid_cmu.toml")).unwrap();
    imported.name.clone_from(&shipped.name);
    assert!(
        imported == shipped,
        "data/characters/humanoid_cmu.toml differs from a fresh import"
    );

    let runs = dir.join("runs");
    let (ok, _, stderr) = trainer(&[
        "data/runs/humanoid_cmu_walk.toml",
        "--set",
        "train.max_samples=16384",
        "--set",
        &format!("train.runs_dir=\"{}\"", runs.display()),
        "--set",
        "train.name=\"cmu\"",
    ]);
    assert!(ok, "{stderr}");
    let run = runs.join("cmu");
    let take = dir.join("cmu.bvh");
    let (ok, stdout, stderr) = trainer(&[
        "export",
        run.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
        "--secs",
        "0.5",
    ]);
    assert!(ok && stdout.contains("read back"), "{stdout}{stderr}");
    let (ok, stdout, stderr) =
        trainer(&["eval", run.to_str().unwrap(), "--episodes", "1", "--json"]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let nr = v["normalized_return"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&nr), "{nr}");
}
