//! Sharing the kernel's independent work units among the ranks of a group (one process,
//! or the ranks of an MPI job: `mpi_world`, with the `mpi` feature) so that the merged
//! result does not depend on the number of ranks.
//!
//! Units are numbered `0..n` in the serial order; unit `u` belongs to rank `u mod K` of
//! `K` (round robin: neighbouring units, whose costs are alike, land on different ranks).
//! Every unit draws its random numbers from a seed derived from its own index (a class
//! member from its size and number, a pair from its class indices), never from a stream
//! shared with other units, so a unit computes the same bits on whichever rank runs it.
//! Each rank runs its units, the dearest first, on one or more lanes at once (threads
//! with a service connection each, [`run_part`]), and after a failure only the units
//! below it; the parts of all ranks travel to every rank (one collective per batch, so a
//! failed rank cannot leave the others waiting), and [`merge`] puts the results back in
//! unit order, or returns the failure of the lowest failed unit, the one a serial run
//! stops at.

use super::PbeError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// Runs the units of `rank` on `lanes` threads at once. Each lane takes the rank's next
/// unit, the dearest first by `cost` (ties in unit order; a long unit started last would
/// leave the other lanes idle), and keeps its own state `open()`, made in its own thread
/// at its first unit (a service connection: one request at a time each). After a failure
/// the lanes take only units below the lowest failure so far, so every unit below it is
/// run and the failure kept is the one a serial run stops at.
pub fn run_part<T: Send, S>(
    units: usize,
    (rank, size): (usize, usize),
    lanes: usize,
    cost: impl Fn(usize) -> usize,
    open: impl Fn() -> Result<S, PbeError> + Sync,
    work: impl Fn(usize, &mut S) -> Result<T, PbeError> + Sync,
) -> Part<T> {
    let mut mine: Vec<usize> = assigned(units, rank, size).collect();
    mine.sort_by_key(|&u| std::cmp::Reverse(cost(u)));
    let next = AtomicUsize::new(0);
    let lowest_failure = AtomicUsize::new(usize::MAX);
    let lane = || {
        let mut part = Part {
            done: Vec::new(),
            failed: None,
        };
        let mut state = None;
        while let Some(&unit) = mine.get(next.fetch_add(1, Ordering::SeqCst)) {
            if unit > lowest_failure.load(Ordering::SeqCst) {
                continue;
            }
            let result = match &mut state {
                Some(state) => work(unit, state),
                None => open().and_then(|s| work(unit, state.insert(s))),
            };
            match result {
                Ok(result) => part.done.push((unit, result)),
                Err(error) => {
                    lowest_failure.fetch_min(unit, Ordering::SeqCst);
                    if part.failed.as_ref().is_none_or(|(u, _)| unit < *u) {
                        part.failed = Some((unit, error));
                    }
                }
            }
        }
        part
    };
    let parts: Vec<Part<T>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..lanes.clamp(1, mine.len().max(1)))
            .map(|_| scope.spawn(lane))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    let mut done: Vec<(usize, T)> = Vec::with_capacity(mine.len());
    let mut failed: Option<(usize, PbeError)> = None;
    for part in parts {
        done.extend(part.done);
        if let Some((unit, error)) = part.failed {
            if failed.as_ref().is_none_or(|(u, _)| unit < *u) {
                failed = Some((unit, error));
            }
        }
    }
    done.sort_by_key(|&(unit, _)| unit);
    Part { done, failed }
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

