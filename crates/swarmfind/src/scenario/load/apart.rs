//! A hash grid of robots kept apart, for the overlap checks of placed robots
//! (robots.rs) and of robots added by events (imperfect_robots.rs).

use std::collections::HashMap;

use nalgebra::Vector2;

/// Robots that do not overlap, in a hash grid of cells one diameter (of the
/// largest robot) wide: a robot overlapping one of them is reported and left out,
/// so a cell holds a few robots, even when a file piles them on one spot, and
/// each check costs O(1). The overlap checks of placed robots and of robots added
/// by events share it.
pub(super) struct ApartGrid {
    cell: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
}

impl ApartGrid {
    /// An empty grid of cells `cell` m wide (1 m if `cell` is not a positive number).
    pub fn new(cell: f64) -> Self {
        ApartGrid {
            cell: if cell.is_finite() && cell > 0.0 { cell } else { 1.0 },
            cells: HashMap::new(),
        }
    }

    fn key(&self, p: Vector2<f64>) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// Forgets every robot.
    pub fn clear(&mut self) {
        self.cells.clear();
    }

    /// Keeps robot `id` at `p`.
    pub fn insert(&mut self, p: Vector2<f64>, id: usize) {
        let key = self.key(p);
        self.cells.entry(key).or_default().push(id);
    }

    /// The robots kept in the cells next to `p`'s, cell by cell, each in the
    /// order it was kept.
    pub fn near(&self, p: Vector2<f64>) -> impl Iterator<Item = usize> + '_ {
        let (kx, ky) = self.key(p);
        (-1..=1)
            .flat_map(move |dx| (-1..=1).map(move |dy| (kx + dx, ky + dy)))
            .filter_map(|c| self.cells.get(&c))
            .flatten()
            .copied()
    }
}
