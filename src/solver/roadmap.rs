//! The roadmap dynamic program: complete sets of unique-loss minimal
//! strategies from every joint state over the product of the robots' cell
//! graphs (paper §IV, with the correction DESIGN.md §2 asks for).
//!
//! The coordination graph has cycles, and with one loss per robot a minimal
//! strategy can take more stages than the fewest possible, so processing each
//! state once in breadth-first order from the goal (the paper's Fig. 3) can
//! miss strategies. This solver orders the work by *labels* instead: a
//! multi-objective label-setting search backwards from the goal, labels taken
//! in increasing order of their loss sum. Every stage away from the goal costs
//! some robot one stage, so a label's predecessors all have larger sums; when
//! the labels of sum S are taken, every label of sum S already exists and none
//! yet to come can dominate them. Each taken label is final and is extended,
//! once, backwards along every valid joint transition into its state; a
//! candidate joins the predecessor's set unless a label there is no worse, and
//! removes the tentative labels it dominates. The result is the fixpoint
//! M(s) for every state s, and every label's continuation is the label it was
//! extended from, which stays final, so next-indices follow real continuations.
//!
//! Stage costs (INTERFACE.md): with `time_away` a stage costs robot i one
//! unless it begins the stage at its goal and halts; with `arrival` it also
//! costs one when the robot halts at its goal but leaves it later (its
//! continuation loss is not 0), so a robot's loss is its final arrival stage.
//!
//! Ties (two ways to the same loss vector from one state) go to the joint
//! action whose moves bring the robots most stages closer to their goals in
//! total (on each robot's own cell graph), then to the one that moves fewer
//! robots (no pacing back and forth while waiting), then to the
//! lexicographically smaller action bytes. On fixed paths, where every move
//! is progress, this is the fixed-path solver's rule (more moves first).
//! Every candidate for a label exists before the label is taken, so the
//! choice does not depend on the order of the work.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Barrier, Mutex};

use crate::progress::Progress;
use crate::roadmap::cspace::RoadmapSpace;
use crate::scenario::LossConvention;

use super::{Solution, SolveError, NO_NEXT};

const NONE: u32 = u32::MAX;
const TENTATIVE: u8 = 0;
const FINAL: u8 = 1;
const DEAD: u8 = 2;

/// Solves the roadmap DP over `space` with loss convention `loss`, on
/// `threads` threads (0 = all cores, at most [`MAX_THREADS`]). The tables are
/// the same whatever the thread count.
pub fn solve(
    space: &RoadmapSpace,
    loss: LossConvention,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    let threads = if threads == 0 {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    } else {
        threads
    };
    match space.robots.len() {
        1 => kernel::<1>(space, loss, threads, progress),
        2 => kernel::<2>(space, loss, threads, progress),
        3 => kernel::<3>(space, loss, threads, progress),
        4 => kernel::<4>(space, loss, threads, progress),
        5 => kernel::<5>(space, loss, threads, progress),
        6 => kernel::<6>(space, loss, threads, progress),
        7 => kernel::<7>(space, loss, threads, progress),
        8 => kernel::<8>(space, loss, threads, progress),
        n => Err(SolveError::TooManyRobots { robots: n }),
    }
}

/// A way into a cell: from cell `from` by action `action` (0 = halt), as motion `motion`.
#[derive(Clone, Copy)]
struct Into {
    from: u32,
    action: u8,
    motion: u32,
}

/// What a walk along a state's label list reads, kept together (one cache line).
#[derive(Clone, Copy)]
struct Rec<const N: usize> {
    losses: [u32; N],
    /// Next label of the same state.
    link: u32,
    /// Tie-break key of the label's joint action: higher is preferred.
    key: u16,
    flag: u8,
    actions: [u8; N],
}

/// Labels kept inline per state: most states have one or two, and a walk
/// over them then reads one place in memory instead of chasing a list.
const INLINE: usize = 2;

/// A state's live labels: up to [`INLINE`] inline (id and losses), the rest
/// in a list through [`Rec::link`] starting at `more`.
#[derive(Clone, Copy)]
struct Slot<const N: usize> {
    losses: [[u32; N]; INLINE],
    ids: [u32; INLINE],
    more: u32,
    len: u8,
}

