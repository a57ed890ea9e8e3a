//! Dynamic moduli from a DMA table (docs/model.md section 7): a consistency check of the
//! table's columns and the storage modulus at a requested frequency.
//!
//! A row holds the stress and strain amplitudes `sigma_max`, `epsilon_max`, the complex
//! (dynamic) modulus `E*`, the storage modulus `E'`, the phase lag `delta` and the loss
//! factor `eta`, tied by `E* = sigma_max / epsilon_max`, `E' = E* cos delta` and
//! `eta = tan delta`. The check compares each relation in the form that is well
//! conditioned (see [`DmaRelation`]) and reports every disagreement; a table that fails
//! it can still be interpolated, the caller decides.

use serde::Deserialize;
use std::fmt;
use thiserror::Error;

/// Default relative tolerance of [`check_dma_rows`].
pub const DEFAULT_DMA_TOLERANCE: f64 = 0.02;

/// One row of a DMA table, as given in the configuration.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmaRow {
    /// Test frequency `f` (Hz).
    pub frequency: f64,
    /// Stress amplitude `sigma_max` (Pa).
    pub stress_amplitude: f64,
    /// Strain amplitude `epsilon_max` (-).
    pub strain_amplitude: f64,
    /// Complex (dynamic) modulus `|E*|` (Pa).
    pub complex_modulus: f64,
    /// Storage modulus `E'` (Pa).
    pub storage_modulus: f64,
    /// Phase lag `delta` of strain behind stress (degrees).
    pub phase: f64,
    /// Loss factor `eta = tan delta` (-).
    pub loss_factor: f64,
}

/// A column of the DMA table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DmaColumn {
    /// `frequency` (Hz).
    Frequency,
    /// `stress_amplitude` (Pa).
    StressAmplitude,
    /// `strain_amplitude` (-).
    StrainAmplitude,
    /// `complex_modulus` (Pa).
    ComplexModulus,
    /// `storage_modulus` (Pa).
    StorageModulus,
    /// `phase` (degrees).
    Phase,
    /// `loss_factor` (-).
    LossFactor,
}

impl DmaColumn {
    /// The column's field name in the configuration.
    pub fn name(self) -> &'static str {
        match self {
            Self::Frequency => "frequency",
            Self::StressAmplitude => "stress_amplitude",
            Self::StrainAmplitude => "strain_amplitude",
            Self::ComplexModulus => "complex_modulus",
            Self::StorageModulus => "storage_modulus",
            Self::Phase => "phase",
            Self::LossFactor => "loss_factor",
        }
    }

    fn value(self, row: &DmaRow) -> f64 {
        match self {
            Self::Frequency => row.frequency,
            Self::StressAmplitude => row.stress_amplitude,
            Self::StrainAmplitude => row.strain_amplitude,
            Self::ComplexModulus => row.complex_modulus,
            Self::StorageModulus => row.storage_modulus,
            Self::Phase => row.phase,
            Self::LossFactor => row.loss_factor,
        }
    }

    fn set(self, row: &mut DmaRow, v: f64) {
        match self {
            Self::Frequency => row.frequency = v,
            Self::StressAmplitude => row.stress_amplitude = v,
            Self::StrainAmplitude => row.strain_amplitude = v,
            Self::ComplexModulus => row.complex_modulus = v,
            Self::StorageModulus => row.storage_modulus = v,
            Self::Phase => row.phase = v,
            Self::LossFactor => row.loss_factor = v,
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Self::Frequency => " Hz",
            Self::StressAmplitude | Self::ComplexModulus | Self::StorageModulus => " Pa",
            Self::Phase => " deg",
            Self::StrainAmplitude | Self::LossFactor => "",
        }
    }

    /// The column of a configuration field name (see [`DmaColumn::name`]).
    pub fn from_name(name: &str) -> Option<DmaColumn> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// All columns, in table order.
    pub const ALL: [DmaColumn; 7] = [
        Self::Frequency,
        Self::StressAmplitude,
        Self::StrainAmplitude,
        Self::ComplexModulus,
        Self::StorageModulus,
        Self::Phase,
        Self::LossFactor,
    ];
}

impl fmt::Display for DmaColumn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A relation between columns that a consistent row satisfies. Each is checked on the
/// column named by [`DmaRelation::checked_column`], whose value is implied by the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DmaRelation {
    /// `complex_modulus = stress_amplitude / strain_amplitude`.
    ComplexModulusFromAmplitudes,
    /// `storage_modulus = complex_modulus * cos(phase)`.
    StorageModulusFromPhase,
    /// `loss_factor = tan(phase)`.
    LossFactorFromPhase,
    /// `storage_modulus = complex_modulus / sqrt(1 + loss_factor^2)` (`cos(atan eta)`):
    /// whether `E'` and `eta` imply the same phase.
    // NB: compared on E', not on the phase: acos(E'/E*) is ill-conditioned for small
    // phases (a 0.05 % rounding of E' moves an 8 degree phase by ~5 %).
    StorageModulusFromLossFactor,
}

impl DmaRelation {
    /// All relations, in the order they are checked.
    pub const ALL: [DmaRelation; 4] = [
        Self::ComplexModulusFromAmplitudes,
        Self::StorageModulusFromPhase,
        Self::LossFactorFromPhase,
        Self::StorageModulusFromLossFactor,
    ];

