//! The fixed-path dynamic program (docs/design.md, "The fixed-path DP", paper Fig. 2).
//!
//! Cells are swept in reverse lexicographic order, so every successor is done
//! first. For each valid joint state s the kernel gathers, over every valid
//! joint action u (a non-empty set of robots that advance one cell), the
//! entries of M(s + u), keeps the unique-loss minimal ones, and stores them
//! with the stage's losses added. With time losses the stage cost does not
//! depend on the action (every robot not yet at its goal pays one stage), so
//! the comparison is made on the successors' losses directly.
//!
//! On one thread entries are written straight into the table's arrays: each
//! state's block is appended in reverse, and the whole arrays are reversed
//! once at the end, which leaves blocks in state order and each block sorted
//! by loss vector.
//!
//! On several threads the sweep is a wavefront. A state's successors lie in
//! its own slab (robot 0's cell) or in the slab above, so the slabs are dealt
//! out to the threads in turn, each cut into *units* of consecutive states
//! (at least four per slab). A thread sweeps its slab's units in the same
//! reverse order and waits only for the unit of the slab above that its
//! current unit needs, so it sweeps one unit while the thread above sweeps
//! the next. Each unit keeps its blocks exactly as the one-thread sweep lays
//! them out; at the end the units are copied, reversed, into the table's
//! arrays (each freed once copied, so the build peaks near one table's
//! bytes, not two). The arrays are identical whatever the thread count.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::cspace::fixed_path::{CSpace, BOTH_MOVE, I_MOVES, J_MOVES, STATE_FREE};
use crate::model::pareto::no_worse;
use crate::progress::Progress;

use super::{Solution, SolveError, NO_NEXT};

/// States between two progress reports.
const PROGRESS_CHUNK: usize = 1 << 16;

/// Solves the DP over the coordination space `cs` on up to `threads`
/// threads (0 = every core); the solution is the same whatever the thread
/// count. The wavefront runs only where it pays (see [`wavefront_pays`]).
pub fn solve(cs: &CSpace, threads: usize, progress: &dyn Progress) -> Result<Solution, SolveError> {
    let threads = if wavefront_pays(cs) {
        crate::cspace::thread_count(threads)
    } else {
        1
    };
    solve_on(cs, threads, progress)
}

/// Whether the wavefront is faster than one thread: with three robots or
/// more and slabs (robot 0's cells) of at least 16,384 joint states.
/// Smaller slabs, and every two-robot space, cut into units too small to be
/// worth a hand-over (`paracord bench solver` on two threads: 2 × 1000
/// cells and 3 × 50 slower, 3 × 100 either way from run to run, 3 × 200,
/// 4 × 30 and 4 × 50 faster in every run).
pub fn wavefront_pays(cs: &CSpace) -> bool {
    let first = cs.robots.first().map_or(1, |r| r.len() as u64).max(1);
    cs.robots.len() >= 3 && cs.states() / first >= 16_384
}

/// [`solve`] on exactly `threads` threads (1: the one-thread sweep).
fn solve_on(cs: &CSpace, threads: usize, progress: &dyn Progress) -> Result<Solution, SolveError> {
    match cs.robots.len() {
        1 => kernel::<1, 1>(cs, threads, progress),
        2 => kernel::<2, 1>(cs, threads, progress),
        3 => kernel::<3, 1>(cs, threads, progress),
        4 => kernel::<4, 1>(cs, threads, progress),
        5 => kernel::<5, 1>(cs, threads, progress),
        6 => kernel::<6, 1>(cs, threads, progress),
        7 => kernel::<7, 2>(cs, threads, progress),
        8 => kernel::<8, 4>(cs, threads, progress),
        n => Err(SolveError::TooManyRobots { robots: n }),
    }
}

/// A set of joint actions (robot bitmasks), `W` words of 64.
type MaskSet<const W: usize> = [u64; W];

#[derive(Clone, Copy)]
struct Candidate<const N: usize> {
    losses: [u32; N],
    mask: u16,
    next: u16,
}

