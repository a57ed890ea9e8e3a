//! `cdpr-wfw import caspr`: a CASPR model (bodies and cables XML files) written as a
//! commented config (see [`crate::import::caspr`]).

use crate::config::Config;
use crate::error::{Error, Result};
use crate::export::{check_distinct, Output, RunPath};
use crate::import::caspr::Model;
use std::io::Write;
use std::path::PathBuf;

/// Options of `import caspr`.
#[derive(Debug, Clone)]
pub struct ImportCasprOptions {
    /// CASPR's bodies file (`<bodies_system>`).
    pub bodies: PathBuf,
    /// CASPR's cables file (`<cables>`).
    pub cables: PathBuf,
    /// The cable set to import (default: the file's `default_cable_set`).
    pub cable_set: Option<String>,
    /// The config written (`-` for standard output).
    pub output: PathBuf,
}

/// What `import caspr` did.
#[derive(Debug, Clone)]
pub struct ImportOutcome {
    /// The model read.
    pub model: Model,
    /// The config's text, as written.
    pub text: String,
}

/// Reads the model, checks that the config it gives is valid, and writes it.
pub fn import_caspr(opts: &ImportCasprOptions) -> Result<ImportOutcome> {
    check_distinct(&[
        RunPath::input("BODIES", &opts.bodies),
        RunPath::input("CABLES", &opts.cables),
        RunPath::output("output", &opts.output),
    ])?;
    let model = Model::read(&opts.bodies, &opts.cables, opts.cable_set.as_deref())?;
    let text = model.to_toml();
    // NB: what is written must be a config `analyze` accepts; a model whose numbers
    // the config refuses (an inertia that is not positive semi-definite) is refused
    // here, with the config's message, and nothing is written.
    if let Err(e) = Config::from_str_with_sets(&text, &opts.output.display().to_string(), &[]) {
        return Err(Error::Unmet(format!(
            "the model of {} and {} gives a config that cannot be analysed: {e}",
            opts.bodies.display(),
            opts.cables.display()
        )));
    }
    let mut out = Output::create(&opts.output)?;
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io("cannot write", &opts.output, e))?;
    out.commit()?;
    Ok(ImportOutcome { model, text })
}
