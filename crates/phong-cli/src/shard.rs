//! `--shard K/N`: one deterministic slice of a batch's sorted inputs or a
//! turntable's frames, so that N processes (a Slurm job array, a Kubernetes
//! Indexed Job, N machines) render everything exactly once between them.
//!
//! Item i belongs to shard i mod N: the slices are disjoint, together they
//! are everything, and each holds every N-th item, so that models of one
//! folder (often alike in size) spread over the shards.

use anyhow::{anyhow, bail, Result};
use clap::Args;

#[derive(Args, Clone, Debug, Default)]
pub struct ShardArgs {
    /// Render only slice K of N (K from 0 to N-1); without it, a Slurm job
    /// array's or a Kubernetes Indexed Job's index is used where set
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The number of shards, with a Kubernetes Indexed Job's JOB_COMPLETION_INDEX
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
}

/// One slice: `index` of `count`, and where it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
    pub from: String,
}

impl Shard {
    /// The items of this slice, with their indices in the whole list.
    pub fn take<T>(&self, items: Vec<T>) -> Vec<(usize, T)> {
        items.into_iter().enumerate().filter(|(i, _)| i % self.count == self.index).collect()
    }
}

impl ShardArgs {
    /// The slice to render: `--shard`, else the environment's (`env` reads
    /// a variable), else `None` (everything).
    pub fn shard(&self, env: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
        if let Some(s) = &self.shard {
            if self.shards.is_some() {
                bail!("--shards: expected either --shard K/N or --shards N, not both");
            }
            let bad = || anyhow!("--shard {s}: expected K/N, K from 0 to N-1");
            let (k, n) = s.split_once('/').ok_or_else(bad)?;
            let (index, count): (usize, usize) =
                (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
            if index >= count {
                return Err(bad());
            }
            return Ok(Some(Shard { index, count, from: "--shard".into() }));
        }
        let number = |name: &str| -> Result<Option<usize>> {
            env(name).map(|v| v.trim().parse().map_err(|_| anyhow!("{name}={v}: expected a whole number"))).transpose()
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let count = match (number("SLURM_ARRAY_TASK_COUNT")?, number("SLURM_ARRAY_TASK_MAX")?) {
                (Some(c), _) => c,
                (None, Some(max)) if max >= min => (max - min) / step + 1,
                _ => bail!(
                    "SLURM_ARRAY_TASK_ID={id}: expected SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MIN/MAX beside it"
                ),
            };
            let index = id.checked_sub(min).map(|d| d / step).filter(|&i| i < count).ok_or_else(|| {
                anyhow!("SLURM_ARRAY_TASK_ID={id}: expected an index from {min} in a job array of {count} tasks")
            })?;
            return Ok(Some(Shard { index, count, from: "SLURM_ARRAY_TASK_ID".into() }));
        }
        if let Some(count) = self.shards {
            if count == 0 {
                bail!("--shards 0: expected at least 1");
            }
            let index = number("JOB_COMPLETION_INDEX")?
                .ok_or_else(|| anyhow!("--shards {count}: expected JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) in the environment, or --shard K/N"))?;
            if index >= count {
                bail!("JOB_COMPLETION_INDEX={index}: expected an index below --shards {count}");
            }
            return Ok(Some(Shard { index, count, from: "JOB_COMPLETION_INDEX".into() }));
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| vars.iter().find(|v| v.0 == name).map(|v| v.1.to_string())
    }

    #[test]
    fn shards_are_disjoint_and_complete() {
        for count in 1..6 {
            let mut seen = vec![0; 17];
            for index in 0..count {
                let shard = Shard { index, count, from: String::new() };
                for (i, _) in shard.take((0..17).collect()) {
                    seen[i] += 1;
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{count}: {seen:?}");
        }
    }

    #[test]
    fn the_slice_comes_from_the_flag_slurm_or_kubernetes() {
        let flag = ShardArgs { shard: Some("1/2".into()), shards: None };
        assert_eq!(flag.shard(env(&[])).unwrap().map(|s| (s.index, s.count)), Some((1, 2)));
        let none = ShardArgs::default();
        assert_eq!(none.shard(env(&[])).unwrap(), None);
        let slurm = [("SLURM_ARRAY_TASK_ID", "5"), ("SLURM_ARRAY_TASK_MIN", "3"), ("SLURM_ARRAY_TASK_MAX", "6")];
        assert_eq!(none.shard(env(&slurm)).unwrap().map(|s| (s.index, s.count)), Some((2, 4)));
        let slurm = [("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        assert_eq!(none.shard(env(&slurm)).unwrap().map(|s| (s.index, s.count)), Some((2, 4)));
        let k8s = ShardArgs { shard: None, shards: Some(3) };
        let s = k8s.shard(env(&[("JOB_COMPLETION_INDEX", "2")])).unwrap().unwrap();
        assert_eq!((s.index, s.count, s.from.as_str()), (2, 3, "JOB_COMPLETION_INDEX"));
        for bad in ["2/2", "1", "a/b", "-1/3"] {
            assert!(ShardArgs { shard: Some(bad.into()), shards: None }.shard(env(&[])).is_err(), "{bad}");
        }
        assert!(k8s.shard(env(&[])).is_err(), "--shards without the index");
        assert!(none.shard(env(&[("SLURM_ARRAY_TASK_ID", "1")])).is_err(), "no count");
    }
}