    /// The columns the relation involves; the checked column first.
    pub fn columns(self) -> &'static [DmaColumn] {
        use DmaColumn::*;
        match self {
            Self::ComplexModulusFromAmplitudes => {
                &[ComplexModulus, StressAmplitude, StrainAmplitude]
            }
            Self::StorageModulusFromPhase => &[StorageModulus, ComplexModulus, Phase],
            Self::LossFactorFromPhase => &[LossFactor, Phase],
            Self::StorageModulusFromLossFactor => &[StorageModulus, ComplexModulus, LossFactor],
        }
    }

    /// The column whose table value is compared with the value the others imply.
    pub fn checked_column(self) -> DmaColumn {
        self.columns()[0]
    }

    /// The relation as a formula.
    pub fn formula(self) -> &'static str {
        match self {
            Self::ComplexModulusFromAmplitudes => {
                "complex_modulus = stress_amplitude / strain_amplitude"
            }
            Self::StorageModulusFromPhase => "storage_modulus = complex_modulus * cos(phase)",
            Self::LossFactorFromPhase => "loss_factor = tan(phase)",
            Self::StorageModulusFromLossFactor => {
                "storage_modulus = complex_modulus / sqrt(1 + loss_factor^2)"
            }
        }
    }

    /// The right-hand side of [`DmaRelation::formula`]: what implies the checked column.
    pub fn implied_by(self) -> &'static str {
        self.formula().split_once(" = ").map_or("", |(_, rhs)| rhs)
    }

    /// The checked column's value implied by the relation's other columns.
    fn implied(self, row: &DmaRow) -> f64 {
        let delta = row.phase.to_radians();
        match self {
            Self::ComplexModulusFromAmplitudes => row.stress_amplitude / row.strain_amplitude,
            Self::StorageModulusFromPhase => row.complex_modulus * delta.cos(),
            Self::LossFactorFromPhase => delta.tan(),
            Self::StorageModulusFromLossFactor => row.complex_modulus / row.loss_factor.hypot(1.0),
        }
    }
}

impl fmt::Display for DmaRelation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.formula())
    }
}

/// What is wrong in a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DmaIssueKind {
    /// A value is out of its physical range (see [`check_dma_rows`]); relations using
    /// it are not checked.
    InvalidValue,
    /// The table value of the relation's checked column differs from the value the
    /// other columns imply by more than the tolerance.
    Disagreement {
        /// The relation that fails.
        relation: DmaRelation,
        /// The value the other columns imply, in the checked column's unit.
        implied_value: f64,
        /// `|table - implied| / max(|table|, |implied|)`.
        relative_difference: f64,
    },
}

/// One problem found in a DMA table.
#[derive(Debug, Clone, PartialEq)]
pub struct DmaIssue {
    /// 0-based index of the row, in the order given.
    pub row: usize,
    /// The row's frequency (Hz) as given.
    pub frequency: f64,
    /// The columns involved (for a disagreement: the relation's, checked column first).
    pub columns: Vec<DmaColumn>,
    /// The column whose value is reported.
    pub column: DmaColumn,
    /// That column's value in the table.
    pub table_value: f64,
    /// Invalid value, or disagreement with the implied value.
    pub kind: DmaIssueKind,
}

/// Per row: the phase as given and as implied by the other columns, and which
/// columns the check blames.
#[derive(Debug, Clone, PartialEq)]
pub struct DmaRowSummary {
    /// 0-based index of the row, in the order given.
    pub row: usize,
    /// The row's frequency (Hz).
    pub frequency: f64,
    /// The phase column (degrees).
    pub phase: f64,
    /// `acos(storage_modulus / complex_modulus)` in degrees; `None` when the ratio is
    /// not in `[0, 1]` or a modulus is invalid.
    pub phase_from_moduli: Option<f64>,
    /// `atan(loss_factor)` in degrees; `None` when the loss factor is invalid.
    pub phase_from_loss_factor: Option<f64>,
    /// Relations that fail in this row.
    pub failing: Vec<DmaRelation>,
    /// The likely culprits: the columns that, replaced alone by a value one relation
    /// implies, make every relation hold (with invalid values, those columns). More
    /// than one when the relations cannot tell them apart (stress and strain amplitude
    /// always; phase and loss factor at small phases, where `cos` is insensitive).
    /// Empty when the row is consistent or no single column explains it.
    pub suspects: Vec<DmaColumn>,
    /// A human-readable one-line summary (rows numbered from 1).
    pub message: String,
    /// What disagrees, without the row's label or numbers (for example "the phase
    /// column agrees with neither storage_modulus nor loss_factor, which agree with each
    /// other"): the one wording of the warning and of the strict error. Empty when consistent.
    pub diagnosis: String,
    /// Whether a value of the row is out of range.
    pub has_invalid_value: bool,
}

impl DmaRowSummary {
    /// Whether the row disagrees only in a way that one of the `known` columns explains
    /// (a column marked as known to be inconsistent): some `known` column is a suspect
    /// and no value is out of range.
    pub fn explained_by(&self, known: &[DmaColumn]) -> bool {
        !self.has_invalid_value && self.suspects.iter().any(|c| known.contains(c))
    }

    /// The column to blame in a message: the first suspect, if any.
    pub fn blamed_column(&self) -> Option<DmaColumn> {
        self.suspects.first().copied()
    }

