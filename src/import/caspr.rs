//! CASPR's model files read into a config.
//!
//! A CASPR robot is two XML files: the *bodies* file (`<bodies_system>`: the links, each
//! with its joint, mass, centre of mass and inertia) and the *cables* file (`<cables>`:
//! one or more `<cable_set>`s of cables, each with its force limits and its attachment
//! points on the links). This project's robot is one rigid platform (link 1) on the
//! frame (link 0, the base) with straight cables, so the import reads:
//!
//! - the one `<link_rigid>`: its joint type (which motion pattern), `mass`,
//!   `com_location`, `inertia` (about the centre of mass, or about the joint and moved
//!   to the centre of mass by the parallel-axis theorem) and the parent location of its
//!   joint on the base;
//! - the chosen cable set's `<cable_ideal>`s: the frame point (link 0, world frame), the
//!   platform point (link 1, platform frame; measured from the joint or, for
//!   `attachment_reference="com"`, from the centre of mass) and `force_min`/`force_max`.
//!
//! What would change the analysis and cannot be carried over is refused with the file
//! and line: several links, cables over more than two attachments, other cable kinds,
//! force limits that differ between cables, joint types without a motion pattern here.
//! What changes nothing the analysis computes (plot settings, the initial pose, the
//! rotation range, other cable sets) is listed in [`Model::notes`] and in the config's
//! comments.
//!
//! The joint's translation range (`q_min`..`q_max`) becomes the grid, and the weight at
//! rest the one load case: both are the import's choices, said so in the config.
//!
//! A planar robot of CASPR moves in the x-y plane (`PLANAR_XY`), with gravity along z,
//! normal to that plane; this project's planar robots lie in the x-z plane. The import
//! turns the model by +90 degrees about x (CASPR's `(x, y, z)` is written as
//! `(x, -z, y)`): the motion is then in the x-z plane and gravity along -y, normal to
//! it, where it has no force along x or z and no moment about y; the config says
//! `gravity = [0, 0, 0]`, the same on the balanced rows.

use crate::error::{Error, Result};
use crate::motion::MotionPattern;
use nalgebra::{Matrix3, Vector3};
use roxmltree::{Document, Node, ParsingOptions};
use std::fmt::Write as _;
use std::path::Path;

/// Largest model file read (bytes): CASPR's files are a few KB.
pub const MAX_MODEL_BYTES: u64 = 4 << 20;

/// Gravity in CASPR's models (m/s^2, along -z of the base frame).
pub const CASPR_GRAVITY: f64 = 9.81;

/// Points the import aims at along the longest axis of the grid it writes.
pub const GRID_POINTS_ALONG_LONGEST_AXIS: f64 = 20.0;

/// One cable of the imported set.
#[derive(Debug, Clone, PartialEq)]
pub struct Cable {
    /// The cable's `name` (CASPR's `cable 1`, ...).
    pub name: String,
    /// The frame point (link 0), world frame (m).
    pub frame: [f64; 3],
    /// The platform point (link 1), platform frame, from the joint's origin (m).
    pub anchor: [f64; 3],
    /// The line of the cable's element in the cables file.
    pub line: u64,
}

/// A CASPR model read into this project's terms (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The link's `name`, when it has one.
    pub name: Option<String>,
    /// CASPR's joint type, for example `SPATIAL_EULER_XYZ`.
    pub joint_type: String,
    /// The motion pattern of that joint.
    pub motion: MotionPattern,
    /// True if the model was turned from CASPR's x-y plane into the x-z plane.
    pub turned_into_xz: bool,
    /// Gravity (m/s^2, world frame).
    pub gravity: [f64; 3],
    /// Platform mass (kg).
    pub mass: f64,
    /// Centre of mass in the platform frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass, platform frame (kg m^2).
    pub inertia: [[f64; 3]; 3],
    /// Where the platform frame's origin is, in the world, when the joint is at zero
    /// (the parent location on the base, m).
    pub joint_origin: [f64; 3],
    /// The range of the platform frame's origin, world frame (`[lo, hi]` per axis, m):
    /// the joint's translation range `q_min..q_max` from [`Model::joint_origin`], or the
    /// frame points' bounding box when the joint gives no range.
    pub range: [[f64; 2]; 3],
    /// True if [`Model::range`] came from the joint's `q_min` and `q_max`.
    pub range_from_joint: bool,
    /// The cable set imported.
    pub cable_set: String,
    /// The cables, in the file's order.
    pub cables: Vec<Cable>,
    /// `force_min` and `force_max` of every cable (N).
    pub tension: [f64; 2],
    /// What the files hold that the config does not carry over.
    pub notes: Vec<Note>,
    /// The bodies file, as named in messages.
    pub bodies_file: String,
    /// The cables file, as named in messages.
    pub cables_file: String,
}

