//! The service's workers: a fixed number of threads, each answering one request at a time
//! with the shared [`Engine`], so that one long request does not hold up the others. Each
//! computes its requests on a thread pool of its own ([`Workers`]): their serial parts then
//! share no core with spinning pool threads, and one request's parallel parts never wait
//! behind another's.
//!
//! The pool knows nothing of iceoryx2 (its ports stay on the serving thread,
//! [`super::serve`]): a [`Job`] carries a copy of the request header and entries, a
//! [`Done`] the reply and response entries back. After every answer the worker calls
//! `wake` (the serving thread's own notifier on the service's `wake` event), so the serving
//! thread sleeps in its WaitSet and is woken by hosts and workers alike. A job stops at
//! the next step of an advance when its `cancel` flag (the host left) or the pool's `stop`
//! flag (SIGINT, SIGTERM or Shutdown) is set, answered with the state reached.
//!
//! Workers share nothing that changes an answer: the engine is stateless apart from its
//! body cache, whose answers do not depend on its content, and the carried solves, each
//! host's own ([`HostId`]: a job carries its host's), so a request's answer is the same
//! whatever another host's requests run beside it.

use super::carried_solves::HostId;
use super::engine::{Engine, Interruption, Reply};
use crate::workers::Workers;
use easd_protocol::{RequestHeader, WireEntry};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Instant;

/// One request for a worker.
pub(super) struct Job {
    /// The serving thread's number for the request.
    pub ticket: u64,
    /// The host that sent it.
    pub host: HostId,
    /// The request header.
    pub header: RequestHeader,
    /// The request entries (copied out of the host's shared memory).
    pub entries: Vec<WireEntry>,
    /// A buffer for the response entries (returned in [`Done::out`]).
    pub out: Vec<WireEntry>,
    /// Set by the serving thread when the host left: the job stops at the next step.
    pub cancel: Arc<AtomicBool>,
}

/// One answered job.
pub(super) struct Done {
    /// The job's ticket.
    pub ticket: u64,
    /// The engine's reply.
    pub reply: Reply,
    /// The response entries.
    pub out: Vec<WireEntry>,
    /// The request entries' buffer, for reuse.
    pub entries: Vec<WireEntry>,
}

/// A fixed set of worker threads.
pub(super) struct Pool {
    jobs: Option<Sender<Job>>,
    done: Receiver<Done>,
    threads: Vec<JoinHandle<()>>,
    /// Jobs handed out and not yet collected.
    out: usize,
    stop: Arc<AtomicBool>,
}

impl Pool {
    /// Starts `workers` threads (at least one) answering with `engine`; each calls `wake`
    /// after every answer.
    pub(super) fn new(
        workers: usize,
        engine: Arc<Engine>,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let (jobs, queue) = mpsc::channel::<Job>();
        let (done_tx, done) = mpsc::channel::<Done>();
        let queue = Arc::new(Mutex::new(queue));
        let stop = Arc::new(AtomicBool::new(false));
        let mut threads = Vec::with_capacity(workers.max(1));
        for k in 0..workers.max(1) {
            let (queue, engine, done_tx, wake, stop) = (
                Arc::clone(&queue),
                Arc::clone(&engine),
                done_tx.clone(),
                Arc::clone(&wake),
                Arc::clone(&stop),
            );
            let own_threads =
                Workers::new(&format!("easd-worker-{k}")).map_err(std::io::Error::other)?;
            let thread = std::thread::Builder::new()
                .name(format!("easd-worker-{k}"))
                .spawn(move || {
                    work(
                        &queue,
                        &engine,
                        &own_threads,
                        &done_tx,
                        wake.as_ref(),
                        &stop,
                    )
                })?;
            threads.push(thread);
        }
        Ok(Self {
            jobs: Some(jobs),
            done,
            out: 0,
            threads,
            stop,
        })
    }

