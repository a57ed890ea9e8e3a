//! The columns of the voxel-map CSV, in order: the one list from which the writer
//! builds both the header and every row. A new column is one entry here and one arm
//! in the writer's `push_field`.

/// A group of columns, present in a file or not as a whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// In every voxel map.
    Base,
    /// With `Columns::cable`: the cable response under an elastic tension model.
    Cable,
    /// With `Columns::catenary`: the catenary model's per-cable figures.
    Catenary,
    /// With `Columns::orientations`: how the position fared over an orientation set.
    Orientations,
    /// With `Columns::orientations` under `require = "all"`: the first failing
    /// orientation.
    OrientationFailure,
    /// With `Columns::largest_tilt`: the largest feasible tilt.
    LargestTilt,
    /// With `Columns::interference`: the smallest distance between cables.
    Interference,
    /// With `Columns::margin`: the capacity margin and the tension factor.
    Margin,
    /// With `Columns::closure`: the wrench-closure verdict.
    Closure,
    /// With `Columns::sampled`: `p_feasible` and `robust`.
    Sampled,
    /// With `Columns::linear`: `margin_sigma`, `worst_margin` and `robust`.
    Linear,
}

/// The value a column holds, for the writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// Platform position along axis 0, 1 or 2 (m).
    Coordinate(usize),
    /// `true` or `false`.
    Feasible,
    /// The point's status name.
    Status,
    /// The largest tension (N), feasible points.
    MaxTension,
    /// The load case of the largest tension, feasible points.
    WorstCase,
    /// The worst case's tension of a cable (N), feasible points.
    Tension,
    /// The smallest tension (N), feasible points.
    MinTension,
    /// The load case that made the point infeasible or failed.
    FailedCase,
    /// Why the point is infeasible.
    Cause,
    /// Reason for `invalid_pose` or `solver_error`.
    Detail,
    /// Commanded (unstretched) length of a cable (m).
    Unstretched,
    /// Elongation of a cable (m).
    Elongation,
    /// Axial stiffness of a cable (N/m).
    AxialStiffness,
    /// Smallest eigenvalue of the platform stiffness.
    KMin,
    /// Component 0..6 of its eigenvector (translation, rotation).
    KMinDirection(usize),
    /// Tension of a cable where it leaves the pulley (N), catenary model.
    PulleyTension,
    /// Sag of a cable below its chord (m), catenary model.
    Sag,
    /// The number of orientations of the set found feasible.
    OrientationsFeasible,
    /// Roll (0), pitch (1) or yaw (2) of the first failing orientation (rad).
    FailedOrientation(usize),
    /// The largest feasible tilt (rad), feasible points.
    LargestTilt,
    /// The smallest distance between two cables' free segments (m), valid poses.
    MinCableDistance,
    /// The capacity margin of the wrench set (N), valid poses.
    Margin,
    /// `min t / max t` of the worst case's tensions, feasible points.
    TensionFactor,
    /// The wrench-closure verdict, valid poses.
    Closure,
    /// The fraction of parameter draws feasible at the point.
    PFeasible,
    /// `true` or `false`: robustly feasible (empty without a criterion).
    Robust,
    /// The margin's first-order standard deviation (N).
    MarginSigma,
    /// The margin's first-order worst case within k sigma (N).
    WorstMargin,
}

/// One column, or one per cable (`name` followed by the cable number from 1).
#[derive(Debug, Clone, Copy)]
pub struct Column {
    /// The header name (the prefix of a per-cable column).
    pub name: &'static str,
    /// One column per cable: `t1..tN`.
    pub per_cable: bool,
    /// The group the column belongs to.
    pub group: Group,
    /// What it holds.
    pub field: Field,
}

const fn base(name: &'static str, field: Field) -> Column {
    Column {
        name,
        per_cable: false,
        group: Group::Base,
        field,
    }
}

const fn cable(name: &'static str, per_cable: bool, field: Field) -> Column {
    Column {
        name,
        per_cable,
        group: Group::Cable,
        field,
    }
}

/// Every column of the voxel map, in file order.
pub const COLUMNS: &[Column] = &[
    base("x", Field::Coordinate(0)),
    base("y", Field::Coordinate(1)),
    base("z", Field::Coordinate(2)),
    base("feasible", Field::Feasible),
    base("status", Field::Status),
    base("max_tension", Field::MaxTension),
    base("worst_case", Field::WorstCase),
    Column {
        name: "t",
        per_cable: true,
        group: Group::Base,
        field: Field::Tension,
    },
    base("min_tension", Field::MinTension),
    base("failed_case", Field::FailedCase),
    base("cause", Field::Cause),
    base("detail", Field::Detail),
    cable("l", true, Field::Unstretched),
    cable("dl", true, Field::Elongation),
    cable("k", true, Field::AxialStiffness),
    cable("k_min", false, Field::KMin),
    cable("k_min_x", false, Field::KMinDirection(0)),
    cable("k_min_y", false, Field::KMinDirection(1)),
    cable("k_min_z", false, Field::KMinDirection(2)),
    cable("k_min_rx", false, Field::KMinDirection(3)),
    cable("k_min_ry", false, Field::KMinDirection(4)),
    cable("k_min_rz", false, Field::KMinDirection(5)),
    Column {
        name: "tp",
        per_cable: true,
        group: Group::Catenary,
        field: Field::PulleyTension,
    },
    Column {
        name: "sag",
        per_cable: true,
        group: Group::Catenary,
        field: Field::Sag,
    },
    orientation(
        "orientations_feasible",
        Group::Orientations,
        Field::OrientationsFeasible,
    ),
    orientation(
        "failed_roll",
        Group::OrientationFailure,
        Field::FailedOrientation(0),
    ),
    orientation(
        "failed_pitch",
        Group::OrientationFailure,
        Field::FailedOrientation(1),
    ),
    orientation(
        "failed_yaw",
        Group::OrientationFailure,
        Field::FailedOrientation(2),
    ),
    orientation("largest_tilt", Group::LargestTilt, Field::LargestTilt),
    Column {
        name: "min_cable_distance",
        per_cable: false,
        group: Group::Interference,
        field: Field::MinCableDistance,
    },
    Column {
        name: "margin",
        per_cable: false,
        group: Group::Margin,
        field: Field::Margin,
    },
    Column {
        name: "tension_factor",
        per_cable: false,
        group: Group::Margin,
        field: Field::TensionFactor,
    },
    Column {
        name: "wrench_closure",
        per_cable: false,
        group: Group::Closure,
        field: Field::Closure,
    },
    orientation("p_feasible", Group::Sampled, Field::PFeasible),
    orientation("robust", Group::Sampled, Field::Robust),
    orientation("margin_sigma", Group::Linear, Field::MarginSigma),
    orientation("worst_margin", Group::Linear, Field::WorstMargin),
    orientation("robust", Group::Linear, Field::Robust),
];

const fn orientation(name: &'static str, group: Group, field: Field) -> Column {
    Column {
        name,
        per_cable: false,
        group,
        field,
    }
}
