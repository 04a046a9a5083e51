//! What the controller sees: a snapshot of the robots, the target, and the sensed sets.

use nalgebra::Vector2;

/// The compressed-rows mechanics that [`Neighbours`] and [`ObstacleHits`] share:
/// robot i's items are `items[offsets[i]..offsets[i + 1]]`.
mod rows {
    /// Empties the rows, keeping the memory.
    pub fn clear<T>(offsets: &mut Vec<u32>, items: &mut Vec<T>) {
        offsets.clear();
        offsets.push(0);
        items.clear();
    }

    /// Closes the row being filled.
    pub fn end_row<T>(offsets: &mut Vec<u32>, items: &[T]) {
        offsets.push(items.len() as u32);
    }

    /// Row `i`.
    pub fn row<'a, T>(offsets: &[u32], items: &'a [T], i: usize) -> &'a [T] {
        &items[offsets[i] as usize..offsets[i + 1] as usize]
    }
}

/// Neighbour sets `N_i^alpha` (eq. 2) in compressed rows: robot i's neighbours are
/// `indices[offsets[i]..offsets[i + 1]]`, in ascending order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Neighbours {
    /// Row starts, one more than the number of robots.
    pub offsets: Vec<u32>,
    /// Neighbour indices.
    pub indices: Vec<u32>,
}

impl Neighbours {
    /// Empties the sets, keeping the memory.
    pub fn clear(&mut self) {
        rows::clear(&mut self.offsets, &mut self.indices);
    }

    /// Closes robot `offsets.len() - 1`'s row.
    pub fn end_row(&mut self) {
        rows::end_row(&mut self.offsets, &self.indices);
    }

    /// Number of robots described.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when no robot is described.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Robot i's neighbours.
    pub fn of(&self, i: usize) -> &[u32] {
        rows::row(&self.offsets, &self.indices, i)
    }

    /// `N_i(t)`, the number of robot i's neighbours.
    pub fn count(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }

    /// Builds the (symmetric) sets of `n` robots from unordered pairs, each given
    /// once; rows come out in ascending order (already so when the pairs are
    /// sorted with `i < j` in each, which skips sorting the rows). `cursor` is
    /// scratch space.
    pub fn fill_from_pairs(&mut self, n: usize, pairs: &[(u32, u32)], cursor: &mut Vec<u32>) {
        self.scatter_pairs(n, pairs, cursor);
        // Sorted pairs with i < j fill row k with its i < k in ascending order, then
        // its j > k. (The ideal backend's pairs come in either orientation.)
        if !(pairs.iter().all(|&(i, j)| i < j) && pairs.is_sorted()) {
            for k in 0..n {
                self.indices[self.offsets[k] as usize..self.offsets[k + 1] as usize].sort_unstable();
            }
        }
    }

    /// Builds the (symmetric) sets of `n` robots from unordered pairs, each given
    /// once, in the order the pairs give them: rows are not sorted (see
    /// [`Neighbours::fill_from_pairs`]). `cursor` is scratch space.
    pub fn scatter_pairs(&mut self, n: usize, pairs: &[(u32, u32)], cursor: &mut Vec<u32>) {
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for &(i, j) in pairs {
            self.offsets[i as usize + 1] += 1;
            self.offsets[j as usize + 1] += 1;
        }
        for k in 0..n {
            self.offsets[k + 1] += self.offsets[k];
        }
        cursor.clear();
        cursor.extend_from_slice(&self.offsets[..n]);
        self.indices.clear();
        self.indices.resize(2 * pairs.len(), 0);
        for &(i, j) in pairs {
            self.indices[cursor[i as usize] as usize] = j;
            cursor[i as usize] += 1;
            self.indices[cursor[j as usize] as usize] = i;
            cursor[j as usize] += 1;
        }
    }

    /// Builds the sets from rows of neighbour indices (tests and tools).
    pub fn from_rows(rows: &[Vec<u32>]) -> Self {
        let mut n = Neighbours::default();
        n.clear();
        for row in rows {
            n.indices.extend_from_slice(row);
            n.end_row();
        }
        n
    }
}

