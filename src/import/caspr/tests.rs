//! The CASPR import on models written here: values carried over as the files say,
//! the parallel-axis theorem and the com reference checked by hand, the planar turn
//! checked against the structure matrix computed in CASPR's own plane, and every
//! refusal naming its file and line.

use super::*;
use crate::config::Config;

/// A bodies file of one link with `joint` (the `<joint .../>` element) and `inertia`
/// (the `<inertia>` element).
fn bodies(joint: &str, com: &str, inertia: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "bodies.dtd">
<bodies_system>
  <links display_range="-2 2 -2 2 0 2" view_angle="-37 32">
    <link_rigid num="1" name="test bed">
      {joint}
      <physical>
        <mass>2.0</mass>
        <com_location>{com}</com_location>
        <end_location>0.0 0.0 0.0</end_location>
        {inertia}
      </physical>
      <parent>
        <num>0</num>
        <location>0.0 0.0 0.0</location>
      </parent>
    </link_rigid>
  </links>
</bodies_system>
"#
    )
}

const SPATIAL: &str = r#"<joint type="SPATIAL_EULER_XYZ" q_initial="0 0 1 0 0 0" q_min="-1 -0.8 0.1 -3.1416 -3.1416 -3.1416" q_max="1 0.8 1.9 3.1416 3.1416 3.1416"/>"#;

const DIAGONAL: &str = r#"<inertia ref="com"><Ixx>1.0</Ixx><Iyy>2.0</Iyy><Izz>3.0</Izz><Ixy>0.0</Ixy><Ixz>0.0</Ixz><Iyz>0.0</Iyz></inertia>"#;

/// One `<cable_ideal>` from `frame` (link 0) to `anchor` (link 1).
fn cable(name: &str, reference: &str, limits: (f64, f64), frame: &str, anchor: &str) -> String {
    format!(
        r#"    <cable_ideal name="{name}" attachment_reference="{reference}">
      <properties>
        <force_min>{}</force_min>
        <force_max>{}</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>{frame}</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>{anchor}</location>
        </attachment>
      </attachments>
    </cable_ideal>
"#,
        limits.0, limits.1
    )
}

/// A cables file of the sets `(id, cables)`, the first the default.
fn cables(sets: &[(&str, String)]) -> String {
    let mut t = format!(
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<!DOCTYPE cables SYSTEM \"cables.dtd\">\n<cables default_cable_set=\"{}\">\n",
        sets[0].0
    );
    for (id, body) in sets {
        t += &format!("  <cable_set id=\"{id}\">\n{body}  </cable_set>\n");
    }
    t + "</cables>\n"
}

/// Eight cables from the corners of a box 2 x 2 x 2 m to the corners of a 0.2 m
/// square platform, all of limits `limits` and attachment reference `reference`.
fn box_cables(reference: &str, limits: (f64, f64)) -> String {
    let mut t = String::new();
    let mut k = 0;
    for z in [2.0, 0.0] {
        for (sx, sy) in [(-1.0, 1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
            k += 1;
            t += &cable(
                &format!("cable {k}"),
                reference,
                limits,
                &format!("{sx} {sy} {z}"),
                &format!("{} {} 0.0", 0.1 * sx, 0.1 * sy),
            );
        }
    }
    t
}

fn parse(b: &str, c: &str, set: Option<&str>) -> Result<Model> {
    Model::parse(b, "robot_bodies.xml", c, "robot_cables.xml", set)
}

fn parse_ok(b: &str, c: &str) -> Model {
    parse(b, c, None).unwrap_or_else(|e| panic!("{e}"))
}

fn parse_err(b: &str, c: &str, set: Option<&str>) -> String {
    match parse(b, c, set) {
        Ok(m) => panic!("imported, expected a refusal: {m:?}"),
        Err(e) => e.to_string(),
    }
}

/// The config the model's text gives, validated as `analyze` reads it.
fn config_of(m: &Model) -> Config {
    Config::from_str_with_sets(&m.to_toml(), "robot.toml", &[])
        .unwrap_or_else(|e| panic!("{e}\n{}", m.to_toml()))
}

#[test]
fn a_spatial_model_becomes_a_config_of_the_same_numbers() {
    let m = parse_ok(
        &bodies(SPATIAL, "0.0 0.0 0.05", DIAGONAL),
        &cables(&[("original", box_cables("joint", (5.0, 500.0)))]),
    );
    assert_eq!(m.motion, MotionPattern::SixD);
    let c = config_of(&m);
    assert_eq!(c.name.as_deref(), Some("test bed"));
    assert_eq!(c.gravity, Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(c.platform.mass, 2.0);
    assert_eq!(c.platform.com, Vector3::new(0.0, 0.0, 0.05));
    assert_eq!(
        c.platform.inertia,
        Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0))
    );
    assert_eq!((c.limits.min, c.limits.max), (5.0, 500.0));
    assert_eq!(c.routes.len(), 8);
    assert_eq!(c.routes[1].name, "cable 2");
    assert_eq!(c.routes[1].pulley.point, Vector3::new(1.0, 1.0, 2.0));
    assert_eq!(c.routes[1].pulley.radius, 0.0);
    assert_eq!(c.routes[6].anchor, Vector3::new(0.1, -0.1, 0.0));
    assert_eq!(c.load_cases.len(), 1);
    // The joint's range: x, the longest axis, is 2 m, in 20 steps of 0.1 m.
    let g = c.grid.expect("a grid");
    assert_eq!(g.lo, [-1.0, -0.8, 0.1]);
    assert_eq!(g.step, [0.1; 3]);
    assert_eq!(g.counts, [21, 17, 19]);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

#[test]
fn inertia_about_the_joint_is_moved_to_the_centre_of_mass() {
    // I_com = diag(1, 2, 3), m = 2, c = (0.1, 0.2, 0.3): by hand, I_joint = I_com +
    // m (|c|^2 E - c c^T) = [[1.26, -0.04, -0.06], [-0.04, 2.2, -0.12], [-0.06, -0.12, 3.1]].
    let joint = r#"<inertia ref="joint"><Ixx>1.26</Ixx><Iyy>2.2</Iyy><Izz>3.1</Izz><Ixy>-0.04</Ixy><Ixz>-0.06</Ixz><Iyz>-0.12</Iyz></inertia>"#;
    let m = parse_ok(
        &bodies(SPATIAL, "0.1 0.2 0.3", joint),
        &cables(&[("original", box_cables("joint", (0.0, 100.0)))]),
    );
    let expected = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]];
    for (row, want) in m.inertia.iter().zip(&expected) {
        for (got, want) in row.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{:?}", m.inertia);
        }
    }
}

