//! MJCF (MuJoCo's XML): bodies, `<include>`, free / ball / hinge joints (several in one body,
//! applied in order as MuJoCo does), capsule, sphere, box, cylinder and ellipsoid geoms (with
//! `fromto`), inertials or mass from geom density, `<default>` classes, the compiler's angle
//! unit, Euler sequence, `inertiafromgeom`, `autolimits` and `settotalmass`, joint ranges, and
//! motor gears and position gains, read into a [`Model`].
//!
//! Left out with one note: sites, cameras, lights, sensors, assets, keyframes and the other
//! purely visual or bookkeeping sections, the world's ground plane, `<option>` (the run sets
//! the physics) and the geoms' contact-solver parameters. Refused, naming the element and its
//! line: tendons, equality constraints, contact pairs and exclusions, slide joints, meshes,
//! height fields, static world geometry, frames, plugins, composites and anything unknown.

mod classes;
mod frames;

use std::collections::{BTreeMap, HashMap};

use glam::Vec3;
use roxmltree::Node;

use self::classes::Classes;
use self::frames::Angles;
use super::model::{Geom, GeomShape, Inertial, Link, LinkJoint, LinkJointKind, Model};
use super::xml::Source;
use crate::error::{Error, Result};

/// MuJoCo's default geom density (kg/m³), water's.
pub const DEFAULT_DENSITY_KG_M3: f32 = 1000.0;
/// Bodies (and default classes) nested deeper than this are refused, so that a malformed
/// file cannot exhaust the stack.
pub const MAX_DEPTH: usize = 256;

/// Reads an MJCF file, and the files it includes from its folder.
pub fn parse_file(path: &std::path::Path) -> Result<Model> {
    let main = (path.display().to_string(), crate::error::read_text(path)?);
    parse(main, &mut includes_beside(path))
}

/// Reads the files an `<include>` names from `main`'s folder (MuJoCo's rule).
pub fn includes_beside(
    main: &std::path::Path,
) -> impl FnMut(&str) -> Result<(String, String)> + use<> {
    let folder = main.parent().unwrap_or(std::path::Path::new("")).to_owned();
    move |file: &str| {
        let p = folder.join(file);
        Ok((p.display().to_string(), crate::error::read_text(&p)?))
    }
}

/// Reads an MJCF model. `main` is the file's name and text; `read(file)` returns the name and
/// text of a file an `<include file=...>` names (MuJoCo resolves it from the main file's
/// folder).
pub fn parse(
    main: (String, String),
    read: &mut dyn FnMut(&str) -> Result<(String, String)>,
) -> Result<Model> {
    let texts = gather(main, read)?;
    let mut sources = Vec::with_capacity(texts.len());
    for (name, text, _) in &texts {
        sources.push(Source::parse(name, text)?);
    }
    let includes = texts
        .iter()
        .enumerate()
        .filter_map(|(i, (_, _, key))| key.clone().map(|k| (k, i)))
        .collect();
    Reader::new(&sources, includes).model()
}

/// The main file and every file it includes, transitively: (name, text, include key).
fn gather(
    main: (String, String),
    read: &mut dyn FnMut(&str) -> Result<(String, String)>,
) -> Result<Vec<(String, String, Option<String>)>> {
    let mut out = vec![(main.0, main.1, None)];
    let mut seen: std::collections::HashSet<String> = std::collections::HashSet::new();
    let mut next = 0;
    while next < out.len() {
        let mut found = Vec::new();
        {
            let src = Source::parse(&out[next].0, &out[next].1)?;
            for node in src.doc.descendants().filter(|n| n.has_tag_name("include")) {
                let file = src.required(node, "file")?;
                let key = include_key(file);
                if !seen.insert(key.clone()) {
                    return Err(src.error(
                        node,
                        format!("'{file}' is included twice (MuJoCo includes a file once)"),
                    ));
                }
                found.push((key, src.line(node)));
            }
        }
        for (key, line) in found {
            let (name, text) = read(&key).map_err(|e| Error::Xml {
                source_name: out[next].0.clone(),
                line,
                msg: format!("<include>: {e}"),
            })?;
            out.push((name, text, Some(key)));
        }
        next += 1;
    }
    Ok(out)
}

