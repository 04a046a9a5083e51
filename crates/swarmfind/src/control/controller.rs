//! The controller seam: what a controller sees, what it must declare, and how a
//! force term is added to any controller.
//!
//! A controller is given a [`Snapshot`] of the sensed state each step and
//! writes one force per robot. It declares the sensing ranges it needs
//! ([`SensingRanges`]); the backends sense with those, not with the paper's
//! `r_alpha` and `r_beta`. The built-in [`DangHorn`](super::dang_horn::DangHorn) is the
//! paper's controller (the default). One call per step goes through the trait object;
//! the per-robot and per-pair work stays inside the controller.

use nalgebra::Vector2;

use super::snapshot::Snapshot;

/// How far a robot senses other robots and obstacles, m.
///
/// Neighbour sets hold every other robot whose centre is within `robots`
/// (strictly less than); obstacle sets every obstacle whose surface is within
/// `obstacles` of the robot's centre.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensingRanges {
    /// Robot-robot range (the paper's `r_alpha`), m.
    pub robots: f64,
    /// Robot-obstacle range (the paper's `r_beta`), m.
    pub obstacles: f64,
}

impl Default for SensingRanges {
    /// Table I: `r_alpha` = 30 m, `r_beta` = 30 m.
    fn default() -> Self {
        SensingRanges {
            robots: 30.0,
            obstacles: 30.0,
        }
    }
}

/// A formation controller: from the sensed state, one force per robot.
///
/// Implement it in your own crate and hand it to
/// [`Run::builder`](crate::sim::Run::builder); see `examples/custom_controller.rs`.
pub trait Controller: Send {
    /// A short name, written to `summary.json` (`"dang_horn"`, `"olfati_saber"`, ...).
    fn name(&self) -> &str;

    /// The sensing ranges this controller needs; the backend senses with them.
    fn ranges(&self) -> SensingRanges;

    /// The inter-robot distance this controller aims for, m, if it has one; the
    /// spacing error of the metrics is measured against it (none: no spacing error).
    fn desired_distance(&self) -> Option<f64> {
        None
    }

    /// Whether its forces are the paper's force laws, so that the stability bound
    /// of those laws ([`crate::scenario::stability_bound`]) holds for it and a
    /// run watches it step by step (`summary.unstable_since`). The default: no.
    fn has_paper_stability_bound(&self) -> bool {
        false
    }

    /// Threads the controller may use for its per-robot work (none: the calling
    /// thread); [`Run`](crate::sim::Run) hands it the run's pool (`--threads`).
    /// The default ignores them. A controller that uses them must give the same
    /// forces, to the bit, for any number of threads.
    fn set_threads(&mut self, _pool: Option<std::sync::Arc<rayon::ThreadPool>>) {}

    /// Which robots are in the world, called whenever that changes (`remove` and
    /// `add` events; never for a scenario without them). The snapshot still has
    /// every robot index, and the absent ones have no neighbours and are in no
    /// one's set; a controller with a swarm-wide term (the paper's VAP, a mean
    /// over the robots) must take only the present ones into it. The forces it
    /// writes for absent robots are ignored. The default ignores the call.
    fn set_present(&mut self, _present: &[bool]) {}

    /// Writes the force (N) on every robot into `out` (`out.len()` = number of robots;
    /// its previous contents are unspecified).
    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]);

    /// This controller with `term` added after its own forces (and after the
    /// terms added before, by [`WithTerms::with_term`]).
    fn with_term(self, term: impl ForceTerm + 'static) -> WithTerms<Self>
    where
        Self: Sized,
    {
        WithTerms::new(self).with_term(term)
    }
}

/// An extra force term, added on top of any controller's forces
/// ([`Controller::with_term`]).
///
/// One call per step for the whole swarm, so a term can keep its own buffers and
/// loop over robots without a virtual call per robot.
pub trait ForceTerm: Send {
    /// Adds this term's force on every robot to `out`, which already holds the
    /// forces of the controller the term is attached to.
    fn add(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]);
}

impl<F> ForceTerm for F
where
    F: FnMut(&Snapshot, &mut [Vector2<f64>]) + Send,
{
    fn add(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        self(snap, out)
    }
}

/// Which controller a scenario runs (`[controller] kind`): a built-in one, or
/// one registered by name in a binary of the user's (`swarmfind::registry`).
/// Written and read as its name.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "String", into = "String")]
pub enum ControllerKind {
    /// The paper's controller, [`DangHorn`](super::dang_horn::DangHorn) (the default).
    #[default]
    DangHorn,
    /// Olfati-Saber's (2006) flocking Algorithm 3, [`OlfatiSaber`](super::olfati_saber::OlfatiSaber).
    OlfatiSaber,
    /// A controller of the user's, by the name it was registered under.
    Custom(String),
}

impl ControllerKind {
    /// Is this the default, `dang_horn`? (Records leave the default out.)
    pub fn is_default(&self) -> bool {
        *self == ControllerKind::default()
    }

    /// The name a scenario gives it: `"dang_horn"`, `"olfati_saber"` or the custom name.
    pub fn name(&self) -> &str {
        match self {
            ControllerKind::DangHorn => "dang_horn",
            ControllerKind::OlfatiSaber => "olfati_saber",
            ControllerKind::Custom(name) => name,
        }
    }
}

impl From<String> for ControllerKind {
    fn from(name: String) -> Self {
        match name.as_str() {
            "dang_horn" => ControllerKind::DangHorn,
            "olfati_saber" => ControllerKind::OlfatiSaber,
            _ => ControllerKind::Custom(name),
        }
    }
}

impl From<ControllerKind> for String {
    fn from(kind: ControllerKind) -> Self {
        kind.name().to_string()
    }
}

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

    /// Adds a boxed term after those added before.
    pub fn with_boxed_term(mut self, term: Box<dyn ForceTerm>) -> Self {
        self.terms.push(term);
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

/// A boxed controller is a controller (so that terms can be added to one).
impl Controller for Box<dyn Controller> {
    fn name(&self) -> &str {
        (**self).name()
    }

    fn ranges(&self) -> SensingRanges {
        (**self).ranges()
    }

    fn desired_distance(&self) -> Option<f64> {
        (**self).desired_distance()
    }

    fn has_paper_stability_bound(&self) -> bool {
        (**self).has_paper_stability_bound()
    }

    fn set_threads(&mut self, pool: Option<std::sync::Arc<rayon::ThreadPool>>) {
        (**self).set_threads(pool);
    }

    fn set_present(&mut self, present: &[bool]) {
        (**self).set_present(present);
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        (**self).forces(snap, out);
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
    use crate::control::{Sensing, TargetState};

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
    }
}
