//! Reading a scenario file: TOML and serde for the shape, then validation with
//! every error located at a file, line, column and field.
//!
//! - file.rs: `Scenario::from_file` and `from_toml`, the timing keys, the top level;
//! - raw.rs: the top level's shape for serde;
//! - check.rs: the error collector, and reading a table of a kind into its type;
//! - robots.rs: robots, robot groups (one table per kind), overlaps;
//! - obstacles.rs: one table per shape, robots inside obstacles;
//! - target.rs: one table per kind of trajectory;
//! - params.rs: Table I; controller.rs: `[controller]` and `[params.olfati_saber]`;
//! - imperfect_robots.rs: `[actuation]`, `[sensing]` and `[[events]]`;
//! - record.rs: `Scenario::from_record`, a scenario from its `scenario.json`;
//! - apart.rs: the grid of robots kept apart that both overlap checks use.

mod apart;
mod check;
mod controller;
mod file;
mod imperfect_robots;
mod obstacles;
mod params;
mod raw;
mod record;
mod robots;
mod target;

pub use robots::MAX_ROBOTS;