    /// The diagnosis with the row's phases: what strict mode reports for the row.
    pub fn detail(&self) -> String {
        let show = |p: Option<f64>| p.map_or("undefined".to_string(), |p| format!("{p:.3} deg"));
        format!(
            "{}: phase {} deg in the table, {} from storage/complex modulus, {} from loss factor (docs/model.md 7)",
            self.diagnosis,
            self.phase,
            show(self.phase_from_moduli),
            show(self.phase_from_loss_factor)
        )
    }
}

/// Result of [`check_dma_rows`].
#[derive(Debug, Clone, PartialEq)]
pub struct DmaCheck {
    /// The relative tolerance used.
    pub tolerance: f64,
    /// Every problem found, by row then relation.
    pub issues: Vec<DmaIssue>,
    /// One summary per row, in the order given.
    pub rows: Vec<DmaRowSummary>,
}

impl DmaCheck {
    /// Whether no issue was found.
    pub fn is_consistent(&self) -> bool {
        self.issues.is_empty()
    }

    /// The rows that disagree and that none of the `known` columns explains (see
    /// [`DmaRowSummary::explained_by`]).
    pub fn unexplained(&self, known: &[DmaColumn]) -> Vec<&DmaRowSummary> {
        self.rows
            .iter()
            .filter(|r| !r.diagnosis.is_empty() && !r.explained_by(known))
            .collect()
    }

    /// One line for the user about the rows that disagree and are not explained by the
    /// `known` columns, rows of the same diagnosis grouped; `None` when there is none.
    ///
    /// ```
    /// use cdpr_wfw::cable::dma::{check_dma_rows, DmaColumn, DmaRow};
    /// let row = DmaRow { frequency: 1.0, stress_amplitude: 53.54e6,
    ///     strain_amplitude: 5.2031e-4, complex_modulus: 102.9e9,
    ///     storage_modulus: 75.5e9, phase: 7.03, loss_factor: 0.93 };
    /// let check = check_dma_rows(&[row], 0.02).unwrap();
    /// let line = check.warning_line(&[]).unwrap();
    /// assert!(line.starts_with("cable.dma row 1 (1 Hz): the phase column"));
    /// assert_eq!(check.warning_line(&[DmaColumn::Phase]), None);
    /// ```
    pub fn warning_line(&self, known: &[DmaColumn]) -> Option<String> {
        let rows = self.unexplained(known);
        if rows.is_empty() {
            return None;
        }
        // Groups in the order of their first row.
        let mut groups: Vec<(&str, Vec<&DmaRowSummary>)> = Vec::new();
        for r in rows {
            match groups.iter_mut().find(|(d, _)| *d == r.diagnosis) {
                Some((_, g)) => g.push(r),
                None => groups.push((&r.diagnosis, vec![r])),
            }
        }
        let parts: Vec<String> = groups
            .iter()
            .map(|(diagnosis, g)| {
                let numbers: Vec<String> = g.iter().map(|r| (r.row + 1).to_string()).collect();
                let hz: Vec<String> = g.iter().map(|r| r.frequency.to_string()).collect();
                let s = if g.len() == 1 { "" } else { "s" };
                format!(
                    "row{s} {} ({} Hz): {diagnosis}",
                    numbers.join(", "),
                    hz.join(", ")
                )
            })
            .collect();
        let marks: Vec<&str> = {
            let mut m: Vec<&str> = groups
                .iter()
                .filter_map(|(_, g)| g[0].blamed_column().map(DmaColumn::name))
                .collect();
            m.dedup();
            m
        };
        let hint = match marks.as_slice() {
            [one] => format!(
                " (docs/model.md 7); if this is known, say so with cable.dma_known_inconsistent = \"{one}\""
            ),
            _ => " (docs/model.md 7)".to_string(),
        };
        Some(format!("cable.dma {}{hint}", parts.join("; ")))
    }
}

/// Errors of the DMA table.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DmaError {
    /// The table has no row.
    #[error("the DMA table has no row")]
    Empty,
    /// A row's frequency is not finite and positive.
    #[error("DMA row {} has frequency {value} Hz: it must be finite and positive", row + 1)]
    InvalidFrequency {
        /// 0-based row index.
        row: usize,
        /// The frequency given (Hz).
        value: f64,
    },
    /// Two rows share a frequency.
    #[error("DMA rows {} and {} have the same frequency {frequency} Hz", first + 1, second + 1)]
    DuplicateFrequency {
        /// 0-based index of the first row.
        first: usize,
        /// 0-based index of the second row.
        second: usize,
        /// The shared frequency (Hz).
        frequency: f64,
    },
    /// A row's storage modulus cannot be interpolated.
    #[error("DMA row {} has storage modulus {value} Pa: it must be finite and positive", row + 1)]
    InvalidStorageModulus {
        /// 0-based row index.
        row: usize,
        /// The value given (Pa).
        value: f64,
    },
    /// The requested frequency is not finite and positive.
    #[error("requested frequency {0} Hz must be finite and positive")]
    InvalidRequestedFrequency(f64),
    /// The check's tolerance is not finite and positive.
    #[error("DMA check tolerance {0} must be finite and positive")]
    InvalidTolerance(f64),
}

fn relative_difference(table: f64, implied: f64) -> f64 {
    let scale = table.abs().max(implied.abs());
    if scale == 0.0 {
        0.0
    } else {
        (table - implied).abs() / scale
    }
}

/// Whether a column's value is in range: frequency, amplitudes and moduli finite and
/// positive, phase in `[0, 90)` degrees, loss factor finite and non-negative.
fn valid(column: DmaColumn, v: f64) -> bool {
    v.is_finite()
        && match column {
            DmaColumn::Phase => (0.0..90.0).contains(&v),
            DmaColumn::LossFactor => v >= 0.0,
            _ => v > 0.0,
        }
}

