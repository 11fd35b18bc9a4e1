//! `[character]`, `[motion]` and the environment they make with `[sim]`, `[episode]` and
//! `[reward]`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::paths::{DEFAULT_CHARACTER, DEFAULT_MOTION, portable, resolve_data};

/// `[character]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CharacterSection {
    /// Character file: our TOML, or DeepMimic's JSON with `controller`. Default: the
    /// project's humanoid3d (data/characters/humanoid3d.toml).
    pub file: PathBuf,
    /// DeepMimic controller JSON (PD gains), only with a DeepMimic character file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<PathBuf>,
    /// How to read an MJCF (.xml) or URDF (.urdf) `file`: `{ scale, up, forward }`, as
    /// `trainer import-character` takes them. Only with such a file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub import: Option<ImportSection>,
    /// A character file whose joints of the same names give this character's control: PD
    /// gains, torque limits, joint limits, pose weights, end effectors, fall-contact bodies and
    /// left/right pairs (docs/CHARACTERS.md). The body stays `file`'s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_from: Option<PathBuf>,
    /// The character's name, which checkpoints record and check (a policy runs only on the
    /// character it was trained on). Default: the file's own (TOML `name`, MJCF `model`,
    /// URDF `robot name`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// `[character] import`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImportSection {
    /// Every length is multiplied by this (default 1).
    pub scale: f32,
    /// The file's up axis: "x", "y", "z", "-x", "-y" or "-z" (default "z").
    pub up: String,
    /// The way the character faces in the file (default "x").
    pub forward: String,
}

impl Default for ImportSection {
    fn default() -> Self {
        Self {
            scale: 1.0,
            up: "z".into(),
            forward: "x".into(),
        }
    }
}

impl Default for CharacterSection {
    fn default() -> Self {
        Self {
            file: PathBuf::from(DEFAULT_CHARACTER),
            controller: None,
            import: None,
            control_from: None,
            name: None,
        }
    }
}

impl CharacterSection {
    /// Loads the character: our TOML, DeepMimic's JSON, or an MJCF or URDF file imported with
    /// `import`; then `control_from`'s control, if given.
    pub fn load(&self) -> Result<motion::Character> {
        let err = |path: &Path| {
            let path = path.to_owned();
            move |source| Error::Motion {
                what: "character",
                path,
                source,
            }
        };
        let mut character = match motion::import::Format::of(&self.file) {
            Some(_) => {
                let options = self.import_options()?;
                motion::import::import_file(&self.file, &options)
                    .map_err(err(&self.file))?
                    .character
            }
            None => {
                if self.import.is_some() {
                    return Err(Error::Motion {
                        what: "character",
                        path: self.file.clone(),
                        source: motion::Error::invalid(
                            self.file.display().to_string(),
                            "[character] import",
                            "import options are for MJCF (.xml) and URDF (.urdf) files only",
                        ),
                    });
                }
                motion::load_character_file(&self.file, self.controller.as_deref())
                    .map_err(err(&self.file))?
            }
        };
        if let Some(from) = &self.control_from {
            let other = motion::load_character_file(from, None).map_err(err(from))?;
            motion::import::take_control_from(&mut character, &other, &from.display().to_string())
                .map_err(err(from))?;
        }
        if let Some(name) = &self.name {
            character.name.clone_from(name);
        }
        Ok(character)
    }

    /// The `import` options as the importer takes them.
    fn import_options(&self) -> Result<motion::import::ImportOptions> {
        let spec = self.import.clone().unwrap_or_default();
        let axis = |field: &str, v: &str| {
            v.parse::<motion::import::Axis>()
                .map_err(|msg| Error::Motion {
                    what: "character",
                    path: self.file.clone(),
                    source: motion::Error::invalid(
                        self.file.display().to_string(),
                        format!("[character] import.{field}"),
                        msg,
                    ),
                })
        };
        Ok(motion::import::ImportOptions {
            scale: spec.scale,
            up: axis("up", &spec.up)?,
            forward: axis("forward", &spec.forward)?,
        })
    }
}

/// How the reference clip repeats, overriding the clip file's `"Loop"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LoopOverride {
    /// Cyclic: time wraps and each cycle offsets the root by the clip's displacement.
    Wrap,
    /// Acyclic: the reference holds the last frame past the clip's end.
    None,
}

