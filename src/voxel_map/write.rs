//! The voxel-map writer: a header and one line per record, both from the column
//! list of [`super::schema`]. Numbers are plain decimals with the fewest digits that
//! round-trip (no exponent); fields that do not apply are empty, never NaN.

use super::schema::{Field, COLUMNS};
use super::Columns;
use crate::config::Config;
use crate::workspace::{CablePoint, PointRecord, PointStatus};
use std::fmt::Write as _;

/// The header line (with newline) for `n` cables.
pub fn header(n: usize, columns: Columns) -> String {
    let mut h = String::new();
    for col in COLUMNS.iter().filter(|c| columns.has(c.group)) {
        if col.per_cable {
            for i in 1..=n {
                let _ = write!(h, ",{}{i}", col.name);
            }
        } else {
            h.push(',');
            h.push_str(col.name);
        }
    }
    h.remove(0);
    h.push('\n');
    h
}

/// Appends `v` as a plain decimal with the fewest digits that read back as `v`, never an
/// exponent; `-0` is written `0`. This is `{v}`'s text, except that of two equally short
/// candidates exactly halfway (`...20.625` as `...20.62` or `...20.63`) the even one is
/// taken.
pub fn push_number(buf: &mut String, v: f64) {
    debug_assert!(v.is_finite());
    let v = if v == 0.0 { 0.0 } else { v };
    // NB: zmij finds the shortest digits several times faster than `Display`, which
    // dominated the cost of a row; its spelling differs: `1.0` for `1`, and an exponent
    // outside [1e-5, 1e16), where `Display` is used instead (rare values).
    let mut digits = zmij::Buffer::new();
    let s = digits.format_finite(v);
    if s.contains('e') {
        let _ = write!(buf, "{v}");
    } else {
        buf.push_str(s.strip_suffix(".0").unwrap_or(s));
    }
}

/// Appends a text field, quoted when it holds a comma, a quote or a line break.
pub fn push_text(buf: &mut String, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        buf.push('"');
        buf.push_str(&s.replace('"', "\"\""));
        buf.push('"');
    } else {
        buf.push_str(s);
    }
}

/// Formats one record as a CSV line (with newline) into `buf` (cleared first).
pub fn format_record(buf: &mut String, rec: &PointRecord, config: &Config, columns: Columns) {
    buf.clear();
    let n = config.cable_count();
    let feasible = rec.status == PointStatus::Feasible;
    let mut first = true;
    for col in COLUMNS.iter().filter(|c| columns.has(c.group)) {
        let count = if col.per_cable { n } else { 1 };
        for i in 0..count {
            if !first {
                buf.push(',');
            }
            first = false;
            push_field(buf, col.field, i, rec, config, feasible);
        }
    }
    buf.push('\n');
}

/// Appends the field `field` (of cable `i` for a per-cable column) of `rec`; nothing
/// where it does not apply.
#[inline]
fn push_field(
    buf: &mut String,
    field: Field,
    i: usize,
    rec: &PointRecord,
    config: &Config,
    feasible: bool,
) {
    match field {
        Field::Coordinate(a) => push_number(buf, rec.position[a]),
        Field::Feasible => buf.push_str(if feasible { "true" } else { "false" }),
        Field::Status => buf.push_str(rec.status.name()),
        Field::MaxTension if feasible => push_number(buf, rec.max_tension),
        Field::WorstCase if feasible => push_text(buf, &config.load_cases[rec.worst_case].name),
        Field::Tension if feasible => push_number(buf, rec.tensions[i]),
        Field::MinTension if feasible => push_number(buf, rec.min_tension),
        Field::MaxTension | Field::WorstCase | Field::Tension | Field::MinTension => {}
        Field::FailedCase => {
            if let Some(c) = rec.failed_case {
                push_text(buf, &config.load_cases[c].name);
            }
        }
        Field::Cause => {
            if let Some(c) = rec.cause {
                buf.push_str(c.name());
            }
        }
        Field::Detail => push_text(buf, &rec.detail),
        Field::Unstretched => push_cable(buf, rec, |c| c.unstretched[i]),
        Field::Elongation => push_cable(buf, rec, |c| c.elongation[i]),
        Field::AxialStiffness => push_cable(buf, rec, |c| c.axial_stiffness[i]),
        Field::KMin => push_cable(buf, rec, |c| c.k_min),
        Field::KMinDirection(k) => push_cable(buf, rec, |c| c.k_min_direction[k]),
        Field::PulleyTension => push_catenary(buf, rec, |c| c.pulley_tension[i]),
        Field::Sag => push_catenary(buf, rec, |c| c.sag[i]),
        Field::OrientationsFeasible => {
            if let Some(o) = rec.orientations {
                let _ = write!(buf, "{}", o.feasible);
            }
        }
        Field::FailedOrientation(a) => {
            let set = config.orientation_set.as_ref();
            let failing = rec.orientations.and_then(|o| o.first_failing);
            if let (Some(set), Some(k)) = (set, failing) {
                push_number(buf, set.rpy[k as usize][a]);
            }
        }
        Field::LargestTilt => {
            if let Some(t) = rec.largest_tilt {
                push_number(buf, t);
            }
        }
        Field::MinCableDistance => {
            if let Some(d) = rec.min_cable_distance {
                push_number(buf, d);
            }
        }
        Field::Margin => {
            if let Some(m) = rec.margin {
                push_number(buf, m);
            }
        }
        Field::TensionFactor => {
            if let Some(f) = crate::margin::tension_factor(&rec.tensions).filter(|_| feasible) {
                push_number(buf, f);
            }
        }
        Field::Closure => {
            if let Some(c) = rec.closure {
                buf.push_str(c.name());
            }
        }
        Field::PFeasible => {
            if let Some(p) = rec.robust.and_then(|r| r.p_feasible) {
                push_number(buf, p);
            }
        }
        Field::Robust => {
            if let Some(r) = rec.robust.and_then(|r| r.robust) {
                buf.push_str(if r { "true" } else { "false" });
            }
        }
        Field::MarginSigma => {
            if let Some(s) = rec.robust.and_then(|r| r.margin_sigma) {
                push_number(buf, s);
            }
        }
        Field::WorstMargin => {
            if let Some(w) = rec.robust.and_then(|r| r.worst_margin) {
                push_number(buf, w);
            }
        }
    }
}

