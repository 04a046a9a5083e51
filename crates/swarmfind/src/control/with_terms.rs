//! Extra force terms on any controller: [`WithTerms`], made by
//! [`Controller::with_term`].

use nalgebra::Vector2;

use super::controller::{Controller, ForceTerm, SensingRanges};
use super::snapshot::Snapshot;

/// A controller whose forces get extra [`ForceTerm`]s added, in the order they
/// were given, after its own. Everything else (name, ranges, desired distance,
/// threads, present robots, the stability bound) is the inner controller's.
pub struct WithTerms<C> {
    inner: C,
    terms: Vec<Box<dyn ForceTerm>>,
}

impl<C: Controller> WithTerms<C> {
    /// `inner` with no extra term yet.
    pub fn new(inner: C) -> Self {
        WithTerms {
            inner,
            terms: Vec::new(),
        }
    }

    /// Adds a term after those added before.
    pub fn with_term(mut self, term: impl ForceTerm + 'static) -> Self {
        self.terms.push(Box::new(term));
        self
    }

    /// The controller the terms are added to.
    pub fn inner(&self) -> &C {
        &self.inner
    }
}

impl<C: std::fmt::Debug> std::fmt::Debug for WithTerms<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WithTerms")
            .field("inner", &self.inner)
            .field("terms", &self.terms.len())
            .finish()
    }
}

impl<C: Controller> Controller for WithTerms<C> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn ranges(&self) -> SensingRanges {
        self.inner.ranges()
    }

    fn desired_distance(&self) -> Option<f64> {
        self.inner.desired_distance()
    }

    fn has_paper_stability_bound(&self) -> bool {
        self.inner.has_paper_stability_bound()
    }

    fn set_threads(&mut self, pool: Option<std::sync::Arc<rayon::ThreadPool>>) {
        self.inner.set_threads(pool);
    }

    fn set_present(&mut self, present: &[bool]) {
        self.inner.set_present(present);
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        self.inner.forces(snap, out);
        for term in &mut self.terms {
            term.add(snap, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::dang_horn::DangHorn;
    use crate::control::olfati_saber::OlfatiSaber;
    use crate::control::{Sensing, TargetState};
    use crate::model::{OlfatiSaberParams, Params};

    /// A controller of this test's own: 1 N along +y on every robot.
    struct Up;

    impl Controller for Up {
        fn name(&self) -> &str {
            "up"
        }
        fn ranges(&self) -> SensingRanges {
            SensingRanges {
                robots: 7.0,
                obstacles: 3.0,
            }
        }
        fn forces(&mut self, _snap: &Snapshot, out: &mut [Vector2<f64>]) {
            out.fill(Vector2::new(0.0, 1.0));
        }
    }

    #[test]
    fn terms_add_in_order_after_any_controllers_own_forces() {
        let positions = [Vector2::new(0.0, 0.0), Vector2::new(3.0, 4.0)];
        let velocities = [Vector2::zeros(); 2];
        let sensing = Sensing::default();
        let snap = Snapshot {
            t: 0.0,
            positions: &positions,
            velocities: &velocities,
            target: TargetState {
                position: Vector2::zeros(),
                velocity: Vector2::zeros(),
            },
            sensing: &sensing,
            members: &[true, false],
        };
        // The second term sees the first's sum: it doubles x, after +0.5 on x.
        let mut c = Up
            .with_term(|_: &Snapshot, out: &mut [Vector2<f64>]| out.iter_mut().for_each(|f| f.x += 0.5))
            .with_term(|s: &Snapshot, out: &mut [Vector2<f64>]| {
                for (i, f) in out.iter_mut().enumerate() {
                    f.x *= 2.0;
                    if !s.members[i] {
                        f.y -= 1.0;
                    }
                }
            });
        let mut out = [Vector2::new(9.0, 9.0); 2];
        c.forces(&snap, &mut out);
        assert_eq!(out, [Vector2::new(1.0, 1.0), Vector2::new(1.0, 0.0)]);
        assert_eq!((c.name(), c.ranges().robots, c.ranges().obstacles), ("up", 7.0, 3.0));
        assert!(!c.has_paper_stability_bound());
        assert_eq!(c.desired_distance(), None);
        // The built-in controllers keep what they declare under terms.
        let d = DangHorn::new(Params::default()).with_term(|_: &Snapshot, _: &mut [Vector2<f64>]| {});
        assert!(d.has_paper_stability_bound());
        assert_eq!((d.name(), d.desired_distance()), ("dang_horn", Some(20.0)));
        let o = OlfatiSaber::new(OlfatiSaberParams::default(), Vec::new())
            .with_term(|_: &Snapshot, _: &mut [Vector2<f64>]| {});
        assert_eq!(o.name(), "olfati_saber");
        assert!(!o.has_paper_stability_bound());
    }
}
