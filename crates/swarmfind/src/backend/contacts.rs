//! Contact tracking: which bodies touched, from when to when, how deep.
//! (`contacts.csv` is written by [`crate::record::contacts`].)

use std::collections::HashMap;
use std::fmt;

/// A robot or an obstacle, by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Body {
    /// Robot index.
    Robot(u32),
    /// Obstacle index.
    Obstacle(u32),
}

impl fmt::Display for Body {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Body::Robot(i) => write!(f, "robot:{i}"),
            Body::Obstacle(j) => write!(f, "obstacle:{j}"),
        }
    }
}

/// One contact between two bodies.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    /// The first body (robots before obstacles, lower index first).
    pub a: Body,
    /// The second body.
    pub b: Body,
    /// Time of the first state in which they touch, s.
    pub t_start: f64,
    /// Time of the first state in which they no longer touch; `None` while touching.
    pub t_end: Option<f64>,
    /// Deepest penetration seen, m.
    pub max_depth: f64,
}

/// Turns per-instant lists of touching pairs into contacts with start, end and depth.
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub struct ContactTracker {
    all: Vec<Contact>,
    // A map saved as its entries: the order of a `HashMap`'s iteration is never
    // relied on (see `update`), so a restored one works alike.
    #[serde(with = "open_entries")]
    open: HashMap<(Body, Body), usize>,
    seen: Vec<u64>,
    generation: u64,
}

impl ContactTracker {
    /// Records the pairs `(a, b, depth)` touching at time `t`; pairs not in the
    /// list stop touching at `t`. Empties `touching`.
    pub fn update(&mut self, t: f64, touching: &mut Vec<(Body, Body, f64)>) {
        if touching.is_empty() && self.open.is_empty() {
            return;
        }
        self.generation += 1;
        let generation = self.generation;
        for (a, b, depth) in touching.drain(..) {
            let key = if a <= b { (a, b) } else { (b, a) };
            match self.open.get(&key) {
                Some(&k) => {
                    let c = &mut self.all[k];
                    c.max_depth = c.max_depth.max(depth);
                    self.seen[k] = generation;
                }
                None => {
                    self.open.insert(key, self.all.len());
                    self.all.push(Contact {
                        a: key.0,
                        b: key.1,
                        t_start: t,
                        t_end: None,
                        max_depth: depth,
                    });
                    self.seen.push(generation);
                }
            }
        }
        let (all, seen) = (&mut self.all, &self.seen);
        self.open.retain(|_, k| {
            if seen[*k] == generation {
                true
            } else {
                all[*k].t_end = Some(t);
                false
            }
        });
    }

    /// Every contact so far, in the order they began.
    pub fn all(&self) -> &[Contact] {
        &self.all
    }
}

/// `ContactTracker::open` as a list of its entries, sorted, for checkpoints.
mod open_entries {
    use std::collections::HashMap;

    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::Body;

    pub fn serialize<S: Serializer>(map: &HashMap<(Body, Body), usize>, s: S) -> Result<S::Ok, S::Error> {
        let mut entries: Vec<_> = map.iter().map(|(k, v)| (*k, *v)).collect();
        entries.sort_unstable();
        entries.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<HashMap<(Body, Body), usize>, D::Error> {
        let entries = Vec::<((Body, Body), usize)>::deserialize(d)?;
        Ok(entries.into_iter().collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_end_and_depth() {
        let mut t = ContactTracker::default();
        let (r0, r1, o0) = (Body::Robot(0), Body::Robot(1), Body::Obstacle(0));
        t.update(1.0, &mut vec![(r1, r0, 0.1)]);
        t.update(2.0, &mut vec![(r0, r1, 0.3), (r0, o0, 0.05)]);
        t.update(3.0, &mut vec![(r0, o0, 0.02)]);
        t.update(4.0, &mut vec![]);
        let all = t.all();
        assert_eq!(all.len(), 2);
        assert_eq!(
            all[0],
            Contact {
                a: r0,
                b: r1,
                t_start: 1.0,
                t_end: Some(3.0),
                max_depth: 0.3
            }
        );
        assert_eq!(
            all[1],
            Contact {
                a: r0,
                b: o0,
                t_start: 2.0,
                t_end: Some(4.0),
                max_depth: 0.05
            }
        );
        assert_eq!(format!("{}", all[1].b), "obstacle:0");
    }
}
