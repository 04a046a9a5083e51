//! Fault events (`[[events]]`): a robot fails, leaves the world or joins it, at a
//! whole step (docs/MODEL.md, "Imperfect robots").

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// What happens to a robot at an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The robot applies no more force: a passive body that others still sense
    /// (and, on rapier, collide with and push).
    Fail,
    /// The robot leaves the world: no body, not sensed by anyone, no force, no
    /// trajectory rows and no part in the metrics or membership from then on.
    Remove,
    /// A new robot (the next index) appears at the event's position and velocity.
    Add,
}

impl EventKind {
    /// `"fail"`, as in the scenario and `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Fail => "fail",
            EventKind::Remove => "remove",
            EventKind::Add => "add",
        }
    }
}

/// One fault event (`[[events]]`), at a whole step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Step index at which it takes effect: the forces computed from the state at
    /// that step on are affected.
    pub step: u64,
    /// Its time, s (`step dt`).
    pub t: f64,
    /// What happens.
    pub kind: EventKind,
    /// Which robot (for `add`, the new robot's index: the next one).
    pub robot: u32,
    /// For `add`: the new robot's state and body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<AddedRobot>,
}

/// The robot an `add` event puts into the world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AddedRobot {
    /// Its centre when it appears, m.
    pub position: Vector2<f64>,
    /// Its velocity when it appears, m/s.
    pub velocity: Vector2<f64>,
    /// kg (the scenario's `[robot] mass`).
    pub mass: f64,
    /// m (the scenario's `[robot] radius`).
    pub radius: f64,
}
