//! Reproducing the paper's section V: what is measured at every step of a run.

pub mod measure;
