//! `--push BODY:FORCE:SECS@T`: a push given on the command line (`trainer export`), and
//! its body resolved against a character.

use std::str::FromStr;

use glam::Vec3;
use motion::Character;

use crate::error::{Error, Result};

/// A push as written: body name, force, duration and start time.
#[derive(Clone, Debug, PartialEq)]
pub struct PushSpec {
    /// Body (joint) name, e.g. `root` or `chest`.
    pub body: String,
    /// Force (N) in the character's heading frame: x forward, y up, z right.
    pub force_heading_n: Vec3,
    /// Duration (s).
    pub secs: f64,
    /// Start (s since the episode started).
    pub at_secs: f64,
}

/// A push whose body is resolved against a character.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedPush {
    /// Body (joint index).
    pub body: usize,
    /// See [`PushSpec::force_heading_n`].
    pub force_heading_n: Vec3,
    /// Duration (s).
    pub secs: f64,
    /// Start (s).
    pub at_secs: f64,
}

const FORM: &str = "expected BODY:FORCE:SECS@T, e.g. root:300:0.2@2 or chest:0,0,-250:0.2@1.5";

impl FromStr for PushSpec {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let err = |what: &str| format!("'{s}': {what}; {FORM}");
        let (head, at) = s.rsplit_once('@').ok_or_else(|| err("no @T"))?;
        let mut parts = head.split(':');
        let (Some(body), Some(force), Some(secs), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(err("expected three ':'-separated fields before @"));
        };
        let number = |t: &str, what: &str| -> std::result::Result<f64, String> {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(&format!("{what} '{t}' is not a finite number")))
        };
        let f: Vec<f64> = force
            .split(',')
            .map(|t| number(t, "force"))
            .collect::<std::result::Result<_, _>>()?;
        let force_heading_n = match f.as_slice() {
            [x] => Vec3::new(*x as f32, 0.0, 0.0),
            [x, y, z] => Vec3::new(*x as f32, *y as f32, *z as f32),
            _ => return Err(err("the force is one number or three (FX,FY,FZ)")),
        };
        let secs = number(secs, "duration")?;
        let at_secs = number(at, "start time")?;
        if secs <= 0.0 || at_secs < 0.0 {
            return Err(err(
                "the duration must be positive and the start time not negative",
            ));
        }
        if body.is_empty() {
            return Err(err("no body name"));
        }
        Ok(Self {
            body: body.to_owned(),
            force_heading_n,
            secs,
            at_secs,
        })
    }
}

impl PushSpec {
    /// The push with its body looked up in `character`.
    pub fn resolve(&self, character: &Character) -> Result<ResolvedPush> {
        let body = character.joint_index(&self.body).ok_or_else(|| {
            let names: Vec<&str> = character.joints.iter().map(|j| j.name.as_str()).collect();
            Error::arg(
                "--push",
                format!(
                    "the character has no body '{}' (bodies: {})",
                    self.body,
                    names.join(", ")
                ),
            )
        })?;
        Ok(ResolvedPush {
            body,
            force_heading_n: self.force_heading_n,
            secs: self.secs,
            at_secs: self.at_secs,
        })
    }
}

/// Every push of `specs` resolved against `character`, in start order; pushes that overlap
/// in time are an error (a new push replaces the one in progress, so the first would be cut
/// short).
pub fn resolve_all(specs: &[PushSpec], character: &Character) -> Result<Vec<ResolvedPush>> {
    let mut pushes = specs
        .iter()
        .map(|p| p.resolve(character))
        .collect::<Result<Vec<_>>>()?;
    pushes.sort_by(|a, b| a.at_secs.total_cmp(&b.at_secs));
    for w in pushes.windows(2) {
        if w[1].at_secs < w[0].at_secs + w[0].secs - 1e-9 {
            return Err(Error::arg(
                "--push",
                format!(
                    "the push at {} s starts before the one at {} s ends ({} s): pushes may not overlap",
                    w[1].at_secs,
                    w[0].at_secs,
                    w[0].at_secs + w[0].secs
                ),
            ));
        }
    }
    Ok(pushes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_pushes_are_an_error_and_the_rest_come_in_start_order() {
        let c = motion::character_toml::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../data/characters/humanoid3d.toml"),
        )
        .unwrap();
        let specs: Vec<PushSpec> = ["root:100:0.2@2", "chest:50:0.1@1"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let got = resolve_all(&specs, &c).unwrap();
        assert_eq!((got[0].at_secs, got[1].at_secs), (1.0, 2.0));
        let specs: Vec<PushSpec> = ["root:100:0.2@2", "chest:50:0.3@1.8"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let err = resolve_all(&specs, &c).unwrap_err().to_string();
        assert!(err.contains("may not overlap"), "{err}");
    }

    #[test]
    fn pushes_parse_with_one_or_three_force_components() {
        let p: PushSpec = "root:300:0.2@2".parse().unwrap();
        assert_eq!(p.body, "root");
        assert_eq!(p.force_heading_n, Vec3::new(300.0, 0.0, 0.0));
        assert_eq!((p.secs, p.at_secs), (0.2, 2.0));
        let p: PushSpec = "chest:0,0,-250:0.1@1.5".parse().unwrap();
        assert_eq!(p.force_heading_n, Vec3::new(0.0, 0.0, -250.0));
        for bad in [
            "root:300:0.2",
            "root:300@2",
            "root:1,2:0.2@1",
            "root:x:0.2@1",
            ":1:1@1",
            "root:1:0@1",
            "root:1:1@-1",
        ] {
            let err = bad.parse::<PushSpec>().unwrap_err();
            assert!(err.contains("expected BODY:FORCE:SECS@T"), "{bad}: {err}");
        }
    }
}