#[test]
fn platform_points_measured_from_the_centre_of_mass_are_moved_to_the_joint() {
    let m = parse_ok(
        &bodies(SPATIAL, "0.01 -0.02 0.3", DIAGONAL),
        &cables(&[("original", box_cables("com", (0.0, 100.0)))]),
    );
    // Cable 1's platform point is (-0.1, 0.1, 0) from the centre of mass.
    let a = m.cables[0].anchor;
    assert!(
        (a[0] - (-0.09)).abs() < 1e-15 && (a[1] - 0.08).abs() < 1e-15,
        "{a:?}"
    );
    assert_eq!(a[2], 0.3);
    assert_eq!(m.cables[0].frame, [-1.0, 1.0, 2.0]);
}

#[test]
fn a_cable_set_is_chosen_by_name_and_the_others_are_noted() {
    let other = box_cables("joint", (1.0, 50.0));
    let c = cables(&[
        ("original", box_cables("joint", (0.0, 100.0))),
        ("light", other),
    ]);
    let b = bodies(SPATIAL, "0 0 0", DIAGONAL);
    let m = parse_ok(&b, &c);
    assert_eq!(
        (m.cable_set.as_str(), m.tension),
        ("original", [0.0, 100.0])
    );
    assert!(
        m.notes.iter().any(|n| n.what.contains("light")),
        "{:?}",
        m.notes
    );
    let m = parse(&b, &c, Some("light")).unwrap();
    assert_eq!((m.cable_set.as_str(), m.tension), ("light", [1.0, 50.0]));
    let e = parse_err(&b, &c, Some("heavy"));
    assert!(
        e.contains("`cable-set` heavy") && e.contains("`original`, `light`"),
        "{e}"
    );
}

#[test]
fn what_is_not_carried_over_is_noted_with_its_line_and_written_in_the_config() {
    let m = parse_ok(
        &bodies(SPATIAL, "0 0 0", DIAGONAL),
        &cables(&[("original", box_cables("joint", (0.0, 100.0)))]),
    );
    let text = m.to_toml();
    for (line, what) in [
        (4, "plot settings"),
        (6, "rotation range"),
        (6, "q_initial"),
    ] {
        let note = m
            .notes
            .iter()
            .find(|n| n.what.contains(what))
            .unwrap_or_else(|| panic!("no note of {what}: {:?}", m.notes));
        assert_eq!(note.line, Some(line), "{note}");
        assert!(
            text.contains(&format!("#   - robot_bodies.xml:{line}: ")),
            "{text}"
        );
    }
    assert!(
        text.contains("# robot_cables.xml:5\nname = \"cable 1\""),
        "{text}"
    );
}

