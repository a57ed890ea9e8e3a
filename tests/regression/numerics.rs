//! Wrong numbers with exit 0: tolerances, certified answers, determinism.