/// Order of candidates: losses ascending, then the action that moves more
/// robots, then the lower robot bitmask. The first candidate with a given
/// loss vector is the one kept.
#[inline]
fn precedes<const N: usize>(a: &Candidate<N>, b: &Candidate<N>) -> bool {
    if a.losses != b.losses {
        return a.losses < b.losses;
    }
    let (pa, pb) = (a.mask.count_ones(), b.mask.count_ones());
    if pa != pb {
        return pa > pb;
    }
    (a.mask, a.next) < (b.mask, b.next)
}

/// What the sweep needs to know about the space, computed once.
struct Setup<'c, const N: usize, const W: usize> {
    last: [usize; N],
    dims: [usize; N],
    states: usize,
    /// Per pair: robots i and j, the table's columns and its 4-bit cells.
    pairs: Vec<(usize, usize, usize, &'c [u8])>,
    /// For every pair and every value of its 4 bits: which joint actions it allows.
    allowed: Vec<[MaskSet<W>; 16]>,
    /// For every set of robots not at their goal: the non-empty actions that move only them.
    movable: Vec<MaskSet<W>>,
    /// Per joint action: how far its successor's state index lies.
    delta: Vec<usize>,
}

impl<'c, const N: usize, const W: usize> Setup<'c, N, W> {
    fn new(cs: &'c CSpace) -> Self {
        let mut last = [0usize; N];
        let mut dims = [0usize; N];
        for i in 0..N {
            last[i] = cs.robots[i].last as usize;
            dims[i] = last[i] + 1;
        }
        let mut strides = [1usize; N];
        for i in (0..N.saturating_sub(1)).rev() {
            strides[i] = strides[i + 1] * dims[i + 1];
        }
        let masks = 1usize << N;
        let pairs: Vec<(usize, usize, usize, &[u8])> = cs
            .pairs
            .iter()
            .map(|p| (p.i, p.j, p.cols, p.bits.as_slice()))
            .collect();
        let mut allowed: Vec<[MaskSet<W>; 16]> = Vec::with_capacity(pairs.len());
        for &(i, j, _, _) in &pairs {
            let mut table = [[0u64; W]; 16];
            for (nib, set) in table.iter_mut().enumerate() {
                for m in 0..masks {
                    let need = match ((m >> i) & 1, (m >> j) & 1) {
                        (0, 0) => STATE_FREE,
                        (1, 0) => I_MOVES,
                        (0, 1) => J_MOVES,
                        _ => BOTH_MOVE,
                    };
                    if nib as u8 & need != 0 {
                        set[m / 64] |= 1 << (m % 64);
                    }
                }
            }
            allowed.push(table);
        }
        let mut movable: Vec<MaskSet<W>> = vec![[0u64; W]; masks];
        for (free, set) in movable.iter_mut().enumerate() {
            for m in 1..masks {
                if m & !free == 0 {
                    set[m / 64] |= 1 << (m % 64);
                }
            }
        }
        let delta = (0..masks)
            .map(|m| (0..N).filter(|i| m >> i & 1 == 1).map(|i| strides[i]).sum())
            .collect();
        Setup {
            last,
            dims,
            states: dims.iter().product(),
            pairs,
            allowed,
            movable,
            delta,
        }
    }

    /// Odometer: steps the coordinates `c` of state s down to those of
    /// state s - 1 (from state 0, robot 0's cell wraps; nothing reads it).
    #[inline]
    fn step_down(&self, c: &mut [usize; N]) {
        let mut i = N - 1;
        while i > 0 && c[i] == 0 {
            c[i] = self.last[i];
            i -= 1;
        }
        c[i] = c[i].wrapping_sub(1);
    }

    /// At the joint state with coordinates `c`: `None` when two robots
    /// collide there, else the robots not yet at their goal (a bitmask) and
    /// the joint actions allowed.
    #[inline(always)]
    fn actions_at(&self, c: &[usize; N]) -> Option<(usize, MaskSet<W>)> {
        let mut nongoal = 0usize;
        for (i, (ci, li)) in c.iter().zip(&self.last).enumerate() {
            if ci < li {
                nongoal |= 1 << i;
            }
        }
        let mut allow = self.movable[nongoal];
        for (p, &(i, j, cols, bits)) in self.pairs.iter().enumerate() {
            let nib = bits[c[i] * cols + c[j]];
            if nib & STATE_FREE == 0 {
                return None;
            }
            let a = &self.allowed[p][nib as usize];
            for w in 0..W {
                allow[w] &= a[w];
            }
        }
        Some((nongoal, allow))
    }
}

