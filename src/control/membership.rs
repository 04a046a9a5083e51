//! Free robots and member robots (paper section IV.A).
//!
//! For 2 <= N <= 5 the rule is the paper's as printed. For N >= 6 the paper's
//! Fig. 4 is not legible; swarmfind's reconstruction, `majority`, makes robot i a
//! member iff `N_i >= 2` and i lies in a connected component of the neighbour
//! graph holding more than half of all N robots (the paper's "basic swarm"),
//! found by a depth-first labelling in O(N + E).

use serde::{Deserialize, Serialize};

use super::snapshot::Neighbours;

/// Which membership rule a scenario uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MembershipKind {
    /// Sizes 2-5 as printed, `majority` for N >= 6.
    #[default]
    Paper,
}

/// Classifies every robot as a member (`true`) or free (`false`).
pub trait MembershipRule: Send {
    /// Writes one flag per robot into `members` (`members.len()` = number of robots).
    fn classify(&mut self, neighbours: &Neighbours, members: &mut [bool]);

    /// Like [`MembershipRule::classify`] when only the robots with `present[i]`
    /// are in the world (`remove`/`add` events): the others have no neighbours
    /// and are never members, and a rule that depends on the swarm's size N
    /// must use the present robots' number. The default classifies every robot
    /// with [`MembershipRule::classify`] and then clears the absent ones; the
    /// paper's rule overrides it with N = the present robots.
    fn classify_present(&mut self, neighbours: &Neighbours, present: &[bool], members: &mut [bool]) {
        self.classify(neighbours, members);
        for (m, &p) in members.iter_mut().zip(present) {
            *m &= p;
        }
    }
}

/// Makes the rule a scenario asks for.
pub fn rule(kind: MembershipKind) -> Box<dyn MembershipRule> {
    match kind {
        MembershipKind::Paper => Box::new(PaperRule::default()),
    }
}

/// The paper's rule; keeps its component-labelling buffers between calls.
#[derive(Debug, Default, Clone)]
pub struct PaperRule {
    label: Vec<u32>,
    size: Vec<u32>,
    stack: Vec<u32>,
}

impl PaperRule {
    /// Labels the connected components of the neighbour graph (depth-first,
    /// O(N + E)); `label[i]` indexes `size`.
    fn components(&mut self, nb: &Neighbours, n: usize) {
        const UNSEEN: u32 = u32::MAX;
        self.label.clear();
        self.label.resize(n, UNSEEN);
        self.size.clear();
        for start in 0..n {
            if self.label[start] != UNSEEN {
                continue;
            }
            let id = self.size.len() as u32;
            let mut count = 0u32;
            self.label[start] = id;
            self.stack.push(start as u32);
            while let Some(i) = self.stack.pop() {
                count += 1;
                for &j in nb.of(i as usize) {
                    if self.label[j as usize] == UNSEEN {
                        self.label[j as usize] = id;
                        self.stack.push(j);
                    }
                }
            }
            self.size.push(count);
        }
    }
}

impl MembershipRule for PaperRule {
    fn classify(&mut self, nb: &Neighbours, members: &mut [bool]) {
        let n = members.len();
        self.classify_n(nb, n, members);
    }

    fn classify_present(&mut self, nb: &Neighbours, present: &[bool], members: &mut [bool]) {
        let n = present.iter().filter(|&&p| p).count();
        self.classify_n(nb, n, members);
        for (m, &p) in members.iter_mut().zip(present) {
            *m &= p;
        }
    }
}