    /// Workers without a job.
    pub(super) fn idle(&self) -> usize {
        self.threads.len().saturating_sub(self.out)
    }

    /// Hands `job` to an idle worker (the caller checks [`Pool::idle`] first; a job given
    /// to a full pool waits for the next free worker).
    pub(super) fn submit(&mut self, job: Job) {
        self.out += 1;
        if let Some(jobs) = &self.jobs {
            // The workers hold the receiver until the pool is dropped.
            let _ = jobs.send(job);
        }
    }

    /// An answered job, if one is waiting.
    pub(super) fn try_done(&mut self) -> Option<Done> {
        let done = self.done.try_recv().ok()?;
        self.out -= 1;
        Some(done)
    }

    /// Waits for the next answered job until `deadline` (`None` when no job is out or
    /// none was answered in time).
    pub(super) fn wait_done_until(&mut self, deadline: Instant) -> Option<Done> {
        if self.out == 0 {
            return None;
        }
        let left = deadline.saturating_duration_since(Instant::now());
        let done = self.done.recv_timeout(left).ok()?;
        self.out -= 1;
        Some(done)
    }

    /// Jobs handed out and not yet collected.
    pub(super) fn running(&self) -> usize {
        self.out
    }

    /// Makes every running and later job stop at its next step.
    pub(super) fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl Drop for Pool {
    /// Stops the workers and joins them; workers still inside a job that has no steps to
    /// stop at (a long dense solve) are left to finish on their own, so dropping the pool
    /// never waits for them (their answers go nowhere).
    fn drop(&mut self) {
        self.stop();
        self.jobs = None;
        if self.out == 0 {
            for thread in self.threads.drain(..) {
                let _ = thread.join();
            }
        }
    }
}

/// A worker's loop: takes jobs until the pool is dropped.
fn work(
    queue: &Mutex<Receiver<Job>>,
    engine: &Engine,
    workers: &Workers,
    done: &Sender<Done>,
    wake: &(dyn Fn() + Send + Sync),
    stop: &AtomicBool,
) {
    loop {
        let job = {
            let queue = queue.lock().unwrap_or_else(PoisonError::into_inner);
            match queue.recv() {
                Ok(job) => job,
                Err(_) => return,
            }
        };
        let Job {
            ticket,
            host,
            header,
            entries,
            mut out,
            cancel,
        } = job;
        let interrupted = || {
            tracing::trace!(ticket, "step boundary");
            if stop.load(Ordering::Relaxed) {
                Some(Interruption::Stopping)
            } else if cancel.load(Ordering::Relaxed) {
                Some(Interruption::HostLeft)
            } else {
                None
            }
        };
        let reply =
            workers.run(|| engine.handle_watched(host, &header, &entries, &mut out, &interrupted));
        if done
            .send(Done {
                ticket,
                reply,
                out,
                entries,
            })
            .is_err()
        {
            return;
        }
        wake();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The next answered job, waiting as long as it takes (`None` when no job is out).
    fn wait_done(pool: &mut Pool) -> Option<Done> {
        pool.wait_done_until(Instant::now() + std::time::Duration::from_secs(3600))
    }
    use easd_protocol::{EntryKind, ModelCode, RequestKind, Status};
    use std::sync::atomic::AtomicUsize;

    fn sphere(id: u64, body: u64, x: f64) -> WireEntry {
        WireEntry {
            kind: EntryKind::Sphere as u32,
            id,
            body,
            position: [x * 1e-6, 0.0, 0.0],
            force: [0.0, -1e-12, 0.0],
            ..WireEntry::default()
        }
    }

    fn body(id: u64) -> WireEntry {
        WireEntry {
            kind: EntryKind::Body as u32,
            id,
            orientation: [1.0, 0.0, 0.0, 0.0],
            ..WireEntry::default()
        }
    }

    /// Two free spheres 4 a apart falling side by side for `steps` steps of 1 ms.
    fn advance(steps: u64) -> (RequestHeader, Vec<WireEntry>) {
        let mut h = RequestHeader::new(RequestKind::Advance, 1e-6, 1e-3);
        h.model = ModelCode::SdFt as u32;
        h.dt = 1e-3;
        h.duration = h.dt * steps as f64;
        let entries = vec![sphere(1, 1, -2.0), sphere(2, 2, 2.0), body(1), body(2)];
        (h, entries)
    }

    fn job(ticket: u64, (header, entries): (RequestHeader, Vec<WireEntry>)) -> Job {
        Job {
            ticket,
            host: HostId(u128::from(ticket)),
            header,
            entries,
            out: Vec::new(),
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    #[test]
    fn answers_equal_the_engines_whatever_runs_beside_them() {
        // Three requests at once on two workers, then each alone on the engine: every
        // reply's status, steps, time and entries equal bit for bit, and each answer
        // rang `wake` once.
        let engine = Arc::new(Engine::new());
        let rings = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&rings);
        let wake = Arc::new(move || {
            counter.fetch_add(1, Ordering::Relaxed);
        });
        let mut pool = Pool::new(2, Arc::clone(&engine), wake).expect("threads start");
        let requests = [advance(300), advance(40), advance(7)];
        for (k, request) in requests.iter().enumerate() {
            pool.submit(job(k as u64, request.clone()));
        }
        let mut answers = Vec::new();
        while let Some(done) = wait_done(&mut pool) {
            answers.push(done);
        }
        assert_eq!(answers.len(), 3);
        assert_eq!(pool.idle(), 2);
        drop(pool); // joins the workers: each has rung after its answer
        assert_eq!(rings.load(Ordering::Relaxed), 3);
        for done in &answers {
            let (header, entries) = &requests[done.ticket as usize];
            let mut alone = Vec::new();
            let reply = Engine::new().handle(header, entries, &mut alone);
            assert_eq!(done.reply.header.status, Status::Ok as u32);
            assert_eq!(reply.header.status, done.reply.header.status);
            assert_eq!(reply.header.steps, done.reply.header.steps);
            assert_eq!(reply.header.time_reached, done.reply.header.time_reached);
            assert_eq!(alone.len(), done.out.len());
            for (a, b) in alone.iter().zip(&done.out) {
                assert_eq!(
                    (a.id, a.position, a.velocity),
                    (b.id, b.position, b.velocity)
                );
            }
        }
    }

    #[test]
    fn a_cancelled_job_stops_at_the_next_step_with_the_state_reached() {
        // A job cancelled before it starts takes one step: status Warning, one step, the
        // reason in the message and no final velocities (nobody reads them). The stop
        // flag does the same with its own reason, and the velocities of the state.
        let mut pool =
            Pool::new(1, Arc::new(Engine::new()), Arc::new(|| {})).expect("threads start");
        let cancelled = job(1, advance(1_000_000));
        cancelled.cancel.store(true, Ordering::Relaxed);
        pool.submit(cancelled);
        let done = wait_done(&mut pool).expect("answered");
        assert_eq!(done.reply.header.status, Status::Warning as u32);
        assert_eq!(done.reply.header.steps, 1);
        let text = done.reply.header.message_text();
        assert!(text.contains(Interruption::HostLeft.reason()), "{text}");
        assert_eq!(done.out.len(), 4);
        assert!(
            done.out.iter().all(|e| e.velocity == [0.0; 3]),
            "no final velocities"
        );
        pool.stop();
        pool.submit(job(2, advance(1_000_000)));
        let done = wait_done(&mut pool).expect("answered");
        assert_eq!(done.reply.header.steps, 1);
        let text = done.reply.header.message_text();
        assert!(text.contains(Interruption::Stopping.reason()), "{text}");
        assert!(
            done.out[0].velocity[1] < 0.0,
            "the velocities of the state reached"
        );
        assert!(wait_done(&mut pool).is_none(), "no job is out");
    }
}