/// Entries in processing order: each state's block appended in reverse
/// (its entries by descending loss vector, each loss vector and action
/// bytes robot N-1 first).
#[derive(Default)]
struct Entries {
    losses: Vec<u32>,
    next: Vec<u16>,
    actions: Vec<u8>,
}

impl Entries {
    fn with_capacity<const N: usize>(entries: usize) -> Self {
        Entries {
            losses: Vec::with_capacity(entries * N),
            next: Vec::with_capacity(entries),
            actions: Vec::with_capacity(entries * N),
        }
    }

    fn len(&self) -> usize {
        self.next.len()
    }

    /// The goal's block: M(goal) = {(halt-all, 0, -)}.
    fn push_goal<const N: usize>(&mut self) {
        self.losses.extend_from_slice(&[0; N]);
        self.actions.extend_from_slice(&[0; N]);
        self.next.push(NO_NEXT);
    }

    /// A state's block from its minimal candidates (sorted by loss vector),
    /// with the stage's losses added for the robots in `nongoal`.
    fn push_block<const N: usize>(&mut self, kept: &[Candidate<N>], nongoal: usize) {
        for k in kept.iter().rev() {
            for i in (0..N).rev() {
                let pays = (nongoal >> i & 1) as u32;
                self.losses.push(k.losses[i] + pays);
                self.actions.push((k.mask >> i & 1) as u8);
            }
            self.next.push(k.next);
        }
    }
}

/// Fills `kept` with the minimal candidates of a state whose allowed joint
/// actions are `allow`, sorted by loss vector. `block(m)` gives the
/// successor's block under joint action `m`: the stored losses it lies in
/// (processing order) and the block's start and end there.
#[inline]
fn gather<'a, const N: usize, const W: usize, E>(
    allow: &MaskSet<W>,
    kept: &mut Vec<Candidate<N>>,
    mut block: impl FnMut(usize) -> Result<(&'a [u32], usize, usize), E>,
) -> Result<(), E> {
    kept.clear();
    // Larger joint moves first: they usually dominate, so fewer kept
    // candidates have to be removed again.
    for (w, word) in allow.iter().enumerate().rev() {
        let mut bitsleft = *word;
        while bitsleft != 0 {
            let top = 63 - bitsleft.leading_zeros() as usize;
            let m = w * 64 + top;
            bitsleft &= !(1u64 << top);
            let (losses, start, end) = block(m)?;
            for k in start..end {
                let mut l = [0u32; N];
                for (i, li) in l.iter_mut().enumerate() {
                    // Stored entries hold their losses reversed.
                    *li = losses[k * N + (N - 1 - i)];
                }
                let cand = Candidate {
                    losses: l,
                    mask: m as u16,
                    // Stored blocks are reversed: position k is sorted index end-1-k.
                    next: (end - 1 - k) as u16,
                };
                insert_minimal(kept, cand);
            }
        }
    }
    // Sort by loss vector (all distinct now); lists are short.
    for a in 1..kept.len() {
        let mut b = a;
        while b > 0 && kept[b].losses < kept[b - 1].losses {
            kept.swap(b, b - 1);
            b -= 1;
        }
    }
    Ok(())
}

/// The error for a state with more minimal strategies than a next-index holds.
fn check_count<const N: usize>(kept: &[Candidate<N>], c: &[usize; N]) -> Result<(), SolveError> {
    if kept.len() >= NO_NEXT as usize {
        return Err(SolveError::TooManyStrategies {
            state: coords(c),
            count: kept.len(),
        });
    }
    Ok(())
}

fn kernel<const N: usize, const W: usize>(
    cs: &CSpace,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    let setup = Setup::<N, W>::new(cs);
    let threads = threads.min(setup.dims[0]);
    progress.start("dynamic program", setup.states as u64);
    let solved = if N == 1 || threads <= 1 {
        one_thread(&setup, progress)
    } else {
        wavefront(&setup, threads, progress)
    };
    progress.finish();
    let (offsets, entries, valid_states, max_entries) = solved?;
    Ok(Solution {
        robots: N,
        cells: setup.dims.iter().map(|d| *d as u32).collect(),
        offsets,
        losses: entries.losses,
        next: entries.next,
        actions: entries.actions,
        valid_states,
        max_entries: max_entries as u32,
    })
}

