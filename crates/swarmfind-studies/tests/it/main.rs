//! The studies' golden tests: each report, computed afresh, equals the committed one.

#[macro_use]
#[path = "../../../swarmfind/tests/it/common.rs"]
mod common;

mod controllers;
mod falsification;
mod no_contact_seeds;
mod reproduce;
mod robustness;
mod wheeled_report;
