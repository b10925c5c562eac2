//! An explicit step's passes run by one team of tasks: one fork-join per
//! step instead of one per pass.
//!
//! Why: a step is three short passes, and each rayon fork-join costs a
//! wake-up and a join of its own, a visible part of the 2-thread speed-up
//! (BENCHMARKS.md, "Explicit dynamics"). Here every thread of the pool runs the same sequence of
//! passes. A pass is cut into pieces; a member claims pieces (its own
//! range first, then what the others left) until none is left, then waits
//! until the pieces the others claimed are done, and goes on to the next
//! pass. Nobody waits for a member that has not started: its pieces are
//! taken by the others, so the team cannot deadlock however rayon
//! schedules it, even on a pool shared by several runs.
//!
//! Which thread runs a piece does not matter for the bits: each piece
//! writes its own slots, and sums are added in piece order afterwards.

use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// The most passes one team runs (a step has four: integrate, bonds, star
/// term, particles). A fixed array: the step allocates nothing.
pub const MAX_PASSES: usize = 4;

/// One pass: `pieces` calls of `run`, each with its own piece index, in
/// any order and on any member.
#[derive(Clone, Copy)]
pub struct Pass<'a> {
    pub pieces: usize,
    pub run: &'a (dyn Fn(usize) + Sync),
}

/// The most members a team has: a pool with more threads runs the team on
/// 16 of them (a step of the paper's cube has ~100 pieces in all).
pub const MAX_MEMBERS: usize = 16;

/// An atomic counter on a cache line of its own (128 bytes: adjacent-line
/// prefetch pairs lines), so that members counting on different counters
/// do not pull one line between their cores.
#[derive(Default)]
#[repr(align(128))]
struct Padded(AtomicUsize);

/// The team's shared progress. Pass k's pieces are dealt in contiguous
/// ranges, member m's being `range(k, m)`, and `next[k][m]` is the next
/// piece of that range to hand out. A member takes its own range first,
/// then what is left of the others' (a member that starts late, or not at
/// all, has its range taken by the others). Contiguous ranges keep each
/// member on the same particles and bonds in every pass and every step, so
/// the data a pass writes is in the cache of the core that reads it next;
/// pieces dealt one by one from a common counter lose that (measured: the
/// particle pass 35 % slower on 2 threads).
struct Progress<'p, 'a> {
    passes: &'p [Pass<'a>],
    members: usize,
    next: [[Padded; MAX_MEMBERS]; MAX_PASSES],
    /// Pieces finished, per pass: each member adds its count once, when it
    /// finds nothing left to claim.
    done: [Padded; MAX_PASSES],
    /// Set when a piece panicked: the others stop waiting, and the panic
    /// reaches the caller through rayon's join.
    poisoned: AtomicBool,
}

/// Adds a member's finished pieces of a pass to the pass's count when the
/// member leaves the pass, also when a piece unwinds (which counts as
/// finished: nobody must wait for it).
struct Finish<'c> {
    done: &'c AtomicUsize,
    poisoned: &'c AtomicBool,
    count: usize,
}

impl Drop for Finish<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.poisoned.store(true, Ordering::Relaxed);
            self.count += 1;
        }
        // Release: the pieces' writes are visible to whoever sees the count.
        self.done.fetch_add(self.count, Ordering::Release);
    }
}

impl Progress<'_, '_> {
    /// Member m's range of pass k's pieces.
    fn range(&self, k: usize, m: usize) -> std::ops::Range<usize> {
        let p = self.passes[k].pieces;
        m * p / self.members..(m + 1) * p / self.members
    }

    /// Member `me`'s run through all passes. `times`, for the calling
    /// thread, gets the wall time at which it saw each pass finish.
    fn work(&self, me: usize, mut times: Option<&mut [Instant; MAX_PASSES]>) {
        for (k, pass) in self.passes.iter().enumerate() {
            let mut finish = Finish {
                done: &self.done[k].0,
                poisoned: &self.poisoned,
                count: 0,
            };
            for m in (me..self.members).chain(0..me) {
                let end = self.range(k, m).end;
                loop {
                    let piece = self.next[k][m].0.fetch_add(1, Ordering::Relaxed);
                    if piece >= end || self.poisoned.load(Ordering::Relaxed) {
                        break;
                    }
                    (pass.run)(piece);
                    finish.count += 1;
                }
            }
            drop(finish);
            // Wait only for pieces others are running now: they were
            // claimed by members that are running, so they end. Spin first
            // (a piece is a few µs), then yield the core, which matters when
            // more threads than cores share the machine (tests).
            let mut spins = 0u32;
            // Acquire: pairs with the Release in `Finish`.
            while self.done[k].0.load(Ordering::Acquire) < pass.pieces {
                if self.poisoned.load(Ordering::Relaxed) {
                    return;
                }
                if spins < 2000 {
                    std::hint::spin_loop();
                    spins += 1;
                } else {
                    std::thread::yield_now();
                }
            }
            if let Some(times) = times.as_deref_mut() {
                times[k] = Instant::now();
            }
        }
    }
}

/// Members `first..members` of the team on the current rayon pool, as
/// joined tasks (joins, not spawns: no allocation).
fn members(progress: &Progress, first: usize) {
    if first + 1 >= progress.members {
        progress.work(first, None);
    } else {
        rayon::join(
            || progress.work(first, None),
            || members(progress, first + 1),
        );
    }
}