/// What a sweep produced: the final offsets and entries, the valid states and
/// the most entries at one state.
type Swept = (Vec<u32>, Entries, u64, usize);

/// The sweep on one thread, straight into the table's arrays.
fn one_thread<const N: usize, const W: usize>(
    setup: &Setup<'_, N, W>,
    progress: &dyn Progress,
) -> Result<Swept, SolveError> {
    let states = setup.states;
    // During the sweep `offsets[s]` holds where state s's block starts in
    // processing order; its block ends where state s-1's starts.
    let mut offsets = vec![0u32; states + 1];
    let mut out = Entries::with_capacity::<N>(states + states / 4);
    let mut kept: Vec<Candidate<N>> = Vec::with_capacity(16);
    let mut valid_states = 0u64;
    let mut max_entries = 0usize;

    let mut c = setup.last;
    let mut s = states - 1;
    loop {
        let total = out.len();
        if total >= u32::MAX as usize {
            return Err(SolveError::TooManyEntries {
                entries: total as u64,
            });
        }
        offsets[s] = total as u32;
        if let Some((nongoal, allow)) = setup.actions_at(&c) {
            valid_states += 1;
            if nongoal == 0 {
                out.push_goal::<N>();
                max_entries = max_entries.max(1);
            } else {
                let offsets = &offsets;
                let losses = &out.losses[..];
                gather::<N, W, SolveError>(&allow, &mut kept, |m| {
                    let s2 = s + setup.delta[m];
                    Ok((losses, offsets[s2] as usize, offsets[s2 - 1] as usize))
                })?;
                check_count(&kept, &c)?;
                max_entries = max_entries.max(kept.len());
                out.push_block(&kept, nongoal);
            }
        }

        if s.is_multiple_of(PROGRESS_CHUNK) {
            progress.inc(PROGRESS_CHUNK.min(states - s) as u64);
        }
        if s == 0 {
            break;
        }
        s -= 1;
        setup.step_down(&mut c);
    }

    finish_sweep(&mut offsets, &mut out);
    Ok((offsets, out, valid_states, max_entries))
}

/// Reverses the entries of a sweep into state order and turns its block
/// starts (`offsets[s]`: where state s's block starts in processing order)
/// into final offsets.
fn finish_sweep(offsets: &mut [u32], out: &mut Entries) {
    let entries = out.len();
    out.losses.reverse();
    out.actions.reverse();
    out.next.reverse();
    for k in (1..offsets.len()).rev() {
        offsets[k] = (entries as u32) - offsets[k - 1];
    }
    offsets[0] = 0;
}

/// A run of consecutive states inside one slab (one cell of robot 0), with
/// its blocks laid out as the one-thread sweep lays them out.
struct Unit {
    /// Its states: `lo..hi`.
    lo: usize,
    hi: usize,
    /// `starts[p]`: where the block of state `hi - 1 - p` (the p-th in
    /// processing order) starts; `starts[hi - lo]` = its entries.
    starts: Vec<u32>,
    entries: Entries,
    valid_states: u64,
    max_entries: usize,
}

impl Unit {
    /// Where state `s`'s block lies in `entries` (processing order).
    #[inline]
    fn block(&self, s: usize) -> (usize, usize) {
        let p = self.hi - 1 - s;
        (self.starts[p] as usize, self.starts[p + 1] as usize)
    }
}

/// Why a wavefront thread stopped early.
enum Stop {
    /// This thread found the error.
    Failed(SolveError),
    /// Another thread did; this one gave up waiting.
    Aborted,
}

/// A unit's place: empty until it is swept, then the unit until the
/// collector has moved it into the table's arrays.
type Slot = Mutex<Option<Arc<Unit>>>;

/// How the slabs are cut into units, and the shared state of a wavefront.
struct Wave<'w, const N: usize, const W: usize> {
    setup: &'w Setup<'w, N, W>,
    threads: usize,
    /// States per slab, per unit, and units per slab.
    slab: usize,
    size: usize,
    per_slab: usize,
    slots: Vec<Slot>,
    /// Per slab: every unit of it is swept.
    slab_done: Vec<AtomicBool>,
    /// Some thread failed: the others stop.
    abort: AtomicBool,
    /// Entries swept so far.
    total: AtomicU64,
}

