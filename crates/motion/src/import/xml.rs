//! Reading MJCF and URDF elements: attribute values as numbers and vectors, and errors that
//! name the file, the element's line and the attribute.

use glam::{Vec3, Vec4};
use roxmltree::Node;

use crate::error::{Error, Result};

/// The longest name (`name`, `class` and `childclass` attributes) the readers accept, in
/// bytes. Readers build default names and messages from their elements' names (a body's
/// unnamed joints are named after it), so an unbounded name makes their memory grow with
/// the name's length times the count of elements under it.
pub const MAX_NAME_BYTES: usize = 1024;

/// The attributes that hold names, which [`MAX_NAME_BYTES`] bounds.
const NAME_ATTRIBUTES: [&str; 3] = ["name", "class", "childclass"];

/// One parsed XML file: its name for errors and its tree.
pub struct Source<'a> {
    /// File name as the user gave it (for errors).
    pub name: String,
    /// The parsed tree.
    pub doc: roxmltree::Document<'a>,
    /// Byte offset of the start of each line after the first, for [`Source::line`].
    line_starts: Vec<usize>,
}

impl<'a> Source<'a> {
    /// Parses `text`; `name` names it in errors. NUL bytes at the very end, which some
    /// exporters write (pybullet's humanoid.urdf ends in one), are ignored.
    pub fn parse(name: &str, text: &'a str) -> Result<Self> {
        let text = text.trim_end_matches('\0');
        let options = roxmltree::ParsingOptions {
            allow_dtd: true,
            ..roxmltree::ParsingOptions::default()
        };
        let doc =
            roxmltree::Document::parse_with_options(text, options).map_err(|e| Error::Xml {
                source_name: name.to_owned(),
                line: e.pos().row as usize,
                msg: format!("malformed XML: {e}"),
            })?;
        let line_starts = text
            .bytes()
            .enumerate()
            .filter(|&(_, b)| b == b'\n')
            .map(|(i, _)| i + 1)
            .collect();
        let src = Self {
            name: name.to_owned(),
            doc,
            line_starts,
        };
        src.check_name_lengths()?;
        Ok(src)
    }

