//! How many runs one `swarmfind sweep` call may take on without being told to:
//! a grid product of millions of runs is refused at once (each run writes a
//! directory; such a sweep would run for days and fill a disk), unless the call
//! asks for it (`--allow-large`) or is one shard of few enough runs.

use std::path::Path;

use super::spec::{Shard, Sweep};
use crate::error::{Error, InputError, Result};
use crate::scenario::source::SourceMap;

/// The most runs one call (a whole sweep, or one shard) takes on without `allow_large`.
pub const DEFAULT_MAX_RUNS: usize = 100_000;

/// Runs in shard `shard` of `total` runs: the ids `< total` with `id % n == k - 1`.
pub fn shard_len(total: usize, shard: Option<Shard>) -> usize {
    match shard {
        None => total,
        Some(s) => (total + s.n - s.k) / s.n,
    }
}

/// Refuses `sweep` (or its shard) if it has more than [`DEFAULT_MAX_RUNS`] runs
/// and `allow_large` is not set: an input error at the sweep file's `[grid]`.
pub fn check_size(sweep: &Sweep, shard: Option<Shard>, allow_large: bool) -> Result<()> {
    let total = sweep.len();
    let runs = shard_len(total, shard);
    if allow_large || runs <= DEFAULT_MAX_RUNS {
        return Ok(());
    }
    let which = match shard {
        Some(s) => format!("shard {s} of this sweep holds {runs} of its {total} runs"),
        None => format!("the grid and the seeds make {total} runs"),
    };
    let message = format!(
        "{which}, more than the {DEFAULT_MAX_RUNS} one call takes on unasked (each run writes a directory); \
         split it into shards (--shard K/N), shrink the grid, or pass --allow-large"
    );
    Err(Error::input(located(&sweep.file, message)))
}

/// The error at the sweep file's `[grid]` (line 1 if the file cannot be read again).
fn located(file: &Path, message: String) -> InputError {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).unwrap_or_default();
    match SourceMap::parse(&name, &text) {
        Ok(src) => src.error_at("grid", message),
        Err(_) => InputError {
            file: name,
            line: 1,
            column: 1,
            field: "grid".into(),
            message,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_lengths_add_up() {
        for total in [0, 1, 7, 12, 100_001] {
            for n in 1..=5 {
                let sum: usize = (1..=n).map(|k| shard_len(total, Some(Shard { k, n }))).sum();
                assert_eq!(sum, total, "{total} in {n}");
                for k in 1..=n {
                    let by_hand = (0..total).filter(|&id| Shard { k, n }.holds(id)).count();
                    assert_eq!(shard_len(total, Some(Shard { k, n })), by_hand);
                }
            }
        }
        assert_eq!(shard_len(12, None), 12);
    }
}