/// Whether every relation holds in `row` within `tolerance`.
fn all_hold(row: &DmaRow, tolerance: f64) -> bool {
    DmaRelation::ALL
        .into_iter()
        .all(|r| relative_difference(r.checked_column().value(row), r.implied(row)) <= tolerance)
}

/// Values of `column` that make one of the relations involving it hold exactly, the
/// other columns being kept.
fn candidates(row: &DmaRow, column: DmaColumn) -> Vec<f64> {
    let delta = row.phase.to_radians();
    let ratio = row.storage_modulus / row.complex_modulus;
    let values = match column {
        DmaColumn::Frequency => vec![],
        DmaColumn::StressAmplitude => vec![row.complex_modulus * row.strain_amplitude],
        DmaColumn::StrainAmplitude => vec![row.stress_amplitude / row.complex_modulus],
        DmaColumn::ComplexModulus => vec![
            row.stress_amplitude / row.strain_amplitude,
            row.storage_modulus / delta.cos(),
            row.storage_modulus * row.loss_factor.hypot(1.0),
        ],
        DmaColumn::StorageModulus => vec![
            row.complex_modulus * delta.cos(),
            row.complex_modulus / row.loss_factor.hypot(1.0),
        ],
        DmaColumn::Phase => vec![
            ratio.acos().to_degrees(),
            row.loss_factor.atan().to_degrees(),
        ],
        DmaColumn::LossFactor => vec![delta.tan(), (1.0 / (ratio * ratio) - 1.0).sqrt()],
    };
    values.into_iter().filter(|v| valid(column, *v)).collect()
}

/// Whether replacing `column` alone, by a value some relation implies, makes the whole
/// row consistent.
fn repairs(row: &DmaRow, column: DmaColumn, tolerance: f64) -> bool {
    candidates(row, column).into_iter().any(|v| {
        let mut fixed = *row;
        column.set(&mut fixed, v);
        all_hold(&fixed, tolerance)
    })
}

/// Checks every row of a DMA table against the relations of [`DmaRelation`] with a
/// relative tolerance (`|table - implied| / max(|table|, |implied|) <= tolerance`;
/// [`DEFAULT_DMA_TOLERANCE`] is 2 %), and reports per row the phases implied by
/// `E'/E*` and by `eta`. Values out of range (see [`DmaIssueKind::InvalidValue`]) are
/// reported and the relations using them skipped.
pub fn check_dma_rows(rows: &[DmaRow], tolerance: f64) -> Result<DmaCheck, DmaError> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(DmaError::InvalidTolerance(tolerance));
    }
    let mut issues = Vec::new();
    let mut summaries = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let label = format!("row {} ({} Hz)", i + 1, row.frequency);
        let first_issue = issues.len();
        let invalid: Vec<DmaColumn> = DmaColumn::ALL
            .into_iter()
            .filter(|c| !valid(*c, c.value(row)))
            .collect();
        for &c in &invalid {
            issues.push(DmaIssue {
                row: i,
                frequency: row.frequency,
                columns: vec![c],
                column: c,
                table_value: c.value(row),
                kind: DmaIssueKind::InvalidValue,
            });
        }
        let mut failing = Vec::new();
        for relation in DmaRelation::ALL {
            if relation.columns().iter().any(|c| invalid.contains(c)) {
                continue;
            }
            let column = relation.checked_column();
            let table_value = column.value(row);
            let implied_value = relation.implied(row);
            let rel = relative_difference(table_value, implied_value);
            // NB: a NaN (from an overflow) fails too.
            if rel.is_nan() || rel > tolerance {
                failing.push(relation);
                issues.push(DmaIssue {
                    row: i,
                    frequency: row.frequency,
                    columns: relation.columns().to_vec(),
                    column,
                    table_value,
                    kind: DmaIssueKind::Disagreement {
                        relation,
                        implied_value,
                        relative_difference: rel,
                    },
                });
            }
        }
        let suspects: Vec<DmaColumn> = if !invalid.is_empty() {
            invalid.clone()
        } else if failing.is_empty() {
            Vec::new()
        } else {
            DmaColumn::ALL
                .into_iter()
                .filter(|&c| repairs(row, c, tolerance))
                .collect()
        };
        let ok = |c: DmaColumn| !invalid.contains(&c);
        let phase_from_moduli = (ok(DmaColumn::StorageModulus) && ok(DmaColumn::ComplexModulus))
            .then(|| row.storage_modulus / row.complex_modulus)
            .filter(|r| (0.0..=1.0).contains(r))
            .map(|r| r.acos().to_degrees());
        let phase_from_loss_factor =
            ok(DmaColumn::LossFactor).then(|| row.loss_factor.atan().to_degrees());
        let show = |p: Option<f64>| p.map_or("undefined".to_string(), |p| format!("{p:.3} deg"));
        let implied = format!(
            "phase {} deg in the table, {} from storage/complex modulus, {} from loss factor",
            row.phase,
            show(phase_from_moduli),
            show(phase_from_loss_factor)
        );
        let checked = |r: DmaRelation| !r.columns().iter().any(|c| invalid.contains(c));
        let phase_alone = failing.contains(&DmaRelation::StorageModulusFromPhase)
            && failing.contains(&DmaRelation::LossFactorFromPhase)
            && checked(DmaRelation::StorageModulusFromLossFactor)
            && !failing.contains(&DmaRelation::StorageModulusFromLossFactor);
        let diagnosis = if issues.len() == first_issue {
            String::new()
        } else if !invalid.is_empty() {
            let parts: Vec<String> = invalid
                .iter()
                .map(|c| format!("{c} = {}{} is out of range", c.value(row), c.unit()))
                .collect();
            parts.join(", ")
        } else if phase_alone && suspects.first() == Some(&DmaColumn::Phase) {
            "the phase column agrees with neither storage_modulus nor loss_factor, which \
             agree with each other"
                .to_string()
        } else {
            let failed: Vec<&str> = failing.iter().map(|r| r.formula()).collect();
            let names: Vec<&str> = suspects.iter().map(|c| c.name()).collect();
            match names.as_slice() {
                [] => format!("fails {}; no single column explains it", failed.join(", ")),
                [one] => format!("the {one} column disagrees ({})", failed.join(", ")),
                many => format!(
                    "one of the columns {} disagrees ({})",
                    many.join(", "),
                    failed.join(", ")
                ),
            }
        };
        let message = if issues.len() == first_issue {
            format!("{label}: consistent ({implied})")
        } else {
            let names: Vec<&str> = suspects.iter().map(|c| c.name()).collect();
            let failed: Vec<&str> = failing.iter().map(|r| r.formula()).collect();
            let mut m = format!("{label}: ");
            if !failed.is_empty() {
                m += &format!("fails {}; ", failed.join(", "));
            }
            if phase_alone {
                m += "storage_modulus and loss_factor agree with each other, phase agrees \
                      with neither; ";
            }
            if names.is_empty() {
                m += "no single column explains it; ";
            } else {
                m += &format!("suspect column(s): {}; ", names.join(", "));
            }
            m + &implied
        };
        summaries.push(DmaRowSummary {
            row: i,
            frequency: row.frequency,
            phase: row.phase,
            phase_from_moduli,
            phase_from_loss_factor,
            failing,
            suspects,
            message,
            diagnosis,
            has_invalid_value: !invalid.is_empty(),
        });
    }
    Ok(DmaCheck {
        tolerance,
        issues,
        rows: summaries,
    })
}

