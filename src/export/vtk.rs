//! The voxel map as an ASCII XML VTK file that ParaView opens: `.vti` (image data on
//! the map's regular lattice) or `.vtu` (an unstructured grid of one vertex per row).
//!
//! Point data, one array per point:
//! - `feasible` (UInt8): 1 at feasible points, else 0;
//! - `status` (Int8): 0 feasible, 1 infeasible, 2 invalid pose, 3 solver error, 4
//!   interference, and in
//!   a `.vti` -1 at lattice points the CSV has no row for;
//! - `worst_case` (Int32): the feasible point's worst load case, an index into the
//!   names the file lists in its `load cases:` comment; -1 where there is none;
//! - `wrench_closure` (Int8, when the CSV has the column): 1 closed, 0 open, 2
//!   rank-deficient, 3 uncertain, -1 where the field is empty (an invalid pose) or, in a
//!   `.vti`, the lattice point has no row;
//! - `present` (UInt8, `.vti` only, written when some lattice point has no row): 1
//!   where the CSV has a row;
//! - every numeric column of the CSV (Float64), `max_tension`, `t1..tN`, then the
//!   others. VTK's ASCII reader cannot read NaN, so an empty field is written as 0
//!   and a mask says where values are: for a column empty exactly at the points that
//!   are not feasible (the tensions) that mask is `feasible`; any other column with
//!   empty fields gets its own `NAME_valid` (UInt8, 1 where the field has a value).

use crate::error::{Error, Result};
use crate::export::Output;
use crate::margin::Closure;
use crate::voxel_map::{PointStatus, VoxelMap};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

/// Largest lattice a `.vti` is written for; larger maps need a `.vtu`.
pub const MAX_IMAGE_POINTS: usize = 50_000_000;

/// A `.vti` has every lattice point: it is written only when the lattice has at most
/// this many points per CSV row (plus [`SPARSE_SLACK`]); sparser maps need a `.vtu`.
pub const MAX_POINTS_PER_ROW: usize = 4;

/// Lattice points a `.vti` may have beyond [`MAX_POINTS_PER_ROW`] per row.
pub const SPARSE_SLACK: usize = 1000;

/// The two VTK dataset kinds written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VtkFormat {
    /// `.vti`: image data on the regular lattice.
    ImageData,
    /// `.vtu`: one vertex cell per row.
    UnstructuredGrid,
}

impl VtkFormat {
    /// The format of `path` by its extension, or a usage error.
    pub fn of(path: &Path) -> Result<VtkFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("vti") => Ok(VtkFormat::ImageData),
            Some("vtu") => Ok(VtkFormat::UnstructuredGrid),
            _ => Err(Error::option(
                "vtk",
                path.display(),
                "unknown VTK format: expected a .vti or .vtu file name",
            )),
        }
    }
}

/// The `status` array's code of a status.
pub fn status_code(s: PointStatus) -> i8 {
    match s {
        PointStatus::Feasible => 0,
        PointStatus::Infeasible => 1,
        PointStatus::InvalidPose => 2,
        PointStatus::SolverError => 3,
        PointStatus::Interference => 4,
    }
}

/// The `wrench_closure` array's code of a verdict.
pub fn closure_code(c: Closure) -> i8 {
    match c {
        Closure::Open => 0,
        Closure::Closed => 1,
        Closure::RankDeficient => 2,
        Closure::Uncertain => 3,
    }
}

/// Escapes text for an XML attribute.
fn attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes one `DataArray` of `values` (already formatted) on lines of 10.
fn data_array(out: &mut String, ty: &str, name: &str, components: usize, values: &[String]) {
    let _ = write!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{}\"",
        attr(name)
    );
    if components > 1 {
        let _ = write!(out, " NumberOfComponents=\"{components}\"");
    }
    out.push_str(" format=\"ascii\">\n");
    for chunk in values.chunks(10) {
        out.push_str("          ");
        out.push_str(&chunk.join(" "));
        out.push('\n');
    }
    out.push_str("        </DataArray>\n");
}

fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v}")
    }
}

/// The grid step along `axis` for the `.vti` `Spacing`: the span of the positions over
/// the count of intervals (not the smallest gap, which carries the round-off of one
/// subtraction), printed as the shortest decimal of at most 12 significant digits that
/// is within 1e-9 of a step of it: a 0.1 m grid prints `0.1`, not `0.09999999999999998`.
fn spacing(map: &VoxelMap, axis: usize) -> f64 {
    let l = &map.lattice;
    let intervals = l.counts[axis].saturating_sub(1);
    let step = if intervals == 0 {
        l.step[axis]
    } else {
        let (lo, hi) = map
            .positions
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            });
        (hi - lo) / intervals as f64
    };
    (1..=12)
        .filter_map(|digits| format!("{step:.*e}", digits - 1).parse::<f64>().ok())
        .find(|short| (short - step).abs() <= 1e-9 * step.abs())
        .unwrap_or(step)
}

/// The VTK text of `map`.
pub fn vtk_text(map: &VoxelMap, format: VtkFormat) -> Result<String> {
    let l = &map.lattice;
    // Point order: the rows themselves (.vtu) or the lattice, x fastest (.vti).
    let slots: Vec<Option<usize>> = match format {
        VtkFormat::UnstructuredGrid => (0..map.len()).map(Some).collect(),
        VtkFormat::ImageData => {
            let total = l.counts[0]
                .checked_mul(l.counts[1])
                .and_then(|n| n.checked_mul(l.counts[2]))
                .filter(|&n| {
                    n <= MAX_IMAGE_POINTS
                        && n <= MAX_POINTS_PER_ROW.saturating_mul(map.len()) + SPARSE_SLACK
                })
                .ok_or_else(|| {
                    Error::data(
                        &map.source,
                        None,
                        None,
                        format!(
                            "the positions span a lattice of {} x {} x {} points for {} rows, too many for a .vti: write a .vtu",
                            l.counts[0],
                            l.counts[1],
                            l.counts[2],
                            map.len()
                        ),
                        "",
                    )
                })?;
            let mut slots = Vec::with_capacity(total);
            for k in 0..l.counts[2] {
                for j in 0..l.counts[1] {
                    for i in 0..l.counts[0] {
                        slots.push(map.row_at([i, j, k]));
                    }
                }
            }
            slots
        }
    };
    let n = slots.len();
    let mut s = String::with_capacity(64 * n + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n");
    let cases: Vec<String> = map
        .load_cases
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{i} = {}", c.replace("--", "- -")))
        .collect();
    let _ = writeln!(
        s,
        "<!-- voxel map {}: worst_case load cases: {} -->",
        map.source.replace("--", "- -"),
        if cases.is_empty() {
            "none".to_string()
        } else {
            cases.join(", ")
        }
    );
    let _ = writeln!(
        s,
        "<!-- empty CSV fields are 0 here; the mask of the tension columns is `feasible`, other columns with empty fields have NAME_valid -->"
    );
    let piece_extent = format!(
        "0 {} 0 {} 0 {}",
        l.counts[0] - 1,
        l.counts[1] - 1,
        l.counts[2] - 1
    );
    match format {
        VtkFormat::ImageData => {
            s.push_str("<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
            let _ = writeln!(
                s,
                "  <ImageData WholeExtent=\"{piece_extent}\" Origin=\"{} {} {}\" Spacing=\"{} {} {}\" Direction=\"1 0 0 0 1 0 0 0 1\">",
                num(l.origin[0]),
                num(l.origin[1]),
                num(l.origin[2]),
                num(spacing(map, 0)),
                num(spacing(map, 1)),
                num(spacing(map, 2))
            );
            let _ = writeln!(s, "    <Piece Extent=\"{piece_extent}\">");
        }
        VtkFormat::UnstructuredGrid => {
            s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
            s.push_str("  <UnstructuredGrid>\n");
            let _ = writeln!(
                s,
                "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
            );
        }
    }
    s.push_str("      <PointData Scalars=\"max_tension\">\n");
    let feasible: Vec<bool> = slots
        .iter()
        .map(|r| r.is_some_and(|r| map.feasible(r)))
        .collect();
    data_array(
        &mut s,
        "UInt8",
        "feasible",
        1,
        &feasible
            .iter()
            .map(|&f| u8::from(f).to_string())
            .collect::<Vec<_>>(),
    );
    let status: Vec<String> = slots
        .iter()
        .map(|r| r.map_or(-1, |r| status_code(map.status[r])).to_string())
        .collect();
    data_array(&mut s, "Int8", "status", 1, &status);
    let worst: Vec<String> = slots
        .iter()
        .map(|r| {
            r.and_then(|r| map.worst_case[r])
                .map_or(-1, |c| c as i64)
                .to_string()
        })
        .collect();
    data_array(&mut s, "Int32", "worst_case", 1, &worst);
    if let Some(closure) = &map.closure {
        let codes: Vec<String> = slots
            .iter()
            .map(|r| {
                r.and_then(|r| closure[r])
                    .map_or(-1, closure_code)
                    .to_string()
            })
            .collect();
        data_array(&mut s, "Int8", "wrench_closure", 1, &codes);
    }
    if slots.iter().any(Option::is_none) {
        let present: Vec<String> = slots
            .iter()
            .map(|r| u8::from(r.is_some()).to_string())
            .collect();
        data_array(&mut s, "UInt8", "present", 1, &present);
    }
    for col in &map.columns {
        let values: Vec<String> = slots
            .iter()
            .map(|r| match r.map(|r| col.values[r]) {
                Some(v) if v.is_finite() => num(v),
                _ => "0".into(),
            })
            .collect();
        data_array(&mut s, "Float64", &col.name, 1, &values);
        let valid: Vec<bool> = slots
            .iter()
            .map(|r| r.is_some_and(|r| col.values[r].is_finite()))
            .collect();
        if valid != feasible {
            let mask: Vec<String> = valid.iter().map(|&v| u8::from(v).to_string()).collect();
            data_array(&mut s, "UInt8", &format!("{}_valid", col.name), 1, &mask);
        }
    }
    s.push_str("      </PointData>\n");
    match format {
        VtkFormat::ImageData => {
            s.push_str("    </Piece>\n  </ImageData>\n</VTKFile>\n");
        }
        VtkFormat::UnstructuredGrid => {
            s.push_str("      <Points>\n");
            let pts: Vec<String> = map
                .positions
                .iter()
                .flat_map(|p| p.iter().map(|&v| num(v)))
                .collect();
            data_array(&mut s, "Float64", "Points", 3, &pts);
            s.push_str("      </Points>\n      <Cells>\n");
            let conn: Vec<String> = (0..n).map(|i| i.to_string()).collect();
            data_array(&mut s, "Int64", "connectivity", 1, &conn);
            let offs: Vec<String> = (1..=n).map(|i| i.to_string()).collect();
            data_array(&mut s, "Int64", "offsets", 1, &offs);
            // 1 is VTK_VERTEX.
            let types: Vec<String> = vec!["1".to_string(); n];
            data_array(&mut s, "UInt8", "types", 1, &types);
            s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
        }
    }
    Ok(s)
}

/// Writes `map` as VTK to `path` (appearing only when complete); returns the number
/// of points written.
pub fn write_vtk(map: &VoxelMap, format: VtkFormat, path: &Path) -> Result<usize> {
    let text = vtk_text(map, format)?;
    let points = match format {
        VtkFormat::UnstructuredGrid => map.len(),
        VtkFormat::ImageData => map.lattice.counts.iter().product(),
    };
    let mut out = Output::create(path)?;
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io("cannot write", path, e))?;
    out.commit()?;
    Ok(points)
}