/// CASPR's planar robot moves in its x-y plane; turned into the x-z plane, the rows a
/// 1R2T robot balances must be CASPR's planar structure matrix: forces along x and y
/// of CASPR, and its moment about z with the sign of a moment about -y.
#[test]
fn a_planar_robot_is_turned_into_the_x_z_plane_with_its_structure_matrix() {
    let joint = r#"<joint type="PLANAR_XY" q_initial="0 0 0" q_min="-1 -0.5 -3.1416" q_max="1 0.5 3.1416"/>"#;
    let inertia = r#"<inertia ref="com"><Ixx>0.0</Ixx><Iyy>0.0</Iyy><Izz>0.1</Izz><Ixy>0.0</Ixy><Ixz>0.0</Ixz><Iyz>0.0</Iyz></inertia>"#;
    let frame = [(-1.2, -1.0), (-1.2, 1.0), (1.2, -1.0), (1.1, 1.05)];
    let anchor = [(-0.15, -0.05), (-0.15, 0.05), (0.15, -0.05), (0.12, 0.06)];
    let mut set = String::new();
    for k in 0..4 {
        set += &cable(
            &format!("cable {}", k + 1),
            "joint",
            (0.001, 60.0),
            &format!("{} {} 0.0", frame[k].0, frame[k].1),
            &format!("{} {} 0", anchor[k].0, anchor[k].1),
        );
    }
    let m = parse_ok(
        &bodies(joint, "0 0 0", inertia),
        &cables(&[("original", set)]),
    );
    assert_eq!(m.motion, MotionPattern::OneRTwoT);
    assert_eq!(m.gravity, [0.0; 3]);
    assert_eq!(m.inertia[1][1], 0.1);
    assert_eq!(m.range, [[-1.0, 1.0], [0.0, 0.0], [-0.5, 0.5]]);
    let c = config_of(&m);
    let (px, py) = (0.3, -0.2);
    let pose = crate::kinematics::Pose {
        position: Vector3::new(px, 0.0, py),
        rotation: nalgebra::Rotation3::identity(),
    };
    let mut w = nalgebra::DMatrix::zeros(6, 4);
    crate::kinematics::structure_matrix_only(&c.routes, &pose, &mut w).unwrap();
    for k in 0..4 {
        // In CASPR's plane: u from the platform point to the frame point, and the
        // moment of r x u about z.
        let (rx, ry) = anchor[k];
        let (dx, dy) = (frame[k].0 - px - rx, frame[k].1 - py - ry);
        let l = dx.hypot(dy);
        let (ux, uy) = (dx / l, dy / l);
        let mz = rx * uy - ry * ux;
        for (row, value) in [(0, ux), (2, uy), (4, -mz)] {
            assert!(
                (w[(row, k)] - value).abs() < 1e-12,
                "cable {k} row {row}: {} vs {value}",
                w[(row, k)]
            );
        }
    }
}

#[test]
fn a_translational_joint_is_a_point_mass() {
    let joint =
        r#"<joint type="TRANSLATIONAL_XYZ" q_initial="0 0 1" q_min="-1 -1 0" q_max="1 1 2"/>"#;
    let m = parse_ok(
        &bodies(joint, "0 0 0", DIAGONAL),
        &cables(&[("original", box_cables("joint", (0.0, 100.0)))]),
    );
    assert_eq!(config_of(&m).motion, MotionPattern::ThreeT);
    assert!(!m.notes.iter().any(|n| n.what.contains("rotation range")));
}

#[test]
fn a_joint_origin_off_the_base_origin_moves_the_grid() {
    let b = bodies(SPATIAL, "0 0 0", DIAGONAL).replace(
        "<location>0.0 0.0 0.0</location>\n      </parent>",
        "<location>0.5 0.0 0.2</location>\n      </parent>",
    );
    let m = parse_ok(
        &b,
        &cables(&[("original", box_cables("joint", (0.0, 100.0)))]),
    );
    assert_eq!(m.joint_origin, [0.5, 0.0, 0.2]);
    let expected = [[-0.5, 1.5], [-0.8, 0.8], [0.3, 2.1]];
    for (got, want) in m.range.iter().flatten().zip(expected.iter().flatten()) {
        assert!((got - want).abs() < 1e-12, "{:?}", m.range);
    }
    let (bounds, step) = m.grid();
    assert_eq!(step, 0.1);
    assert_eq!(bounds, [[-0.5, 1.5], [-0.8, 0.8], [0.3, 2.1]]);
}

#[test]
fn round_steps_are_the_smallest_round_number_at_least_the_raw_step() {
    for (raw, step) in [
        (0.09, 0.1),
        (0.1, 0.1),
        (0.11, 0.2),
        (0.21, 0.25),
        (0.3, 0.5),
        (0.7, 1.0),
        (1.5, 2.0),
        (3.0, 5.0),
        (6.0, 10.0),
        (0.0012, 0.002),
    ] {
        assert_eq!(round_step(raw), step, "{raw}");
    }
}

