//! The voxel-map CSV writer, now part of [`crate::voxel_map`]; kept under this path
//! for the commands that write it.

pub use crate::voxel_map::{format_record, header, push_number, push_text, Columns, CsvWriter};