/// Appends a cable-response value, where the point has a cable response.
#[inline]
fn push_cable(buf: &mut String, rec: &PointRecord, value: impl Fn(&CablePoint) -> f64) {
    if let Some(c) = &rec.cable {
        push_number(buf, value(c));
    }
}

/// Appends a catenary value, where the point has the catenary's figures.
#[inline]
fn push_catenary(
    buf: &mut String,
    rec: &PointRecord,
    value: impl Fn(&crate::workspace::CatenaryColumns) -> f64,
) {
    if let Some(c) = rec.cable.as_ref().and_then(|c| c.catenary.as_ref()) {
        push_number(buf, value(c));
    }
}

/// Writes records as CSV lines.
pub struct CsvWriter {
    columns: Columns,
}

impl CsvWriter {
    /// A writer of the given column groups.
    pub fn new(columns: Columns) -> Self {
        CsvWriter { columns }
    }

    /// The CSV lines of `records`, as one string (for formatting blocks in parallel).
    pub fn format_block(&self, records: &[PointRecord], config: &Config) -> String {
        let mut block = String::with_capacity(records.len() * 200);
        let mut line = String::new();
        for rec in records {
            format_record(&mut line, rec, config, self.columns);
            block.push_str(&line);
        }
        block
    }
}

#[cfg(test)]
mod tests {
    use super::push_number;
    use proptest::prelude::*;

    fn pushed(v: f64) -> String {
        let mut s = String::from("prefix,");
        push_number(&mut s, v);
        s
    }

    fn displayed(v: f64) -> String {
        format!("prefix,{}", if v == 0.0 { 0.0 } else { v })
    }

    #[test]
    fn numbers_read_as_display_writes_them() {
        let edges = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1 + 0.2,
            123456.0,
            1e-5,
            9.999999999999999e-6,
            1e-7,
            1e15,
            9.999999999999998e15,
            1e16,
            1e21,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0,
            f64::EPSILON,
            5.551115123125783e-17,
            4000.0,
            1024.9760689913744,
        ];
        for v in edges {
            assert_eq!(pushed(v), displayed(v), "{v:e}");
        }
        assert_eq!(pushed(-0.0), "prefix,0");
        assert_eq!(pushed(4000.0), "prefix,4000");
    }

    /// A tie between two shortest candidates: `Display` rounds it up, this takes the even.
    #[test]
    fn halfway_digits_go_to_even() {
        // NB: exactly ...120.625 (the spacing of doubles there is 1/32).
        let v = -(226_303_656_982_120.0 + 0.625);
        assert_eq!(pushed(v), "prefix,-226303656982120.62");
        assert_eq!(displayed(v), "prefix,-226303656982120.63");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        /// Over every bit pattern of a finite double: reads back exactly, as short as
        /// `Display`, no exponent; and over the magnitudes the CSV carries, where halfway
        /// ties cannot occur, `Display`'s very text.
        #[test]
        fn numbers_round_trip_as_short_as_display(bits in any::<u64>(), x in -1e5f64..1e5) {
            let v = f64::from_bits(bits);
            if v.is_finite() {
                let (p, d) = (pushed(v), displayed(v));
                let text = p.strip_prefix("prefix,").unwrap();
                prop_assert_eq!(text.parse::<f64>().unwrap(), v);
                prop_assert_eq!(p.len(), d.len(), "{} vs {}", p, d);
                prop_assert!(!text.contains(['e', 'E']));
            }
            prop_assert_eq!(pushed(x), displayed(x));
        }
    }
}
