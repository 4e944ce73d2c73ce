//! A team of worker threads for the parallel phases of a step.
//!
//! A step of a dense impact has a dozen short phases (a fraction of a millisecond each on
//! 12 000 balls), each split over the threads and joined before the next. A thread pool that
//! puts idle workers to sleep pays a wake-up at every phase: on the two-core virtual machine
//! granula is developed on, a rayon join whose other worker has gone to sleep costs far more
//! than the serial code, and the whole step ran slower on two threads than on one
//! (docs/performance.md, "Threads"). A [`Team`] keeps its workers spinning on an atomic
//! counter between phases, as OpenMP runtimes do between parallel regions (LLVM's default
//! `KMP_BLOCKTIME` is 200 ms), and parks them only after [`SPIN`] without work, so a run keeps
//! every phase's hand-over at the cost of a cache line, and an idle world costs no CPU.
//!
//! [`Team::broadcast`] runs one closure on every member, `f(0)` on the caller and `f(t)` on
//! worker `t`, and returns when all have finished. What each member computes is chosen by
//! the closure from `t` alone, so the results never depend on scheduling; granula's phases
//! are written so that they do not depend on the number of members either (fixed chunks,
//! fixed summation trees). Writes of different members to disjoint parts of one slice go
//! through [`Disjoint`].

use std::cell::{Cell, UnsafeCell};
use std::marker::PhantomData;
use std::ops::Range;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker spins for the next phase before it parks.
pub const SPIN: Duration = Duration::from_millis(2);

type Job = dyn Fn(usize) + Sync;

thread_local! {
    /// Whether this thread is running a member's part of a broadcast (a nested broadcast
    /// then runs serially instead of waiting for workers that are busy with the outer one).
    static IN_JOB: Cell<bool> = const { Cell::new(false) };
}

struct State {
    /// Incremented by every broadcast (and by the shutdown); a worker runs the job when it
    /// sees a value it has not seen.
    epoch: AtomicU64,
    /// Workers that have not finished the current job.
    running: AtomicUsize,
    /// The current job. Written by the caller before it increments `epoch` and cleared after
    /// `running` reached zero; read by the workers between the two (the `epoch` increment
    /// publishes it, each worker's decrement of `running` ends its use).
    job: UnsafeCell<Option<*const Job>>,
    shutdown: AtomicBool,
    worker_panicked: AtomicBool,
    /// Workers parked on `wake` (or about to check `epoch` under `lock` and park).
    parked: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is only written by the one caller that holds `Team::caller`, while no worker
// reads it (before the epoch increment that starts a broadcast, after `running` fell to
// zero); the pointee is `Sync`. Everything else is atomics and std's synchronisation.
unsafe impl Sync for State {}
// SAFETY: as above; the raw pointer is only dereferenced under that protocol.
unsafe impl Send for State {}

/// A fixed set of threads: the caller of [`Team::broadcast`] and `threads − 1` workers.
#[derive(Debug)]
pub struct Team {
    state: Arc<State>,
    workers: Vec<JoinHandle<()>>,
    /// One broadcast at a time (a team shared by cloned worlds on different threads).
    caller: Mutex<()>,
}

impl std::fmt::Debug for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("State").field("epoch", &self.epoch).finish_non_exhaustive()
    }
}