/// Something the model files hold that the config does not carry over.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// The file, as named in messages.
    pub file: String,
    /// The line of the element, when one is to blame.
    pub line: Option<u64>,
    /// What is not carried over, and what that means for the analysis.
    pub what: String,
}

impl Note {
    /// The note as `FILE:LINE: what`, with the file named by its last component (as
    /// in the config's comments).
    pub fn short(&self) -> String {
        let name = Path::new(&self.file)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.file.clone());
        Note {
            file: name,
            ..self.clone()
        }
        .to_string()
    }
}

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.what)
    }
}

/// An XML document and the file it came from, for errors with file and line.
struct Xml<'a, 'input> {
    file: &'a str,
    doc: &'a Document<'input>,
}

impl<'a, 'input> Xml<'a, 'input> {
    fn line(&self, n: Node) -> u64 {
        u64::from(self.doc.text_pos_at(n.range().start).row)
    }

    fn error(&self, n: Node, problem: impl Into<String>, expected: impl Into<String>) -> Error {
        Error::data(self.file, Some(self.line(n)), None, problem, expected)
    }

    fn note(&self, n: Node, what: impl Into<String>) -> Note {
        Note {
            file: self.file.to_string(),
            line: Some(self.line(n)),
            what: what.into(),
        }
    }

    fn elements(n: Node<'a, 'input>) -> impl Iterator<Item = Node<'a, 'input>> {
        n.children().filter(|c| c.is_element())
    }

    /// The one child element `name` of `n`.
    fn child(&self, n: Node<'a, 'input>, name: &str) -> Result<Node<'a, 'input>> {
        let mut found = Self::elements(n).filter(|c| c.tag_name().name() == name);
        let first = found.next().ok_or_else(|| {
            self.error(
                n,
                format!("<{}> has no <{name}>", n.tag_name().name()),
                format!("one <{name}> element"),
            )
        })?;
        if let Some(second) = found.next() {
            return Err(self.error(
                second,
                format!("a second <{name}> in <{}>", n.tag_name().name()),
                format!("one <{name}> element"),
            ));
        }
        Ok(first)
    }

    fn attribute(&self, n: Node<'a, 'input>, name: &str) -> Result<&'a str> {
        n.attribute(name).ok_or_else(|| {
            self.error(
                n,
                format!("<{}> has no `{name}` attribute", n.tag_name().name()),
                format!("`{name}=\"...\"`"),
            )
        })
    }

    /// The numbers of `text` (separated by white space), `what` naming them in messages.
    fn numbers_of(
        &self,
        n: Node,
        text: &str,
        what: &str,
        count: Option<usize>,
    ) -> Result<Vec<f64>> {
        let mut values = Vec::new();
        for word in text.split_whitespace() {
            match word.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= crate::config::MAX_MAGNITUDE => values.push(v),
                Ok(_) => {
                    return Err(self.error(
                        n,
                        format!("{what}: {word} is not a finite number of plausible size"),
                        "finite numbers",
                    ))
                }
                Err(_) => {
                    return Err(self.error(
                        n,
                        format!("{what}: cannot read {word:?} as a number"),
                        "numbers separated by spaces",
                    ))
                }
            }
        }
        if let Some(k) = count {
            if values.len() != k {
                return Err(self.error(
                    n,
                    format!("{what} has {} numbers", values.len()),
                    format!("{k} numbers separated by spaces"),
                ));
            }
        }
        Ok(values)
    }

    /// The numbers in the text of element `n`.
    fn numbers(&self, n: Node, count: Option<usize>) -> Result<Vec<f64>> {
        let what = format!("<{}>", n.tag_name().name());
        self.numbers_of(n, n.text().unwrap_or(""), &what, count)
    }

    fn number(&self, n: Node) -> Result<f64> {
        Ok(self.numbers(n, Some(1))?[0])
    }

    fn triple(&self, n: Node) -> Result<[f64; 3]> {
        let v = self.numbers(n, Some(3))?;
        Ok([v[0], v[1], v[2]])
    }

    fn integer(&self, n: Node) -> Result<i64> {
        let text = n.text().unwrap_or("").trim();
        text.parse().map_err(|_| {
            self.error(
                n,
                format!(
                    "<{}>: cannot read {text:?} as a link number",
                    n.tag_name().name()
                ),
                "an integer",
            )
        })
    }
}

