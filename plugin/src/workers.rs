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

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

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
