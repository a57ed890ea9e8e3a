//! Files lost or half-written: inputs overwritten by outputs, write errors, signals.