/// An include's file name with any leading `./`.
fn include_key(file: &str) -> String {
    let mut f = file.trim();
    while let Some(rest) = f.strip_prefix("./") {
        f = rest;
    }
    f.to_owned()
}

/// An element and the file it is in.
#[derive(Clone, Copy)]
struct El<'s, 'i> {
    src: usize,
    node: Node<'s, 'i>,
}

/// How a body's mass comes about (`<compiler inertiafromgeom>`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum InertiaFrom {
    /// From the geoms, always.
    Geoms,
    /// From `<inertial>`, always.
    Inertial,
    /// From `<inertial>` where there is one, else the geoms (MuJoCo's default).
    Auto,
}

/// A motor's or servo's settings for one joint.
#[derive(Clone, Copy, Default)]
struct Actuation {
    gear: Option<f32>,
    effort_nm: Option<f32>,
    kp: Option<f32>,
}

struct Reader<'s, 'i> {
    sources: &'s [Source<'i>],
    includes: HashMap<String, usize>,
    angles: Angles,
    inertia_from: InertiaFrom,
    autolimits: bool,
    total_mass_kg: Option<f32>,
    classes: Classes,
    links: Vec<Link>,
    root_free: bool,
    /// tag → how many were left out.
    skipped: BTreeMap<String, usize>,
    /// Geoms whose contact-solver parameters are not used.
    contact_params: usize,
    excluded_pairs: Vec<(String, String, usize)>,
}

