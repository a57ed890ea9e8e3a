//! The command-line tests, one module per concern; `common` holds the helpers.

mod analyze;
pub(crate) mod common;
mod compare;
mod determinism;
mod first_run;
mod margin;
mod options;
mod outputs;
mod pose;
mod recovery;
mod reference;
mod robustness;
mod shards;
mod typed_options;
mod validation;
