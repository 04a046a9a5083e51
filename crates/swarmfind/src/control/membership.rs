//! Free robots and member robots (paper section IV.A).
//!
//! For 2 <= N <= 5 the rule is the paper's as printed. For N >= 6 the paper's
//! Fig. 4 is not legible; swarmfind's reconstruction, `majority`, makes robot i a
//! member iff `N_i >= 2` and i lies in a connected component of the neighbour
//! graph holding more than half of all N robots (the paper's "basic swarm"),
//! found by a depth-first labelling in O(N + E) (on threads: a union-find,
//! the same components).

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::snapshot::Neighbours;

/// Which membership rule a scenario uses (`[membership] rule`): the paper's,
/// or one registered by name in a binary of the user's (`swarmfind::registry`).
/// Written and read as its name.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(from = "String", into = "String")]
pub enum MembershipKind {
    /// Sizes 2-5 as printed, `majority` for N >= 6.
    #[default]
    Paper,
    /// A rule of the user's, by the name it was registered under.
    Custom(String),
}

impl MembershipKind {
    /// The name a scenario gives it: `"paper"` or the custom name.
    pub fn name(&self) -> &str {
        match self {
            MembershipKind::Paper => "paper",
            MembershipKind::Custom(name) => name,
        }
    }
}

impl From<String> for MembershipKind {
    fn from(name: String) -> Self {
        match name.as_str() {
            "paper" => MembershipKind::Paper,
            _ => MembershipKind::Custom(name),
        }
    }
}

impl From<MembershipKind> for String {
    fn from(kind: MembershipKind) -> Self {
        kind.name().to_string()
    }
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

    /// Threads the rule may use (none: the calling thread); [`Run`](crate::sim::Run)
    /// hands it the run's pool (`--threads`). The default ignores them. A rule
    /// that uses them must give the same flags for any number of threads.
    fn set_threads(&mut self, _pool: Option<Arc<rayon::ThreadPool>>) {}
}

/// The paper's rule; keeps its component-labelling buffers between calls.
#[derive(Debug, Default, Clone)]
pub struct PaperRule {
    label: Vec<u32>,
    size: Vec<u32>,
    stack: Vec<u32>,
    /// Threads for the components of large swarms (none: the depth-first labelling).
    pool: Option<Arc<rayon::ThreadPool>>,
    /// On threads: the union-find's parents, each chunk's links to later
    /// chunks, and its depth-first stack.
    parent: Vec<u32>,
    cross: Vec<Vec<(u32, u32)>>,
    stacks: Vec<Vec<u32>>,
}

/// Fewest robots whose components are found on threads.
const PAR_ROBOTS: usize = 4096;

/// The root of `x`'s tree in `parent`, halving the path on the way.
#[inline]
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// The root of `x`'s tree in `parent`, reading only.
#[inline]
fn root(parent: &[u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        x = parent[x as usize];
    }
    x
}