impl Team {
    /// A team of `threads` members (at least 1). If the system refuses to start a worker,
    /// the team has fewer members: results do not depend on the count.
    pub fn new(threads: usize) -> Team {
        let state = Arc::new(State {
            epoch: AtomicU64::new(0),
            running: AtomicUsize::new(0),
            job: UnsafeCell::new(None),
            shutdown: AtomicBool::new(false),
            worker_panicked: AtomicBool::new(false),
            parked: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut workers = Vec::new();
        for t in 1..threads.max(1) {
            let s = Arc::clone(&state);
            match std::thread::Builder::new().name(format!("granula-{t}")).spawn(move || work(&s, t)) {
                Ok(handle) => workers.push(handle),
                Err(_) => break,
            }
        }
        Team { state, workers, caller: Mutex::new(()) }
    }

    /// Number of members (the caller included).
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `f(t)` for every member `t` in `0..threads()`, `f(0)` on the calling thread, and
    /// returns when all have returned. A panic in any member is resumed on the caller after
    /// every member has finished. Called from inside a member's part, it runs every `f(t)`
    /// on the current thread, in order.
    pub fn broadcast(&self, f: &(dyn Fn(usize) + Sync)) {
        let helpers = self.workers.len();
        if helpers == 0 || IN_JOB.with(Cell::get) {
            (0..=helpers).for_each(f);
            return;
        }
        let _one_caller = self.caller.lock().unwrap_or_else(|e| e.into_inner());
        let s = &*self.state;
        // SAFETY: erasing the lifetime is sound because this function does not return (nor
        // unwind) before every worker has finished with the job (`running` back at zero),
        // and clears it before returning.
        let job: *const Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static Job>(f) };
        // SAFETY: no worker reads `job` now: the previous broadcast ended with `running` at
        // zero, and the workers read it only after an epoch increment.
        unsafe { *s.job.get() = Some(job) };
        s.running.store(helpers, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.parked.load(Ordering::SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        IN_JOB.with(|c| c.set(true));
        let own = catch_unwind(AssertUnwindSafe(|| f(0)));
        IN_JOB.with(|c| c.set(false));
        let mut spins = 0u32;
        while s.running.load(Ordering::Acquire) != 0 {
            relax(&mut spins);
        }
        // SAFETY: every worker has finished with the job (`running` is zero).
        unsafe { *s.job.get() = None };
        if let Err(payload) = own {
            resume_unwind(payload);
        }
        if s.worker_panicked.swap(false, Ordering::Relaxed) {
            panic!("a worker thread of the team panicked (its message is above)");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.state;
        s.shutdown.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// A worker's life: wait for each new epoch, run its part of the job, report.
fn work(s: &State, t: usize) {
    IN_JOB.with(|c| c.set(true));
    let mut seen = 0;
    loop {
        seen = wait_for_epoch(s, seen);
        if s.shutdown.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the caller wrote the job before the epoch increment we observed (SeqCst,
        // so with acquire-release ordering) and keeps it alive until we decrement `running`.
        let job = unsafe { *s.job.get() };
        if let Some(job) = job {
            // SAFETY: see above; the pointee is alive until our decrement below.
            let f = unsafe { &*job };
            if catch_unwind(AssertUnwindSafe(|| f(t))).is_err() {
                s.worker_panicked.store(true, Ordering::Relaxed);
            }
        }
        s.running.fetch_sub(1, Ordering::Release);
    }
}

/// Spins until `epoch` differs from `seen`, then parks after [`SPIN`]; returns the new epoch.
///
/// No wake-up is lost: a worker increments `parked` before it checks `epoch` under `lock`,
/// and the caller increments `epoch` before it reads `parked` (all sequentially consistent):
/// either the worker's check sees the new epoch, or the caller sees the worker parked and
/// notifies under `lock`, which the worker holds from its check until it waits.
fn wait_for_epoch(s: &State, seen: u64) -> u64 {
    let start = Instant::now();
    let mut spins = 0u32;
    loop {
        let e = s.epoch.load(Ordering::SeqCst);
        if e != seen {
            return e;
        }
        relax(&mut spins);
        if spins.is_multiple_of(64) && start.elapsed() > SPIN {
            break;
        }
    }
    s.parked.fetch_add(1, Ordering::SeqCst);
    let mut g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
    let mut e = s.epoch.load(Ordering::SeqCst);
    while e == seen {
        g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
        e = s.epoch.load(Ordering::SeqCst);
    }
    drop(g);
    s.parked.fetch_sub(1, Ordering::SeqCst);
    e
}

/// One round of a wait: a pause instruction for the first rounds, then a yield of the
/// core, so that a team with more members than free cores lets the others run.
#[inline]
fn relax(spins: &mut u32) {
    *spins = spins.wrapping_add(1);
    if *spins < 16 {
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
}

/// A slice that the members of a broadcast write in disjoint ranges.
#[derive(Debug)]
pub struct Disjoint<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: PhantomData<&'a mut [T]>,
}

// SAFETY: `Disjoint` hands out `&mut [T]` for ranges that its users keep disjoint (the
// contract of `range`), which is what sending parts of a `&mut [T]` to threads allows.
unsafe impl<T: Send> Sync for Disjoint<'_, T> {}
// SAFETY: as above.
unsafe impl<T: Send> Send for Disjoint<'_, T> {}

impl<'a, T> Disjoint<'a, T> {
    /// Shares `slice` for disjoint writes.
    pub fn new(slice: &'a mut [T]) -> Self {
        Disjoint { ptr: slice.as_mut_ptr(), len: slice.len(), _slice: PhantomData }
    }

    /// The elements `r` (panics if `r` is not within the slice).
    ///
    /// # Safety
    /// Ranges borrowed at the same time, from any threads, must not overlap.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, r: Range<usize>) -> &'a mut [T] {
        assert!(r.start <= r.end && r.end <= self.len, "range {r:?} outside a slice of {}", self.len);
        // SAFETY: within the slice (checked), and not aliased (the caller's contract).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start) }
    }
}

/// The part `t` of `parts` equal ranges of `0..n`, cut at multiples of `align`: member `t`'s
/// share of a phase over `n` items. The parts cover `0..n` in order; which items a part
/// holds depends on the member count, so phases use it only where every item is computed
/// on its own (element-wise passes, fixed chunks).
pub fn share(n: usize, parts: usize, t: usize, align: usize) -> Range<usize> {
    let chunks = n.div_ceil(align);
    let cut = |t: usize| (chunks * t / parts * align).min(n);
    cut(t)..cut(t + 1)
}

/// Shares of a phase's items per member that follow the members' measured times: a phase
/// whose items cost unequal work (contacts against candidates found apart, a range that must
/// also scan the items before it) gives each member the share it finished in about the same
/// time as the others. Only for phases whose results do not depend on where the items are
/// cut (each item, or each fixed block, computed on its own): the cuts follow wall-clock
/// times, which no run repeats.
#[derive(Clone, Debug, Default)]
pub struct Balance {
    /// Fraction of the items per member; they sum to 1.
    shares: Vec<f64>,
}

/// Smallest share a member keeps, so that its time stays measurable.
const MIN_SHARE: f64 = 0.02;

impl Balance {
    /// Where member `t` of `parts` starts and ends in `0..n`, cut at multiples of `align`
    /// (equal shares until [`Balance::update`] has times).
    pub fn cut(&self, n: usize, parts: usize, t: usize, align: usize) -> Range<usize> {
        if self.shares.len() != parts {
            return share(n, parts, t, align);
        }
        let chunks = n.div_ceil(align);
        let at = |t: usize| {
            let before: f64 = self.shares[..t].iter().sum();
            if t == parts { n } else { (((before * chunks as f64).round() as usize) * align).min(n) }
        };
        at(t)..at(t + 1)
    }

    /// Moves the shares toward equal times, from the members' `seconds` for their shares
    /// (halfway in the logarithm per update: noisy times are averaged over a few steps).
    pub fn update(&mut self, seconds: &[f64]) {
        let parts = seconds.len();
        if self.shares.len() != parts {
            self.shares = vec![1.0 / parts as f64; parts];
        }
        if parts < 2 || seconds.iter().any(|&s| !(s > 0.0)) {
            return;
        }
        let mean = seconds.iter().sum::<f64>() / parts as f64;
        for (share, &s) in self.shares.iter_mut().zip(seconds) {
            *share = (*share * (mean / s).sqrt()).max(MIN_SHARE);
        }
        let total: f64 = self.shares.iter().sum();
        self.shares.iter_mut().for_each(|s| *s /= total);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_cuts_cover_the_items_and_follow_the_times() {
        let mut b = Balance::default();
        for parts in 1..5 {
            b.update(&vec![1.0; parts]);
            for n in [0, 1, 7, 1000] {
                let cuts: Vec<_> = (0..parts).map(|t| b.cut(n, parts, t, 4)).collect();
                assert_eq!(cuts.first().map(|c| c.start), Some(0));
                assert_eq!(cuts.last().map(|c| c.end), Some(n));
                assert!(cuts.windows(2).all(|w| w[0].end == w[1].start), "{cuts:?}");
            }
        }
        // Member 1 takes three times as long for the same share: its share shrinks until the
        // times (proportional to the shares here) agree, at a quarter of the items.
        let mut b = Balance::default();
        for _ in 0..60 {
            let s = (b.cut(1000, 2, 0, 1).len() as f64, b.cut(1000, 2, 1, 1).len() as f64);
            b.update(&[s.0.max(1.0), 3.0 * s.1.max(1.0)]);
        }
        let first = b.cut(1000, 2, 0, 1).len();
        assert!((740..=760).contains(&first), "member 0 holds {first} of 1000");
        // A member that reports no time keeps the shares as they are.
        let before = b.cut(1000, 2, 0, 1);
        b.update(&[1.0, 0.0]);
        assert_eq!(b.cut(1000, 2, 0, 1), before);
    }

    #[test]
    fn every_member_runs_once_per_broadcast() {
        for threads in 1..5 {
            let team = Team::new(threads);
            let count: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
            for _ in 0..1000 {
                team.broadcast(&|t| {
                    count[t].fetch_add(1, Ordering::Relaxed);
                });
            }
            assert!(count.iter().all(|c| c.load(Ordering::Relaxed) == 1000), "threads {threads}");
        }
    }

    #[test]
    fn disjoint_writes_and_shares_cover_the_slice() {
        let team = Team::new(3);
        let mut v = vec![0usize; 10_001];
        let n = v.len();
        let d = Disjoint::new(&mut v);
        team.broadcast(&|t| {
            // SAFETY: `share` gives each member a different range.
            let part = unsafe { d.range(share(n, 3, t, 64)) };
            part.iter_mut().for_each(|x| *x += t + 1);
        });
        let covered: Vec<usize> = (0..3).flat_map(|t| share(n, 3, t, 64)).collect();
        assert_eq!(covered, (0..n).collect::<Vec<_>>());
        assert!(v.iter().all(|&x| (1..=3).contains(&x)));
    }

    #[test]
    fn a_worker_panic_reaches_the_caller_and_the_team_survives() {
        let team = Team::new(2);
        let r = catch_unwind(AssertUnwindSafe(|| team.broadcast(&|t| assert!(t != 1, "member 1 fails"))));
        assert!(r.is_err());
        let ran = AtomicUsize::new(0);
        team.broadcast(&|_| {
            ran.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(ran.load(Ordering::Relaxed), 2);
    }

    #[test]
    fn parked_workers_wake_up() {
        let team = Team::new(2);
        let ran = AtomicUsize::new(0);
        for _ in 0..3 {
            std::thread::sleep(SPIN * 3);
            team.broadcast(&|_| {
                ran.fetch_add(1, Ordering::Relaxed);
            });
        }
        assert_eq!(ran.load(Ordering::Relaxed), 6);
    }

    #[test]
    fn nested_broadcast_runs_serially() {
        let team = Team::new(2);
        let ran = AtomicUsize::new(0);
        team.broadcast(&|_| team.broadcast(&|_| {
            ran.fetch_add(1, Ordering::Relaxed);
        }));
        assert_eq!(ran.load(Ordering::Relaxed), 4);
    }
}
