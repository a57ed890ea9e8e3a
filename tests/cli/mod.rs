//! The command-line tests, one module per concern; `common` holds the helpers.

mod analyze;
mod catenary;
pub(crate) mod common;
mod compare;
mod determinism;
mod first_run;
mod fit_effects;
mod fit_trust;
mod import;
mod interference;
mod margin;
mod options;
mod orientation;
mod outputs;
mod pose;
mod recovery;
mod reference;
mod robustness;
mod shards;
mod typed_options;
mod uncertainty;
mod validation;