/// Which end of the table a requested frequency lies beyond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExtrapolationSide {
    /// Below the lowest table frequency.
    Below,
    /// Above the highest table frequency.
    Above,
}

/// A requested frequency outside the table: the end value was used (clamped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extrapolation {
    /// Which end.
    pub side: ExtrapolationSide,
    /// The frequency requested (Hz).
    pub requested_frequency: f64,
    /// The table frequency whose value was used (Hz).
    pub table_frequency: f64,
    /// Distance outside the table in decades, `|log10(requested / table_frequency)|`.
    pub decades: f64,
}

impl fmt::Display for Extrapolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = match self.side {
            ExtrapolationSide::Below => "below the lowest",
            ExtrapolationSide::Above => "above the highest",
        };
        write!(
            f,
            "frequency {} Hz is {} DMA table frequency {} Hz by {:.3} decade(s) (factor {:.4}); \
             using the storage modulus at {} Hz",
            self.requested_frequency,
            side,
            self.table_frequency,
            self.decades,
            10f64.powf(self.decades),
            self.table_frequency
        )
    }
}

/// A storage modulus read from the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StorageModulus {
    /// Storage modulus `E'` (Pa).
    pub value: f64,
    /// `Some` when the frequency was outside the table and the end value was used; the
    /// caller should warn.
    pub extrapolation: Option<Extrapolation>,
}

/// A DMA table sorted by frequency, for reading the storage modulus.
#[derive(Debug, Clone, PartialEq)]
pub struct DmaTable {
    rows: Vec<DmaRow>,
}

impl DmaTable {
    /// Sorts the rows by frequency. Errors: no row, a frequency not finite and positive,
    /// two equal frequencies, a storage modulus not finite and positive. The other
    /// columns are not checked here: see [`check_dma_rows`].
    pub fn new(rows: &[DmaRow]) -> Result<Self, DmaError> {
        if rows.is_empty() {
            return Err(DmaError::Empty);
        }
        for (row, r) in rows.iter().enumerate() {
            if !(r.frequency.is_finite() && r.frequency > 0.0) {
                return Err(DmaError::InvalidFrequency {
                    row,
                    value: r.frequency,
                });
            }
            if !(r.storage_modulus.is_finite() && r.storage_modulus > 0.0) {
                return Err(DmaError::InvalidStorageModulus {
                    row,
                    value: r.storage_modulus,
                });
            }
        }
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by(|&a, &b| rows[a].frequency.total_cmp(&rows[b].frequency));
        for w in order.windows(2) {
            if rows[w[0]].frequency == rows[w[1]].frequency {
                return Err(DmaError::DuplicateFrequency {
                    first: w[0].min(w[1]),
                    second: w[0].max(w[1]),
                    frequency: rows[w[0]].frequency,
                });
            }
        }
        Ok(Self {
            rows: order.into_iter().map(|i| rows[i]).collect(),
        })
    }

    /// The rows, sorted by frequency.
    pub fn rows(&self) -> &[DmaRow] {
        &self.rows
    }

