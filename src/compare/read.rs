//! The voxel-map reader of `compare`, shared with the pictures and the VTK export:
//! the same checks (header, field counts, numbers, status, duplicate positions) and
//! the same messages for every command that reads a CSV.

use super::{CompareError, PointStatus, Position, Table};
use std::io::Read;

/// A voxel-map CSV as parsed, column by column.
pub(crate) struct ParsedMap {
    /// The cable count (`t1..tN`).
    pub cables: usize,
    /// Value columns: `max_tension`, `t1..tN`, then every further column, in that order.
    pub value_names: Vec<String>,
    /// Per value column: every non-empty field parsed as a number.
    pub numeric: Vec<bool>,
    /// Row-major values, `value_names.len()` per row; NaN where the field is empty or
    /// not a number.
    pub values: Vec<f64>,
    /// Status per row.
    pub status: Vec<PointStatus>,
    /// Worst load case per row, as an index into `worst_case_names`.
    pub worst_case: Vec<u32>,
    /// Distinct `worst_case` fields in order of first appearance (may include "").
    pub worst_case_names: Vec<String>,
    /// Position per row (m).
    pub positions: Vec<Position>,
}

/// Reads a voxel map; `name` is used in messages.
pub(crate) fn read_map(name: &str, input: impl Read) -> Result<ParsedMap, CompareError> {
    let t = Table::read(name, input)?;
    let required = 1 + t.cables;
    let mut numeric = vec![true; required];
    numeric.extend(&t.extra_numeric);
    Ok(ParsedMap {
        cables: t.cables,
        value_names: t.value_names,
        numeric,
        values: t.values,
        status: t.status,
        worst_case: t.worst_case,
        worst_case_names: t.worst_case_names,
        positions: t.positions,
    })
}
