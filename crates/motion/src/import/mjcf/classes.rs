//! MJCF `<default>` classes: each class holds attribute values per element tag (`joint`,
//! `geom`, `motor`, ...) and inherits its parent class's. An element takes its own attribute,
//! else its class's (its `class`, or the nearest enclosing body's `childclass`, or `main`).

use std::collections::HashMap;

use roxmltree::Node;

use crate::error::Result;
use crate::import::xml::Source;

/// The class every model has: the top `<default>`.
pub const MAIN: &str = "main";

/// One class's values.
#[derive(Debug, Default)]
struct Class {
    parent: Option<usize>,
    /// tag → attribute → value.
    values: HashMap<String, HashMap<String, String>>,
}

/// All classes of a model.
#[derive(Debug)]
pub struct Classes {
    classes: Vec<Class>,
    by_name: HashMap<String, usize>,
}

impl Default for Classes {
    fn default() -> Self {
        Self {
            classes: vec![Class::default()],
            by_name: HashMap::from([(MAIN.to_owned(), 0)]),
        }
    }
}

impl Classes {
    /// Reads a top-level `<default>` element (and the classes nested in it).
    pub fn read_top(&mut self, src: &Source<'_>, node: Node<'_, '_>) -> Result<()> {
        match node.attribute("class") {
            None | Some(MAIN) => self.read_into(src, node, 0, 0),
            Some(other) => Err(src.error(
                node,
                format!("the top <default> is class '{MAIN}', not '{other}' (nest other classes inside it)"),
            )),
        }
    }

    fn read_into(
        &mut self,
        src: &Source<'_>,
        node: Node<'_, '_>,
        class: usize,
        depth: usize,
    ) -> Result<()> {
        if depth >= super::MAX_DEPTH {
            return Err(src.error(
                node,
                format!("default classes nested more than {} deep", super::MAX_DEPTH),
            ));
        }
        for child in Source::elements(node) {
            if child.has_tag_name("default") {
                let name = src.required(child, "class")?;
                if self.by_name.contains_key(name) {
                    return Err(src.error(child, format!("a second default class '{name}'")));
                }
                let index = self.classes.len();
                self.classes.push(Class {
                    parent: Some(class),
                    values: HashMap::new(),
                });
                self.by_name.insert(name.to_owned(), index);
                self.read_into(src, child, index, depth + 1)?;
            } else {
                let values = self.classes[class]
                    .values
                    .entry(child.tag_name().name().to_owned())
                    .or_default();
                for a in child.attributes() {
                    values.insert(a.name().to_owned(), a.value().to_owned());
                }
            }
        }
        Ok(())
    }

    /// The index of class `name`, as named by attribute `attr` of `node`.
    pub fn index(
        &self,
        src: &Source<'_>,
        node: Node<'_, '_>,
        attr: &str,
        name: &str,
    ) -> Result<usize> {
        self.by_name
            .get(name)
            .copied()
            .ok_or_else(|| src.attr_error(node, attr, format!("no default class '{name}'")))
    }

    /// The class an element uses: its `class`, else `inherited` (the enclosing childclass).
    pub fn of(&self, src: &Source<'_>, node: Node<'_, '_>, inherited: usize) -> Result<usize> {
        match node.attribute("class") {
            Some(name) => self.index(src, node, "class", name),
            None => Ok(inherited),
        }
    }

    /// Attribute `attr` of a `tag` element in class `class` (walking up to `main`).
    pub fn value(&self, class: usize, tag: &str, attr: &str) -> Option<&str> {
        let mut at = Some(class);
        while let Some(c) = at {
            if let Some(v) = self.classes[c].values.get(tag).and_then(|m| m.get(attr)) {
                return Some(v);
            }
            at = self.classes[c].parent;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_classes_inherit_and_override() {
        let text = r#"<default>
  <joint damping="1" stiffness="0.1"/>
  <default class="legs"><joint damping="5"/>
    <default class="knee"><geom type="capsule"/></default>
  </default>
</default>"#;
        let src = Source::parse("m.xml", text).unwrap();
        let mut classes = Classes::default();
        classes.read_top(&src, src.doc.root_element()).unwrap();
        let node = src.doc.root_element();
        let knee = classes.index(&src, node, "class", "knee").unwrap();
        assert_eq!(classes.value(knee, "joint", "damping"), Some("5"));
        assert_eq!(classes.value(knee, "joint", "stiffness"), Some("0.1"));
        assert_eq!(classes.value(knee, "geom", "type"), Some("capsule"));
        assert_eq!(classes.value(0, "joint", "damping"), Some("1"));
        assert_eq!(classes.value(0, "geom", "type"), None);
        let err = classes.index(&src, node, "class", "arms").unwrap_err();
        assert_eq!(
            err.to_string(),
            "m.xml:1: <default>: attribute 'class': no default class 'arms'"
        );
    }
}