    /// Refuses any name longer than [`MAX_NAME_BYTES`], at its element's line.
    fn check_name_lengths(&self) -> Result<()> {
        for node in self.doc.descendants().filter(Node::is_element) {
            for attr in NAME_ATTRIBUTES {
                if let Some(value) = node.attribute(attr)
                    && value.len() > MAX_NAME_BYTES
                {
                    return Err(self.attr_error(
                        node,
                        attr,
                        format!("is {} bytes long (at most {MAX_NAME_BYTES})", value.len()),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The 1-based line where `node` starts (a binary search: every element of a large file
    /// can ask for its line).
    pub fn line(&self, node: Node<'_, '_>) -> usize {
        let offset = node.range().start;
        self.line_starts.partition_point(|&start| start <= offset) + 1
    }

    /// An error at `node`: `file:line: <tag>: msg`.
    pub fn error(&self, node: Node<'_, '_>, msg: impl std::fmt::Display) -> Error {
        Error::Xml {
            source_name: self.name.clone(),
            line: self.line(node),
            msg: format!("<{}>: {msg}", node.tag_name().name()),
        }
    }

    /// An error about attribute `attr` of `node`.
    pub fn attr_error(&self, node: Node<'_, '_>, attr: &str, msg: impl std::fmt::Display) -> Error {
        self.error(node, format!("attribute '{attr}': {msg}"))
    }

    /// The numbers of attribute `attr` (whitespace-separated), `None` when absent.
    pub fn numbers(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<Vec<f32>>> {
        let Some(text) = node.attribute(attr) else {
            return Ok(None);
        };
        self.numbers_in(node, attr, text).map(Some)
    }

    /// The numbers of `text`, the value of attribute `attr` of `node` (or of its default class).
    pub fn numbers_in(&self, node: Node<'_, '_>, attr: &str, text: &str) -> Result<Vec<f32>> {
        parse_numbers(text)
            .map_err(|bad| self.attr_error(node, attr, format!("'{bad}' is not a finite number")))
    }

    /// Attribute `attr` as exactly `N` numbers, `None` when absent.
    pub fn array<const N: usize>(
        &self,
        node: Node<'_, '_>,
        attr: &str,
    ) -> Result<Option<[f32; N]>> {
        let Some(values) = self.numbers(node, attr)? else {
            return Ok(None);
        };
        let found = values.len();
        <[f32; N]>::try_from(values).map(Some).map_err(|_| {
            self.attr_error(
                node,
                attr,
                format!(
                    "expected {N} number{}, found {found}",
                    if N == 1 { "" } else { "s" }
                ),
            )
        })
    }

    /// Attribute `attr` as one number, `None` when absent.
    pub fn number(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<f32>> {
        Ok(self.array::<1>(node, attr)?.map(|[v]| v))
    }

    /// Attribute `attr` as a 3-vector, `None` when absent.
    pub fn vec3(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<Vec3>> {
        Ok(self.array::<3>(node, attr)?.map(Vec3::from))
    }

    /// Attribute `attr` as a 4-vector, `None` when absent.
    pub fn vec4(&self, node: Node<'_, '_>, attr: &str) -> Result<Option<Vec4>> {
        Ok(self.array::<4>(node, attr)?.map(Vec4::from))
    }

    /// A required attribute's text.
    pub fn required<'n>(&self, node: Node<'n, '_>, attr: &str) -> Result<&'n str> {
        node.attribute(attr)
            .ok_or_else(|| self.error(node, format!("needs the attribute '{attr}'")))
    }

    /// The element children of `node`.
    pub fn elements<'n>(node: Node<'n, 'a>) -> impl Iterator<Item = Node<'n, 'a>> {
        node.children().filter(Node::is_element)
    }
}

/// Whitespace-separated finite numbers; the offending word on failure.
fn parse_numbers(text: &str) -> std::result::Result<Vec<f32>, String> {
    text.split_ascii_whitespace()
        .map(|word| match word.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(word.to_owned()),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_file_the_line_and_the_attribute() {
        let text = "<robot>\n  <link name=\"a\">\n    <origin xyz=\"0 1 x\"/>\n  </link>\n</robot>";
        let src = Source::parse("r.urdf", text).unwrap();
        let origin = src
            .doc
            .descendants()
            .find(|n| n.has_tag_name("origin"))
            .unwrap();
        let err = src.vec3(origin, "xyz").unwrap_err().to_string();
        assert_eq!(
            err,
            "r.urdf:3: <origin>: attribute 'xyz': 'x' is not a finite number"
        );
    }

    #[test]
    fn lines_count_from_one_as_roxmltree_counts_them() {
        let text = "<a>\n  <b/>\r\n\n<c/></a>";
        let src = Source::parse("x.xml", text).unwrap();
        for node in src.doc.descendants().filter(Node::is_element) {
            let want = src.doc.text_pos_at(node.range().start).row as usize;
            assert_eq!(src.line(node), want, "{}", node.tag_name().name());
        }
    }

    #[test]
    fn a_vector_of_the_wrong_length_is_refused() {
        let src = Source::parse("m.xml", "<geom size=\"1 2\"/>").unwrap();
        let geom = src.doc.root_element();
        let err = src.vec3(geom, "size").unwrap_err().to_string();
        assert_eq!(
            err,
            "m.xml:1: <geom>: attribute 'size': expected 3 numbers, found 2"
        );
        assert_eq!(src.array::<2>(geom, "size").unwrap(), Some([1.0, 2.0]));
        assert_eq!(src.vec3(geom, "pos").unwrap(), None);
    }

    #[test]
    fn malformed_xml_names_its_line() {
        let Err(err) = Source::parse("m.xml", "<mujoco>\n<body>\n</mujoco>") else {
            panic!("malformed XML parsed");
        };
        assert!(
            err.to_string().starts_with("m.xml:3: malformed XML"),
            "{err}"
        );
    }

    #[test]
    fn a_name_over_the_limit_is_refused_at_its_line() {
        // A name of exactly the limit is read; one byte more is refused, naming the line,
        // the attribute and both lengths.
        let at_limit = "a".repeat(MAX_NAME_BYTES);
        let text = format!("<mujoco>\n<body name=\"{at_limit}\"/>\n</mujoco>");
        assert!(Source::parse("m.xml", &text).is_ok());
        let over = format!("{at_limit}b");
        let text = format!("<robot>\n<link/>\n<link name=\"{over}\"/>\n</robot>");
        let Err(err) = Source::parse("r.urdf", &text) else {
            panic!("a {}-byte name was accepted", over.len());
        };
        assert_eq!(
            err.to_string(),
            "r.urdf:3: <link>: attribute 'name': is 1025 bytes long (at most 1024)"
        );
        let text = format!("<mujoco><default class=\"{over}\"/></mujoco>");
        assert!(Source::parse("m.xml", &text).is_err());
    }

    #[test]
    fn a_trailing_nul_is_ignored_but_not_one_inside() {
        assert!(Source::parse("r.urdf", "<robot/>\r\n\0").is_ok());
        assert!(Source::parse("r.urdf", "<robot>\0</robot>").is_err());
    }

    #[test]
    fn infinities_and_nans_are_not_numbers() {
        assert_eq!(parse_numbers("1 inf"), Err("inf".to_owned()));
        assert_eq!(parse_numbers("NaN"), Err("NaN".to_owned()));
        assert_eq!(parse_numbers(" 1  -2.5e1 "), Ok(vec![1.0, -25.0]));
    }
}
