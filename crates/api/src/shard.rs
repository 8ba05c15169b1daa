//! A batch's share for one of several processes (a scheduler's array jobs): shard
//! `I` of `N` takes a deterministic part of the inputs, the parts balanced by the
//! files' sizes, together every input once.
//!
//! Balancing is the longest-processing-time rule (R. L. Graham, "Bounds on
//! multiprocessing timing anomalies", SIAM J. Appl. Math. 17, 1969): the files
//! from largest to smallest, each to the shard with the fewest bytes so far (the
//! lowest-numbered on a tie), so no shard holds more than 4/3 of the best
//! possible largest share. The order of the inputs decides ties among equal
//! sizes, so every process of an array computes the same split from the same list.

use std::str::FromStr;

/// Shard `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// Why a shard could not be named.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("{0:?}: a shard is I/N, 1 <= I <= N (or auto)")]
    Syntax(String),
    #[error("auto: {0} is not set (not in a Slurm array job?)")]
    NotInArray(&'static str),
    #[error("auto: {name}={value} is not a whole number")]
    NotANumber { name: &'static str, value: String },
    #[error("auto: task {id} is not one of the array's {count} tasks (from {min}, step {step})")]
    OutOfArray {
        id: usize,
        min: usize,
        step: usize,
        count: usize,
    },
}

impl FromStr for Shard {
    type Err = ShardError;

    /// `I/N` with `I` counted from 1, or `auto` ([`Shard::from_slurm`] on this
    /// process's environment).
    fn from_str(text: &str) -> Result<Shard, ShardError> {
        if text == "auto" {
            return Shard::from_slurm(|name| std::env::var(name).ok());
        }
        let bad = || ShardError::Syntax(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

impl Shard {
    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID` and
    /// `SLURM_ARRAY_TASK_COUNT` (with `SLURM_ARRAY_TASK_MIN` and `_STEP`, so that
    /// `--array=1-8`, `0-7` and `0-14:2` all number their tasks 1 to 8).
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
        let number = |name: &'static str, default: Option<usize>| -> Result<usize, ShardError> {
            match var(name) {
                Some(value) => value.trim().parse().map_err(|_| ShardError::NotANumber {
                    name,
                    value: value.clone(),
                }),
                None => default.ok_or(ShardError::NotInArray(name)),
            }
        };
        let id = number("SLURM_ARRAY_TASK_ID", None)?;
        let count = number("SLURM_ARRAY_TASK_COUNT", None)?;
        let min = number("SLURM_ARRAY_TASK_MIN", Some(0))?;
        let step = number("SLURM_ARRAY_TASK_STEP", Some(1))?.max(1);
        let out = ShardError::OutOfArray {
            id,
            min,
            step,
            count,
        };
        let offset = id.checked_sub(min).ok_or(out.clone())?;
        if offset % step != 0 || offset / step >= count {
            return Err(out);
        }
        Ok(Shard {
            index: offset / step,
            count,
        })
    }

    /// The positions (ascending) of this shard's inputs among inputs of `sizes`
    /// bytes (see the module doc).
    pub fn select(&self, sizes: &[u64]) -> Vec<usize> {
        let mut order: Vec<usize> = (0..sizes.len()).collect();
        order.sort_by_key(|&i| (std::cmp::Reverse(sizes[i]), i));
        let mut load = vec![0u64; self.count.max(1)];
        let mut mine = Vec::new();
        for i in order {
            let lightest = (0..load.len()).min_by_key(|&s| (load[s], s)).unwrap_or(0);
            load[lightest] += sizes[i].max(1);
            if lightest == self.index {
                mine.push(i);
            }
        }
        mine.sort_unstable();
        mine
    }
}

/// The bytes of an input: a file's length, a folder's (a case) the sum of its
/// files' (symlinks not followed); 0 for what cannot be read, which its reader
/// then reports.
pub fn input_bytes(path: &std::path::Path) -> u64 {
    fn walk(path: &std::path::Path, depth: usize) -> u64 {
        let Ok(meta) = std::fs::symlink_metadata(path) else {
            return 0;
        };
        if meta.is_file() {
            return meta.len();
        }
        if !meta.is_dir() || depth == 0 {
            return 0;
        }
        std::fs::read_dir(path)
            .map(|entries| {
                entries
                    .filter_map(Result::ok)
                    .map(|e| walk(&e.path(), depth - 1))
                    .sum()
            })
            .unwrap_or(0)
    }
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => m.len(),
        Ok(m) if m.is_dir() => walk(path, 8),
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_from_one() {
        assert_eq!("2/5".parse(), Ok(Shard { index: 1, count: 5 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard { index: 1, count: 5 }.to_string(), "2/5");
    }

    #[test]
    fn slurm_arrays_number_their_tasks_from_their_first() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        let from = |p| Shard::from_slurm(env(p));
        assert_eq!(
            from(&[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
                ("SLURM_ARRAY_TASK_MIN", "1")
            ]),
            Ok(Shard { index: 2, count: 8 })
        );
        assert_eq!(
            from(&[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "8")
            ]),
            Ok(Shard { index: 0, count: 8 })
        );
        assert_eq!(
            from(&[
                ("SLURM_ARRAY_TASK_ID", "14"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_STEP", "2")
            ]),
            Ok(Shard { index: 7, count: 8 })
        );
        assert_eq!(
            from(&[]),
            Err(ShardError::NotInArray("SLURM_ARRAY_TASK_ID"))
        );
        assert!(from(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "8")
        ])
        .is_err());
    }

    #[test]
    fn shards_cover_every_input_once_and_balance_bytes() {
        let sizes: Vec<u64> = (0..103).map(|i| (i * 7919 % 1000 + 1) as u64).collect();
        let n = 4;
        let mut seen = vec![0; sizes.len()];
        let mut loads = Vec::new();
        for index in 0..n {
            let mine = Shard { index, count: n }.select(&sizes);
            assert!(mine.windows(2).all(|w| w[0] < w[1]));
            for &i in &mine {
                seen[i] += 1;
            }
            loads.push(mine.iter().map(|&i| sizes[i]).sum::<u64>());
        }
        assert!(seen.iter().all(|&s| s == 1));
        let (lo, hi) = (loads.iter().min().copied(), loads.iter().max().copied());
        let (lo, hi) = (lo.unwrap_or(0) as f64, hi.unwrap_or(0) as f64);
        assert!(hi / lo < 1.02, "loads {loads:?}");
        // The same list gives the same split.
        assert_eq!(
            Shard { index: 2, count: n }.select(&sizes),
            Shard { index: 2, count: n }.select(&sizes)
        );
    }
}
