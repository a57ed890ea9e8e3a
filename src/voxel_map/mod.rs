//! The voxel map: the CSV `analyze` writes, one row per grid point in grid order, and
//! everything that reads it back. This module owns its column list ([`schema`]), the
//! writer ([`mod@write`]), the checked reader shared by `compare`, `plot` and `export`
//! ([`Error::Data`](crate::Error::Data) for what it refuses), the lattice a map's positions lie on
//! ([`VoxelMap`]) and the point status of its `status` column.
//!
//! Columns: `x,y,z,feasible,status,max_tension,worst_case,t1..tN,min_tension,
//! failed_case,cause,detail`. With the cable columns (an elastic tension model)
//! `l1..lN` (commanded lengths, m), `dl1..dlN` (elongations, m), `k1..kN` (axial
//! stiffness, N/m) under the worst case's tensions, then `k_min` (the smallest
//! eigenvalue of the platform stiffness) and its direction
//! `k_min_x,k_min_y,k_min_z,k_min_rx,k_min_ry,k_min_rz` follow; under the catenary
//! model `tp1..tpN` (tension at the pulley end, N) and `sag1..sagN` (m) after them.
//! With an orientation set, `orientations_feasible` (the count) and, under
//! `require = "all"`, the first failing orientation `failed_roll,failed_pitch,failed_yaw`
//! (rad) come next, and with a tilt search `largest_tilt` (rad); with the interference
//! column, `min_cable_distance` (m). With the margin columns, `margin` (the capacity
//! margin of the wrench set, N, every valid pose: positive exactly where every case is
//! feasible) and `tension_factor` (`min t / max t` of the worst case, feasible points);
//! with `[analysis] condition = "wrench_closure"`, `wrench_closure` (`closed`, `open`,
//! `rank_deficient` or `uncertain`). Under `--uncertainty`, last: `p_feasible,robust`
//! (sampled: the fraction of parameter draws feasible, and `p_feasible >= confidence`)
//! or `margin_sigma,worst_margin,robust` (linear: the margin's first-order sigma, its
//! worst case within k sigma, and feasible with `worst_margin > 0`).

mod lattice;
mod read;
pub mod schema;
pub mod write;

pub use crate::workspace::PointStatus;
pub use lattice::{axis_name, Cell, Column, Lattice, VoxelMap, FALLBACK_STEP};
pub(crate) use read::Table;
pub use read::{Position, REQUIRED_COLUMNS};
pub use write::{format_record, header, push_number, push_text, CsvWriter};

/// Which optional column groups a CSV has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Columns {
    /// The cable-model columns (`l`, `dl`, `k`, `k_min` and its direction).
    pub cable: bool,
    /// The catenary model's columns `tp1..tpN` (tension at the pulley end, N) and
    /// `sag1..sagN` (m), after the cable columns.
    pub catenary: bool,
    /// The orientation-set columns: `orientations_feasible`, and under
    /// `require = "all"` the first failing orientation `failed_roll,failed_pitch,
    /// failed_yaw`.
    pub orientations: Option<crate::orientation::Require>,
    /// The `largest_tilt` column (rad).
    pub largest_tilt: bool,
    /// The interference column (`min_cable_distance`).
    pub interference: bool,
    /// The capacity margin and the tension factor (`margin`, `tension_factor`).
    pub margin: bool,
    /// The wrench-closure verdict (`wrench_closure`).
    pub closure: bool,
    /// The sampled uncertainty's columns: `p_feasible` (fraction of parameter draws
    /// feasible) and `robust` (`p_feasible >= confidence`, empty without one).
    pub sampled: bool,
    /// The linear uncertainty's columns: `margin_sigma`, `worst_margin` (N) and
    /// `robust` (feasible and `worst_margin > 0`).
    pub linear: bool,
}

impl Columns {
    /// Whether a file of these columns has the columns of `group`.
    pub fn has(self, group: schema::Group) -> bool {
        match group {
            schema::Group::Base => true,
            schema::Group::Cable => self.cable,
            schema::Group::Catenary => self.catenary,
            schema::Group::Orientations => self.orientations.is_some(),
            schema::Group::OrientationFailure => {
                self.orientations == Some(crate::orientation::Require::All)
            }
            schema::Group::LargestTilt => self.largest_tilt,
            schema::Group::Interference => self.interference,
            schema::Group::Margin => self.margin,
            schema::Group::Closure => self.closure,
            schema::Group::Sampled => self.sampled,
            schema::Group::Linear => self.linear,
        }
    }
}

/// Every point status, in the order of the `status` column's documentation.
pub const STATUSES: [PointStatus; 5] = [
    PointStatus::Feasible,
    PointStatus::Infeasible,
    PointStatus::InvalidPose,
    PointStatus::SolverError,
    PointStatus::Interference,
];

/// The status whose name ([`PointStatus::name`]) is `s`.
pub fn parse_status(s: &str) -> Option<PointStatus> {
    STATUSES.into_iter().find(|p| p.name() == s)
}

#[cfg(test)]
mod tests;
