//! `--shard I/N`: which slice of every condition's dyads a run covers.

use serde::{Deserialize, Serialize};

/// Which slice of every condition's dyads a run covers: shard `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

/// A shard that is not `I/N` with `1 <= I <= N`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--shard {0}: expected I/N with 1 <= I <= N, for example 2/3")]
pub struct ShardParseError(pub String);

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `I/N` with `1 <= I <= N` (the same as [`str::parse`]).
    pub fn parse(s: &str) -> Result<Shard, ShardParseError> {
        s.parse()
    }

    /// The dyads of a condition with `dyads` dyads that this shard runs: a contiguous slice,
    /// `[(I-1) D / N, I D / N)`.
    pub fn range(&self, dyads: u32) -> std::ops::Range<u32> {
        let d = dyads as u64;
        let lo = (self.index as u64 - 1) * d / self.count as u64;
        let hi = self.index as u64 * d / self.count as u64;
        lo as u32..hi as u32
    }
}

impl std::str::FromStr for Shard {
    type Err = ShardParseError;

    fn from_str(s: &str) -> Result<Shard, ShardParseError> {
        let err = || ShardParseError(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(err)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(err());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_dyads() {
        for d in [0u32, 1, 7, 50, 101] {
            for n in 1..6 {
                let mut all = Vec::new();
                for i in 1..=n {
                    all.extend(Shard { index: i, count: n }.range(d));
                }
                assert_eq!(all, (0..d).collect::<Vec<_>>(), "{d} dyads in {n} shards");
            }
        }
        assert_eq!("2/3".parse(), Ok(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "a/b", "3", "1/0"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert_eq!(e, ShardParseError(bad.into()));
            assert!(
                e.to_string().starts_with(&format!("--shard {bad}: ")),
                "{e}"
            );
        }
    }

    #[test]
    fn a_shard_reads_back_from_its_display() {
        let s = Shard { index: 3, count: 7 };
        assert_eq!(s.to_string().parse(), Ok(s));
    }
}
