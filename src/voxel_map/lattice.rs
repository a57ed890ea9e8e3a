//! A voxel map read back from its CSV (for the pictures and the VTK export), placed
//! on the regular lattice its positions lie on (origin, step and point count per
//! axis, inferred from the positions).

use super::read::Table;
use super::PointStatus;
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Voxel size used on an axis along which the map has a single point and no other
/// axis gives a step (a map of one point): 0.1 m.
pub const FALLBACK_STEP: f64 = 0.1;

/// Positions may lie this fraction of a step off the lattice (printing round-off).
const LATTICE_TOL: f64 = 1e-6;

/// One numeric column of the map.
#[derive(Debug, Clone)]
pub struct Column {
    /// The header name, for example `max_tension` or `t3`.
    pub name: String,
    /// One value per row; NaN where the field is empty.
    pub values: Vec<f64>,
}

/// The regular lattice the map's positions lie on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// Smallest coordinate per axis (m).
    pub origin: [f64; 3],
    /// Grid step per axis (m): the smallest gap between two coordinates on that axis.
    pub step: [f64; 3],
    /// Points per axis, from the smallest to the largest coordinate.
    pub counts: [usize; 3],
}

impl Lattice {
    /// The coordinate of index `i` on `axis`.
    pub fn coordinate(&self, axis: usize, i: usize) -> f64 {
        self.origin[axis] + i as f64 * self.step[axis]
    }

    /// The largest coordinate per axis (m).
    pub fn upper(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| self.coordinate(a, self.counts[a].saturating_sub(1)))
    }

    /// The centre of the lattice's bounding box (m).
    pub fn centre(&self) -> [f64; 3] {
        let hi = self.upper();
        [0, 1, 2].map(|a| 0.5 * (self.origin[a] + hi[a]))
    }

    /// The index of the plane nearest `value` on `axis`, if one lies within half a step.
    pub fn plane(&self, axis: usize, value: f64) -> Option<usize> {
        let k = ((value - self.origin[axis]) / self.step[axis]).round();
        if !(k >= 0.0 && k < self.counts[axis] as f64) {
            return None;
        }
        let off = (self.coordinate(axis, k as usize) - value).abs();
        (off <= 0.5 * self.step[axis] * (1.0 - LATTICE_TOL)).then_some(k as usize)
    }
}

/// A voxel map: every row of the CSV with its lattice index, its status and its
/// numeric columns.
#[derive(Debug, Clone)]
pub struct VoxelMap {
    /// The file the map came from, for messages and legends.
    pub source: String,
    /// The number of cables (`t1..tN`).
    pub cables: usize,
    /// Position per row (m).
    pub positions: Vec<[f64; 3]>,
    /// Lattice index per row.
    pub index: Vec<[usize; 3]>,
    /// Status per row.
    pub status: Vec<PointStatus>,
    /// Worst load case per row (feasible rows), as an index into `load_cases`.
    pub worst_case: Vec<Option<usize>>,
    /// The load-case names of the `worst_case` column, in order of first appearance.
    pub load_cases: Vec<String>,
    /// The numeric columns: `max_tension`, `t1..tN`, then every further column whose
    /// non-empty fields are all numbers and that has at least one.
    pub columns: Vec<Column>,
    /// The wrench-closure verdict per row, when the map has a `wrench_closure` column
    /// (`None` where its field is empty: an invalid pose).
    pub closure: Option<Vec<Option<crate::margin::Closure>>>,
    /// The lattice.
    pub lattice: Lattice,
    lookup: HashMap<[usize; 3], usize>,
}

impl VoxelMap {
    /// Reads the voxel-map CSV at `path`.
    pub fn read_file(path: &Path) -> Result<VoxelMap> {
        let file = File::open(path).map_err(|e| Error::io("cannot read", path, e))?;
        VoxelMap::read(&path.display().to_string(), file)
    }

