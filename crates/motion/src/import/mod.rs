//! Characters from MJCF (`.xml`, `.mjcf`) and URDF (`.urdf`) files: the file is read into a
//! body tree ([`model::Model`]) and built into a [`Character`], with notes on what was left
//! out or changed. docs/CHARACTERS.md is the user's reference: formats, rules,
//! defaults and errors.

pub mod axes;
mod build;
pub mod control_from;
pub mod defaults;
pub mod mjcf;
pub mod model;
pub mod urdf;
mod xml;

use std::path::Path;

pub use axes::Axis;
pub use build::BASE_MASS_KG;
pub use control_from::take_control_from;

use crate::character::Character;
use crate::error::{Error, Result, read_text};

/// How to read a file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportOptions {
    /// Every length is multiplied by this; masses are kept (default 1).
    pub scale: f32,
    /// The file's up axis (default +z, as MJCF and URDF are by convention).
    pub up: Axis,
    /// The way the character faces in the file (default +x).
    pub forward: Axis,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            up: Axis::PosZ,
            forward: Axis::PosX,
        }
    }
}

/// An imported character and the notes of the import.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The character, valid ([`Character::validate`]).
    pub character: Character,
    /// What was left out (visual and sensing elements) and what was changed or filled in.
    pub notes: Vec<String>,
}

/// The formats this module reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// MuJoCo's MJCF.
    Mjcf,
    /// ROS's URDF.
    Urdf,
}

impl Format {
    /// The format of a file by its extension: `.urdf`, or `.xml` / `.mjcf`.
    pub fn of(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "urdf" => Some(Self::Urdf),
            "xml" | "mjcf" => Some(Self::Mjcf),
            _ => None,
        }
    }
}

/// Reads a character from an MJCF or URDF file (MJCF `<include>`s from the file's folder).
pub fn import_file(path: &Path, options: &ImportOptions) -> Result<Imported> {
    let name = path.display().to_string();
    let format = Format::of(path).ok_or_else(|| {
        Error::invalid(
            &name,
            "file",
            "expected a .urdf, .xml or .mjcf character file",
        )
    })?;
    let text = read_text(path)?;
    import_text(
        format,
        (name, text),
        &mut mjcf::includes_beside(path),
        options,
    )
}

/// Reads a character from text; `read` gives the text of an MJCF `<include file>`.
pub fn import_text(
    format: Format,
    (name, text): (String, String),
    read: &mut dyn FnMut(&str) -> Result<(String, String)>,
    options: &ImportOptions,
) -> Result<Imported> {
    if !(options.scale.is_finite() && options.scale > 0.0) {
        return Err(Error::invalid(
            &name,
            "scale",
            format!("expected a positive scale, found {}", options.scale),
        ));
    }
    let ours_from_file = axes::ours_from_file(options.up, options.forward).ok_or_else(|| {
        Error::invalid(
            &name,
            "up, forward",
            format!(
                "the up axis {} and the forward axis {} must be perpendicular",
                options.up, options.forward
            ),
        )
    })?;
    let model = match format {
        Format::Urdf => urdf::parse(&xml::Source::parse(&name, &text)?)?,
        Format::Mjcf => mjcf::parse((name.clone(), text), read)?,
    };
    let build_options = build::BuildOptions {
        scale: options.scale,
        ours_from_file,
    };
    let (character, mut notes) = build::build(&model, &name, &build_options)?;
    if !model.skipped.is_empty() {
        notes.insert(
            0,
            format!(
                "left out (no effect on the dynamics): {}",
                model.skipped.join(", ")
            ),
        );
    }
    Ok(Imported { character, notes })
}