/// Runs this rank's share of `units` with `work` on `lanes` lanes, the dearest by `cost`
/// first ([`run_part`]), exchanges the parts (bit-exact binary encoding) and merges them:
/// every rank gets the same results, or the same error. A run error of another rank is
/// prefixed with its rank.
pub fn share<T: Serialize + DeserializeOwned + Send, S>(
    group: &dyn Group,
    units: usize,
    lanes: usize,
    cost: impl Fn(usize) -> usize,
    open: impl Fn() -> Result<S, PbeError> + Sync,
    work: impl Fn(usize, &mut S) -> Result<T, PbeError> + Sync,
) -> Result<Vec<T>, PbeError> {
    let (rank, size) = (group.rank(), group.size());
    let mut part = run_part(units, (rank, size), lanes, cost, open, work);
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
    fn work(
        failing: &[usize],
    ) -> impl Fn(usize, &mut ()) -> Result<Vec<f64>, PbeError> + Sync + '_ {
        move |unit, _| {
            if failing.contains(&unit) {
                return Err(PbeError::Input(format!("unit {unit} failed")));
            }
            let mut rng = Rng::new(1000 + unit as u64);
            Ok((0..3).map(|_| rng.uniform() / 3.0).collect())
        }
    }

    /// The lanes' state of the fake work: none.
    fn no_state() -> Result<(), PbeError> {
        Ok(())
    }

    /// Orders of taking the units: in order, in reverse, shuffled.
    const COSTS: [fn(usize) -> usize; 3] = [|_| 0, |u| u, |u| u * 7 % 5];

    /// Every (ranks, lanes, cost) of 1 to 5 ranks, the given lanes and the three costs.
    fn cases(lanes: [usize; 4]) -> impl Iterator<Item = (usize, usize, usize)> {
        (1..6).flat_map(move |size| {
            lanes
                .into_iter()
                .flat_map(move |l| (0..COSTS.len()).map(move |c| (size, l, c)))
        })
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
    fn the_merge_equals_the_serial_run_for_any_rank_and_lane_count_and_part_order() {
        let serial = merge(
            13,
            vec![run_part(13, (0, 1), 1, |_| 0, no_state, work(&[]))],
        )
        .unwrap();
        assert_eq!(serial.len(), 13);
        for (size, lanes, cost) in cases([1, 2, 3, 20]) {
            let mut parts: Vec<_> = (0..size)
                .map(|r| run_part(13, (r, size), lanes, COSTS[cost], no_state, work(&[])))
                .collect();
            let case = format!("{size} ranks, {lanes} lanes, cost {cost}");
            assert_eq!(merge(13, parts.clone()), Ok(serial.clone()), "{case}");
            parts.reverse();
            assert_eq!(merge(13, parts), Ok(serial.clone()), "{case}, reversed");
        }
    }

    #[test]
    fn lanes_run_at_once_each_with_the_state_it_opened() {
        // Three lanes over nine units of 50 ms: a lane opens its state (numbered as opened)
        // at its first unit and works with it only, so at most three are opened (at least
        // two: a lane starting late on a loaded machine may find no unit left), and at
        // some moment two units run at once.
        let (opened, running, most) = (
            AtomicUsize::new(0),
            AtomicUsize::new(0),
            AtomicUsize::new(0),
        );
        let open = || Ok(opened.fetch_add(1, Ordering::SeqCst));
        let part = run_part(
            9,
            (0, 1),
            3,
            |_| 0,
            open,
            |unit, lane: &mut usize| {
                let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                most.fetch_max(now, Ordering::SeqCst);
                std::thread::sleep(std::time::Duration::from_millis(50));
                running.fetch_sub(1, Ordering::SeqCst);
                Ok((unit, *lane))
            },
        );
        assert_eq!(part.failed, None);
        let units: Vec<usize> = part.done.iter().map(|&(u, _)| u).collect();
        assert_eq!(
            units,
            (0..9).collect::<Vec<_>>(),
            "every unit once, in order"
        );
        assert!(part
            .done
            .iter()
            .all(|&(u, (unit, lane))| u == unit && lane < 3));
        let opened = opened.load(Ordering::SeqCst);
        assert!((2..=3).contains(&opened), "{opened} states for three lanes");
        assert!(most.load(Ordering::SeqCst) >= 2, "no two units ran at once");
    }

    #[test]
    fn the_failure_is_the_one_a_serial_run_stops_at() {
        let failing = [4, 9];
        let serial = merge(
            13,
            vec![run_part(13, (0, 1), 1, |_| 0, no_state, work(&failing))],
        );
        assert_eq!(serial, Err(PbeError::Input("unit 4 failed".into())));
        for (size, lanes, cost) in cases([1, 2, 3, 4]) {
            let parts = (0..size)
                .rev()
                .map(|r| run_part(13, (r, size), lanes, COSTS[cost], no_state, work(&failing)))
                .collect();
            let case = format!("{size} ranks, {lanes} lanes, cost {cost}");
            assert_eq!(merge(13, parts), serial, "{case}");
        }
    }

    #[test]
    fn a_lost_or_repeated_unit_is_a_run_error() {
        let mut parts: Vec<_> = (0..3)
            .map(|r| run_part(7, (r, 3), 1, |_| 0, no_state, work(&[])))
            .collect();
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
                std::thread::spawn(move || share(&group, 11, 2, |u| u % 3, no_state, work(failing)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    }

    #[test]
    fn shared_results_are_bit_identical_on_every_rank() {
        let serial = share(&Alone, 11, 1, |_| 0, no_state, work(&[])).unwrap();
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