/// Runs `passes` in order, each complete before the next begins, on the
/// threads of the current rayon pool (at most [`MAX_MEMBERS`]). Returns how
/// long each pass took as the calling thread saw it \[s\] (from the end of
/// the previous one).
pub fn run_passes(passes: &[Pass]) -> [f64; MAX_PASSES] {
    assert!(
        passes.len() <= MAX_PASSES,
        "a team runs at most {MAX_PASSES} passes"
    );
    let mut progress = Progress {
        passes,
        members: rayon::current_num_threads().clamp(1, MAX_MEMBERS),
        next: Default::default(),
        done: Default::default(),
        poisoned: AtomicBool::new(false),
    };
    for k in 0..passes.len() {
        for m in 0..progress.members {
            progress.next[k][m] = Padded(AtomicUsize::new(progress.range(k, m).start));
        }
    }
    let start = Instant::now();
    let mut ends = [start; MAX_PASSES];
    if progress.members == 1 {
        progress.work(0, Some(&mut ends));
    } else {
        rayon::join(
            || progress.work(0, Some(&mut ends)),
            || members(&progress, 1),
        );
    }
    let mut times = [0.0; MAX_PASSES];
    let mut before = start;
    for (k, t) in times.iter_mut().enumerate().take(passes.len()) {
        *t = (ends[k] - before).as_secs_f64();
        before = ends[k];
    }
    times
}

/// A slice the members of a team write in disjoint pieces during one pass
/// and read whole during a later one. The pass structure is what makes the
/// accesses disjoint, so the two accessors are `unsafe`: each call site
/// says why its access cannot overlap another.
pub struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// Safety: `Shared` hands out `&mut [T]` and `&[T]` across threads, which is
// sound for `T: Send + Sync` given the disjointness each accessor requires.
unsafe impl<T: Send + Sync> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    pub fn new(slice: &'a mut [T]) -> Self {
        Shared {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _borrow: PhantomData,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Piece `k` of pieces of `size` elements (the last may be shorter).
    ///
    /// # Safety
    /// No other reference to these elements may be alive while the returned
    /// one is: the piece is claimed once in its pass, and no member reads
    /// the slice whole during that pass.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn piece(&self, k: usize, size: usize) -> &mut [T] {
        let start = (k * size).min(self.len);
        let end = (start + size).min(self.len);
        // Safety: in bounds, and exclusive by the caller's guarantee.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), end - start) }
    }

    /// The whole slice, read-only.
    ///
    /// # Safety
    /// Nobody may write any element while the returned reference is alive:
    /// no member holds a piece of this slice in the same pass.
    pub unsafe fn whole(&self) -> &[T] {
        // Safety: the caller guarantees there is no writer.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each pass sees every write of the pass before it, whatever the
    /// number of threads, and every piece runs exactly once: pass 1 writes
    /// x[i] = i, pass 2 writes y[i] = x[n−1−i] (a read across pieces),
    /// pass 3 sums y in pieces, added in piece order afterwards.
    #[test]
    fn passes_see_each_other_and_run_each_piece_once() {
        let n: usize = 10_007;
        let size = 64;
        let pieces = n.div_ceil(size);
        for threads in [1, 2, 3] {
            let (mut x, mut y, mut sums) = (vec![0u64; n], vec![0u64; n], vec![0u64; pieces]);
            let runs = AtomicUsize::new(0);
            super::super::with_threads(threads, || {
                let (xs, ys, ss) = (
                    Shared::new(&mut x),
                    Shared::new(&mut y),
                    Shared::new(&mut sums),
                );
                let first = |k: usize| {
                    runs.fetch_add(1, Ordering::Relaxed);
                    // Safety: piece k of x is this call's alone in pass 1.
                    for (m, v) in unsafe { xs.piece(k, size) }.iter_mut().enumerate() {
                        *v = (k * size + m) as u64;
                    }
                };
                let second = |k: usize| {
                    // Safety: x is only read in pass 2, piece k of y is ours.
                    let xw = unsafe { xs.whole() };
                    for (m, v) in unsafe { ys.piece(k, size) }.iter_mut().enumerate() {
                        *v = xw[n - 1 - (k * size + m)];
                    }
                };
                let third = |k: usize| {
                    // Safety: y is only read in pass 3, slot k of the sums is ours.
                    let yw = unsafe { ys.whole() };
                    let end = ((k + 1) * size).min(n);
                    let slot = unsafe { ss.piece(k, 1) };
                    slot[0] = yw[k * size..end].iter().sum();
                };
                let times = run_passes(&[
                    Pass {
                        pieces,
                        run: &first,
                    },
                    Pass {
                        pieces,
                        run: &second,
                    },
                    Pass {
                        pieces,
                        run: &third,
                    },
                ]);
                assert!(times.iter().all(|t| t.is_finite() && *t >= 0.0));
            });
            assert_eq!(runs.load(Ordering::Relaxed), pieces, "{threads} threads");
            assert!(y.iter().enumerate().all(|(i, &v)| v == (n - 1 - i) as u64));
            assert_eq!(sums.iter().sum::<u64>(), (n * (n - 1) / 2) as u64);
        }
    }

    /// A panicking piece reaches the caller instead of leaving the other
    /// members waiting for it.
    #[test]
    fn a_panic_in_a_piece_reaches_the_caller() {
        for threads in [1, 2] {
            let outcome = std::panic::catch_unwind(|| {
                super::super::with_threads(threads, || {
                    let boom = |k: usize| assert!(k != 3, "piece 3 fails");
                    let after = |_k: usize| {};
                    run_passes(&[
                        Pass {
                            pieces: 8,
                            run: &boom,
                        },
                        Pass {
                            pieces: 8,
                            run: &after,
                        },
                    ]);
                })
            });
            assert!(outcome.is_err(), "{threads} threads");
        }
    }
}