/// Asserts that `message` names `file:line` and contains every one of `needles`.
#[track_caller]
fn names(message: &str, at: &str, needles: &[&str]) {
    assert!(
        message.starts_with(at),
        "{message}\n(expected it to start with {at})"
    );
    for n in needles {
        assert!(message.contains(n), "{message}\n(expected {n:?})");
    }
}

#[test]
fn what_cannot_be_read_is_refused_with_file_and_line() {
    let b = bodies(SPATIAL, "0 0 0", DIAGONAL);
    let c = cables(&[("original", box_cables("joint", (0.0, 100.0)))]);
    // Not XML.
    names(
        &parse_err(&b.replace("</mass>", "</mas>"), &c, None),
        "robot_bodies.xml:8:",
        &["not well-formed XML"],
    );
    // The files given the wrong way round.
    names(
        &parse_err(&c, &b, None),
        "robot_bodies.xml:3:",
        &["<cables>", "<bodies_system>"],
    );
    // A number that is not one.
    names(
        &parse_err(&b.replace("<mass>2.0</mass>", "<mass>2,0</mass>"), &c, None),
        "robot_bodies.xml:8:",
        &["\"2,0\"", "number"],
    );
    names(
        &parse_err(&b.replace("<mass>2.0</mass>", "<mass>-2</mass>"), &c, None),
        "robot_bodies.xml:8:",
        &["positive mass"],
    );
    names(
        &parse_err(
            &b.replace("0 0 0</com_location>", "0 0</com_location>"),
            &c,
            None,
        ),
        "robot_bodies.xml:9:",
        &["<com_location> has 2 numbers", "3 numbers"],
    );
    names(
        &parse_err(&b.replace("<Iyz>0.0</Iyz>", ""), &c, None),
        "robot_bodies.xml:11:",
        &["no <Iyz>"],
    );
    // Several links.
    let two = b.replace(
        "    </link_rigid>\n",
        "    </link_rigid>\n    <link_rigid num=\"2\" name=\"arm\"></link_rigid>\n",
    );
    names(
        &parse_err(&two, &c, None),
        "robot_bodies.xml:18:",
        &["2 links", "one rigid link"],
    );
    // A joint with no motion pattern here.
    names(
        &parse_err(&b.replace("SPATIAL_EULER_XYZ", "R_Z"), &c, None),
        "robot_bodies.xml:6:",
        &["joint type R_Z", "PLANAR_XY"],
    );
    // Cables routed over three points, other cable kinds, a third link.
    let three = c.replacen(
        "        </attachment>\n      </attachments>",
        "        </attachment>\n        <attachment><link>1</link><location>0 0 0</location></attachment>\n      </attachments>",
        1,
    );
    names(
        &parse_err(&b, &three, None),
        "robot_cables.xml:10:",
        &["cable `cable 1` has 3 attachments"],
    );
    names(
        &parse_err(&b, &c.replacen("cable_ideal", "cable_vsd", 2), None),
        "robot_cables.xml:5:",
        &["<cable_vsd>", "<cable_ideal>"],
    );
    names(
        &parse_err(&b, &c.replacen("<link>1</link>", "<link>2</link>", 1), None),
        "robot_cables.xml:16:",
        &["attached to link 2"],
    );
    names(
        &parse_err(&b, &c.replacen("<link>1</link>", "<link>0</link>", 1), None),
        "robot_cables.xml:15:",
        &["two attachments on one link"],
    );
    names(
        &parse_err(&b, &c.replacen("joint\"", "base\"", 1), None),
        "robot_cables.xml:5:",
        &["attachment_reference=\"base\""],
    );
    // Force limits that differ between cables: the second cable's properties.
    names(
        &parse_err(
            &b,
            &c.replacen(
                "<force_max>100</force_max>",
                "<force_max>200</force_max>",
                2,
            )
            .replacen(
                "<force_max>200</force_max>",
                "<force_max>100</force_max>",
                1,
            ),
            None,
        ),
        "robot_cables.xml:22:",
        &[
            "cable `cable 2` has force limits [0, 200] N",
            "cable `cable 1` (line 6) [0, 100] N",
            "one tension interval",
        ],
    );
    names(
        &parse_err(
            &b,
            &c.replacen("<force_min>0</force_min>", "<force_min>300</force_min>", 1),
            None,
        ),
        "robot_cables.xml:6:",
        &["force_min 300 and force_max 100"],
    );
    // A default set that is not there.
    names(
        &parse_err(
            &b,
            &c.replace("default_cable_set=\"original\"", "default_cable_set=\"x\""),
            None,
        ),
        "robot_cables.xml:3:",
        &["default cable set `x`", "`original`"],
    );
}
