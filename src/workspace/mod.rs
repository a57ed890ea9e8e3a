//! The wrench-feasible workspace over a grid (docs/model.md sections 4 and 8): a point is in
//! the WFW iff every load case of the required wrench set can be balanced by tensions
//! within the limits there. By job: `point` evaluates one point, `driver` runs a grid
//! in parallel and in order, `summary` counts what it found; `refine` and `shard`
//! choose which points a run evaluates.

pub mod catenary;
mod driver;
mod orientations;
mod point;
mod refine;
mod robust;
mod shard;
mod summary;
mod tilt;

pub use crate::grid::{Grid, COORDINATE_RESOLUTION, MAX_GRID_POINTS};
pub use driver::{run_grid, run_points, CHUNK, FORMAT_BLOCK};
pub use point::{
    Analysis, CablePoint, CaseResult, CatenaryColumns, InfeasibleCause, PointEvaluator,
    PointRecord, PointStatus, StiffnessBound, INLINE_CABLES,
};
pub use refine::{fine_grid, refine, RefineStats, MAX_REFINE_LEVELS};
pub use robust::{assess, RobustPoint, Robustness};
pub use shard::{RowsChecksum, Shard};
pub use summary::{CableSummary, Extreme, MaxTension, RobustSummary, Summary};
pub use tilt::{largest_tilt, TiltAxis, CONE_AZIMUTHS, MAX_TILT, TILT_SCAN_STEP, TILT_TOLERANCE};