    /// Storage modulus at `frequency` (Hz): a table value at a table frequency, linear
    /// interpolation in `log10(frequency)` between rows, the end value (flagged) outside.
    pub fn storage_modulus_at(&self, frequency: f64) -> Result<StorageModulus, DmaError> {
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(DmaError::InvalidRequestedFrequency(frequency));
        }
        let (first, last) = (self.rows[0], self.rows[self.rows.len() - 1]);
        let clamp = |side, end: DmaRow| StorageModulus {
            value: end.storage_modulus,
            extrapolation: Some(Extrapolation {
                side,
                requested_frequency: frequency,
                table_frequency: end.frequency,
                decades: (frequency / end.frequency).log10().abs(),
            }),
        };
        if frequency < first.frequency {
            return Ok(clamp(ExtrapolationSide::Below, first));
        }
        if frequency > last.frequency {
            return Ok(clamp(ExtrapolationSide::Above, last));
        }
        // First row whose frequency is >= the requested one; exists since f <= last.
        let hi = self.rows.partition_point(|r| r.frequency < frequency);
        let upper = self.rows[hi];
        let value = if upper.frequency == frequency || hi == 0 {
            // NB: exact table value, not an interpolation that rounds.
            upper.storage_modulus
        } else {
            let lower = self.rows[hi - 1];
            // NB: log10 of the ratio, one rounding each, rather than a difference of logs.
            let w =
                (frequency / lower.frequency).log10() / (upper.frequency / lower.frequency).log10();
            lower.storage_modulus + w * (upper.storage_modulus - lower.storage_modulus)
        };
        Ok(StorageModulus {
            value,
            extrapolation: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::value::{Error as DeError, MapDeserializer};

    /// The paper's Table 2, converted to SI (MPa, GPa -> Pa).
    fn table2() -> Vec<DmaRow> {
        let raw = [
            (0.1, 53.155, 5.6877e-4, 93.5, 92.6, 34.7, 0.14),
            (1.0, 53.54, 5.2031e-4, 102.9, 75.5, 7.03, 0.93),
            (2.0, 53.474, 5.2052e-4, 102.7, 75.4, 7.03, 0.93),
            (5.0, 53.442, 4.9898e-4, 107.1, 78.2, 16.4, 0.94),
        ];
        raw.iter()
            .map(|&(f, s, e, c, st, p, eta)| DmaRow {
                frequency: f,
                stress_amplitude: s * 1e6,
                strain_amplitude: e,
                complex_modulus: c * 1e9,
                storage_modulus: st * 1e9,
                phase: p,
                loss_factor: eta,
            })
            .collect()
    }

    /// A consistent row from `E*` (Pa), `delta` (deg) and the strain amplitude.
    fn consistent(frequency: f64, complex: f64, delta: f64, strain: f64) -> DmaRow {
        let d = delta.to_radians();
        DmaRow {
            frequency,
            stress_amplitude: complex * strain,
            strain_amplitude: strain,
            complex_modulus: complex,
            storage_modulus: complex * d.cos(),
            phase: delta,
            loss_factor: d.tan(),
        }
    }

    fn consistent_table() -> Vec<DmaRow> {
        vec![
            consistent(0.1, 95e9, 8.0, 5.6e-4),
            consistent(1.0, 100e9, 20.0, 5.2e-4),
            consistent(2.0, 102e9, 35.0, 5.2e-4),
            consistent(5.0, 107e9, 43.0, 5.0e-4),
        ]
    }

    #[test]
    fn a_consistent_table_passes() {
        let check = check_dma_rows(&consistent_table(), DEFAULT_DMA_TOLERANCE).unwrap();
        assert!(check.is_consistent(), "{:?}", check.issues);
        for (s, delta) in check.rows.iter().zip([8.0, 20.0, 35.0, 43.0]) {
            assert!((s.phase_from_moduli.unwrap() - delta).abs() < 1e-9);
            assert!((s.phase_from_loss_factor.unwrap() - delta).abs() < 1e-9);
            assert!(s.suspects.is_empty() && s.failing.is_empty());
        }
        // Just inside the tolerance still passes.
        let mut rows = consistent_table();
        rows[1].storage_modulus *= 1.0 + 0.9 * DEFAULT_DMA_TOLERANCE;
        assert!(check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE)
            .unwrap()
            .is_consistent());
    }

    #[test]
    fn each_perturbed_column_is_named() {
        use DmaColumn::*;
        for column in [
            StressAmplitude,
            StrainAmplitude,
            ComplexModulus,
            StorageModulus,
            Phase,
            LossFactor,
        ] {
            for (row, factor) in [(0, 1.05), (3, 0.95)] {
                let mut rows = consistent_table();
                let v = column.value(&rows[row]);
                column.set(&mut rows[row], v * factor);
                let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
                let issues: Vec<_> = check.issues.iter().collect();
                assert!(
                    !issues.is_empty(),
                    "{column} perturbed in row {row}: no issue"
                );
                for issue in &issues {
                    assert_eq!(issue.row, row);
                    assert_eq!(issue.frequency, rows[row].frequency);
                    assert!(issue.columns.contains(&column), "{column}: {issue:?}");
                }
                let suspects = &check.rows[row].suspects;
                assert!(
                    suspects.contains(&column),
                    "{column}: suspects {suspects:?}"
                );
                // Stress and strain amplitude cannot be told apart; at 8 degrees
                // (row 0) neither can phase and loss factor, since cos barely moves.
                let expected = match (column, row) {
                    (StressAmplitude | StrainAmplitude, _) => {
                        vec![StressAmplitude, StrainAmplitude]
                    }
                    (Phase | LossFactor, 0) => vec![Phase, LossFactor],
                    (c, _) => vec![c],
                };
                assert_eq!(suspects, &expected, "{column} in row {row}");
                for other in (0..4).filter(|&r| r != row) {
                    assert!(check.rows[other].suspects.is_empty());
                }
            }
        }
    }

    #[test]
    fn paper_table_2_fails_on_the_phase_column() {
        let rows = table2();
        let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
        assert!(!check.is_consistent());
        // Every row: E* = sigma/epsilon and E' ~ E*/sqrt(1+eta^2) hold; both relations
        // through the phase column fail, so the phase column alone is blamed.
        for (i, s) in check.rows.iter().enumerate() {
            assert_eq!(
                s.failing,
                vec![
                    DmaRelation::StorageModulusFromPhase,
                    DmaRelation::LossFactorFromPhase
                ],
                "row {i}"
            );
            assert_eq!(s.suspects, vec![DmaColumn::Phase], "row {i}");
            assert!(
                s.message.contains("suspect column(s): phase;"),
                "{}",
                s.message
            );
        }
        assert_eq!(check.issues.len(), 8);
        // Implied phases (degrees) from E'/E* and from eta, to 1e-3 degree.
        let from_moduli = [7.956, 42.801, 42.762, 43.100];
        let from_eta = [7.970, 42.923, 42.923, 43.229];
        for (s, (m, e)) in check.rows.iter().zip(from_moduli.iter().zip(&from_eta)) {
            assert!((s.phase_from_moduli.unwrap() - m).abs() < 1e-3, "{s:?}");
            assert!(
                (s.phase_from_loss_factor.unwrap() - e).abs() < 1e-3,
                "{s:?}"
            );
        }
        // The implied values: E* cos(phase) in GPa and tan(phase).
        let storage_implied = [76.870, 102.126, 101.928, 102.743];
        let eta_implied = [0.6924, 0.1233, 0.1233, 0.2943];
        for issue in &check.issues {
            let DmaIssueKind::Disagreement {
                relation,
                implied_value,
                ..
            } = issue.kind
            else {
                panic!("unexpected {issue:?}");
            };
            match relation {
                DmaRelation::StorageModulusFromPhase => {
                    assert_eq!(issue.column, DmaColumn::StorageModulus);
                    assert!((implied_value / 1e9 - storage_implied[issue.row]).abs() < 1e-3);
                }
                DmaRelation::LossFactorFromPhase => {
                    assert_eq!(issue.column, DmaColumn::LossFactor);
                    assert!((implied_value - eta_implied[issue.row]).abs() < 1e-4);
                }
                r => panic!("unexpected failing relation {r:?}"),
            }
            assert!(issue.columns.contains(&DmaColumn::Phase));
        }
        // A tolerance loose enough to accept the tabulated rounding of E* and E' still
        // rejects the phase column.
        let loose = check_dma_rows(&rows, 0.1).unwrap();
        assert!(loose
            .rows
            .iter()
            .all(|s| s.suspects == vec![DmaColumn::Phase]));
    }

    /// The mark of a known-inconsistent column explains exactly the rows that column
    /// alone repairs; the one-line warning lists the others.
    #[test]
    fn known_column_explains_only_the_rows_it_repairs() {
        let mut rows = table2();
        let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
        assert_eq!(check.unexplained(&[]).len(), 4);
        assert!(check.unexplained(&[DmaColumn::Phase]).is_empty());
        assert_eq!(check.warning_line(&[DmaColumn::Phase]), None);
        assert_eq!(check.unexplained(&[DmaColumn::LossFactor]).len(), 4);
        let line = check.warning_line(&[]).unwrap();
        assert!(
            line.starts_with(
                "cable.dma rows 1, 2, 3, 4 (0.1, 1, 2, 5 Hz): the phase column agrees with neither"
            ),
            "{line}"
        );
        assert_eq!(line.lines().count(), 1);
        // Row 2 also gets a wrong stress amplitude: phase alone no longer repairs it.
        rows[1].stress_amplitude *= 1.2;
        let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
        let left: Vec<usize> = check
            .unexplained(&[DmaColumn::Phase])
            .iter()
            .map(|r| r.row)
            .collect();
        assert_eq!(left, vec![1]);
        let line = check.warning_line(&[DmaColumn::Phase]).unwrap();
        assert!(line.starts_with("cable.dma row 2 (1 Hz): "), "{line}");
        // A consistent table has nothing to say.
        let ok = check_dma_rows(&consistent_table(), DEFAULT_DMA_TOLERANCE).unwrap();
        assert_eq!(ok.warning_line(&[]), None);
        assert!(ok.rows.iter().all(|r| r.diagnosis.is_empty()));
    }

    #[test]
    fn invalid_values_are_reported_not_checked() {
        let mut rows = consistent_table();
        rows[2].phase = 95.0;
        rows[1].strain_amplitude = f64::NAN;
        let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
        let kinds: Vec<_> = check
            .issues
            .iter()
            .map(|i| (i.row, i.column, i.kind))
            .collect();
        assert_eq!(
            kinds,
            vec![
                (1, DmaColumn::StrainAmplitude, DmaIssueKind::InvalidValue),
                (2, DmaColumn::Phase, DmaIssueKind::InvalidValue)
            ]
        );
        assert_eq!(check.rows[2].suspects, vec![DmaColumn::Phase]);
        assert!(check_dma_rows(&rows, 0.0).is_err());
        assert!(check_dma_rows(&rows, f64::NAN).is_err());
        // E' > E*: no phase from the moduli.
        let mut rows = consistent_table();
        rows[0].storage_modulus = 1.1 * rows[0].complex_modulus;
        let check = check_dma_rows(&rows, DEFAULT_DMA_TOLERANCE).unwrap();
        assert_eq!(check.rows[0].phase_from_moduli, None);
        assert!(check.rows[0].message.contains("undefined"));
    }

    #[test]
    fn interpolation_in_log_frequency() {
        // Out of order on purpose: the table sorts.
        let mut rows = table2();
        rows.swap(0, 2);
        let table = DmaTable::new(&rows).unwrap();
        let freqs: Vec<f64> = table.rows().iter().map(|r| r.frequency).collect();
        assert_eq!(freqs, vec![0.1, 1.0, 2.0, 5.0]);
        for (f, e) in [(0.1, 92.6e9), (1.0, 75.5e9), (2.0, 75.4e9), (5.0, 78.2e9)] {
            let s = table.storage_modulus_at(f).unwrap();
            assert_eq!(s.value, e);
            assert_eq!(s.extrapolation, None);
        }
        // Hand-computed: at 1.5 Hz, w = log10(1.5)/log10(2) = 0.5849625;
        // E' = 75.5 - 0.1 w = 75.44150375 GPa.
        let s = table.storage_modulus_at(1.5).unwrap();
        assert!((s.value - 75.441_503_75e9).abs() < 1e3, "{}", s.value);
        assert_eq!(s.extrapolation, None);
        // At sqrt(0.1 * 1) Hz, halfway in log: (92.6 + 75.5) / 2 = 84.05 GPa.
        let s = table.storage_modulus_at(0.1f64.sqrt()).unwrap();
        assert!((s.value - 84.05e9).abs() < 1e3, "{}", s.value);
        // At 3 Hz: w = log10(1.5)/log10(2.5) = 0.4425070; 75.4 + 2.8 w = 76.6390196 GPa.
        let s = table.storage_modulus_at(3.0).unwrap();
        assert!((s.value - 76.639_019_6e9).abs() < 1e3, "{}", s.value);
    }

    #[test]
    fn outside_the_table_clamps_and_warns() {
        let table = DmaTable::new(&table2()).unwrap();
        let s = table.storage_modulus_at(0.01).unwrap();
        assert_eq!(s.value, 92.6e9);
        let x = s.extrapolation.unwrap();
        assert_eq!(x.side, ExtrapolationSide::Below);
        assert_eq!(x.table_frequency, 0.1);
        assert!((x.decades - 1.0).abs() < 1e-12);
        assert!(x.to_string().contains("below the lowest"), "{x}");
        let s = table.storage_modulus_at(50.0).unwrap();
        assert_eq!(s.value, 78.2e9);
        let x = s.extrapolation.unwrap();
        assert_eq!(x.side, ExtrapolationSide::Above);
        assert!((x.decades - 1.0).abs() < 1e-12);
        // A single-row table is constant, flagged away from its frequency.
        let one = DmaTable::new(&table2()[1..2]).unwrap();
        assert_eq!(one.storage_modulus_at(1.0).unwrap().extrapolation, None);
        assert!(one.storage_modulus_at(1.1).unwrap().extrapolation.is_some());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(table.storage_modulus_at(bad).is_err());
        }
    }