impl<'s, 'i> Reader<'s, 'i> {
    fn new(sources: &'s [Source<'i>], includes: HashMap<String, usize>) -> Self {
        Self {
            sources,
            includes,
            angles: Angles::default(),
            inertia_from: InertiaFrom::Auto,
            autolimits: true,
            total_mass_kg: None,
            classes: Classes::default(),
            links: Vec::new(),
            root_free: false,
            skipped: BTreeMap::new(),
            contact_params: 0,
            excluded_pairs: Vec::new(),
        }
    }

    fn src(&self, el: El<'s, 'i>) -> &'s Source<'i> {
        &self.sources[el.src]
    }

    fn error(&self, el: El<'s, 'i>, msg: impl std::fmt::Display) -> Error {
        self.src(el).error(el.node, msg)
    }

    fn skip(&mut self, el: El<'s, 'i>) {
        *self
            .skipped
            .entry(format!("<{}>", el.node.tag_name().name()))
            .or_default() += 1;
    }

    /// The element children of `el`, with `<include>`s replaced by the included file's.
    fn children(&self, el: El<'s, 'i>) -> Result<Vec<El<'s, 'i>>> {
        let mut out = Vec::new();
        for node in Source::elements(el.node) {
            let child = El { src: el.src, node };
            if node.has_tag_name("include") {
                let file = self.src(child).required(node, "file")?;
                let Some(&index) = self.includes.get(&include_key(file)) else {
                    return Err(self.error(child, format!("'{file}' was not read")));
                };
                let root = self.sources[index].doc.root_element();
                if !root.has_tag_name("mujoco") {
                    return Err(self.sources[index]
                        .error(root, "an included file's root element is <mujoco>"));
                }
                out.extend(self.children(El {
                    src: index,
                    node: root,
                })?);
            } else {
                out.push(child);
            }
        }
        Ok(out)
    }

    fn model(mut self) -> Result<Model> {
        let root = El {
            src: 0,
            node: self.sources[0].doc.root_element(),
        };
        if !root.node.has_tag_name("mujoco") {
            return Err(self.error(root, "an MJCF file's root element is <mujoco>"));
        }
        let sections = self.children(root)?;
        let of = |tag: &'static str| {
            sections
                .iter()
                .copied()
                .filter(move |s| s.node.has_tag_name(tag))
        };
        for el in of("compiler") {
            self.compiler(el)?;
        }
        for el in of("default") {
            self.classes.read_top(self.src(el), el.node)?;
        }
        let mut worldbodies = 0;
        for el in &sections {
            match el.node.tag_name().name() {
                "compiler" | "default" | "actuator" => {}
                "worldbody" => {
                    worldbodies += 1;
                    self.worldbody(*el)?;
                }
                "option" | "size" | "visual" | "statistic" | "asset" | "custom" | "keyframe"
                | "sensor" => self.skip(*el),
                "contact" => self.contact(*el)?,
                "tendon" => {
                    return Err(self.error(
                        *el,
                        "tendons couple joints and bodies, which is not supported",
                    ));
                }
                "equality" => return Err(self.error(*el, "equality constraints are not supported")),
                other => return Err(self.error(*el, format!("<{other}> is not supported"))),
            }
        }
        if worldbodies == 0 || self.links.is_empty() {
            return Err(self.error(
                root,
                "no body: a character is the one body tree in <worldbody>",
            ));
        }
        // By joint name, in name order, so that the first error is the same on every run.
        let mut actuation = BTreeMap::new();
        for el in of("actuator") {
            self.actuators(el, &mut actuation)?;
        }
        let mut joint_at: HashMap<String, (usize, usize)> = HashMap::new();
        for (i, link) in self.links.iter().enumerate() {
            for (k, j) in link.joints.iter().enumerate() {
                joint_at.entry(j.name.clone()).or_insert((i, k));
            }
        }
        for (name, (a, el)) in actuation {
            let &(i, k) = joint_at.get(&name).ok_or_else(|| {
                self.sources[el.src].error(el.node, format!("no joint named '{name}'"))
            })?;
            let joint = &mut self.links[i].joints[k];
            joint.gear = a.gear;
            joint.effort_nm = a.effort_nm.or(joint.effort_nm);
            joint.kp_nm_per_rad = a.kp;
        }
        if let Some(total) = self.total_mass_kg {
            self.set_total_mass(total);
        }
        let mut skipped: Vec<String> = self
            .skipped
            .iter()
            .map(|(tag, n)| format!("{n} {tag}"))
            .collect();
        if self.contact_params > 0 {
            skipped.push(format!(
                "the contact parameters of {} geoms (friction, solref, solimp, ...; the run's [sim] friction applies)",
                self.contact_params
            ));
        }
        Ok(Model {
            name: root.node.attribute("model").unwrap_or("mjcf").to_owned(),
            links: self.links,
            root_free: self.root_free,
            excluded_pairs: self.excluded_pairs,
            skipped,
        })
    }

    fn compiler(&mut self, el: El<'s, 'i>) -> Result<()> {
        let src = self.src(el);
        for a in el.node.attributes() {
            let bad = |msg: String| src.attr_error(el.node, a.name(), msg);
            match a.name() {
                "angle" => {
                    self.angles.rad_per_unit = match a.value() {
                        "degree" => std::f32::consts::PI / 180.0,
                        "radian" => 1.0,
                        v => return Err(bad(format!("'{v}' (expected degree or radian)"))),
                    }
                }
                "eulerseq" => {
                    let seq: Vec<char> = a.value().chars().collect();
                    let ok = seq.len() == 3 && seq.iter().all(|c| "xyzXYZ".contains(*c));
                    self.angles.euler_seq = match <[char; 3]>::try_from(seq) {
                        Ok(s) if ok => s,
                        _ => {
                            return Err(bad(format!(
                                "'{}' (expected three of x, y, z, X, Y, Z)",
                                a.value()
                            )));
                        }
                    };
                }
                "inertiafromgeom" => {
                    self.inertia_from = match a.value() {
                        "true" => InertiaFrom::Geoms,
                        "false" => InertiaFrom::Inertial,
                        "auto" => InertiaFrom::Auto,
                        v => return Err(bad(format!("'{v}' (expected true, false or auto)"))),
                    }
                }
                "autolimits" => {
                    self.autolimits = bool_value(a.value())
                        .ok_or_else(|| bad(format!("'{}' (expected true or false)", a.value())))?
                }
                "settotalmass" => {
                    let m = src.numbers_in(el.node, a.name(), a.value())?;
                    match m.as_slice() {
                        [m] if *m > 0.0 => self.total_mass_kg = Some(*m),
                        [m] if *m <= 0.0 => {}
                        _ => return Err(bad("expected one number".into())),
                    }
                }
                "coordinate" if a.value() == "local" => {}
                "meshdir" | "texturedir" | "assetdir" | "discardvisual" | "strippath"
                | "convexhull" | "usethread" | "exactmeshinertia" | "fitaabb" => {}
                other => {
                    return Err(bad(format!(
                        "'{other}=\"{}\"' is not supported (it changes the model in ways the importer does not follow)",
                        a.value()
                    )));
                }
            }
        }
        Ok(())
    }

    fn worldbody(&mut self, el: El<'s, 'i>) -> Result<()> {
        for child in self.children(el)? {
            match child.node.tag_name().name() {
                "body" => {
                    if !self.links.is_empty() {
                        return Err(self.error(
                            child,
                            "a second body tree in <worldbody>; a character is one tree",
                        ));
                    }
                    self.body(child, None, 0, 0)?;
                }
                "geom" => {
                    let class = self.classes.of(self.src(child), child.node, 0)?;
                    let kind = self
                        .attr(child, class, "geom", "type")
                        .unwrap_or("sphere")
                        .to_owned();
                    if kind != "plane" {
                        return Err(self.error(child, format!(
                            "a {kind} fixed in the world: static geometry is not part of a character")));
                    }
                    *self
                        .skipped
                        .entry("ground plane in <worldbody> (the run's ground is used)".into())
                        .or_default() += 1;
                }
                "light" | "camera" | "site" => self.skip(child),
                other => {
                    return Err(
                        self.error(child, format!("<{other}> in <worldbody> is not supported"))
                    );
                }
            }
        }
        Ok(())
    }

    /// An attribute of `el` or of its class (`tag`: the element type whose defaults apply).
    fn attr(&self, el: El<'s, 'i>, class: usize, tag: &str, attr: &str) -> Option<&str> {
        el.node
            .attribute(attr)
            .or_else(|| self.classes.value(class, tag, attr))
    }

    fn numbers(
        &self,
        el: El<'s, 'i>,
        class: usize,
        tag: &str,
        attr: &str,
    ) -> Result<Option<Vec<f32>>> {
        match self.attr(el, class, tag, attr) {
            None => Ok(None),
            Some(text) => self.src(el).numbers_in(el.node, attr, text).map(Some),
        }
    }

    fn body(
        &mut self,
        el: El<'s, 'i>,
        parent: Option<usize>,
        inherited_class: usize,
        depth: usize,
    ) -> Result<()> {
        let src = self.src(el);
        if depth >= MAX_DEPTH {
            return Err(self.error(el, format!("bodies nested more than {MAX_DEPTH} deep")));
        }
        if el.node.attribute("mocap").is_some_and(|v| v == "true") {
            return Err(self.error(el, "mocap bodies are not supported"));
        }
        let class = match el.node.attribute("childclass") {
            Some(name) => self.classes.index(src, el.node, "childclass", name)?,
            None => inherited_class,
        };
        let index = self.links.len();
        let name = el
            .node
            .attribute("name")
            .map_or_else(|| format!("body{index}"), str::to_owned);
        let parent_from_link = frames::frame(src, el.node, &self.angles)?;
        self.links.push(Link {
            name: name.clone(),
            line: src.line(el.node),
            parent,
            parent_from_link,
            joints: Vec::new(),
            inertial: None,
            geoms: Vec::new(),
        });
        let mut inertial = None;
        let mut children = Vec::new();
        for child in self.children(el)? {
            match child.node.tag_name().name() {
                "inertial" => inertial = Some(self.inertial(child)?),
                "joint" | "freejoint" => {
                    let joint = self.joint(child, class, &name)?;
                    if joint.kind == LinkJointKind::Free {
                        if parent.is_some() {
                            return Err(self.error(
                                child,
                                "a free joint below the root body is not supported",
                            ));
                        }
                        self.root_free = true;
                    }
                    // Refused at the joint that breaks the rule, so that a body with many
                    // joints is not read to its end first. A free joint can only be the
                    // first (any later one is refused here), so one look at the first
                    // keeps this constant-time per joint.
                    let joints = &self.links[index].joints;
                    if !joints.is_empty()
                        && (joint.kind == LinkJointKind::Free
                            || joints[0].kind == LinkJointKind::Free)
                    {
                        return Err(
                            self.error(child, "a free joint with other joints in the same body")
                        );
                    }
                    self.links[index].joints.push(joint);
                }
                "geom" => {
                    if let Some(g) = self.geom(child, class, &name)? {
                        self.links[index].geoms.push(g);
                    }
                }
                "site" | "camera" | "light" => self.skip(child),
                "body" => children.push(child),
                other => {
                    return Err(self.error(child, format!("<{other}> in a body is not supported")));
                }
            }
        }
        let link = &mut self.links[index];
        link.joints.retain(|j| j.kind != LinkJointKind::Free);
        link.inertial = match self.inertia_from {
            InertiaFrom::Geoms => None,
            InertiaFrom::Inertial => {
                // Mass only from <inertial>, as MuJoCo compiles it: a body without one has none.
                for g in &mut link.geoms {
                    g.mass_kg = None;
                }
                inertial
            }
            InertiaFrom::Auto => inertial,
        };
        for child in children {
            self.body(child, Some(index), class, depth + 1)?;
        }
        Ok(())
    }

    fn inertial(&self, el: El<'s, 'i>) -> Result<Inertial> {
        let src = self.src(el);
        let mass_kg = src
            .number(el.node, "mass")?
            .ok_or_else(|| self.error(el, "needs the attribute 'mass'"))?;
        if mass_kg < 0.0 {
            return Err(src.attr_error(
                el.node,
                "mass",
                format!("a mass cannot be negative ({mass_kg})"),
            ));
        }
        Ok(Inertial {
            mass_kg,
            com_m: src.vec3(el.node, "pos")?.unwrap_or(Vec3::ZERO),
        })
    }

    /// Attribute `attr` (own or the class's) as exactly `N` numbers, `None` when absent.
    fn fixed<const N: usize>(
        &self,
        el: El<'s, 'i>,
        class: usize,
        tag: &str,
        attr: &str,
    ) -> Result<Option<[f32; N]>> {
        let Some(v) = self.numbers(el, class, tag, attr)? else {
            return Ok(None);
        };
        let found = v.len();
        <[f32; N]>::try_from(v).map(Some).map_err(|_| {
            self.src(el).attr_error(
                el.node,
                attr,
                format!(
                    "expected {N} number{}, found {found}",
                    if N == 1 { "" } else { "s" }
                ),
            )
        })
    }

    fn joint(&self, el: El<'s, 'i>, inherited_class: usize, body: &str) -> Result<LinkJoint> {
        let src = self.src(el);
        let class = self.classes.of(src, el.node, inherited_class)?;
        let name = el.node.attribute("name").map_or_else(
            || format!("{body}_joint{}", src.line(el.node)),
            str::to_owned,
        );
        let one = |attr: &str| -> Result<f32> {
            Ok(self
                .fixed::<1>(el, class, "joint", attr)?
                .map_or(0.0, |[v]| v))
        };
        let kind = self.joint_kind(el, class, &name)?;
        let range = self.fixed::<2>(el, class, "joint", "range")?;
        let limited = match self.attr(el, class, "joint", "limited").unwrap_or("auto") {
            "auto" => self.autolimits && range.is_some(),
            v => bool_value(v).ok_or_else(|| {
                src.attr_error(
                    el.node,
                    "limited",
                    format!("'{v}' (expected true, false or auto)"),
                )
            })?,
        };
        let unit = self.angles.rad_per_unit;
        let reference = match kind {
            LinkJointKind::Hinge { .. } => one("ref")? * unit,
            _ => 0.0,
        };
        let range_rad = match (limited, range, kind) {
            (false, _, _) | (_, _, LinkJointKind::Free) => None,
            (true, None, _) => {
                return Err(self.error(el, format!("joint '{name}' is limited but has no range")));
            }
            (true, Some([lo, hi]), _) if lo > hi => {
                return Err(src.attr_error(
                    el.node,
                    "range",
                    format!("low {lo} is above high {hi}"),
                ));
            }
            // The file's rest pose is the joint at `ref`: our zero.
            (true, Some([lo, hi]), _) => Some([lo * unit - reference, hi * unit - reference]),
        };
        let force_limited = self.attr(el, class, "joint", "actuatorfrclimited") != Some("false");
        let effort_nm = self
            .fixed::<2>(el, class, "joint", "actuatorfrcrange")?
            .filter(|_| force_limited)
            .map(|[lo, hi]| lo.abs().max(hi.abs()))
            .filter(|&e| e > 0.0);
        Ok(LinkJoint {
            name,
            line: src.line(el.node),
            kind,
            anchor_m: self
                .fixed::<3>(el, class, "joint", "pos")?
                .map_or(Vec3::ZERO, Vec3::from),
            range_rad,
            effort_nm,
            gear: None,
            kp_nm_per_rad: None,
            damping_nm_s_per_rad: one("damping")?,
            stiffness_nm_per_rad: one("stiffness")?,
            armature_kg_m2: one("armature")?,
            friction_nm: one("frictionloss")?,
        })
    }

    fn joint_kind(&self, el: El<'s, 'i>, class: usize, name: &str) -> Result<LinkJointKind> {
        let src = self.src(el);
        let kind = if el.node.has_tag_name("freejoint") {
            "free"
        } else {
            self.attr(el, class, "joint", "type").unwrap_or("hinge")
        };
        match kind {
            "free" => Ok(LinkJointKind::Free),
            "ball" => Ok(LinkJointKind::Ball),
            "hinge" => {
                let axis = self
                    .fixed::<3>(el, class, "joint", "axis")?
                    .map_or(Vec3::Z, Vec3::from);
                let axis = axis
                    .try_normalize()
                    .ok_or_else(|| src.attr_error(el.node, "axis", "has zero length"))?;
                Ok(LinkJointKind::Hinge { axis })
            }
            "slide" => Err(self.error(
                el,
                format!("joint '{name}' slides: not supported (characters have rotational joints)"),
            )),
            other => Err(src.attr_error(
                el.node,
                "type",
                format!("unknown joint type '{other}' (expected free, ball or hinge)"),
            )),
        }
    }

    fn geom(&mut self, el: El<'s, 'i>, inherited_class: usize, body: &str) -> Result<Option<Geom>> {
        let src = self.src(el);
        let class = self.classes.of(src, el.node, inherited_class)?;
        let line = src.line(el.node);
        let name = el
            .node
            .attribute("name")
            .map_or_else(|| format!("{body} geom (line {line})"), str::to_owned);
        for attr in [
            "pos",
            "quat",
            "axisangle",
            "euler",
            "xyaxes",
            "zaxis",
            "fromto",
        ] {
            if el.node.attribute(attr).is_none()
                && self.classes.value(class, "geom", attr).is_some()
            {
                return Err(self.error(el, format!(
                    "geom '{name}' takes '{attr}' from a default class, which the importer does not follow")));
            }
        }
        let collides = |attr: &str| self.attr(el, class, "geom", attr).unwrap_or("1") != "0";
        if !collides("contype") && !collides("conaffinity") {
            return Err(self.error(el, format!(
                "geom '{name}' does not collide (contype and conaffinity 0) but has mass; the character model's shapes all collide")));
        }
        let contact_params = [
            "friction", "solref", "solimp", "margin", "gap", "condim", "priority", "solmix",
        ]
        .iter()
        .any(|a| self.attr(el, class, "geom", a).is_some());
        self.contact_params += usize::from(contact_params);
        let from_to = match src.array::<6>(el.node, "fromto")? {
            Some(v) => Some(frames::from_to(src, el.node, v)?),
            None => None,
        };
        let shape = self.geom_shape(el, class, &name, from_to.map(|(_, len)| len))?;
        let link_from_geom = match from_to {
            Some((frame, _)) => frame,
            None => frames::frame(src, el.node, &self.angles)?,
        };
        let mass_kg = match self.fixed::<1>(el, class, "geom", "mass")? {
            Some([m]) => m,
            None => {
                let density = self.fixed::<1>(el, class, "geom", "density")?;
                density.map_or(DEFAULT_DENSITY_KG_M3, |[d]| d) * shape.volume_m3()
            }
        };
        if mass_kg < 0.0 {
            return Err(self.error(
                el,
                format!("geom '{name}' has a negative mass ({mass_kg} kg)"),
            ));
        }
        Ok(Some(Geom {
            name,
            line,
            shape,
            link_from_geom,
            mass_kg: Some(mass_kg),
        }))
    }

    /// A geom's shape from its `type` and `size` (`fromto_len`: the length a `fromto` gives).
    fn geom_shape(
        &self,
        el: El<'s, 'i>,
        class: usize,
        name: &str,
        fromto_len: Option<f32>,
    ) -> Result<GeomShape> {
        let src = self.src(el);
        let kind = self.attr(el, class, "geom", "type").unwrap_or("sphere");
        let size = self.numbers(el, class, "geom", "size")?.unwrap_or_default();
        let need = |k: usize| -> Result<f32> {
            match size.get(k) {
                Some(&v) if v > 0.0 => Ok(v),
                Some(&v) => Err(src.attr_error(
                    el.node,
                    "size",
                    format!("value {} must be positive, found {v}", k + 1),
                )),
                None => Err(src.attr_error(
                    el.node,
                    "size",
                    format!(
                        "a {kind} needs {} number{}",
                        k + 1,
                        if k == 0 { "" } else { "s" }
                    ),
                )),
            }
        };
        let half_len = |k: usize| fromto_len.map_or_else(|| need(k), |len| Ok(0.5 * len));
        Ok(match kind {
            "sphere" => GeomShape::Sphere { radius_m: need(0)? },
            "capsule" => GeomShape::Capsule {
                radius_m: need(0)?,
                length_m: 2.0 * half_len(1)?,
            },
            "cylinder" => GeomShape::Cylinder {
                radius_m: need(0)?,
                length_m: 2.0 * half_len(1)?,
            },
            "box" => GeomShape::Box {
                size_m: 2.0 * Vec3::new(need(0)?, need(1)?, half_len(2)?),
            },
            "ellipsoid" => GeomShape::Ellipsoid {
                radii_m: Vec3::new(need(0)?, need(1)?, half_len(2)?),
            },
            "plane" => {
                return Err(self.error(
                    el,
                    format!("geom '{name}' is a plane inside a body: not supported"),
                ));
            }
            "mesh" | "hfield" | "sdf" => {
                return Err(self.error(
                    el,
                    format!("geom '{name}' is a {kind}: not supported (use primitive shapes)"),
                ));
            }
            other => {
                return Err(src.attr_error(
                    el.node,
                    "type",
                    format!("unknown geom type '{other}'"),
                ));
            }
        })
    }

    fn contact(&mut self, el: El<'s, 'i>) -> Result<()> {
        for child in self.children(el)? {
            let src = self.src(child);
            if !child.node.has_tag_name("exclude") {
                return Err(self.error(
                    child,
                    format!(
                        "contact {}s change which bodies collide and how, which is not supported",
                        child.node.tag_name().name()
                    ),
                ));
            }
            self.excluded_pairs.push((
                src.required(child.node, "body1")?.to_owned(),
                src.required(child.node, "body2")?.to_owned(),
                src.line(child.node),
            ));
        }
        Ok(())
    }

    fn actuators(
        &mut self,
        el: El<'s, 'i>,
        out: &mut BTreeMap<String, (Actuation, El<'s, 'i>)>,
    ) -> Result<()> {
        for child in self.children(el)? {
            let tag = child.node.tag_name().name();
            let src = self.src(child);
            let class = self.classes.of(src, child.node, 0)?;
            if !matches!(tag, "motor" | "position") {
                self.skip(child);
                continue;
            }
            let Some(joint) = child
                .node
                .attribute("joint")
                .or_else(|| child.node.attribute("jointinparent"))
            else {
                return Err(self.error(
                    child,
                    "an actuator on a tendon, site or body is not supported (name a joint)",
                ));
            };
            let first = |attr: &str| -> Result<Option<f32>> {
                Ok(self
                    .numbers(child, class, tag, attr)?
                    .and_then(|v| v.first().copied()))
            };
            let limited = |attr: &str, range: &Option<Vec<f32>>| match self
                .attr(child, class, tag, attr)
                .unwrap_or("auto")
            {
                "auto" => self.autolimits && range.is_some(),
                v => bool_value(v).unwrap_or(false),
            };
            let gear = first("gear")?.unwrap_or(1.0);
            let ctrl = self.numbers(child, class, tag, "ctrlrange")?;
            let force = self.numbers(child, class, tag, "forcerange")?;
            let max_abs = |v: &Option<Vec<f32>>| {
                v.as_ref()
                    .map(|v| v.iter().fold(0.0_f32, |m, x| m.max(x.abs())))
            };
            let mut effort = None;
            if tag == "motor" && limited("ctrllimited", &ctrl) {
                effort = max_abs(&ctrl).map(|c| c * gear.abs());
            }
            if limited("forcelimited", &force)
                && let Some(f) = max_abs(&force)
            {
                effort = Some(effort.map_or(f, |e: f32| e.min(f)));
            }
            let entry = out
                .entry(joint.to_owned())
                .or_insert((Actuation::default(), child));
            if tag == "motor" {
                entry.0.gear = Some(gear);
            } else {
                entry.0.kp = Some(first("kp")?.unwrap_or(1.0) * gear);
            }
            entry.0.effort_nm = effort.filter(|&e| e > 0.0).or(entry.0.effort_nm);
        }
        Ok(())
    }

    fn set_total_mass(&mut self, total_kg: f32) {
        let mass = |l: &Link| match l.inertial {
            Some(i) => i.mass_kg,
            None => l.geoms.iter().filter_map(|g| g.mass_kg).sum(),
        };
        let now: f32 = self.links.iter().map(mass).sum();
        if now <= 0.0 {
            return;
        }
        let k = total_kg / now;
        for link in &mut self.links {
            if let Some(i) = &mut link.inertial {
                i.mass_kg *= k;
            }
            for g in &mut link.geoms {
                g.mass_kg = g.mass_kg.map(|m| m * k);
            }
        }
    }
}

