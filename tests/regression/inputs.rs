//! Inputs accepted that should have been refused, and messages that mislead.