/// Parses `text` (the file `file`) as XML; a CASPR file starts with a DTD declaration.
fn parse_xml<'input>(text: &'input str, file: &str) -> Result<Document<'input>> {
    let opts = ParsingOptions {
        allow_dtd: true,
        nodes_limit: 1_000_000,
        ..ParsingOptions::default()
    };
    Document::parse_with_options(text, opts).map_err(|e| {
        Error::data(
            file,
            Some(u64::from(e.pos().row)),
            None,
            format!("not well-formed XML: {e}"),
            "",
        )
    })
}

/// What a bodies file gives.
struct Body {
    name: Option<String>,
    joint_type: String,
    motion: MotionPattern,
    /// The joint's translation range, CASPR's frame (`None` without q_min and q_max).
    q_range: Option<[[f64; 2]; 3]>,
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    origin: Vector3<f64>,
    notes: Vec<Note>,
}

/// The joint types imported: CASPR's name, the motion pattern, how many of the
/// generalised coordinates are translations (x, y, z first).
fn joint_kind(name: &str) -> Option<(MotionPattern, usize)> {
    match name {
        "SPATIAL_EULER_XYZ" | "SPATIAL_QUATERNION" => Some((MotionPattern::SixD, 3)),
        "TRANSLATIONAL_XYZ" => Some((MotionPattern::ThreeT, 3)),
        "PLANAR_XY" => Some((MotionPattern::OneRTwoT, 2)),
        _ => None,
    }
}

const JOINTS_IMPORTED: &str = "SPATIAL_EULER_XYZ or SPATIAL_QUATERNION (6D), TRANSLATIONAL_XYZ (3T, a point mass) or PLANAR_XY (1R2T)";

