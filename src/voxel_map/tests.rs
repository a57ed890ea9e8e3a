//! The schema, the writer and the reader held against each other.

use super::*;
use crate::config::Config;
use crate::workspace::{CablePoint, InfeasibleCause, PointRecord};
use smallvec::SmallVec;

/// The minimal 8-cable robot, with a load-case name that needs quoting.
fn config() -> Config {
    let src = include_str!("../../configs/minimal.toml").replace("name = \"x5\"", "name = \"x,5\"");
    Config::from_str_with_sets(&src, "minimal.toml", &[]).unwrap()
}

fn feasible(position: [f64; 3], n: usize, cable: bool) -> PointRecord {
    let tensions: Vec<f64> = (0..n).map(|i| 10.0 + i as f64 * 0.5).collect();
    PointRecord {
        position,
        status: PointStatus::Feasible,
        max_tension: 13.5,
        min_tension: 10.0,
        worst_case: 0,
        worst_cable: n - 1,
        tensions: SmallVec::from_slice(&tensions),
        failed_case: None,
        cause: None,
        detail: String::new(),
        recoveries: [0; 4],
        min_cable_distance: None,
        robust: None,
        cable: cable.then(|| CablePoint {
            unstretched: (0..n).map(|i| 1.0 + i as f64 * 0.125).collect(),
            elongation: vec![0.001; n],
            axial_stiffness: vec![2.5e4; n],
            k_min: 12.25,
            k_min_direction: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            max_elongation: (0.001, 0, 0),
            max_model_difference: (0.0, 0, 0),
            max_compliance: None,
            catenary: None,
        }),
        orientations: None,
        largest_tilt: None,
        margin: None,
        closure: None,
    }
}

fn infeasible(position: [f64; 3]) -> PointRecord {
    PointRecord {
        position,
        status: PointStatus::Infeasible,
        max_tension: 0.0,
        min_tension: 0.0,
        worst_case: 0,
        worst_cable: 0,
        tensions: SmallVec::new(),
        failed_case: Some(0),
        cause: Some(InfeasibleCause::TensionMax),
        detail: "a \"quoted\", detail".into(),
        recoveries: [0; 4],
        cable: None,
        orientations: None,
        largest_tilt: None,
        min_cable_distance: None,
        robust: None,
        margin: None,
        closure: None,
    }
}

fn fields(line: &str) -> usize {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    rdr.records().next().unwrap().unwrap().len()
}

/// The header as the README and every reference grid spell it, written out here by
/// hand: the schema must produce exactly this.
#[test]
fn header_is_the_documented_column_list() {
    assert_eq!(
        header(2, Columns::default()),
        "x,y,z,feasible,status,max_tension,worst_case,t1,t2,min_tension,failed_case,cause,detail\n"
    );
    assert_eq!(
        header(
            2,
            Columns {
                cable: true,
                ..Columns::default()
            }
        ),
        "x,y,z,feasible,status,max_tension,worst_case,t1,t2,min_tension,failed_case,cause,detail,\
         l1,l2,dl1,dl2,k1,k2,k_min,k_min_x,k_min_y,k_min_z,k_min_rx,k_min_ry,k_min_rz\n"
    );
    let base = header(8, Columns::default());
    for c in REQUIRED_COLUMNS {
        assert!(base.split([',', '\n']).any(|h| h == c), "{c} missing");
    }
}

/// Every row has as many fields as the header, whatever applies to it.
#[test]
fn every_row_has_the_header_s_field_count() {
    let config = config();
    let n = config.cable_count();
    for columns in [
        Columns::default(),
        Columns {
            cable: true,
            ..Columns::default()
        },
    ] {
        let width = fields(&header(n, columns));
        for rec in [
            feasible([0.0; 3], n, true),
            feasible([0.0; 3], n, false),
            infeasible([0.1, 0.0, 0.0]),
        ] {
            let mut line = String::new();
            format_record(&mut line, &rec, &config, columns);
            assert!(line.ends_with('\n'), "{line}");
            assert_eq!(fields(&line), width, "{columns:?}: {line}");
        }
    }
}

/// What the writer writes, the checked reader reads back: positions, statuses,
/// tensions, the quoted load-case name and the cable columns.
#[test]
fn written_maps_read_back() {
    let config = config();
    let n = config.cable_count();
    let columns = Columns {
        cable: true,
        ..Columns::default()
    };
    let recs = [
        feasible([-0.1, 0.0, 0.25], n, true),
        infeasible([0.0, 0.0, 0.25]),
        feasible([0.1, 0.0, 0.25], n, false),
    ];
    let text = header(n, columns) + &CsvWriter::new(columns).format_block(&recs, &config);
    let map = VoxelMap::read("m.csv", text.as_bytes()).unwrap();
    assert_eq!(map.cables, n);
    assert_eq!(map.positions, recs.each_ref().map(|r| r.position));
    assert_eq!(map.status, recs.each_ref().map(|r| r.status));
    assert_eq!(map.load_cases, ["x,5"]);
    assert_eq!(map.worst_case, [Some(0), None, Some(0)]);
    let t8 = map.column("t8").unwrap();
    assert_eq!(t8.values[0], 13.5);
    assert!(t8.values[1].is_nan());
    let l2 = map.column("l2").unwrap();
    assert_eq!(l2.values[0], 1.125);
    assert!(l2.values[2].is_nan(), "no cable response: empty");
    assert_eq!(map.column("k_min_x").unwrap().values[0], 1.0);
    assert_eq!(map.lattice.counts, [3, 1, 1]);
}

#[test]
fn status_names_parse_back() {
    for s in STATUSES {
        assert_eq!(parse_status(s.name()), Some(s));
    }
    assert_eq!(parse_status("Feasible"), None);
    assert_eq!(parse_status(""), None);
}