/// One obstacle within `r_beta` of a robot (eq. 17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleHit {
    /// Obstacle index.
    pub obstacle: u32,
    /// Centre-to-surface distance, m (negative inside the obstacle).
    pub distance: f64,
    /// Unit normal from the surface towards the robot, `n_i^o`.
    pub normal: Vector2<f64>,
}

/// Obstacle sets `N_i^beta` in compressed rows, ascending by obstacle index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObstacleHits {
    /// Row starts, one more than the number of robots.
    pub offsets: Vec<u32>,
    /// The hits.
    pub hits: Vec<ObstacleHit>,
}

impl ObstacleHits {
    /// Empties the sets, keeping the memory.
    pub fn clear(&mut self) {
        rows::clear(&mut self.offsets, &mut self.hits);
    }

    /// Closes the current robot's row.
    pub fn end_row(&mut self) {
        rows::end_row(&mut self.offsets, &self.hits);
    }

    /// Robot i's obstacles.
    pub fn of(&self, i: usize) -> &[ObstacleHit] {
        rows::row(&self.offsets, &self.hits, i)
    }
}

/// What an observer robot senses of one neighbour under imperfect sensing
/// (`[sensing]`): its position and velocity with noise and delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The neighbour's sensed centre, m.
    pub position: Vector2<f64>,
    /// The neighbour's sensed velocity, m/s.
    pub velocity: Vector2<f64>,
}

/// Everything a backend senses at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensing {
    /// `N_i^alpha`; symmetric (j is in i's set iff i is in j's), as eq. 2 is.
    pub neighbours: Neighbours,
    /// `N_i^beta`.
    pub obstacles: ObstacleHits,
    /// Squared distance of the closest pair of neighbours, m^2 (infinite without pairs).
    pub closest_pair_sq: f64,
    /// Under imperfect sensing, what each robot senses of each of its neighbours,
    /// parallel to `neighbours.indices` (robot i's of its neighbour
    /// `neighbours.indices[k]` is `observed[k]`); the sets are then not
    /// symmetric. Empty when sensing is perfect: the controller reads the
    /// neighbours' true states from the snapshot.
    pub observed: Vec<Observation>,
}

impl Default for Sensing {
    fn default() -> Self {
        Sensing {
            neighbours: Neighbours::default(),
            obstacles: ObstacleHits::default(),
            closest_pair_sq: f64::INFINITY,
            observed: Vec::new(),
        }
    }
}

/// Position and velocity of the target at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetState {
    /// m.
    pub position: Vector2<f64>,
    /// m/s.
    pub velocity: Vector2<f64>,
}

/// The state the controller computes its forces from: what the robots sense now.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// Simulated time, s.
    pub t: f64,
    /// Robot centres, m.
    pub positions: &'a [Vector2<f64>],
    /// Robot velocities, m/s.
    pub velocities: &'a [Vector2<f64>],
    /// The target now.
    pub target: TargetState,
    /// Neighbour and obstacle sets, with their distances and normals.
    pub sensing: &'a Sensing,
    /// Membership flags, as the scenario's rule classified them (`true`: member).
    pub members: &'a [bool],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_from_pairs_gives_ascending_rows_from_sorted_and_unsorted_pairs() {
        let expect = Neighbours::from_rows(&[vec![1, 3], vec![0, 2, 3], vec![1], vec![0, 1]]);
        let mut cursor = Vec::new();
        for pairs in [
            [(0, 1), (0, 3), (1, 2), (1, 3)],
            [(1, 3), (0, 3), (1, 2), (0, 1)],
            // Sorted, but not every pair has i < j.
            [(0, 1), (1, 2), (1, 3), (3, 0)],
        ] {
            let mut n = Neighbours::default();
            n.fill_from_pairs(4, &pairs, &mut cursor);
            assert_eq!(n, expect, "from {pairs:?}");
        }
    }
}