fn read_bodies(text: &str, file: &str) -> Result<Body> {
    let doc = parse_xml(text, file)?;
    let x = Xml { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "bodies_system" {
        return Err(x.error(
            root,
            format!("the root element is <{}>", root.tag_name().name()),
            "<bodies_system>, a CASPR bodies file (the cables file comes second)",
        ));
    }
    let mut notes = Vec::new();
    for c in Xml::elements(root) {
        match c.tag_name().name() {
            "links" => {}
            "operational_spaces" => notes.push(x.note(
                c,
                "the operational spaces (<operational_spaces>): the analysis is of the platform's position",
            )),
            other => notes.push(x.note(c, format!("<{other}>, not read"))),
        }
    }
    let links = x.child(root, "links")?;
    if links.attribute("display_range").is_some() || links.attribute("view_angle").is_some() {
        notes.push(x.note(links, "CASPR's plot settings (display_range, view_angle)"));
    }
    let all: Vec<Node> = Xml::elements(links).collect();
    if let Some(other) = all.iter().find(|c| c.tag_name().name() != "link_rigid") {
        return Err(x.error(
            *other,
            format!("a link of kind <{}>", other.tag_name().name()),
            "<link_rigid>, the rigid platform",
        ));
    }
    let link = match all.as_slice() {
        [] => {
            return Err(x.error(
                links,
                "<links> has no <link_rigid>",
                "one <link_rigid>, the platform",
            ))
        }
        [one] => *one,
        [_, second, ..] => {
            return Err(x.error(
                *second,
                format!("the model has {} links", all.len()),
                "one rigid link, the platform: a model of several links (a serial chain, an arm on the platform) cannot be carried over",
            ))
        }
    };
    let num = x.attribute(link, "num")?;
    if num.trim() != "1" {
        return Err(x.error(
            link,
            format!("the link is number {num}"),
            "link 1 (link 0 is the base)",
        ));
    }
    let name = link.attribute("name").map(str::to_string);
    let joint = x.child(link, "joint")?;
    let joint_type = x.attribute(joint, "type")?.trim().to_string();
    let (motion, translations) = joint_kind(&joint_type).ok_or_else(|| {
        x.error(
            joint,
            format!("joint type {joint_type} has no motion pattern here"),
            JOINTS_IMPORTED,
        )
    })?;
    let q_range = match (joint.attribute("q_min"), joint.attribute("q_max")) {
        (Some(lo), Some(hi)) => {
            let lo = x.numbers_of(joint, lo, "q_min", None)?;
            let hi = x.numbers_of(joint, hi, "q_max", None)?;
            if lo.len() < translations || hi.len() < translations {
                return Err(x.error(
                    joint,
                    format!("q_min has {} and q_max {} numbers", lo.len(), hi.len()),
                    format!(
                        "at least {translations}, the translations of a {joint_type} joint first"
                    ),
                ));
            }
            let mut r = [[0.0; 2]; 3];
            for k in 0..translations {
                if lo[k] > hi[k] {
                    return Err(x.error(
                        joint,
                        format!(
                            "q_min {} is above q_max {} (coordinate {})",
                            lo[k],
                            hi[k],
                            k + 1
                        ),
                        "q_min <= q_max",
                    ));
                }
                r[k] = [lo[k], hi[k]];
            }
            Some(r)
        }
        _ => None,
    };
    if motion != MotionPattern::ThreeT {
        notes.push(x.note(
            joint,
            "the joint's rotation range (q_min..q_max past the translations): the platform is analysed at orientation zero ([orientation_set] analyses more)",
        ));
    }
    if joint.attribute("q_initial").is_some() {
        notes.push(x.note(joint, "the initial pose q_initial"));
    }
    let physical = x.child(link, "physical")?;
    let mass_node = x.child(physical, "mass")?;
    let mass = x.number(mass_node)?;
    if mass <= 0.0 {
        return Err(x.error(mass_node, format!("mass {mass}"), "a positive mass (kg)"));
    }
    let com = Vector3::from(x.triple(x.child(physical, "com_location")?)?);
    if let Some(end) = Xml::elements(physical).find(|c| c.tag_name().name() == "end_location") {
        if x.triple(end)?.iter().any(|v| *v != 0.0) {
            notes.push(x.note(
                end,
                "end_location, the end effector of CASPR's operational spaces",
            ));
        }
    }
    let inertia_node = x.child(physical, "inertia")?;
    let mut i = [0.0; 6];
    for (k, key) in ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"]
        .iter()
        .enumerate()
    {
        i[k] = x.number(x.child(inertia_node, key)?)?;
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = i;
    let about = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let inertia = match x.attribute(inertia_node, "ref")?.trim() {
        "com" => about,
        // NB: the parallel-axis theorem, I_joint = I_com + m (|c|^2 E - c c^T).
        "joint" => {
            about - mass * (com.norm_squared() * Matrix3::identity() - com * com.transpose())
        }
        other => {
            return Err(x.error(
                inertia_node,
                format!("inertia ref=\"{other}\""),
                "ref=\"com\" or ref=\"joint\"",
            ))
        }
    };
    let parent = x.child(link, "parent")?;
    let parent_num = x.child(parent, "num")?;
    if x.integer(parent_num)? != 0 {
        return Err(x.error(
            parent_num,
            format!("the link's parent is link {}", x.integer(parent_num)?),
            "0, the base",
        ));
    }
    let origin = Vector3::from(x.triple(x.child(parent, "location")?)?);
    Ok(Body {
        name,
        joint_type,
        motion,
        q_range,
        mass,
        com,
        inertia,
        origin,
        notes,
    })
}

/// One cable as read: its name, frame point, platform point, what the platform point is
/// measured from, and the line of its element.
type RawCable = (String, Vector3<f64>, Vector3<f64>, Reference, u64);

/// What a cables file gives: the chosen set and what is said about the others.
struct CableSet {
    id: String,
    cables: Vec<RawCable>,
    tension: [f64; 2],
    notes: Vec<Note>,
}

/// Where a cable's platform point is measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reference {
    Joint,
    Com,
}

fn read_cables(text: &str, file: &str, wanted: Option<&str>) -> Result<CableSet> {
    let doc = parse_xml(text, file)?;
    let x = Xml { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "cables" {
        return Err(x.error(
            root,
            format!("the root element is <{}>", root.tag_name().name()),
            "<cables>, a CASPR cables file (the bodies file comes first)",
        ));
    }
    let mut sets = Vec::new();
    for c in Xml::elements(root) {
        if c.tag_name().name() != "cable_set" {
            return Err(x.error(
                c,
                format!("<{}> in <cables>", c.tag_name().name()),
                "<cable_set> elements",
            ));
        }
        sets.push((x.attribute(c, "id")?.to_string(), c));
    }
    let ids = || {
        sets.iter()
            .map(|(id, _)| format!("`{id}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let chosen = match wanted.or(root.attribute("default_cable_set")) {
        Some(id) => match sets.iter().find(|(s, _)| s == id) {
            Some(s) => s,
            None if wanted.is_some() => {
                return Err(Error::option(
                    "cable-set",
                    id,
                    format!("{file} has the cable sets {}", ids()),
                ))
            }
            None => {
                return Err(x.error(
                    root,
                    format!("the default cable set `{id}` is not in the file"),
                    format!("one of {}", ids()),
                ))
            }
        },
        None => match sets.as_slice() {
            [one] => one,
            [] => return Err(x.error(root, "<cables> has no <cable_set>", "one or more")),
            _ => {
                return Err(Error::option(
                    "cable-set",
                    "",
                    format!(
                        "{file} has several cable sets and names no default: choose one of {}",
                        ids()
                    ),
                ))
            }
        },
    };
    let mut notes = Vec::new();
    let others: Vec<&str> = sets
        .iter()
        .filter(|(id, _)| id != &chosen.0)
        .map(|(id, _)| id.as_str())
        .collect();
    if !others.is_empty() {
        notes.push(Note {
            file: file.to_string(),
            line: Some(x.line(root)),
            what: format!(
                "the other cable sets of the file ({}): ask for one by name to import it",
                others.join(", ")
            ),
        });
    }
    let set = chosen.1;
    let mut cables = Vec::new();
    let mut tension: Option<([f64; 2], Node, String)> = None;
    for (k, c) in Xml::elements(set).enumerate() {
        let kind = c.tag_name().name();
        if kind != "cable_ideal" {
            return Err(x.error(
                c,
                format!("a cable of kind <{kind}>"),
                "<cable_ideal>: a cable of other properties (stiffness, a flexure) would be analysed as a different robot",
            ));
        }
        let name = c
            .attribute("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("cable {}", k + 1));
        let reference = match x.attribute(c, "attachment_reference")?.trim() {
            "joint" => Reference::Joint,
            "com" => Reference::Com,
            other => {
                return Err(x.error(
                    c,
                    format!("attachment_reference=\"{other}\""),
                    "\"joint\" or \"com\"",
                ))
            }
        };
        let props = x.child(c, "properties")?;
        let lo_node = x.child(props, "force_min")?;
        let hi_node = x.child(props, "force_max")?;
        let (lo, hi) = (x.number(lo_node)?, x.number(hi_node)?);
        if lo < 0.0 || hi <= lo {
            return Err(x.error(
                props,
                format!("cable `{name}`: force_min {lo} and force_max {hi}"),
                "0 <= force_min < force_max (N)",
            ));
        }
        match &tension {
            None => tension = Some(([lo, hi], props, name.clone())),
            Some((t, first, first_name)) if *t != [lo, hi] => {
                return Err(x.error(
                    props,
                    format!(
                        "cable `{name}` has force limits [{lo}, {hi}] N and cable `{first_name}` (line {}) [{}, {}] N",
                        x.line(*first),
                        t[0],
                        t[1]
                    ),
                    "the same limits for every cable: a config has one tension interval for all its cables",
                ));
            }
            Some(_) => {}
        }
        let attachments = x.child(c, "attachments")?;
        let points: Vec<Node> = Xml::elements(attachments).collect();
        if let Some(other) = points.iter().find(|p| p.tag_name().name() != "attachment") {
            return Err(x.error(
                *other,
                format!("<{}> in <attachments>", other.tag_name().name()),
                "<attachment> elements",
            ));
        }
        if points.len() != 2 {
            return Err(x.error(
                attachments,
                format!("cable `{name}` has {} attachments", points.len()),
                "2, one on link 0 (the frame) and one on link 1 (the platform): a cable routed over more points cannot be carried over",
            ));
        }
        let mut frame = None;
        let mut anchor = None;
        for p in &points {
            let link_node = x.child(*p, "link")?;
            let at = Vector3::from(x.triple(x.child(*p, "location")?)?);
            let slot = match x.integer(link_node)? {
                0 => &mut frame,
                1 => &mut anchor,
                l => {
                    return Err(x.error(
                        link_node,
                        format!("cable `{name}` is attached to link {l}"),
                        "link 0 (the frame) or 1 (the platform)",
                    ))
                }
            };
            if slot.is_some() {
                return Err(x.error(
                    *p,
                    format!("cable `{name}` has two attachments on one link"),
                    "one on link 0 (the frame) and one on link 1 (the platform)",
                ));
            }
            *slot = Some(at);
        }
        let (Some(frame), Some(anchor)) = (frame, anchor) else {
            return Err(Error::Internal(
                "a cable of two attachments on distinct links lacks one".into(),
            ));
        };
        cables.push((name, frame, anchor, reference, x.line(c)));
    }
    let Some((tension, _, _)) = tension else {
        return Err(x.error(
            set,
            format!("the cable set `{}` has no cables", chosen.0),
            "<cable_ideal> elements",
        ));
    };
    Ok(CableSet {
        id: chosen.0.clone(),
        cables,
        tension,
        notes,
    })
}

/// The rotation that turns CASPR's x-y plane into the x-z plane: `(x, y, z)` to
/// `(x, -z, y)`.
fn xy_into_xz() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}

impl Model {
    /// Reads the bodies and cables files (each at most [`MAX_MODEL_BYTES`]), with the
    /// cable set `cable_set` or, without one, the file's default set.
    pub fn read(bodies: &Path, cables: &Path, cable_set: Option<&str>) -> Result<Model> {
        let b = crate::export::read_limited(bodies, MAX_MODEL_BYTES, "CASPR bodies file")?;
        let c = crate::export::read_limited(cables, MAX_MODEL_BYTES, "CASPR cables file")?;
        Model::parse(
            &b,
            &bodies.display().to_string(),
            &c,
            &cables.display().to_string(),
            cable_set,
        )
    }

    /// [`Model::read`] of the files' texts; `bodies_file` and `cables_file` name them in
    /// messages.
    pub fn parse(
        bodies: &str,
        bodies_file: &str,
        cables: &str,
        cables_file: &str,
        cable_set: Option<&str>,
    ) -> Result<Model> {
        let body = read_bodies(bodies, bodies_file)?;
        let set = read_cables(cables, cables_file, cable_set)?;
        let planar = body.motion.is_planar();
        let turn = if planar {
            xy_into_xz()
        } else {
            Matrix3::identity()
        };
        let v3 = |v: Vector3<f64>| {
            let w = turn * v;
            // NB: `-0.0` from the turn reads as a mistake in a config; it is 0.
            [w.x + 0.0, w.y + 0.0, w.z + 0.0]
        };
        let inertia = turn * body.inertia * turn.transpose();
        let inertia = [0, 1, 2].map(|r| [0, 1, 2].map(|c| inertia[(r, c)] + 0.0));
        let cables: Vec<Cable> = set
            .cables
            .iter()
            .map(|(name, frame, anchor, reference, line)| Cable {
                name: name.clone(),
                frame: v3(*frame),
                anchor: v3(match reference {
                    Reference::Joint => *anchor,
                    Reference::Com => *anchor + body.com,
                }),
                line: *line,
            })
            .collect();
        let origin = v3(body.origin);
        let (range, range_from_joint) = match body.q_range {
            Some(q) => {
                // NB: the translations are x, y (z) of CASPR; a planar robot's y is our z.
                let q = if planar { [q[0], [0.0, 0.0], q[1]] } else { q };
                (
                    [0, 1, 2].map(|k| [origin[k] + q[k][0], origin[k] + q[k][1]]),
                    true,
                )
            }
            None => {
                let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
                for c in &cables {
                    for (k, range) in r.iter_mut().enumerate() {
                        *range = [range[0].min(c.frame[k]), range[1].max(c.frame[k])];
                    }
                }
                (r, false)
            }
        };
        let mut notes = body.notes;
        notes.extend(set.notes);
        Ok(Model {
            name: body.name,
            joint_type: body.joint_type,
            motion: body.motion,
            turned_into_xz: planar,
            gravity: if planar {
                [0.0; 3]
            } else {
                [0.0, 0.0, -CASPR_GRAVITY]
            },
            mass: body.mass,
            com: v3(body.com),
            inertia,
            joint_origin: origin,
            range,
            range_from_joint,
            cable_set: set.id,
            cables,
            tension: set.tension,
            notes,
            bodies_file: bodies_file.to_string(),
            cables_file: cables_file.to_string(),
        })
    }

    /// The grid the config gets: [`Model::range`] widened to whole steps of a round
    /// step (1, 2, 2.5 or 5 times a power of ten) that gives about
    /// [`GRID_POINTS_ALONG_LONGEST_AXIS`] points along the longest axis.
    pub fn grid(&self) -> ([[f64; 2]; 3], f64) {
        let longest = self
            .range
            .iter()
            .map(|[lo, hi]| hi - lo)
            .fold(0.0, f64::max);
        let step = if longest > 0.0 {
            round_step(longest / GRID_POINTS_ALONG_LONGEST_AXIS)
        } else {
            1.0
        };
        let snap = crate::grid::snap;
        let bounds = self
            .range
            // NB: a bound a rounding error off a whole step is that step, not the next.
            .map(|[lo, hi]| {
                [
                    snap(((lo / step) + 1e-9).floor() * step),
                    snap(((hi / step) - 1e-9).ceil() * step),
                ]
            });
        (bounds, step)
    }

    /// The config, commented: where each value came from and what was not carried over.
    pub fn to_toml(&self) -> String {
        let f = |v: f64| format!("{v:?}");
        let v = |a: [f64; 3]| format!("[{}, {}, {}]", f(a[0]), f(a[1]), f(a[2]));
        let s = |t: &str| toml::Value::String(t.to_string()).to_string();
        let file_name = |p: &str| {
            Path::new(p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.to_string())
        };
        let (bodies, cables) = (file_name(&self.bodies_file), file_name(&self.cables_file));
        let mut t = String::new();
        let _ = writeln!(
            t,
            "# {}: imported from the CASPR model files {bodies} and {cables} (cable set `{}`).",
            self.name.as_deref().unwrap_or("A CASPR robot"),
            self.cable_set
        );
        t.push_str(
            "# Point model (no pulleys), as CASPR's ideal cables: each cable runs straight from\n\
             # its frame point to its platform point. Rigid cables; CASPR's gravity, 9.81 m/s^2.\n",
        );
        if self.turned_into_xz {
            let _ = writeln!(
                t,
                "# CASPR's joint {} moves in the x-y plane, with gravity along -z, normal to it;\n\
                 # here planar robots lie in the x-z plane, so the model is turned by +90 degrees\n\
                 # about x: CASPR's (x, y, z) is written (x, -z, y), its y is z here and its\n\
                 # rotation about z a rotation about -y. Gravity is then along -y, normal to\n\
                 # the plane, where it has no force along x or z and no moment about y: it is\n\
                 # written as zero, the same on the rows a 1R2T robot balances.",
                self.joint_type
            );
        }
        if !self.notes.is_empty() {
            t.push_str("# Not carried over:\n");
            for n in &self.notes {
                let _ = writeln!(t, "#   - {}", n.short());
            }
        }
        t.push_str(
            "# The grid and the load case are the import's choice, not CASPR's: edit them.\n",
        );
        if let Some(name) = &self.name {
            let _ = writeln!(t, "name = {}", s(name));
        }
        let _ = writeln!(t, "gravity = {}", v(self.gravity));
        t.push_str("\n[platform]\n");
        let _ = writeln!(
            t,
            "# The link's mass (kg), inertia about its centre of mass (kg m^2) and centre of\n\
             # mass in the platform frame (m); joint type {}.",
            self.joint_type
        );
        let _ = writeln!(t, "mass = {}", f(self.mass));
        let i = self.inertia;
        let _ = writeln!(t, "inertia = [{}, {}, {}]", v(i[0]), v(i[1]), v(i[2]));
        let _ = writeln!(t, "com = {}", v(self.com));
        if self.motion != MotionPattern::SixD {
            let _ = writeln!(t, "motion = {}", s(self.motion.name()));
        }
        t.push_str("\n[cable]\n");
        t.push_str("# force_min and force_max of the cable set, the same for every cable (N).\n");
        let _ = writeln!(t, "tension_min = {}", f(self.tension[0]));
        let _ = writeln!(t, "tension_max = {}", f(self.tension[1]));
        t.push_str(
            "# Not in CASPR's ideal cable: a placeholder, used only by the elastic cable models\n\
             # and the interference checks. Give your cable's.\n",
        );
        t.push_str("diameter = 0.006\nmodel = \"rigid\"\n");
        t.push_str("\n[pulley]\nradius = 0.0\n");
        for c in &self.cables {
            let _ = writeln!(t, "\n[[cables]]\n# {cables}:{}", c.line);
            let _ = writeln!(t, "name = {}", s(&c.name));
            let _ = writeln!(t, "pulley = {}", v(c.frame));
            let _ = writeln!(t, "anchor = {}", v(c.anchor));
        }
        t.push_str(
            "\n[[load_cases]]\n# The weight at rest.\nname = \"static\"\nacceleration = [0.0, 0.0, 0.0]\n",
        );
        let (bounds, step) = self.grid();
        t.push_str("\n[grid]\n");
        if self.range_from_joint {
            let _ = writeln!(
                t,
                "# The joint's translation range q_min..q_max from its origin {}, widened to whole\n\
                 # steps of a round step giving about {} points along the longest axis.",
                v(self.joint_origin),
                GRID_POINTS_ALONG_LONGEST_AXIS
            );
        } else {
            let _ = writeln!(
                t,
                "# The joint gives no range: the frame points' bounding box, widened to whole\n\
                 # steps of a round step giving about {GRID_POINTS_ALONG_LONGEST_AXIS} points along the longest axis."
            );
        }
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let _ = writeln!(t, "{axis} = [{}, {}]", f(bounds[k][0]), f(bounds[k][1]));
        }
        let _ = writeln!(t, "step = {}", f(step));
        t
    }
}

/// The smallest of 1, 2, 2.5 and 5 times a power of ten that is at least `raw` (> 0).
pub fn round_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| crate::grid::snap(m * p))
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

#[cfg(test)]
mod tests;
