//! One test per fixed bug, each named after the defect it guards against and failing on
//! the code before the fix. Grouped by what went wrong.

mod certify;
mod inputs;
mod messages;
mod numerics;
mod outputs;
