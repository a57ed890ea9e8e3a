//! # cdpr-wfw
//!
//! The wrench-feasible workspace (WFW) of a cable-driven parallel robot: the set of
//! platform positions at which, for every load case of a required wrench set, cable
//! tensions `t_min <= t <= t_max` exist with `W t = w_req`, where `W` is the structure
//! matrix of the pulley-compensated kinematics and `w_req` the wrench that carrying
//! and accelerating the platform demands. Among such tensions the tool reports the
//! minimum-norm distribution (minimise `sum t_i^2`).
//!
//! The formulas are those of docs/model.md; each module says which section it
//! implements:
//!
//! - [`kinematics`]: pulley wrap, cable lengths and directions, structure matrix (2, 3);
//! - [`interference`]: cables against each other, the platform and obstacles at a pose;
//! - [`wrench`]: load cases and the required wrench (4);
//! - [`motion`]: motion patterns, the wrench rows a robot balances;
//! - [`orientation`]: orientation sets, a position analysed over several orientations;
//! - [`distribution`]: the tension QP and the checks of its verdicts (5);
//! - [`cable`]: tension models (6);
//! - [`grid`]: the analysis grid from integer counts (8);
//! - [`certify`], [`interval`]: boxes of positions proven feasible or infeasible by interval analysis;
//! - [`workspace`]: per-point evaluation, the parallel, ordered driver and the summary (8);
//! - [`voxel_map`]: the voxel-map CSV: its columns, writer, checked reader and lattice;
//! - [`compare`]: regression checks between two voxel maps;
//! - [`plot`]: pictures of a voxel map (3D views, sections, slices);
//! - [`underactuated`]: the equilibrium of a robot of fewer than 6 cables (11);
//! - [`trajectory`]: inverse dynamics along a path, sample by sample (4, 5, 6);
//! - [`fit`], [`simulate`]: the model checked against measurement, and measurements of a known truth;
//! - [`import`]: robot models of other tools (CASPR) as configs;
//! - [`config`], [`export`], [`commands`]: input, output and the subcommands.

pub mod cable;
pub mod certify;
pub mod commands;
pub mod compare;
pub mod config;
pub mod distribution;
pub mod error;
pub mod export;
pub mod fit;
pub mod grid;
pub mod import;
pub mod interference;
pub mod interval;
pub mod kinematics;
pub mod margin;
pub mod motion;
pub mod orientation;
pub mod plot;
pub mod random;
pub mod simulate;
pub mod trajectory;
pub mod uncertainty;
pub mod underactuated;
pub mod voxel_map;
pub mod workspace;
pub mod wrench;

pub use config::Config;
pub use error::{Error, Result};
pub use workspace::{Analysis, PointRecord, PointStatus, Summary};