/// Units of at least a quarter slab (a thread waits for one unit of the slab
/// above and sweeps the next meanwhile) and at most 4096 states (so their
/// arrays stay below the allocator's mmap threshold: the memory of a unit
/// moved into the table is reused for the next instead of unmapped).
fn unit_states(slab: usize) -> usize {
    slab.div_ceil(4.max(slab.div_ceil(1 << 12))).max(1)
}

impl<'w, const N: usize, const W: usize> Wave<'w, N, W> {
    fn new(setup: &'w Setup<'w, N, W>, threads: usize) -> Self {
        let slab = setup.states / setup.dims[0];
        let size = unit_states(slab);
        let per_slab = slab.div_ceil(size);
        Wave {
            setup,
            threads,
            slab,
            size,
            per_slab,
            slots: (0..per_slab * setup.dims[0]).map(|_| Mutex::new(None)).collect(),
            slab_done: (0..setup.dims[0]).map(|_| AtomicBool::new(false)).collect(),
            abort: AtomicBool::new(false),
            total: AtomicU64::new(0),
        }
    }

    /// Unit `u`'s slot, locked (a thread that panicked while holding it
    /// left nothing half-written: a slot is only ever replaced whole).
    fn slot(&self, u: usize) -> std::sync::MutexGuard<'_, Option<Arc<Unit>>> {
        self.slots[u].lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The unit holding state `s`.
    fn unit_of(&self, s: usize) -> usize {
        (s / self.slab) * self.per_slab + (s % self.slab) / self.size
    }