    /// Reads a voxel-map CSV from `input`; `name` is used in messages.
    pub fn read(name: &str, input: impl Read) -> Result<VoxelMap> {
        let parsed = Table::read(name, input)?;
        let rows = parsed.positions.len();
        if rows == 0 {
            return Err(Error::data(
                name,
                None,
                None,
                "the voxel map has a header but no rows",
                "one row per grid point",
            ));
        }
        // `max_tension` and `t1..tN` are checked numbers; a further column is numeric
        // when every non-empty field is a number.
        let mut numeric = vec![true; 1 + parsed.cables];
        numeric.extend(&parsed.extra_numeric);
        let stride = parsed.value_names.len();
        let mut columns = Vec::new();
        for (k, col_name) in parsed.value_names.iter().enumerate() {
            if !numeric[k] {
                continue;
            }
            let values: Vec<f64> = (0..rows).map(|r| parsed.values[r * stride + k]).collect();
            // The tension columns always; a further column when it holds a number.
            if k <= parsed.cables || values.iter().any(|v| !v.is_nan()) {
                columns.push(Column {
                    name: col_name.clone(),
                    values,
                });
            }
        }
        let mut load_cases = Vec::new();
        let mut case_of_id = Vec::new();
        for n in &parsed.worst_case_names {
            if n.is_empty() {
                case_of_id.push(None);
            } else {
                case_of_id.push(Some(load_cases.len()));
                load_cases.push(n.clone());
            }
        }
        let worst_case = parsed
            .worst_case
            .iter()
            .map(|&id| case_of_id.get(id as usize).copied().flatten())
            .collect();
        let lattice = infer_lattice(name, &parsed.positions)?;
        let mut index = Vec::with_capacity(rows);
        let mut lookup = HashMap::with_capacity(rows);
        for (row, p) in parsed.positions.iter().enumerate() {
            let mut ijk = [0usize; 3];
            for a in 0..3 {
                ijk[a] = ((p[a] - lattice.origin[a]) / lattice.step[a]).round() as usize;
            }
            if lookup.insert(ijk, row).is_some() {
                return Err(Error::data(
                    name,
                    None,
                    None,
                    format!(
                        "two rows fall on the lattice point near ({}, {}, {})",
                        p[0], p[1], p[2]
                    ),
                    "one row per grid point",
                ));
            }
            index.push(ijk);
        }
        Ok(VoxelMap {
            source: name.to_string(),
            cables: parsed.cables,
            positions: parsed.positions,
            index,
            status: parsed.status,
            worst_case,
            load_cases,
            columns,
            closure: parsed.closure,
            lattice,
            lookup,
        })
    }

    /// The number of rows (grid points).
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the map has no rows (never true for a map that was read).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Whether row `row` is feasible.
    pub fn feasible(&self, row: usize) -> bool {
        self.status[row] == PointStatus::Feasible
    }

    /// The number of feasible rows.
    pub fn feasible_count(&self) -> usize {
        (0..self.len()).filter(|&r| self.feasible(r)).count()
    }

    /// The row at lattice index `ijk`, if the map has one.
    pub fn row_at(&self, ijk: [usize; 3]) -> Option<usize> {
        self.lookup.get(&ijk).copied()
    }

    /// The numeric column called `name`, or a usage error listing the columns there are.
    pub fn column(&self, name: &str) -> Result<&Column> {
        self.columns.iter().find(|c| c.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
            Error::data(
                &self.source,
                None,
                None,
                format!("no numeric column `{name}`"),
                format!("`feasible` or one of {}", names.join(", ")),
            )
        })
    }

    /// The smallest and largest finite value of `column` over the feasible rows, if any.
    pub fn feasible_range(&self, column: &Column) -> Option<(f64, f64)> {
        let mut range: Option<(f64, f64)> = None;
        for (r, &v) in column.values.iter().enumerate() {
            if self.feasible(r) && v.is_finite() {
                range = Some(match range {
                    None => (v, v),
                    Some((lo, hi)) => (lo.min(v), hi.max(v)),
                });
            }
        }
        range
    }
}

/// The box a row stands for: per axis its low and high face (m).
pub type Cell = [[f64; 2]; 3];

impl VoxelMap {
    /// Per row, its own cell: the cube of its own step centred on it, when the rows
    /// are not all at the lattice's step; `None` when they are (every gap between
    /// neighbours on a lattice line is one step, as on a full grid).
    ///
    /// A map from `analyze --refine` has points at several steps: the config's grid,
    /// whose unrefined cells keep only their corners, and each level's subdivision of
    /// the boundary cells. Its lattice is the finest, its largest gap `G` steps (as a
    /// power of two) is the config's step, and a point's own step is the coarsest of
    /// `G, G/2, ..., 1` on whose lattice it lies (a level-0 point: `G`). The own cells
    /// cover the grid (the level-0 points' alone do) and overlap where finer points
    /// lie: drawn coarse first, each place shows its finest point.
    pub fn own_cells(&self) -> Option<Vec<Cell>> {
        self.cells_clipped(false)
    }