impl<const N: usize> Slot<N> {
    const EMPTY: Slot<N> = Slot {
        losses: [[0; N]; INLINE],
        ids: [NONE; INLINE],
        more: NONE,
        len: 0,
    };
}

/// Every label ever made, final, tentative or dead.
struct Labels<const N: usize> {
    rec: Vec<Rec<N>>,
    parent: Vec<u32>,
    state: Vec<u32>,
}

impl<const N: usize> Labels<N> {
    fn len(&self) -> usize {
        self.rec.len()
    }

    fn push(&mut self, rec: Rec<N>, parent: u32, state: u32) -> u32 {
        let id = self.rec.len() as u32;
        self.rec.push(rec);
        self.parent.push(parent);
        self.state.push(state);
        id
    }
}

/// Tie-break key of a joint action that makes `progress` stages towards the
/// robots' goals in total and moves `moving` robots: higher is preferred.
#[inline]
fn tie_key(progress: i32, moving: u32) -> u16 {
    (((progress + 1024) as u16) << 4) | (15 - moving as u16)
}

/// Stages from every cell of `g` to its goal (u32::MAX where it cannot be reached).
fn stages_to_goal(g: &crate::roadmap::cells::CellGraph) -> Vec<u32> {
    let mut dist = vec![u32::MAX; g.cells() as usize];
    let mut queue = std::collections::VecDeque::from([g.geometry.goal]);
    dist[g.geometry.goal as usize] = 0;
    while let Some(c) = queue.pop_front() {
        // Steps are symmetric: c's neighbours are the cells with a step into c.
        for s in g.geometry.steps_from(c) {
            if dist[s.to as usize] == u32::MAX {
                dist[s.to as usize] = dist[c as usize] + 1;
                queue.push_back(s.to);
            }
        }
    }
    dist
}

