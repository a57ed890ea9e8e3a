//! Integration tests of the `cdpr-wfw` binary: the commands run as a user runs them,
//! on the configs in `configs/` and the fixtures in `tests/fixtures/`.

mod cli;
mod docs;
mod plot;
mod regression;
