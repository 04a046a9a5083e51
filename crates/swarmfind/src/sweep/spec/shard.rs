//! Shards: shard `K` of `N` runs the run ids with `id % N == K - 1`.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Shard `k` of `n` (1-based): the runs whose `id % n == k - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, from 1 to `n`.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Whether run `id` belongs to this shard.
    pub fn holds(self, id: usize) -> bool {
        id % self.n == self.k - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("expected K/N with 1 <= K <= N (shard K of N), e.g. 2/8; got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(format!("the number of shards N must be at least 1; got `{s}`"));
        }
        if k == 0 || k > n {
            return Err(format!("the shard K must be from 1 to N = {n}; got `{s}`"));
        }
        Ok(Shard { k, n })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "x", "1/0", "1", "/3", "1/3/4", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let s = Shard { k: 2, n: 3 };
        assert_eq!((0..9).filter(|&i| s.holds(i)).collect::<Vec<_>>(), vec![1, 4, 7]);
    }
}