    #[test]
    fn table_construction_errors() {
        assert_eq!(DmaTable::new(&[]), Err(DmaError::Empty));
        let mut rows = table2();
        rows[3].frequency = 1.0;
        assert_eq!(
            DmaTable::new(&rows),
            Err(DmaError::DuplicateFrequency {
                first: 1,
                second: 3,
                frequency: 1.0
            })
        );
        for bad in [0.0, -2.0, f64::NAN] {
            let mut rows = table2();
            rows[2].frequency = bad;
            assert!(matches!(
                DmaTable::new(&rows),
                Err(DmaError::InvalidFrequency { row: 2, .. })
            ));
        }
        let mut rows = table2();
        rows[0].storage_modulus = f64::INFINITY;
        assert!(matches!(
            DmaTable::new(&rows),
            Err(DmaError::InvalidStorageModulus { row: 0, .. })
        ));
    }

    #[test]
    fn rows_deserialize_with_exact_field_names_only() {
        let fields = [
            "frequency",
            "stress_amplitude",
            "strain_amplitude",
            "complex_modulus",
            "storage_modulus",
            "phase",
            "loss_factor",
        ];
        let values = [1.0, 53.54e6, 5.2031e-4, 102.9e9, 75.5e9, 7.03, 0.93];
        let parse = |pairs: Vec<(&'static str, f64)>| {
            DmaRow::deserialize(MapDeserializer::<_, DeError>::new(pairs.into_iter()))
        };
        let row = parse(fields.into_iter().zip(values).collect()).unwrap();
        assert_eq!(row, table2()[1]);
        let names: Vec<&str> = DmaColumn::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names, fields);
        let mut extra: Vec<(&'static str, f64)> = fields.into_iter().zip(values).collect();
        extra.push(("damping", 0.9));
        assert!(parse(extra).is_err());
        let missing: Vec<(&'static str, f64)> = fields.into_iter().zip(values).skip(1).collect();
        assert!(parse(missing).is_err());
    }
}
