//! [`Radii`]: the ramped rounds of several jobs (turning radii, start headings) on this
//! thread and a helper, taken in turn and appended in order.

use super::*;

/// What runs the ramped rounds of several jobs (turning radii, start headings) for
/// [`ramped_on`]: the safety parameters, the caller's hooks, the initial field, and
/// how many threads besides the caller's take jobs.
pub(super) struct Radii<'r, 'h> {
    pub(super) safety: &'r SafetyParams,
    pub(super) hooks: &'r RoundHooks<'h>,
    pub(super) initial: &'r ClearanceField,
    pub(super) helpers: usize,
    /// The planning maps of the fields every job starts from, grown once.
    pub(super) shared: SharedGrown,
}

/// What one job's [`ramped_at`] gave: whether a round is good, its rounds and its
/// notes.
pub(super) type JobRun = (bool, Vec<Round>, Vec<String>);

/// Which jobs [`Radii::run`] has handed out and what they gave.
pub(super) struct Taken {
    /// The next job to hand out.
    pub(super) next: usize,
    /// The first job with a good round (the number of jobs while none).
    pub(super) good: usize,
    /// Each job's result, once it ended.
    pub(super) done: Vec<Option<Result<JobRun>>>,
    /// Whether the caller cancelled (through this thread's hooks).
    pub(super) cancelled: bool,
}

impl Radii<'_, '_> {
    /// The ramped rounds of each of `jobs` (a job and its turning-radius factor),
    /// appended to `rounds` in order up to the first job with a good round; true when
    /// one is safe within the path-error bound. `first_is_first`: whether the first job
    /// is the first tried at all (it may halve the margin down to the bare radius).
    ///
    /// Two at a time: this thread (with the caller's hooks) and `helpers` others
    /// (quiet) each take the next job not yet started when their last one ends, while
    /// no earlier job has a good round; a job after one with a good round is cancelled
    /// (its flag in `stops`). Each job's rounds depend on nothing the others do, and
    /// they are appended in the order of `jobs`: the result is the sequential one,
    /// whatever the timing or the number of threads. Called on a rayon worker, all run
    /// here in turn (see the comment at the helpers). Errors: the first in that order
    /// ([`CrrtError::Interrupted`] when the caller cancelled).
    pub(super) fn run(
        &self,
        jobs: &[(Job<'_>, f64)],
        first_is_first: bool,
        rounds: &mut Vec<Round>,
        notes: &mut Vec<String>,
    ) -> Result<bool> {
        use std::sync::Mutex;
        let (safety, hooks, initial, shared) =
            (self.safety, self.hooks, self.initial, &self.shared);
        let n = jobs.len();
        let stops: Vec<AtomicBool> = (0..n).map(|_| AtomicBool::new(false)).collect();
        let taken = Mutex::new(Taken {
            next: 0,
            good: n,
            done: (0..n).map(|_| None).collect(),
            cancelled: false,
        });
        let lock = || taken.lock().unwrap_or_else(|e| e.into_inner());
        // Hands out the next job that may still be needed.
        let take = || {
            let mut t = lock();
            (t.next < t.good && !t.cancelled).then(|| {
                t.next += 1;
                t.next - 1
            })
        };
        // Records job `i`'s result; a good one cancels every later job.
        let put = |i: usize, res: Result<JobRun>| {
            let mut t = lock();
            if matches!(res, Ok((true, ..))) && i < t.good {
                t.good = i;
                for s in &stops[i + 1..] {
                    s.store(true, Ordering::Relaxed);
                }
            }
            t.done[i] = Some(res);
        };
        let run = |i: usize, hooks: &RoundHooks<'_>| {
            let at = Turning {
                job: &jobs[i].0,
                factor: jobs[i].1,
                first: first_is_first && i == 0,
            };
            let (mut rounds, mut notes) = (Vec::new(), Vec::new());
            ramped_at(&at, safety, hooks, initial, shared, &mut rounds, &mut notes)
                .map(|good| (good, rounds, notes))
        };
        // On a rayon worker (a caller running jobs on the pool, as `crrt bench
        // tracking` does), no helper: this thread would block until the helper ends,
        // and the helper's tracks wait for pool threads that may all be blocked so
        // (a deadlock). The jobs then run in turn here, which gives the same result.
        let helpers = if rayon::current_thread_index().is_some() {
            0
        } else {
            self.helpers
        };
        std::thread::scope(|scope| {
            for _ in 0..helpers.min(n.saturating_sub(1)) {
                let (take, put, run, stops) = (&take, &put, &run, &stops);
                let room = hooks.room;
                scope.spawn(move || {
                    while let Some(i) = take() {
                        let stop = &stops[i];
                        let quiet = RoundHooks {
                            on_stage: &|_| {},
                            progress: &|_, _| !stop.load(Ordering::Relaxed),
                            cancel: &|| stop.load(Ordering::Relaxed),
                            room,
                        };
                        put(i, run(i, &quiet));
                    }
                });
            }
            while let Some(i) = take() {
                let stop = &stops[i];
                let mine = RoundHooks {
                    on_stage: hooks.on_stage,
                    progress: &|done, total| {
                        !stop.load(Ordering::Relaxed) && (hooks.progress)(done, total)
                    },
                    cancel: &|| stop.load(Ordering::Relaxed) || (hooks.cancel)(),
                    room: hooks.room,
                };
                let res = run(i, &mine);
                if matches!(res, Err(CrrtError::Interrupted)) && !stop.load(Ordering::Relaxed) {
                    // The caller cancelled: so is every job.
                    lock().cancelled = true;
                    for s in &stops {
                        s.store(true, Ordering::Relaxed);
                    }
                }
                put(i, res);
            }
        });
        let t = taken.into_inner().unwrap_or_else(|e| e.into_inner());
        if t.cancelled {
            return Err(CrrtError::Interrupted);
        }
        for res in t.done.into_iter().take(t.good.saturating_add(1).min(n)) {
            let (good, rounds_i, notes_i) = res.expect("every job up to the first good one ran")?;
            rounds.extend(rounds_i);
            notes.extend(notes_i);
            if good {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
