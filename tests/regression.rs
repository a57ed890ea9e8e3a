//! One test per fixed bug, each named after the defect it guards against and failing on
//! the code before the fix. Grouped by what went wrong.

mod catenary;
mod certify;
mod first_hour;
mod fit_inputs;
mod guards;
mod inputs;
mod messages;
mod motion_sets;
mod numerics;
mod outputs;
mod trajectory;
