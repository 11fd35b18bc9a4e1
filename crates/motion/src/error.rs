//! The error type of the motion crate. Every variant names the file (or source) it came from
//! and, where it is known, the line, frame or field.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong while reading, validating or converting characters and clips.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done ("cannot read", "cannot write").
        action: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file could not be written (atomically: the old contents are left as they were).
    #[error(transparent)]
    Write(#[from] atomic_write::Error),
    /// The text is not well-formed JSON, or does not have the expected JSON shape.
    #[error("{source_name}:{line}:{column}: {msg}")]
    Json {
        /// File name or other description of the input.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        msg: String,
    },
    /// The text is not well-formed TOML, or does not have the expected TOML shape.
    #[error("{source_name}:{line}:{column}: {msg}")]
    Toml {
        /// File name or other description of the input.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        msg: String,
    },
    /// The input parsed but a value is not acceptable.
    #[error("{source_name}: {field}: {msg}")]
    Invalid {
        /// File name or other description of the input.
        source_name: String,
        /// Where in the input: `frame 12, value 5 (root_rot)` or `joints[3].body.radius_m`.
        field: String,
        /// What is wrong and what was expected.
        msg: String,
    },
    /// An MJCF or URDF file is malformed, or holds something the importer does not take.
    #[error("{source_name}:{line}: {msg}")]
    Xml {
        /// File name.
        source_name: String,
        /// 1-based line of the element.
        line: usize,
        /// What is wrong: the element, the attribute, what was expected.
        msg: String,
    },
    /// A BVH file is malformed.
    #[error("{source_name}:{line}: {msg}")]
    Bvh {
        /// File name or other description of the input.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// What is wrong and what was expected.
        msg: String,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(
        source_name: impl Into<String>,
        field: impl Into<String>,
        msg: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            source_name: source_name.into(),
            field: field.into(),
            msg: msg.into(),
        }
    }

    /// Wraps a serde_json error with the input's name.
    pub(crate) fn json(source_name: &str, err: &serde_json::Error) -> Self {
        Self::Json {
            source_name: source_name.to_owned(),
            line: err.line(),
            column: err.column(),
            msg: format!("malformed JSON: {err}"),
        }
    }

    /// Wraps a toml error with the input's name, turning its byte span into a line and column.
    pub(crate) fn toml(source_name: &str, text: &str, err: &toml::de::Error) -> Self {
        let (line, column) = err.span().map_or((1, 1), |span| line_col(text, span.start));
        Self::Toml {
            source_name: source_name.to_owned(),
            line,
            column,
            msg: err.message().to_owned(),
        }
    }
}

/// 1-based line and column of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
    (line, column)
}

/// Reads a whole file as UTF-8 text.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        action: "cannot read",
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let text = "ab\ncd\nef";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 4), (2, 2));
        assert_eq!(line_col(text, 6), (3, 1));
    }
}