    /// [`VoxelMap::own_cells`] cut back so that they do not overlap: along each axis a
    /// cell reaches halfway to the neighbour on that side, never more than half its
    /// own step. Neighbours' boxes meet where the points are equally fine; small gaps
    /// are left where a fine point has no neighbour towards a coarse one.
    pub fn cells(&self) -> Option<Vec<Cell>> {
        self.cells_clipped(true)
    }

    fn cells_clipped(&self, clip: bool) -> Option<Vec<Cell>> {
        let l = &self.lattice;
        let n = self.len();
        // Per row and axis, the gaps (in steps) to the previous and next row on its line.
        let mut gaps = vec![[[0usize; 2]; 3]; n];
        let mut largest = 1usize;
        let mut rows: Vec<usize> = (0..n).collect();
        for a in 0..3 {
            if l.counts[a] < 2 {
                continue;
            }
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            rows.sort_unstable_by_key(|&r| {
                let i = self.index[r];
                (i[b], i[c], i[a])
            });
            for w in rows.windows(2) {
                let (p, q) = (self.index[w[0]], self.index[w[1]]);
                if p[b] == q[b] && p[c] == q[c] {
                    let d = q[a] - p[a];
                    gaps[w[0]][a][1] = d;
                    gaps[w[1]][a][0] = d;
                    largest = largest.max(d);
                }
            }
        }
        if largest <= 1 {
            return None;
        }
        // The coarse step in lattice steps: the largest power of two not above the gap.
        let coarse = 1usize << (usize::BITS - 1 - largest.leading_zeros());
        Some(
            (0..n)
                .map(|r| {
                    let ijk = self.index[r];
                    let own = (0..3)
                        .filter(|&a| l.counts[a] > 1)
                        .map(|a| {
                            if ijk[a] == 0 {
                                coarse
                            } else {
                                (1usize << ijk[a].trailing_zeros()).min(coarse)
                            }
                        })
                        .min()
                        .unwrap_or(1);
                    let p = self.positions[r];
                    [0, 1, 2].map(|a| {
                        let step = l.step[a];
                        if l.counts[a] < 2 {
                            return [p[a] - 0.5 * step, p[a] + 0.5 * step];
                        }
                        let reach = |gap: usize| {
                            let g = if gap == 0 || !clip { own } else { gap.min(own) };
                            0.5 * g as f64 * step
                        };
                        [p[a] - reach(gaps[r][a][0]), p[a] + reach(gaps[r][a][1])]
                    })
                })
                .collect(),
        )
    }
}

/// The lattice of `positions`: per axis the smallest coordinate, the smallest gap
/// between distinct coordinates, and the count; every position must lie on it.
fn infer_lattice(name: &str, positions: &[[f64; 3]]) -> Result<Lattice> {
    let mut origin = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut step = [f64::INFINITY; 3];
    for a in 0..3 {
        let mut c: Vec<f64> = positions.iter().map(|p| p[a]).collect();
        c.sort_by(f64::total_cmp);
        origin[a] = c[0];
        hi[a] = c[c.len() - 1];
        let span = (hi[a] - origin[a]).abs().max(1.0);
        for w in c.windows(2) {
            let d = w[1] - w[0];
            if d > 1e-9 * span {
                step[a] = step[a].min(d);
            }
        }
    }
    let known: Vec<f64> = step.iter().copied().filter(|s| s.is_finite()).collect();
    let fallback = known.iter().copied().fold(f64::INFINITY, f64::min);
    let fallback = if fallback.is_finite() {
        fallback
    } else {
        FALLBACK_STEP
    };
    let mut counts = [1usize; 3];
    for a in 0..3 {
        if !step[a].is_finite() {
            step[a] = fallback;
        }
        let n = ((hi[a] - origin[a]) / step[a]).round();
        if !(n.is_finite() && n < 1e7) {
            return Err(Error::data(
                name,
                None,
                None,
                format!(
                    "the positions along {} span {} m in steps of {} m: too many grid planes to draw",
                    axis_name(a),
                    hi[a] - origin[a],
                    step[a]
                ),
                "",
            ));
        }
        counts[a] = n as usize + 1;
    }
    for p in positions {
        for a in 0..3 {
            let q = (p[a] - origin[a]) / step[a];
            if (q - q.round()).abs() > LATTICE_TOL {
                return Err(Error::data(
                    name,
                    None,
                    Some(axis_name(a)),
                    format!(
                        "{} = {} is not on the grid of the other points (from {} in steps of {} m)",
                        axis_name(a),
                        p[a],
                        origin[a],
                        step[a]
                    ),
                    "a regular grid",
                ));
            }
        }
    }
    Ok(Lattice {
        origin,
        step,
        counts,
    })
}