    /// Waits until unit `u` is swept (by another thread), or until another
    /// thread has failed.
    fn wait_unit(&self, u: usize) -> Result<Arc<Unit>, Stop> {
        let mut spins = 0u32;
        loop {
            if let Some(unit) = self.slot(u).as_ref() {
                return Ok(unit.clone());
            }
            if self.abort.load(Ordering::Relaxed) {
                return Err(Stop::Aborted);
            }
            spins += 1;
            if spins < 256 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }

    /// Thread `t`'s part of the sweep: the slabs of robot 0's cells
    /// `last - t, last - t - threads, ..`, each unit by unit.
    fn sweep(&self, t: usize, progress: &dyn Progress) -> Result<(), Stop> {
        let setup = self.setup;
        let mut kept: Vec<Candidate<N>> = Vec::with_capacity(16);
        let mut unreported = 0usize;
        // The furthest a successor lies without robot 0 moving.
        let reach = setup.delta[(1usize << N) - 2];
        let last0 = setup.last[0];
        for k in (0..=last0).rev().filter(|k| (last0 - k) % self.threads == t) {
            let slab_end = (k + 1) * self.slab;
            for j in (0..self.per_slab).rev() {
                let lo = k * self.slab + j * self.size;
                let hi = (lo + self.size).min(slab_end);
                // Every other unit this one's successors lie in: later in
                // this slab, and in the slab above.
                let mut needed: Vec<Arc<Unit>> = Vec::with_capacity(4);
                if hi < slab_end {
                    for u in self.unit_of(hi)..=self.unit_of((hi - 1 + reach).min(slab_end - 1)) {
                        needed.push(self.wait_unit(u)?);
                    }
                }
                if k < last0 {
                    let (from, to) = (
                        lo + self.slab,
                        (hi - 1 + self.slab + reach).min(slab_end + self.slab - 1),
                    );
                    for u in self.unit_of(from)..=self.unit_of(to) {
                        needed.push(self.wait_unit(u)?);
                    }
                }
                let mut unit = Unit {
                    lo,
                    hi,
                    starts: Vec::with_capacity(hi - lo + 1),
                    entries: Entries::with_capacity::<N>(hi - lo + (hi - lo) / 4),
                    valid_states: 0,
                    max_entries: 0,
                };
                // Coordinates of state hi - 1, stepped down with the sweep.
                let mut c = [0usize; N];
                let mut rest = hi - 1;
                for i in (0..N).rev() {
                    c[i] = rest % setup.dims[i];
                    rest /= setup.dims[i];
                }
                for s in (lo..hi).rev() {
                    unit.starts.push(unit.entries.len() as u32);
                    if let Some((nongoal, allow)) = setup.actions_at(&c) {
                        unit.valid_states += 1;
                        if nongoal == 0 {
                            unit.entries.push_goal::<N>();
                            unit.max_entries = unit.max_entries.max(1);
                        } else {
                            let (losses, starts) = (&unit.entries.losses[..], &unit.starts[..]);
                            let needed = &needed;
                            gather::<N, W, Stop>(&allow, &mut kept, |m| {
                                let s2 = s + setup.delta[m];
                                if s2 < hi {
                                    // Swept earlier in this unit: its block ends
                                    // where the next state's (pushed) starts.
                                    let p2 = hi - 1 - s2;
                                    return Ok((losses, starts[p2] as usize, starts[p2 + 1] as usize));
                                }
                                let other = needed
                                    .iter()
                                    .find(|u| u.lo <= s2 && s2 < u.hi)
                                    .expect("a successor lies in a unit waited for");
                                let (start, end) = other.block(s2);
                                Ok((&other.entries.losses[..], start, end))
                            })?;
                            check_count(&kept, &c).map_err(Stop::Failed)?;
                            unit.max_entries = unit.max_entries.max(kept.len());
                            unit.entries.push_block(&kept, nongoal);
                        }
                    }
                    setup.step_down(&mut c);
                }
                unit.starts.push(unit.entries.len() as u32);
                let n = unit.entries.len() as u64;
                let now = self.total.fetch_add(n, Ordering::Relaxed) + n;
                if now >= u32::MAX as u64 {
                    return Err(Stop::Failed(SolveError::TooManyEntries { entries: now }));
                }
                *self.slot(k * self.per_slab + j) = Some(Arc::new(unit));
                unreported += hi - lo;
                if unreported >= PROGRESS_CHUNK {
                    progress.inc(unreported as u64);
                    unreported = 0;
                }
            }
            self.slab_done[k].store(true, Ordering::Release);
        }
        progress.inc(unreported as u64);
        Ok(())
    }

    /// Moves the swept units into one array in processing order, slab by
    /// slab as soon as no thread reads them any more (the slab below is
    /// swept), and frees them; `offsets[s]` becomes where state s's block
    /// starts. Returns `None` if a thread failed.
    fn collect(&self, offsets: &mut [u32], out: &mut Entries) -> Option<(u64, usize)> {
        let (mut valid_states, mut max_entries) = (0u64, 0usize);
        for k in (0..self.setup.dims[0]).rev() {
            let reader = k.saturating_sub(1);
            while !self.slab_done[reader].load(Ordering::Acquire) {
                if self.abort.load(Ordering::Relaxed) {
                    return None;
                }
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            for j in (0..self.per_slab).rev() {
                let taken = self.slot(k * self.per_slab + j).take();
                let unit = taken.expect("a unit of a swept slab is there until collected");
                let base = out.len() as u32;
                for (at, start) in offsets[unit.lo..unit.hi]
                    .iter_mut()
                    .zip(unit.starts.iter().rev().skip(1))
                {
                    *at = base + start;
                }
                out.losses.extend_from_slice(&unit.entries.losses);
                out.next.extend_from_slice(&unit.entries.next);
                out.actions.extend_from_slice(&unit.entries.actions);
                valid_states += unit.valid_states;
                max_entries = max_entries.max(unit.max_entries);
            }
        }
        Some((valid_states, max_entries))
    }
}

/// The sweep on `threads` threads (see the module documentation); this
/// thread collects the units as they are done.
fn wavefront<const N: usize, const W: usize>(
    setup: &Setup<'_, N, W>,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Swept, SolveError> {
    let states = setup.states;
    let wave = Wave::new(setup, threads);
    let mut offsets = vec![0u32; states + 1];
    let mut out = Entries::with_capacity::<N>(states + states / 4);
    let (outcomes, collected) = std::thread::scope(|scope| {
        let wave = &wave;
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    let done = wave.sweep(t, progress);
                    if done.is_err() {
                        wave.abort.store(true, Ordering::Relaxed);
                    }
                    done
                })
            })
            .collect();
        let collected = wave.collect(&mut offsets, &mut out);
        let outcomes: Vec<Result<(), Stop>> = handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
            .collect();
        (outcomes, collected)
    });
    for outcome in outcomes {
        if let Err(Stop::Failed(e)) = outcome {
            return Err(e);
        }
    }
    let (valid_states, max_entries) = collected.expect("every unit is collected when no thread failed");
    finish_sweep(&mut offsets, &mut out);
    Ok((offsets, out, valid_states, max_entries))
}