fn kernel<const N: usize>(
    space: &RoadmapSpace,
    loss: LossConvention,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    let dims: Vec<usize> = space.robots.iter().map(|r| r.cells() as usize).collect();
    let mut strides = [1usize; N];
    for i in (0..N.saturating_sub(1)).rev() {
        strides[i] = strides[i + 1] * dims[i + 1];
    }
    let states: usize = dims.iter().product();
    let mut goal_cells = [0u32; N];
    let mut goal = 0usize;
    for i in 0..N {
        goal_cells[i] = space.robots[i].geometry.goal;
        goal += goal_cells[i] as usize * strides[i];
    }
    // Ways into every cell, per robot: halting first, then each step that ends there.
    let mut into_off: Vec<Vec<u32>> = Vec::with_capacity(N);
    let mut into: Vec<Vec<Into>> = Vec::with_capacity(N);
    for g in &space.robots {
        let cells = g.cells() as usize;
        let mut lists: Vec<Vec<Into>> = (0..cells as u32)
            .map(|c| {
                vec![Into {
                    from: c,
                    action: 0,
                    motion: c,
                }]
            })
            .collect();
        for p in 0..cells as u32 {
            let base = g.geometry.step_offsets[p as usize];
            for (k, s) in g.geometry.steps_from(p).iter().enumerate() {
                lists[s.to as usize].push(Into {
                    from: p,
                    action: (k + 1) as u8,
                    motion: cells as u32 + base + k as u32,
                });
            }
        }
        let mut off = vec![0u32];
        let mut flat = Vec::new();
        for l in lists {
            flat.extend(l);
            off.push(flat.len() as u32);
        }
        into_off.push(off);
        into.push(flat);
    }
    let togo: Vec<Vec<u32>> = space.robots.iter().map(stages_to_goal).collect();
    let mut pair_of = [[usize::MAX; N]; N];
    for (k, p) in space.pairs.iter().enumerate() {
        pair_of[p.i][p.j] = k;
    }

    // The states are split into one contiguous range per thread; a thread
    // owns the labels of its states and hands candidates for other states to
    // their owner in rounds (see the module docs).
    // A power of two, so owners and local indices are shifts and masks.
    let threads = 1usize << threads.clamp(1, MAX_THREADS).ilog2();
    let owned = states.div_ceil(BLOCK * threads) * BLOCK;
    let goal_free = space.state_free(&goal_cells);
    let ctx = Ctx {
        strides,
        goal_cells,
        loss,
        into_off: &into_off,
        into: &into,
        togo: &togo,
        pair_of,
        space,
        threads,
    };
    let outbox: Vec<Mutex<Vec<Cand<N>>>> = (0..threads * threads).map(|_| Mutex::new(Vec::new())).collect();
    let remaining: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
    let max_bucket = AtomicUsize::new(1);
    let abort = AtomicBool::new(false);
    let barrier = Barrier::new(threads);
    let reported = AtomicU64::new(0);

    progress.start("dynamic program (states reached)", states as u64);
    let workers: Vec<(Labels<N>, Vec<Slot<N>>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (ctx, outbox, remaining, max_bucket, abort, barrier, reported) = (
                    &ctx,
                    &outbox,
                    &remaining,
                    &max_bucket,
                    &abort,
                    &barrier,
                    &reported,
                );
                scope.spawn(move || {
                    let mut w = Worker::<N> {
                        t,
                        threads,
                        slots: vec![Slot::EMPTY; owned],
                        labels: Labels {
                            rec: Vec::with_capacity(owned),
                            parent: Vec::with_capacity(owned),
                            state: Vec::with_capacity(owned),
                        },
                        buckets: vec![Vec::new()],
                        reached: vec![false; owned],
                        reached_count: 0,
                    };
                    if goal_free && owner(goal, threads) == t {
                        // M(goal) = {(halt-all, 0, -)}.
                        let rec = Rec {
                            losses: [0; N],
                            link: NONE,
                            key: 0,
                            flag: TENTATIVE,
                            actions: [0; N],
                        };
                        let id = w.labels.push(rec, NONE, goal as u32);
                        let at = local(goal, threads);
                        w.slots[at].ids[0] = id;
                        w.slots[at].len = 1;
                        w.buckets[0].push(id);
                    }
                    let mut out: Vec<Vec<Cand<N>>> = (0..threads).map(|_| Vec::new()).collect();
                    let mut sum = 0usize;
                    let mut bucket = std::mem::take(&mut w.buckets[0]);
                    let mut cursor = 0usize;
                    let mut told = 0u64;
                    loop {
                        // Extend up to a round's worth of this sum's labels.
                        let end = bucket.len().min(cursor + ROUND);
                        for &id in &bucket[cursor..end] {
                            w.extend(ctx, id, &mut out);
                        }
                        cursor = end;
                        remaining[t].store(bucket.len() - cursor, Ordering::Relaxed);
                        for (u, o) in out.iter_mut().enumerate() {
                            if u != t && !o.is_empty() {
                                if let Ok(mut b) = outbox[t * threads + u].lock() {
                                    b.append(o);
                                }
                            }
                        }
                        barrier.wait();
                        // Take the candidates the others made for our states.
                        for u in 0..threads {
                            if u == t {
                                continue;
                            }
                            let got = match outbox[u * threads + t].lock() {
                                Ok(mut b) => std::mem::take(&mut *b),
                                Err(_) => Vec::new(),
                            };
                            for (s, cand, act, key, parent) in got {
                                w.insert(s as usize, cand, (act, key), parent);
                            }
                        }
                        max_bucket.fetch_max(w.buckets.len(), Ordering::Relaxed);
                        if w.labels.len() >= LOCAL_IDS - 1 {
                            abort.store(true, Ordering::Relaxed);
                        }
                        if w.reached_count - told >= 1 << 14 {
                            progress.inc(w.reached_count - told);
                            reported.fetch_add(w.reached_count - told, Ordering::Relaxed);
                            told = w.reached_count;
                        }
                        barrier.wait();
                        let stop = abort.load(Ordering::Relaxed);
                        let left = remaining.iter().any(|r| r.load(Ordering::Relaxed) > 0);
                        let buckets_now = max_bucket.load(Ordering::Relaxed);
                        // Everyone has read the round's state before anyone changes it.
                        barrier.wait();
                        if stop {
                            break;
                        }
                        if !left {
                            sum += 1;
                            if sum >= buckets_now {
                                break;
                            }
                            bucket = match w.buckets.get_mut(sum) {
                                Some(b) => std::mem::take(b),
                                None => Vec::new(),
                            };
                            cursor = 0;
                        }
                    }
                    progress.inc(w.reached_count - told);
                    (w.labels, w.slots)
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    progress.finish();
    if workers.len() != threads || abort.load(Ordering::Relaxed) {
        let labels: u64 = workers.iter().map(|w| w.0.len() as u64).sum();
        return Err(SolveError::TooManyEntries { entries: labels });
    }
    let labels_of = |t: usize| &workers[t].0;

    // Lay the final labels out as the table's arrays: per state, sorted by loss vector.
    let mut rank: Vec<Vec<u16>> = workers.iter().map(|w| vec![0u16; w.0.len()]).collect();
    let mut order: Vec<u32> = Vec::new();
    let mut offsets = Vec::with_capacity(states + 1);
    let mut block: Vec<u32> = Vec::with_capacity(16);
    let mut max_entries = 0usize;
    let mut valid_states = 0u64;
    offsets.push(0u32);
    for s in 0..states {
        let t = owner(s, threads);
        let slot = &workers[t].1[local(s, threads)];
        let labels = labels_of(t);
        block.clear();
        for k in 0..slot.len as usize {
            if labels.rec[slot.ids[k] as usize].flag == FINAL {
                block.push(slot.ids[k]);
            }
        }
        let mut e = slot.more;
        while e != NONE {
            if labels.rec[e as usize].flag == FINAL {
                block.push(e);
            }
            e = labels.rec[e as usize].link;
        }
        block.sort_by(|a, b| {
            labels.rec[*a as usize]
                .losses
                .cmp(&labels.rec[*b as usize].losses)
        });
        if block.len() >= NO_NEXT as usize {
            let mut cells = Vec::with_capacity(N);
            let mut rest = s;
            for st in strides.iter() {
                cells.push((rest / st) as u32);
                rest %= st;
            }
            return Err(SolveError::TooManyStrategies {
                state: cells,
                count: block.len(),
            });
        }
        for (k, e) in block.iter().enumerate() {
            rank[t][*e as usize] = k as u16;
        }
        max_entries = max_entries.max(block.len());
        // Entries by global id, so the arrays can be filled below.
        order.extend(block.iter().map(|e| ((t as u32) << LOCAL_BITS) | e));
        offsets.push(order.len() as u32);
    }
    let mut cells = [0u32; N];
    for s in 0..states {
        let mut rest = s;
        for i in 0..N {
            cells[i] = (rest / strides[i]) as u32;
            rest %= strides[i];
        }
        valid_states += space.state_free(&cells) as u64;
    }
    let entries = order.len();
    let mut losses = Vec::with_capacity(entries * N);
    let mut actions = Vec::with_capacity(entries * N);
    let mut next = Vec::with_capacity(entries);
    for &g in &order {
        let (t, e) = ((g >> LOCAL_BITS) as usize, (g & (LOCAL_IDS as u32 - 1)) as usize);
        let labels = labels_of(t);
        losses.extend_from_slice(&labels.rec[e].losses);
        actions.extend_from_slice(&labels.rec[e].actions);
        let p = labels.parent[e];
        next.push(if p == NONE {
            NO_NEXT
        } else {
            rank[(p >> LOCAL_BITS) as usize][(p & (LOCAL_IDS as u32 - 1)) as usize]
        });
    }
    Ok(Solution {
        robots: N,
        cells: dims.iter().map(|d| *d as u32).collect(),
        offsets,
        losses,
        next,
        actions,
        valid_states,
        max_entries: max_entries as u32,
    })
}

/// The most threads the DP splits its states over (global label ids keep the
/// owner in their top bits); a thread count is rounded down to a power of two.
pub const MAX_THREADS: usize = 4;
/// Bits of a label id local to its thread.
const LOCAL_BITS: u32 = 30;
/// Label ids a thread may hand out.
const LOCAL_IDS: usize = 1 << LOCAL_BITS;
/// States handed to one thread in a row: ownership alternates between the
/// threads block by block, so every thread has a share of every wavefront.
const BLOCK: usize = 64;

const BLOCK_BITS: u32 = BLOCK.trailing_zeros();

/// The thread that owns state `s` (`threads` is a power of two).
#[inline]
fn owner(s: usize, threads: usize) -> usize {
    (s >> BLOCK_BITS) & (threads - 1)
}

/// Where state `s` lies in its owner's slots (`threads` is a power of two).
#[inline]
fn local(s: usize, threads: usize) -> usize {
    ((s >> (BLOCK_BITS + threads.trailing_zeros())) << BLOCK_BITS) | (s & (BLOCK - 1))
}

/// Labels a thread extends between two exchanges of candidates (bounds the
/// memory the exchange takes).
const ROUND: usize = 4096;

/// A candidate for a state: (state, losses, joint action, tie key, global id of the label it extends).
type Cand<const N: usize> = (u32, [u32; N], [u8; N], u16, u32);

/// What every thread reads.
struct Ctx<'a, const N: usize> {
    strides: [usize; N],
    goal_cells: [u32; N],
    loss: LossConvention,
    into_off: &'a [Vec<u32>],
    into: &'a [Vec<Into>],
    togo: &'a [Vec<u32>],
    pair_of: [[usize; N]; N],
    space: &'a RoadmapSpace,
    threads: usize,
}

/// One thread's share: the slots of its states, its labels and buckets.
struct Worker<const N: usize> {
    t: usize,
    threads: usize,
    slots: Vec<Slot<N>>,
    labels: Labels<N>,
    buckets: Vec<Vec<u32>>,
    reached: Vec<bool>,
    reached_count: u64,
}

impl<const N: usize> Worker<N> {
    /// Takes label `id` (of this thread) as final and offers its extension to
    /// every predecessor: here, or through `out` to the predecessor's owner.
    fn extend(&mut self, ctx: &Ctx<'_, N>, id: u32, out: &mut [Vec<Cand<N>>]) {
        let k = id as usize;
        if self.labels.rec[k].flag == DEAD {
            return;
        }
        self.labels.rec[k].flag = FINAL;
        let s2 = self.labels.state[k] as usize;
        let at = local(s2, self.threads);
        if !self.reached[at] {
            self.reached[at] = true;
            self.reached_count += 1;
        }
        let gid = ((self.t as u32) << LOCAL_BITS) | id;
        let l2 = self.labels.rec[k].losses;
        // The predecessors of s2: every joint way in whose motions are pairwise valid.
        let mut c2 = [0u32; N];
        let mut rest = s2;
        for i in 0..N {
            c2[i] = (rest / ctx.strides[i]) as u32;
            rest %= ctx.strides[i];
        }
        let mut lo = [0usize; N];
        let mut hi = [0usize; N];
        for i in 0..N {
            lo[i] = ctx.into_off[i][c2[i] as usize] as usize;
            hi[i] = ctx.into_off[i][c2[i] as usize + 1] as usize;
        }
        let mut idx = lo;
        let mut m = [0u32; N];
        let mut r = 0usize;
        loop {
            if idx[r] == hi[r] {
                if r == 0 {
                    break;
                }
                r -= 1;
                idx[r] += 1;
                continue;
            }
            let way = ctx.into[r][idx[r]];
            let mut good = true;
            for q in 0..r {
                if !ctx.space.pairs[ctx.pair_of[q][r]].ok(m[q] as usize, way.motion as usize) {
                    good = false;
                    break;
                }
            }
            if !good {
                idx[r] += 1;
                continue;
            }
            m[r] = way.motion;
            if r + 1 < N {
                r += 1;
                idx[r] = lo[r];
                continue;
            }
            // A complete joint way in.
            let mut s = 0usize;
            let mut act = [0u8; N];
            let mut cand = [0u32; N];
            let mut moving = 0u32;
            let mut progress = 0i32;
            for i in 0..N {
                let w = ctx.into[i][idx[i]];
                s += w.from as usize * ctx.strides[i];
                act[i] = w.action;
                if w.action != 0 {
                    moving += 1;
                    progress += ctx.togo[i][w.from as usize] as i32 - ctx.togo[i][c2[i] as usize] as i32;
                }
                let free = w.action == 0
                    && w.from == ctx.goal_cells[i]
                    && (ctx.loss == LossConvention::TimeAway || l2[i] == 0);
                cand[i] = l2[i] + (!free) as u32;
            }
            if moving > 0 {
                let key = tie_key(progress, moving);
                let owner = owner(s, ctx.threads);
                if owner == self.t {
                    self.insert(s, cand, (act, key), gid);
                } else {
                    out[owner].push((s as u32, cand, act, key, gid));
                }
            }
            idx[r] += 1;
        }
    }

    /// Offers a candidate to state `s`, one of this thread's.
    #[inline]
    fn insert(&mut self, s: usize, cand: [u32; N], (act, key): ([u8; N], u16), parent: u32) {
        insert(
            &mut self.labels,
            &mut self.slots,
            &mut self.buckets,
            local(s, self.threads),
            s as u32,
            cand,
            (act, key),
            parent,
        );
    }
}

/// Offers candidate `cand` (joint action `act`, continuing label `parent`) to state `s`.
#[inline]
#[allow(clippy::too_many_arguments)]
fn insert<const N: usize>(
    labels: &mut Labels<N>,
    head: &mut [Slot<N>],
    buckets: &mut Vec<Vec<u32>>,
    s: usize,
    state: u32,
    cand: [u32; N],
    (act, key): ([u8; N], u16),
    parent: u32,
) {
    // Inline labels first.
    let slot = &mut head[s];
    let mut k = 0;
    while k < slot.len as usize {
        let el = slot.losses[k];
        if (0..N).all(|i| el[i] <= cand[i]) {
            if el == cand {
                let id = slot.ids[k] as usize;
                let r = &mut labels.rec[id];
                if r.flag == TENTATIVE
                    && (key, std::cmp::Reverse(act)) > (r.key, std::cmp::Reverse(r.actions))
                {
                    r.actions = act;
                    r.key = key;
                    labels.parent[id] = parent;
                }
            }
            return;
        }
        if (0..N).all(|i| cand[i] <= el[i]) {
            // Dominated by the candidate: a tentative label (final ones have smaller sums).
            labels.rec[slot.ids[k] as usize].flag = DEAD;
            let last = slot.len as usize - 1;
            slot.losses[k] = slot.losses[last];
            slot.ids[k] = slot.ids[last];
            slot.len -= 1;
        } else {
            k += 1;
        }
    }
    // Then the list of the rest.
    let mut prev = NONE;
    let mut e = slot.more;
    while e != NONE {
        let k = e as usize;
        let r = &mut labels.rec[k];
        let after = r.link;
        if r.flag != DEAD {
            let e_no_worse = (0..N).all(|i| r.losses[i] <= cand[i]);
            if e_no_worse {
                if r.losses == cand
                    && r.flag == TENTATIVE
                    && (key, std::cmp::Reverse(act)) > (r.key, std::cmp::Reverse(r.actions))
                {
                    r.actions = act;
                    r.key = key;
                    labels.parent[k] = parent;
                }
                return;
            }
            let cand_no_worse = (0..N).all(|i| cand[i] <= r.losses[i]);
            if !cand_no_worse {
                prev = e;
                e = after;
                continue;
            }
            r.flag = DEAD;
        }
        if prev == NONE {
            slot.more = after;
        } else {
            labels.rec[prev as usize].link = after;
        }
        e = after;
    }
    let inline = (slot.len as usize) < INLINE;
    let rec = Rec {
        losses: cand,
        link: if inline { NONE } else { slot.more },
        key,
        flag: TENTATIVE,
        actions: act,
    };
    let id = labels.push(rec, parent, state);
    if inline {
        slot.losses[slot.len as usize] = cand;
        slot.ids[slot.len as usize] = id;
        slot.len += 1;
    } else {
        slot.more = id;
    }
    let sum: usize = cand.iter().map(|x| *x as usize).sum();
    if buckets.len() <= sum {
        buckets.resize_with(sum + 1, Vec::new);
    }
    buckets[sum].push(id);
}