/// `x`, `y` or `z`.
pub fn axis_name(axis: usize) -> &'static str {
    ["x", "y", "z"][axis.min(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "x,y,z,feasible,status,max_tension,worst_case,t1";

    fn read(rows: &[&str]) -> Result<VoxelMap> {
        let text = format!("{HEADER}\n{}\n", rows.join("\n"));
        VoxelMap::read("m.csv", text.as_bytes())
    }

    #[test]
    fn lattice_is_inferred_from_the_positions() {
        let m = read(&[
            "-0.3,0,0.1,true,feasible,5,a,5",
            "0.3,0,0.1,true,feasible,6,b,6",
            "0,0,0.1,false,infeasible,,,",
            "0,0.05,0.1,true,feasible,7,a,7",
        ])
        .unwrap();
        assert_eq!(m.lattice.origin, [-0.3, 0.0, 0.1]);
        assert!((m.lattice.step[0] - 0.3).abs() < 1e-12);
        assert!((m.lattice.step[1] - 0.05).abs() < 1e-12);
        // z has one value: it takes the smallest step of the others.
        assert!((m.lattice.step[2] - 0.05).abs() < 1e-12);
        assert_eq!(m.lattice.counts, [3, 2, 1]);
        assert_eq!(m.index[1], [2, 0, 0]);
        assert_eq!(m.row_at([1, 1, 0]), Some(3));
        assert_eq!(m.load_cases, ["a", "b"]);
        assert_eq!(m.worst_case, [Some(0), Some(1), None, Some(0)]);
        assert_eq!(m.feasible_count(), 3);
        let col = m.column("max_tension").unwrap();
        assert_eq!(m.feasible_range(col), Some((5.0, 7.0)));
        assert!(col.values[2].is_nan());
        assert_eq!(m.lattice.plane(0, 0.1), Some(1));
        assert_eq!(m.lattice.plane(0, 0.16), Some(2));
        assert_eq!(m.lattice.plane(0, 0.46), None);
        assert_eq!(m.lattice.plane(0, 0.5), None);
    }

    #[test]
    fn one_point_gets_the_fallback_step() {
        let m = read(&["1,2,3,true,feasible,5,a,5"]).unwrap();
        assert_eq!(m.lattice.step, [FALLBACK_STEP; 3]);
        assert_eq!(m.lattice.counts, [1, 1, 1]);
    }

    #[test]
    fn irregular_positions_empty_maps_and_unknown_columns_are_usage_errors() {
        let e = read(&[
            "0,0,0,true,feasible,5,a,5",
            "0.1,0,0,true,feasible,5,a,5",
            "0.25,0,0,true,feasible,5,a,5",
        ])
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("x = 0.25 is not on the grid"), "{e}");
        let e = VoxelMap::read("m.csv", format!("{HEADER}\n").as_bytes()).unwrap_err();
        assert!(e.to_string().contains("no rows"), "{e}");
        let e = VoxelMap::read("m.csv", &b""[..]).unwrap_err();
        assert!(e.to_string().contains("no header line"), "{e}");
        let m = read(&["0,0,0,true,feasible,5,a,5"]).unwrap();
        let e = m.column("t9").unwrap_err();
        assert!(
            e.to_string()
                .contains("no numeric column `t9`: expected `feasible` or one of max_tension, t1"),
            "{e}"
        );
    }

    #[test]
    fn text_and_empty_columns_are_not_numeric_columns() {
        let text = "x,y,z,feasible,status,max_tension,worst_case,t1,cause,detail,l1\n\
                    0,0,0,true,feasible,5,a,5,,,1.5\n\
                    0.1,0,0,false,infeasible,,,,tension_max,why,\n";
        let m = VoxelMap::read("m.csv", text.as_bytes()).unwrap();
        let names: Vec<&str> = m.columns.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["max_tension", "t1", "l1"]);
    }
}