/// Adds `cand` to the set of mutually non-dominated, distinct-loss candidates
/// `kept`: dropped if some kept one is no worse (on equal losses the one that
/// [`precedes`] stays), otherwise added and everything it dominates removed.
#[inline]
fn insert_minimal<const N: usize>(kept: &mut Vec<Candidate<N>>, cand: Candidate<N>) {
    let mut k = 0;
    while k < kept.len() {
        let other = &kept[k];
        if no_worse(&other.losses, &cand.losses) {
            if other.losses == cand.losses && precedes(&cand, other) {
                kept[k] = cand;
            }
            return;
        }
        if no_worse(&cand.losses, &other.losses) {
            kept.swap_remove(k);
        } else {
            k += 1;
        }
    }
    kept.push(cand);
}

fn coords<const N: usize>(c: &[usize; N]) -> Vec<u32> {
    c.iter().map(|x| *x as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::fixed_path as cspace;
    use crate::model::scenario::CollisionModel;
    use crate::model::synthetic::{crossing_star, rotating_star, validated};
    use crate::progress::Silent;

    fn space(file: &crate::model::scenario::ScenarioFile) -> CSpace {
        let scenario = validated(file).expect("a valid synthetic scenario");
        cspace::build(&scenario, 1, &Silent).expect("fixed paths")
    }

    #[test]
    fn the_wavefront_gives_the_one_thread_arrays_for_every_thread_count() {
        let mut cases = Vec::new();
        // Small spaces, where `solve` itself would take one thread: the
        // wavefront is forced, and slabs cut into units of a few states.
        for (robots, cells) in [(2, 60), (3, 14), (3, 25), (4, 8), (5, 5)] {
            for seed in [1, 7] {
                cases.push(crossing_star(robots, cells, seed, CollisionModel::Synchronous));
                cases.push(rotating_star(robots, cells, seed, CollisionModel::DelayRobust));
            }
        }
        for file in &cases {
            let cs = space(file);
            let one = solve_on(&cs, 1, &Silent).expect("one thread");
            assert!(one.entries() > 0, "{}: no entries", file.name);
            assert!(
                one.max_entries > 1,
                "{}: the robots never interact, a weak case",
                file.name
            );
            for threads in [2, 3, 5] {
                let many = solve_on(&cs, threads, &Silent).expect("wavefront");
                assert!(
                    many == one,
                    "{} on {threads} threads: the arrays differ",
                    file.name
                );
            }
        }
    }

    #[test]
    fn the_wavefront_runs_on_three_robots_with_slabs_of_16_ki_states() {
        let of = |robots, cells| space(&crossing_star(robots, cells, 1, CollisionModel::Synchronous));
        assert!(!wavefront_pays(&of(2, 1000)));
        assert!(!wavefront_pays(&of(3, 100)));
        assert!(wavefront_pays(&of(3, 130)));
        assert!(!wavefront_pays(&of(4, 20)));
        assert!(wavefront_pays(&of(4, 30)));
        // And where it runs, `solve` gives the one-thread arrays.
        let cs = of(3, 130);
        assert!(solve(&cs, 0, &Silent).expect("wavefront") == solve_on(&cs, 1, &Silent).expect("one thread"));
    }

    #[test]
    fn a_unit_is_at_most_a_quarter_slab_rounded_up_and_at_most_4096_states() {
        assert_eq!(unit_states(1), 1);
        assert_eq!(unit_states(201), 51);
        assert_eq!(unit_states(40_401), 4_041);
        assert_eq!(unit_states(1 << 20), 1 << 12);
        for slab in [1, 2, 3, 5, 99, 40_401, 300_000, 1 << 20] {
            let size = unit_states(slab);
            assert!(size * slab.div_ceil(size) >= slab);
            assert!(size <= 1 << 12 && size <= slab.div_ceil(4), "slab {slab}: {size}");
        }
    }
}
