//! Sharing the kernel's independent work units among the ranks of a group (one process,
//! or the ranks of an MPI job: `mpi_world`, with the `mpi` feature) so that the merged
//! result does not depend on the number of ranks.
//!
//! Units are numbered `0..n` in the serial order; unit `u` belongs to rank `u mod K` of
//! `K` (round robin: neighbouring units, whose costs are alike, land on different ranks).
//! Every unit draws its random numbers from a seed derived from its own index (a class
//! member from its size and number, a pair from its class indices), never from a stream
//! shared with other units, so a unit computes the same bits on whichever rank runs it.
//! Each rank runs its units in increasing order and stops at its first failure; the parts
//! of all ranks travel to every rank (one collective per batch, so a failed rank cannot
//! leave the others waiting), and [`merge`] puts the results back in unit order, or
//! returns the failure of the lowest failed unit, the one a serial run stops at.

use super::PbeError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The processes that share the work, and how their parts travel between them.
pub trait Group {
    /// This process's rank, `0..size()`; rank 0 writes the outputs and the cache.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `part`, in rank order, on every rank (a collective: every rank calls it
    /// once per batch).
    fn all_gather(&self, part: &[u8]) -> Vec<Vec<u8>>;
}

/// A group of one: the single-process run (the build without the `mpi` feature).
#[cfg(any(test, not(feature = "mpi")))]
pub struct Alone;

#[cfg(any(test, not(feature = "mpi")))]
impl Group for Alone {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn all_gather(&self, part: &[u8]) -> Vec<Vec<u8>> {
        vec![part.to_vec()]
    }
}

/// The units of `rank` among `size` ranks: `rank, rank + size, ...` below `units`.
pub fn assigned(units: usize, rank: usize, size: usize) -> impl Iterator<Item = usize> {
    (rank..units).step_by(size.max(1))
}

/// What one rank computed: its finished units, and the unit it stopped at, if one failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part<T> {
    /// `(unit, result)` in increasing unit order.
    pub done: Vec<(usize, T)>,
    /// The first of this rank's units that failed, and why.
    pub failed: Option<(usize, PbeError)>,
}

/// Runs the units of `rank` in increasing order, stopping at the first failure.
pub fn run_part<T>(
    units: usize,
    rank: usize,
    size: usize,
    mut work: impl FnMut(usize) -> Result<T, PbeError>,
) -> Part<T> {
    let mut done = Vec::new();
    for unit in assigned(units, rank, size) {
        match work(unit) {
            Ok(result) => done.push((unit, result)),
            Err(error) => {
                return Part {
                    done,
                    failed: Some((unit, error)),
                }
            }
        }
    }
    Part { done, failed: None }
}

/// The results of all `units` in unit order, whatever the order of `parts`; or the failure
/// of the lowest failed unit; or a run error when a unit is missing or repeated.
pub fn merge<T>(units: usize, parts: Vec<Part<T>>) -> Result<Vec<T>, PbeError> {
    let mut slots: Vec<Option<T>> = (0..units).map(|_| None).collect();
    let mut first_failure: Option<(usize, PbeError)> = None;
    for part in parts {
        if let Some((unit, error)) = part.failed {
            if first_failure.as_ref().is_none_or(|(u, _)| unit < *u) {
                first_failure = Some((unit, error));
            }
        }
        for (unit, result) in part.done {
            match slots.get_mut(unit) {
                Some(slot @ None) => *slot = Some(result),
                _ => {
                    return Err(PbeError::Run(format!(
                        "work unit {unit} of {units} came back twice or does not exist"
                    )))
                }
            }
        }
    }
    if let Some((_, error)) = first_failure {
        return Err(error);
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(unit, slot)| {
            slot.ok_or_else(|| {
                PbeError::Run(format!(
                    "work unit {unit} of {units} came back from no rank"
                ))
            })
        })
        .collect()
}