/// Joins the trees of `a` and `b`, the smaller under the larger (`size` holds
/// each root's tree size).
#[inline]
fn union(parent: &mut [u32], size: &mut [u32], a: u32, b: u32) {
    let (mut ra, mut rb) = (find(parent, a), find(parent, b));
    if ra == rb {
        return;
    }
    if size[ra as usize] < size[rb as usize] {
        std::mem::swap(&mut ra, &mut rb);
    }
    parent[rb as usize] = ra;
    size[ra as usize] += size[rb as usize];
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

impl PaperRule {
    /// The majority rule for a swarm of `n` robots (those in the world; `members`
    /// has a flag per robot index) on the threads of `pool`: the same
    /// components (a partition of the robots), so the same sizes and flags, as
    /// the depth-first labelling of the whole graph. Each chunk of robots labels
    /// the components of its own links depth-first on its own thread (each
    /// labelled by its first robot, which holds its size) and keeps its links to
    /// later chunks; a union-find of those labels over the kept links, on this
    /// thread, joins them; then each chunk reads its robots' sizes.
    fn classify_par(&mut self, nb: &Neighbours, n: usize, members: &mut [bool], pool: &rayon::ThreadPool) {
        const UNSEEN: u32 = u32::MAX;
        let total = members.len();
        let size = total.div_ceil(2 * pool.current_num_threads());
        let chunks = total.div_ceil(size);
        self.label.resize(total, 0);
        self.parent.resize(total, 0);
        self.size.resize(total, 0);
        self.cross.resize_with(chunks, Vec::new);
        self.stacks.resize_with(chunks, Vec::new);
        let (label, parent, sizes) = (&mut self.label, &mut self.parent, &mut self.size);
        let (cross, stacks) = (&mut self.cross, &mut self.stacks);
        pool.install(|| {
            label
                .par_chunks_mut(size)
                .zip(parent.par_chunks_mut(size))
                .zip(sizes.par_chunks_mut(size))
                .zip(cross.par_iter_mut().zip(stacks.par_iter_mut()))
                .enumerate()
                .for_each(|(c, (((label, parent), sizes), (cross_out, stack_out)))| {
                    // The chunk's own copies of the two lists (moved, not copied):
                    // their headers sit side by side in `cross` and `stacks`, and
                    // pushing through them wrote to cache lines that other threads'
                    // chunks share (false sharing: 2 threads were no faster than 1
                    // on 100,000 robots; now 1.8x).
                    let (mut cross, mut stack) = (std::mem::take(cross_out), std::mem::take(stack_out));
                    let a = c * size;
                    let b = a + label.len();
                    label.fill(UNSEEN);
                    cross.clear();
                    for start in a..b {
                        // Every robot its own root; the first of a component holds its size.
                        parent[start - a] = start as u32;
                        if label[start - a] != UNSEEN {
                            continue;
                        }
                        label[start - a] = start as u32;
                        stack.push(start as u32);
                        let mut count = 0u32;
                        while let Some(i) = stack.pop() {
                            count += 1;
                            for &j in nb.of(i as usize) {
                                let k = (j as usize).wrapping_sub(a);
                                if k < b - a {
                                    if label[k] == UNSEEN {
                                        label[k] = start as u32;
                                        stack.push(j);
                                    }
                                } else if j > i {
                                    cross.push((i, j));
                                }
                            }
                        }
                        sizes[start - a] = count;
                    }
                    (*cross_out, *stack_out) = (cross, stack);
                });
        });
        for cross in cross.iter() {
            for &(i, j) in cross {
                union(parent, sizes, label[i as usize], label[j as usize]);
            }
        }
        let (label, parent, sizes) = (&*label, &*parent, &*sizes);
        pool.install(|| {
            members.par_chunks_mut(size).enumerate().for_each(|(c, members)| {
                for (r, m) in members.iter_mut().enumerate() {
                    let i = c * size + r;
                    *m = nb.count(i) >= 2 && 2 * sizes[root(parent, label[i]) as usize] as usize > n;
                }
            });
        });
    }
}

impl MembershipRule for PaperRule {
    fn set_threads(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.pool = pool;
    }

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
                if n >= PAR_ROBOTS
                    && let Some(pool) = self.pool.clone()
                {
                    return self.classify_par(nb, n, members, &pool);
                }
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

    /// The union-find on 1 to 5 threads gives the depth-first labelling's flags.
    #[test]
    fn threaded_components_are_the_depth_first_ones() {
        let mut seed = 7u64;
        let mut next = |m: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        let n = 5000;
        // A chain 0-1-...-2699 across chunks with random links between its inner
        // robots: a component of 2,700 (a majority of 5,000) whose ends have one
        // link; then pieces of 10 robots; robots 4990-4999 have no link.
        let mut edges = Vec::new();
        for i in 0..2699u32 {
            edges.push((i, i + 1));
        }
        for _ in 0..300 {
            let (a, b) = (1 + next(2698) as u32, 1 + next(2698) as u32);
            if a != b {
                edges.push((a, b));
            }
        }
        for i in (2700..4990u32).step_by(10) {
            for k in 0..9 {
                edges.push((i + k, i + k + 1));
            }
            edges.push((i, i + 5));
        }
        edges.sort_unstable();
        edges.dedup();
        let nb = graph(n, &edges);
        let mut serial = vec![false; n];
        PaperRule::default().classify(&nb, &mut serial);
        assert_eq!(
            serial.iter().filter(|&&m| m).count(),
            2698,
            "the chain's ends have one link"
        );
        assert!(serial[1..2699].iter().all(|&m| m));
        for threads in 1..=5 {
            let pool = crate::threads::pool(threads).unwrap();
            let mut rule = PaperRule::default();
            rule.set_threads(Some(Arc::new(pool)));
            let mut par = vec![true; n];
            rule.classify(&nb, &mut par);
            assert_eq!(par, serial, "{threads} threads");
            // no majority once the big component is cut in two halves
            let cut: Vec<_> = edges
                .iter()
                .copied()
                .filter(|&(a, b)| (a < 1350) == (b < 1350))
                .collect();
            let cut_nb = graph(n, &cut);
            let (mut p, mut s) = (vec![true; n], vec![true; n]);
            rule.classify(&cut_nb, &mut p);
            PaperRule::default().classify(&cut_nb, &mut s);
            assert_eq!(p, s);
            assert!(!s.iter().any(|&m| m), "{threads} threads");
        }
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
