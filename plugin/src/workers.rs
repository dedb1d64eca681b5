//! The threads the engine computes on.
//!
//! The dense kernels split their work over rayon's threads. Called from a thread outside
//! the pool, each parallel part is handed to the pool while the caller waits; between the
//! parts the pool's idle threads spin (yielding) for a while before they sleep, and so
//! compete with the caller's serial work for the cores. Run on one of the pool's own
//! threads instead, a computation's serial parts take a core that no spinning thread
//! shares. On the project's 2-core machine the README main job took 6.5-7.2 s with its
//! requests computed beside the pool and 5.3-6.3 s with them computed on it
//! (docs/performance.md, "Where the work runs").

/// A pool of threads of its own, on which a caller runs a whole computation (serial parts
/// included); its parallel parts stay in the same pool.
pub struct Workers {
    pool: rayon::ThreadPool,
}

impl Workers {
    /// A pool of as many threads as the machine has cores (or `RAYON_NUM_THREADS`), named
    /// `{name}-{k}`.
    pub fn new(name: &str) -> Result<Self, rayon::ThreadPoolBuildError> {
        let name = name.to_owned();
        let pool = rayon::ThreadPoolBuilder::new()
            .thread_name(move |k| format!("{name}-{k}"))
            .build()?;
        Ok(Self { pool })
    }

    /// Runs `work` on one of the pool's threads and returns what it returns.
    pub fn run<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        self.pool.install(work)
    }

    /// Threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

/// The serial loop `for (k, e) in entries, for (slot, r) in rows_of(e): add(&mut rows[r],
/// k, e, slot)` on every thread: `rows` is split into one contiguous range per thread,
/// each thread visits every entry and adds only those routed to its range. Each row gets
/// its entries in the serial loop's order, so the result is the serial one bit for bit
/// (sums included); the visits cost `threads x entries` cheap tests.
pub(crate) fn scatter_in_order<R: Send, E: Sync, const K: usize>(
    rows: &mut [R],
    entries: &[E],
    rows_of: impl Fn(&E) -> [usize; K] + Sync,
    add: impl Fn(&mut R, usize, &E, usize) + Sync,
) {
    use rayon::prelude::*;
    let per_thread = rows.len().div_ceil(rayon::current_num_threads()).max(1);
    rows.par_chunks_mut(per_thread)
        .enumerate()
        .for_each(|(chunk, own)| {
            let start = chunk * per_thread;
            for (k, entry) in entries.iter().enumerate() {
                for (slot, row) in rows_of(entry).into_iter().enumerate() {
                    if let Some(r) = row.checked_sub(start).and_then(|r| own.get_mut(r)) {
                        add(r, k, entry, slot);
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn scattering_in_parallel_keeps_the_serial_order() {
        // Entries (i, j) routed to rows i and j (i = j twice), on a pool of three threads
        // so that the rows split in three: every row must hold exactly the serial loop's
        // (entry, slot) sequence.
        let entries: Vec<[usize; 2]> = (0..500).map(|k| [(7 * k) % 31, (k * k) % 31]).collect();
        let mut serial = vec![Vec::new(); 31];
        for (k, e) in entries.iter().enumerate() {
            for (slot, &r) in e.iter().enumerate() {
                serial[r].push((k, slot));
            }
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut parallel = vec![Vec::new(); 31];
        pool.install(|| {
            scatter_in_order(
                &mut parallel,
                &entries,
                |e| *e,
                |row, k, _, slot| row.push((k, slot)),
            )
        });
        assert_eq!(parallel, serial);
    }

    #[test]
    fn work_runs_on_the_pool_and_its_parallel_parts_stay_there() {
        let workers = Workers::new("test-workers").unwrap();
        let (name, threads, parts) = workers.run(|| {
            let names: Vec<String> = (0..64)
                .into_par_iter()
                .map(|_| std::thread::current().name().unwrap_or("").to_owned())
                .collect();
            (
                std::thread::current().name().map(str::to_owned),
                rayon::current_num_threads(),
                names,
            )
        });
        assert!(name.is_some_and(|n| n.starts_with("test-workers-")));
        assert_eq!(threads, workers.threads());
        assert!(
            parts.iter().all(|n| n.starts_with("test-workers-")),
            "{parts:?}"
        );
    }
}