/// Runs this rank's share of `units` with `work`, exchanges the parts (bit-exact binary
/// encoding) and merges them: every rank gets the same results, or the same error. A run
/// error of another rank is prefixed with its rank.
pub fn share<T: Serialize + DeserializeOwned>(
    group: &dyn Group,
    units: usize,
    work: impl FnMut(usize) -> Result<T, PbeError>,
) -> Result<Vec<T>, PbeError> {
    let (rank, size) = (group.rank(), group.size());
    let mut part = run_part(units, rank, size, work);
    if let Some((_, PbeError::Run(message))) = &mut part.failed {
        if size > 1 {
            *message = format!("rank {rank}: {message}");
        }
    }
    let config = bincode::config::standard();
    // Plain records always encode; an empty part would be refused by every decoder below.
    let bytes = bincode::serde::encode_to_vec(&part, config).unwrap_or_default();
    let parts = group
        .all_gather(&bytes)
        .iter()
        .enumerate()
        .map(|(r, bytes)| {
            bincode::serde::decode_from_slice(bytes, config)
                .map(|(part, _)| part)
                .map_err(|e| PbeError::Run(format!("the results of rank {r} are unreadable: {e}")))
        })
        .collect::<Result<Vec<Part<T>>, PbeError>>()?;
    merge(units, parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use easd::random::Rng;
    use std::sync::{Barrier, Mutex};

    /// A fake unit of work: a few draws from the unit's own seed, and a failure at the
    /// units in `failing`.
    fn work(failing: &[usize]) -> impl FnMut(usize) -> Result<Vec<f64>, PbeError> + '_ {
        move |unit| {
            if failing.contains(&unit) {
                return Err(PbeError::Input(format!("unit {unit} failed")));
            }
            let mut rng = Rng::new(1000 + unit as u64);
            Ok((0..3).map(|_| rng.uniform() / 3.0).collect())
        }
    }

    #[test]
    fn every_unit_belongs_to_exactly_one_rank() {
        for units in 0..20 {
            for size in 1..7 {
                let mut count = vec![0; units];
                for rank in 0..size {
                    assigned(units, rank, size).for_each(|u| count[u] += 1);
                }
                assert!(count.iter().all(|&c| c == 1), "{units} units, {size} ranks");
            }
        }
    }

    #[test]
    fn the_merge_equals_the_serial_run_for_any_rank_count_and_part_order() {
        let serial = merge(13, vec![run_part(13, 0, 1, work(&[]))]).unwrap();
        assert_eq!(serial.len(), 13);
        for size in 2..6 {
            let mut parts: Vec<_> = (0..size)
                .map(|r| run_part(13, r, size, work(&[])))
                .collect();
            assert_eq!(merge(13, parts.clone()), Ok(serial.clone()), "{size} ranks");
            parts.reverse();
            assert_eq!(
                merge(13, parts),
                Ok(serial.clone()),
                "{size} ranks, reversed"
            );
        }
    }

    #[test]
    fn the_failure_is_the_one_a_serial_run_stops_at() {
        let failing = [4, 9];
        let serial = merge(13, vec![run_part(13, 0, 1, work(&failing))]);
        assert_eq!(serial, Err(PbeError::Input("unit 4 failed".into())));
        for size in 2..6 {
            let parts = (0..size)
                .rev()
                .map(|r| run_part(13, r, size, work(&failing)))
                .collect();
            assert_eq!(merge(13, parts), serial, "{size} ranks");
        }
    }

    #[test]
    fn a_lost_or_repeated_unit_is_a_run_error() {
        let mut parts: Vec<_> = (0..3).map(|r| run_part(7, r, 3, work(&[]))).collect();
        let lost = parts[1].done.pop().unwrap();
        assert!(matches!(merge(7, parts.clone()), Err(PbeError::Run(m)) if m.contains("no rank")));
        parts[1].done.push(lost.clone());
        parts[2].done.push(lost);
        assert!(matches!(merge(7, parts), Err(PbeError::Run(m)) if m.contains("twice")));
    }

    /// `size` ranks as threads, exchanging their parts through shared slots.
    struct Threads {
        rank: usize,
        size: usize,
        slots: &'static Mutex<Vec<Vec<u8>>>,
        barrier: &'static Barrier,
    }

    impl Group for Threads {
        fn rank(&self) -> usize {
            self.rank
        }

        fn size(&self) -> usize {
            self.size
        }

        fn all_gather(&self, part: &[u8]) -> Vec<Vec<u8>> {
            self.slots.lock().unwrap()[self.rank] = part.to_vec();
            self.barrier.wait();
            self.slots.lock().unwrap().clone()
        }
    }

    fn share_on_threads(
        size: usize,
        failing: &'static [usize],
    ) -> Vec<Result<Vec<Vec<f64>>, PbeError>> {
        let slots = Box::leak(Box::new(Mutex::new(vec![Vec::new(); size])));
        let barrier = Box::leak(Box::new(Barrier::new(size)));
        let handles: Vec<_> = (0..size)
            .map(|rank| {
                let group = Threads {
                    rank,
                    size,
                    slots,
                    barrier,
                };
                std::thread::spawn(move || share(&group, 11, work(failing)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    }

    #[test]
    fn shared_results_are_bit_identical_on_every_rank() {
        let serial = share(&Alone, 11, work(&[])).unwrap();
        for size in [2, 3, 4] {
            for result in share_on_threads(size, &[]) {
                let bits = |r: &Vec<Vec<f64>>| -> Vec<u64> {
                    r.iter().flatten().map(|x| x.to_bits()).collect()
                };
                assert_eq!(bits(&result.unwrap()), bits(&serial), "{size} ranks");
            }
        }
        // A failure reaches every rank, not only the one that failed.
        for result in share_on_threads(3, &[5]) {
            assert_eq!(result, Err(PbeError::Input("unit 5 failed".into())));
        }
    }
}