impl PaperRule {
    /// The rule for a swarm of `n` robots (those in the world); `members` has
    /// one flag per robot index, present or not.
    fn classify_n(&mut self, nb: &Neighbours, n: usize, members: &mut [bool]) {
        match n {
            0..=3 => {
                for (i, m) in members.iter_mut().enumerate() {
                    *m = nb.count(i) >= 1;
                }
            }
            4..=5 => {
                for (i, m) in members.iter_mut().enumerate() {
                    *m = nb.count(i) >= 2;
                }
            }
            _ => {
                self.components(nb, members.len());
                for (i, m) in members.iter_mut().enumerate() {
                    *m = nb.count(i) >= 2 && 2 * self.size[self.label[i] as usize] as usize > n;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Symmetric neighbour sets from an edge list.
    fn graph(n: usize, edges: &[(u32, u32)]) -> Neighbours {
        let mut rows = vec![Vec::new(); n];
        for &(a, b) in edges {
            rows[a as usize].push(b);
            rows[b as usize].push(a);
        }
        for r in &mut rows {
            r.sort_unstable();
        }
        Neighbours::from_rows(&rows)
    }

    fn classify(n: usize, edges: &[(u32, u32)]) -> Vec<bool> {
        let mut m = vec![false; n];
        PaperRule::default().classify(&graph(n, edges), &mut m);
        m
    }

    #[test]
    fn two_and_three_robots_need_one_neighbour() {
        assert_eq!(classify(2, &[]), [false, false]);
        assert_eq!(classify(2, &[(0, 1)]), [true, true]);
        assert_eq!(classify(3, &[(0, 1)]), [true, true, false]);
    }

    #[test]
    fn four_and_five_robots_need_two_neighbours() {
        // the paper's Figs 8-9: R1-R3 linked in a triangle, R4 far away
        assert_eq!(classify(4, &[(0, 1), (1, 2), (0, 2)]), [true, true, true, false]);
        // a chain: the ends have one neighbour only
        assert_eq!(classify(4, &[(0, 1), (1, 2), (2, 3)]), [false, true, true, false]);
        assert_eq!(classify(5, &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 0)]), [true; 5]);
        assert_eq!(
            classify(5, &[(0, 1), (1, 2), (0, 2), (3, 4)]),
            [true, true, true, false, false]
        );
    }

    #[test]
    fn the_rule_counts_the_present_robots_only() {
        // A triangle 0-1-2 and three lone robots: with N = 6 the triangle (3 of 6)
        // is no majority; with 4 and 5 absent, N = 4 and two neighbours suffice.
        let g = graph(6, &[(0, 1), (1, 2), (0, 2)]);
        let mut m = vec![false; 6];
        let mut rule = PaperRule::default();
        rule.classify(&g, &mut m);
        assert_eq!(m, [false; 6]);
        let present = [true, true, true, true, false, false];
        rule.classify_present(&g, &present, &mut m);
        assert_eq!(m, [true, true, true, false, false, false]);
        // 8 robots, 0 and 7 absent (so without links): N = 6, and the square 1-2-3-4
        // (4 of 6) is a majority; counting all 8 it would not be (4 of 8).
        let square = graph(8, &[(1, 2), (2, 3), (3, 4), (4, 1)]);
        let mut m = vec![false; 8];
        rule.classify(&square, &mut m);
        assert_eq!(m, [false; 8]);
        let present = [false, true, true, true, true, true, true, false];
        rule.classify_present(&square, &present, &mut m);
        assert_eq!(m, [false, true, true, true, true, false, false, false]);
        // The default of the trait: classify, then clear the absent.
        struct Everyone;
        impl MembershipRule for Everyone {
            fn classify(&mut self, _: &Neighbours, members: &mut [bool]) {
                members.fill(true);
            }
        }
        let mut m = vec![false; 3];
        Everyone.classify_present(&graph(3, &[]), &[true, false, true], &mut m);
        assert_eq!(m, [true, false, true]);
    }

    #[test]
    fn seven_robots_majority_component() {
        // the paper's Fig. 10: R1-R5 a basic swarm, R6 and R7 outside
        let basic = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (0, 2)];
        assert_eq!(classify(7, &basic), [true, true, true, true, true, false, false]);
        // R6 joins with two links: member; R7 with one: still free
        let mut e = basic.to_vec();
        e.extend([(5, 0), (5, 1), (6, 5)]);
        assert_eq!(classify(7, &e), [true, true, true, true, true, true, false]);
    }

    #[test]
    fn three_mutual_neighbours_outside_the_majority_stay_free() {
        // two triangles and a lone robot: no component holds more than 3.5 robots
        let e = [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5)];
        assert_eq!(classify(7, &e), [false; 7]);
        // a 4-robot component (a majority of 7) next to a triangle: the triangle is free
        let e = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (4, 6)];
        assert_eq!(classify(7, &e), [true, true, true, true, false, false, false]);
    }
}