fn bool_value(v: &str) -> Option<bool> {
    match v {
        "true" => Some(true),
        "false" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: String) -> Result<Model> {
        parse(("m.xml".into(), text), &mut |f: &str| {
            Ok((f.to_owned(), "<mujoco/>".to_owned()))
        })
    }

    #[test]
    fn bodies_nested_too_deep_are_refused_not_a_stack_overflow() {
        let deep = MAX_DEPTH + 10;
        let text = format!(
            "<mujoco><worldbody>{}{}</worldbody></mujoco>",
            "<body><geom size=\"0.1\"/>".repeat(deep),
            "</body>".repeat(deep)
        );
        let err = read(text).unwrap_err().to_string();
        assert!(
            err.contains(&format!("bodies nested more than {MAX_DEPTH} deep")),
            "{err}"
        );
    }

    #[test]
    fn a_file_included_twice_is_refused() {
        let text = "<mujoco>\n<include file=\"a.xml\"/>\n<include file=\"./a.xml\"/>\n</mujoco>"
            .to_owned();
        let err = read(text).unwrap_err().to_string();
        assert_eq!(
            err,
            "m.xml:3: <include>: './a.xml' is included twice (MuJoCo includes a file once)"
        );
    }

    #[test]
    fn a_free_joint_beside_another_joint_is_refused_at_the_second() {
        // Either order: the error names the line of the joint that breaks the rule, so the
        // reader stops there instead of reading the rest of the body.
        for (first, second) in [("<freejoint/>", "<joint/>"), ("<joint/>", "<freejoint/>")] {
            let text = format!(
                "<mujoco><worldbody>\n<body name=\"a\">\n{first}\n{second}\n{second}\n<geom size=\"0.1\"/></body></worldbody></mujoco>"
            );
            let err = read(text).unwrap_err().to_string();
            let tag = second.trim_matches(['<', '/', '>']);
            assert_eq!(
                err,
                format!("m.xml:4: <{tag}>: a free joint with other joints in the same body")
            );
        }
    }

    #[test]
    fn inertiafromgeom_false_takes_mass_from_inertials_only() {
        let text = "<mujoco><compiler inertiafromgeom=\"false\"/><worldbody><body name=\"a\"><freejoint/><geom size=\"0.1\"/></body></worldbody></mujoco>".to_owned();
        let model = read(text).unwrap();
        assert_eq!(model.links[0].inertial, None);
        assert_eq!(model.links[0].geoms[0].mass_kg, None);
    }

    #[test]
    fn a_root_without_a_free_joint_is_read_as_fixed() {
        let text =
            "<mujoco><worldbody><body name=\"a\"><geom size=\"0.1\"/></body></worldbody></mujoco>"
                .to_owned();
        let model = read(text).unwrap();
        assert!(!model.root_free);
        assert_eq!(model.links.len(), 1);
    }
}