/// `[motion]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionSection {
    /// The reference clip (DeepMimic motion JSON). Default data/motions/humanoid3d_walk.txt.
    pub file: PathBuf,
    /// `"wrap"` or `"none"` instead of the clip's own `"Loop"` (e.g. `"none"` for a clip
    /// whose cycle is incomplete). Default: the clip's.
    #[serde(rename = "loop", skip_serializing_if = "Option::is_none")]
    pub loop_mode: Option<LoopOverride>,
}

impl Default for MotionSection {
    fn default() -> Self {
        Self {
            file: PathBuf::from(DEFAULT_MOTION),
            loop_mode: None,
        }
    }
}

impl MotionSection {
    /// Loads the clip for `character`.
    pub fn load(&self, character: &motion::Character) -> Result<motion::MotionClip> {
        let err = |source| Error::Motion {
            what: "motion clip",
            path: self.file.clone(),
            source,
        };
        let clip = motion::deepmimic::load_clip(&self.file, character).map_err(err)?;
        let mode = match self.loop_mode {
            None => return Ok(clip),
            Some(LoopOverride::Wrap) => motion::LoopMode::Wrap,
            Some(LoopOverride::None) => motion::LoopMode::Clamp,
        };
        if mode == clip.loop_mode() {
            return Ok(clip);
        }
        motion::MotionClip::new(
            &self.file.display().to_string(),
            mode,
            clip.frames().to_vec(),
            clip.frame_dt_secs().to_vec(),
            clip.vel_filter_cutoff_hz(),
        )
        .map_err(err)
    }
}

/// Everything that defines the environment of a run. Sections other than these five (the
/// trainer's `[train]` and `[ppo]`) are ignored here: the trainer checks them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnvSpec {
    /// `[character]`.
    pub character: CharacterSection,
    /// `[motion]`.
    pub motion: MotionSection,
    /// `[sim]` (sim::SimConfig).
    pub sim: sim::SimConfig,
    /// `[episode]` (sim::EpisodeConfig).
    pub episode: sim::EpisodeConfig,
    /// `[reward]` (sim::RewardConfig).
    pub reward: sim::RewardConfig,
}

impl EnvSpec {
    /// Reads the environment sections of a run file (a run.toml or a run folder's
    /// config.toml) and makes its relative paths absolute (see [`EnvSpec::resolve_paths`]).
    pub fn load_run_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut spec = Self::parse(&text, path)?;
        spec.resolve_paths(path.parent().unwrap_or(Path::new(".")));
        spec.validate(path)?;
        Ok(spec)
    }

    /// Range checks of `[sim]`, `[episode]` and `[reward]`; errors name `path` and the field.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let invalid = |source| Error::Invalid {
            path: path.to_owned(),
            source,
        };
        self.sim.validate().map_err(invalid)?;
        self.episode.validate().map_err(invalid)?;
        self.reward.validate().map_err(invalid)
    }

    /// Parses the environment sections of a run file's text; `path` names it in errors. The
    /// paths inside are left as written.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::Parse {
            path: path.to_owned(),
            msg: e.to_string(),
        })
    }

    /// Relative character and clip paths become relative to `dir` (the run file's folder)
    /// when the file exists there, else relative to the repository root (the shipped data).
    pub fn resolve_paths(&mut self, dir: &Path) {
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                let beside = dir.join(&*p);
                *p = if beside.exists() {
                    beside
                } else {
                    resolve_data(p)
                };
            }
        };
        fix(&mut self.character.file);
        if let Some(c) = self.character.controller.as_mut() {
            fix(c);
        }
        if let Some(c) = self.character.control_from.as_mut() {
            fix(c);
        }
        fix(&mut self.motion.file);
    }

    /// The inverse of [`EnvSpec::resolve_paths`] for a run folder: the character, controller
    /// and clip paths as [`portable`] writes them into `run_dir`'s config.toml.
    pub fn make_portable(&mut self, run_dir: &Path) {
        self.character.file = portable(&self.character.file, run_dir);
        if let Some(c) = self.character.controller.as_mut() {
            *c = portable(c, run_dir);
        }
        if let Some(c) = self.character.control_from.as_mut() {
            *c = portable(c, run_dir);
        }
        self.motion.file = portable(&self.motion.file, run_dir);
    }

    /// Loads the character and clip and builds the environment model.
    pub fn build_model(&self) -> Result<sim::EnvModel> {
        let character = self.character.load()?;
        let clip = self.motion.load(&character)?;
        Ok(sim::EnvModel::new(
            &character,
            clip,
            self.sim.clone(),
            self.episode.clone(),
            &self.reward,
        )?)
    }
}
