//! Robot models of other tools read into this project's config.
//!
//! - [`caspr`]: the bodies and cables XML files of CASPR (a MATLAB toolbox for cable
//!   robots), written out as a commented config that `analyze` accepts.

pub mod caspr;
