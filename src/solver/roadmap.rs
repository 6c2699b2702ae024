//! The roadmap dynamic program: complete sets of unique-loss minimal
//! strategies from every joint state over the product of the robots' cell
//! graphs (paper §IV, with the correction described in docs/design.md, "The roadmap DP").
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
//! Stage costs (docs/reference.md): with `time_away` a stage costs robot i one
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
//! choice does not depend on the order of the work (except among the
//! loss-free stages inside goal sets below, which are settled in the order
//! they are found, deterministically).
//!
//! Most joint states never see robots interact: each robot can take a
//! shortest path and the state's only minimal loss vector is its ideal point
//! (every robot's own stages to go). [`super::ideal`] finds those states
//! first, in one cheap pass; the label-setting then works only on the others
//! (their labels indexed densely, so memory follows them), collects each
//! one's candidates from the ideal states next to it once at the start (a
//! forward step), and never offers a candidate to an ideal state (it would
//! be dominated). The table is the same, entry for entry, as the
//! label-setting alone ([`solve_plain`]) gives.
//!
//! Goal sets (free motion, docs/reference.md "Free-motion scenarios"): each
//! robot has a set of goal cells (one on roadmaps) and a designated one of
//! them. A stage is free for a robot that begins and ends it in its goal
//! set (with `arrival`: and never leaves it again), moving or not. The
//! designated joint goal state is the first root; once every loss-0 label
//! has spread from it (loss-free moves inside the goal sets), every other
//! joint goal state that has none gets its own root (halt-all, 0, -). So a
//! strategy ends at the designated goal state whenever the robots can get
//! there inside their goal sets, which is where executors stop, and the
//! loss vectors are those of plans that stop as soon as every robot is in
//! its goal set. Tie-break progress is measured towards the designated cells.

use crate::cspace::roadmap::RoadmapSpace;
use crate::model::pareto::no_worse;
use crate::model::scenario::LossConvention;
use crate::progress::Progress;

use super::ideal::{IdealStates, IdealSteps};
use super::joint::{tie_key, Into, States, WaysIn};
use super::{Solution, SolveError, NO_NEXT};

const NONE: u32 = u32::MAX;
/// Parent of a label that continues with an ideal state's only entry.
const IDEAL: u32 = u32::MAX - 1;
const TENTATIVE: u8 = 0;
const FINAL: u8 = 1;
const DEAD: u8 = 2;
/// "No first final label recorded" in the dense rejection array.
const NO_FIRST: u8 = u8::MAX;

/// Solves the roadmap DP over `space` with loss convention `loss`.
pub fn solve(
    space: &RoadmapSpace,
    loss: LossConvention,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    dispatch(space, loss, true, progress)
}

/// The same DP without the pass that takes the interaction-free states out
/// of the label-setting: every state's labels are set by the search. Slower
/// and larger; the result is the same, which the tests check.
pub fn solve_plain(
    space: &RoadmapSpace,
    loss: LossConvention,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    dispatch(space, loss, false, progress)
}

fn dispatch(
    space: &RoadmapSpace,
    loss: LossConvention,
    ideal: bool,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    match space.robots.len() {
        1 => kernel::<1>(space, loss, ideal, progress),
        2 => kernel::<2>(space, loss, ideal, progress),
        3 => kernel::<3>(space, loss, ideal, progress),
        4 => kernel::<4>(space, loss, ideal, progress),
        5 => kernel::<5>(space, loss, ideal, progress),
        6 => kernel::<6>(space, loss, ideal, progress),
        7 => kernel::<7>(space, loss, ideal, progress),
        8 => kernel::<8>(space, loss, ideal, progress),
        n => Err(SolveError::TooManyRobots { robots: n }),
    }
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

fn kernel<const N: usize>(
    space: &RoadmapSpace,
    loss: LossConvention,
    use_ideal: bool,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    // Goal sets: one cell on roadmaps, a goal region's cells in free motion.
    let st = States::<N>::new(space);
    let (dims, strides, states) = (st.dims, st.strides, st.count);
    let (goal_cells, goal) = (st.goal_cells, st.goal);
    // Ways into every cell, per robot: halting first, then each step that ends there.
    let ways_in = WaysIn::<N>::new(space);
    // Progress is measured towards each robot's designated goal cell, so
    // among equal losses robots head for it, and the loss-free moves inside
    // the goal sets take the fewest stages there.
    let togo: Vec<Vec<u32>> = space.robots.iter().map(|g| g.stages_to_goal()).collect();
    // The states that reach their ideal point are settled; the rest (the
    // DP's states) are indexed densely: `ideal.dense(s)`.
    let ideal = if use_ideal {
        IdealStates::find::<N>(space, &st, &togo, progress)
    } else {
        IdealStates::none(states)
    };
    let others = ideal.others();
    let mut head: Vec<Slot<N>> = vec![Slot::EMPTY; others];
    // Per state, the losses of its first final label when all are below
    // NO_FIRST (else NO_FIRST in component 0: unknown).
    let mut first: Vec<[u8; N]> = vec![[NO_FIRST; N]; others];
    let mut reached = vec![false; others];
    let mut labels = Labels::<N> {
        rec: Vec::with_capacity(others),
        parent: Vec::with_capacity(others),
        state: Vec::with_capacity(others),
    };
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new()];
    // M(goal) = {(halt-all, 0, -)}, if the goal state is free (and not
    // already settled as ideal).
    if space.state_free(&goal_cells) && !ideal.is_ideal(goal) {
        let rec = Rec {
            losses: [0; N],
            link: NONE,
            key: 0,
            flag: TENTATIVE,
            actions: [0; N],
        };
        let id = labels.push(rec, NONE, goal as u32);
        let d = ideal.dense(goal);
        head[d].ids[0] = id;
        head[d].len = 1;
        buckets[0].push(0);
    }
    let pushes = Pushes {
        ways_in: &ways_in,
        st: &st,
        togo: &togo,
        loss,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Every candidate an ideal state's entry gives a state of the DP, once:
    // forward along every valid joint way out of each state of the DP.
    if ideal.count(states) > 0 {
        let ways_out = WaysIn::<N>::out_of(space);
        let (st, ideal, togo, pushes) = (&st, &ideal, &togo, &pushes);
        // The offers into the DP's states among `range`, in state order.
        // Each state's offers are reduced to its minimal ones first (what
        // inserting them all into its empty slot would leave), so the dominated
        // ones never take room in the label store.
        let pull = |range: std::ops::Range<usize>| {
            let mut out: Vec<Offer<N>> = Vec::new();
            let mut mine: Vec<Offer<N>> = Vec::new();
            for s in range {
                if ideal.is_ideal(s) {
                    continue;
                }
                let d = ideal.dense(s);
                let c = st.cells(s);
                ways_out.each(&c, |ways| {
                    let to: [u32; N] = std::array::from_fn(|i| ways[i].from);
                    let s2: usize = to.iter().zip(&strides).map(|(c, st)| *c as usize * st).sum();
                    if !ideal.is_ideal(s2) {
                        return;
                    }
                    // The ideal successor's only entry: its ideal point.
                    let l2: [u32; N] = std::array::from_fn(|i| togo[i][to[i] as usize]);
                    if let Some((cand, act, key)) = pushes.stage(&c, &to, ways, &l2) {
                        keep_minimal(&mut mine, Offer { d, s, cand, act, key });
                    }
                });
                out.append(&mut mine);
            }
            out
        };
        progress.start(
            "candidates from states without interaction (states)",
            states as u64,
        );
        let mut at = 0usize;
        while at < states {
            // A block of states per core, their offers inserted in state order.
            let blocks: Vec<std::ops::Range<usize>> = (0..cores)
                .map(|k| (at + k * PULL_BLOCK).min(states)..(at + (k + 1) * PULL_BLOCK).min(states))
                .collect();
            at = blocks.last().map_or(states, |b| b.end);
            for o in on_cores(&blocks, |b| pull(b.clone())).into_iter().flatten() {
                insert(&mut labels, &mut head, &mut buckets, o, IDEAL);
            }
            progress.inc(blocks.iter().map(|b| b.len() as u64).sum());
        }
        progress.finish();
    }

    // Chunks on every core where every candidate lands in a later bucket.
    let threads = if use_ideal && space.goal_sets.iter().all(|g| g.len() == 1) {
        cores
    } else {
        1
    };
    progress.start("dynamic program (states reached)", others as u64);
    let mut reached_count = 0u64;
    let mut reported = 0u64;
    let mut sum = 0usize;
    // Joint goal states other than the designated one get their own root
    // (halt-all, 0) only after every loss-0 label has been spread from the
    // designated goal, so strategies end there whenever they can at no cost.
    let mut other_roots_added = false;
    while sum < buckets.len() {
        let mut bucket = std::mem::take(&mut buckets[sum]);
        if threads > 1 {
            // In state order: neighbouring labels share predecessors, so
            // their offers touch the same slots and first labels.
            bucket.sort_unstable_by_key(|&id| labels.state[id as usize]);
        }
        if bucket.is_empty() {
            if sum == 0 && !other_roots_added {
                other_roots_added = true;
                // Every joint goal state is offered the root label
                // (halt-all, 0, -): it joins where no label of losses 0 is
                // there yet, and removes the tentative labels it dominates.
                st.each_goal_state(space, |s| {
                    if !ideal.is_ideal(s) {
                        let root = Offer {
                            d: ideal.dense(s),
                            s,
                            cand: [0; N],
                            act: [0; N],
                            key: 0,
                        };
                        insert(&mut labels, &mut head, &mut buckets, root, NONE);
                    }
                });
                continue;
            }
            sum += 1;
            continue;
        }
        // A label taken is final; what it offers its predecessors is found
        // by `Pushes::offer`. On roadmaps every candidate costs some robot a
        // stage, so it belongs to a later bucket and the labels of this one
        // can be taken a chunk at a time and their offers found on every
        // core; inside free-motion goal sets, loss-free stages feed the
        // bucket being worked, which is then taken one label at a time.
        let chunk = if threads > 1 { CHUNK } else { 1 };
        for part in bucket.chunks(chunk) {
            let mut taken = Vec::with_capacity(part.len());
            for &id in part {
                let id = id as usize;
                if labels.rec[id].flag == DEAD {
                    continue;
                }
                labels.rec[id].flag = FINAL;
                // The state's first final label, compactly, for the quick rejection.
                let s2 = labels.state[id] as usize;
                let d2 = ideal.dense(s2);
                if first[d2][0] == NO_FIRST && labels.rec[id].losses.iter().all(|l| *l < NO_FIRST as u32) {
                    for (f, l) in first[d2].iter_mut().zip(&labels.rec[id].losses) {
                        *f = *l as u8;
                    }
                }
                if !reached[d2] {
                    reached[d2] = true;
                    reached_count += 1;
                    if reached_count - reported >= 1 << 14 {
                        progress.inc(reached_count - reported);
                        reported = reached_count;
                    }
                }
                if labels.len() >= u32::MAX as usize - 1 {
                    return Err(SolveError::TooManyEntries {
                        entries: labels.len() as u64,
                    });
                }
                taken.push((id as u32, s2 as u32, labels.rec[id].losses));
            }
            if chunk == 1 {
                for &(id, s2, l2) in &taken {
                    pushes.offer(&first, &ideal, (s2, l2), |o| {
                        insert(&mut labels, &mut head, &mut buckets, o, id);
                    });
                }
                continue;
            }
            let share = taken.len().div_ceil(threads).max(1);
            let (first, ideal, pushes) = (&first, &ideal, &pushes);
            let shares: Vec<&[(u32, u32, [u32; N])]> = taken.chunks(share).collect();
            let offers = on_cores(&shares, |mine| {
                let mut out = Vec::new();
                for &(id, s2, l2) in *mine {
                    pushes.offer(first, ideal, (s2, l2), |o| out.push((id, o)));
                }
                out
            });
            for (id, o) in offers.into_iter().flatten() {
                insert(&mut labels, &mut head, &mut buckets, o, id);
            }
        }
        // Loss-free stages (every robot inside its goal set) add labels to
        // the bucket being worked: take it again until it stays empty.
    }
    progress.inc(reached_count - reported);
    progress.finish();

    drop(first);
    drop(reached);
    drop(buckets);
    // Lay the final labels out as the table's arrays: per state, sorted by
    // loss vector; an ideal state's one entry is its ideal point.
    let total = labels.len();
    let mut rank = vec![0u16; total];
    let mut order: Vec<u32> = Vec::new();
    let mut offsets = Vec::with_capacity(states + 1);
    let mut block: Vec<u32> = Vec::with_capacity(16);
    let mut max_entries = 0usize;
    let finals = labels.rec.iter().filter(|r| r.flag == FINAL).count();
    order.reserve_exact(finals);
    offsets.push(0u32);
    let mut total_entries = 0u32;
    for s in 0..states {
        if ideal.is_ideal(s) {
            total_entries += 1;
            max_entries = max_entries.max(1);
            offsets.push(total_entries);
            continue;
        }
        let slot = &head[ideal.dense(s)];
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
            return Err(SolveError::TooManyStrategies {
                state: st.cells(s).to_vec(),
                count: block.len(),
            });
        }
        for (k, e) in block.iter().enumerate() {
            rank[*e as usize] = k as u16;
        }
        max_entries = max_entries.max(block.len());
        order.extend_from_slice(&block);
        total_entries += block.len() as u32;
        offsets.push(total_entries);
    }
    drop(head);
    let valid_states = st.valid(space);
    let entries = total_entries as usize;
    let mut losses = Vec::with_capacity(entries * N);
    let mut actions = Vec::with_capacity(entries * N);
    let mut next = Vec::with_capacity(entries);
    let steps = IdealSteps::<N>::new(space, &togo);
    let mut taken = order.iter();
    for s in 0..states {
        if ideal.is_ideal(s) {
            let c = st.cells(s);
            losses.extend((0..N).map(|i| togo[i][c[i] as usize]));
            if s == goal {
                actions.extend_from_slice(&[0; N]);
                next.push(NO_NEXT);
            } else {
                let act = steps
                    .first(&c, &st, |s2| ideal.is_ideal(s2))
                    .expect("an ideal state has an ideal step to an ideal state");
                actions.extend_from_slice(&act);
                next.push(0);
            }
            continue;
        }
        let n = (offsets[s + 1] - offsets[s]) as usize;
        for &e in taken.by_ref().take(n) {
            let e = e as usize;
            losses.extend_from_slice(&labels.rec[e].losses);
            actions.extend_from_slice(&labels.rec[e].actions);
            next.push(match labels.parent[e] {
                NONE => NO_NEXT,
                IDEAL => 0,
                p => rank[p as usize],
            });
        }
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

/// Offers candidate `o` (continuing label `parent`) to its state.
#[inline]
fn insert<const N: usize>(
    labels: &mut Labels<N>,
    head: &mut [Slot<N>],
    buckets: &mut Vec<Vec<u32>>,
    Offer { d, s, cand, act, key }: Offer<N>,
    parent: u32,
) {
    // Inline labels first.
    let slot = &mut head[d];
    let mut k = 0;
    while k < slot.len as usize {
        let el = slot.losses[k];
        if no_worse(&el, &cand) {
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
        if no_worse(&cand, &el) {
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
            if no_worse(&r.losses, &cand) {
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
            if !no_worse(&cand, &r.losses) {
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
    let id = labels.push(rec, parent, s as u32);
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

/// `f` of every item of `work`, each on a thread of its own, in order.
fn on_cores<W: Sync, T: Send>(work: &[W], f: impl Fn(&W) -> T + Sync) -> Vec<T> {
    std::thread::scope(|sc| {
        let f = &f;
        let workers: Vec<_> = work.iter().map(|w| sc.spawn(move || f(w))).collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("a DP worker thread panicked"))
            .collect()
    })
}

/// Labels taken per chunk when their offers are found on several cores.
const CHUNK: usize = 4096;
/// States per core and round when the ideal states' offers are collected.
const PULL_BLOCK: usize = 1 << 15;

/// A candidate for predecessor state `s` (the DP's state `d`).
#[derive(Clone, Copy)]
struct Offer<const N: usize> {
    d: usize,
    s: usize,
    cand: [u32; N],
    act: [u8; N],
    key: u16,
}

/// Adds `o` to the minimal offers `kept` of one state as [`insert`] would
/// to a slot of tentative labels: unless one there is no worse (an equal one
/// gives way to `o` if `o`'s action wins the tie rule), removing those `o`
/// dominates.
fn keep_minimal<const N: usize>(kept: &mut Vec<Offer<N>>, o: Offer<N>) {
    let mut k = 0;
    while k < kept.len() {
        let el = kept[k];
        if no_worse(&el.cand, &o.cand) {
            if el.cand == o.cand && (o.key, std::cmp::Reverse(o.act)) > (el.key, std::cmp::Reverse(el.act)) {
                kept[k] = o;
            }
            return;
        }
        if no_worse(&o.cand, &el.cand) {
            kept.swap_remove(k);
        } else {
            k += 1;
        }
    }
    kept.push(o);
}

/// What a stage costs and what a final label offers its predecessors: the
/// backward step of the DP (and, with [`Pushes::stage`] alone, the forward
/// step that collects the ideal states' entries).
struct Pushes<'a, 's, const N: usize> {
    ways_in: &'a WaysIn<'s, N>,
    st: &'a States<N>,
    togo: &'a [Vec<u32>],
    loss: LossConvention,
}

impl<const N: usize> Pushes<'_, '_, N> {
    /// The candidate (losses, joint action, tie key) that continuing losses
    /// `l2` at cells `to` give cells `from` along joint way `ways`, or
    /// `None` when no robot moves.
    #[inline]
    fn stage(
        &self,
        from: &[u32; N],
        to: &[u32; N],
        ways: &[Into; N],
        l2: &[u32; N],
    ) -> Option<([u32; N], [u8; N], u16)> {
        let (togo, in_goal) = (self.togo, &self.st.in_goal);
        let mut act = [0u8; N];
        let mut cand = [0u32; N];
        let mut moving = 0u32;
        let mut progress = 0i32;
        for i in 0..N {
            let (a, b) = (from[i] as usize, to[i] as usize);
            act[i] = ways[i].action;
            if ways[i].action != 0 {
                moving += 1;
                progress += togo[i][a] as i32 - togo[i][b] as i32;
            }
            // No cost: the stage begins and ends in the goal set (on a
            // roadmap: halting at the goal), and, for `arrival`, the robot
            // never leaves it again.
            let free =
                in_goal[i][a] && in_goal[i][b] && (self.loss == LossConvention::TimeAway || l2[i] == 0);
            cand[i] = l2[i] + (!free) as u32;
        }
        (moving > 0).then(|| (cand, act, tie_key(progress, moving)))
    }

    /// Calls `f` with every candidate that a final label (state `s2`,
    /// losses `l2`) offers along a valid joint way into `s2`, except those a
    /// state's settled entry dominates: an ideal state's, or the first final
    /// label's (decided from a small dense array before touching the
    /// state's slot).
    #[inline]
    fn offer(
        &self,
        first: &[[u8; N]],
        ideal: &IdealStates,
        (s2, l2): (u32, [u32; N]),
        mut f: impl FnMut(Offer<N>),
    ) {
        let c2 = self.st.cells(s2 as usize);
        self.ways_in.each(&c2, |ways| {
            // A complete joint way in: first where it comes from.
            let from: [u32; N] = std::array::from_fn(|i| ways[i].from);
            let s: usize = from
                .iter()
                .zip(&self.st.strides)
                .map(|(c, st)| *c as usize * st)
                .sum();
            if ideal.is_ideal(s) {
                return;
            }
            let Some((cand, act, key)) = self.stage(&from, &c2, ways, &l2) else {
                return;
            };
            let d = ideal.dense(s);
            let fd = &first[d];
            if fd[0] != NO_FIRST && no_worse(fd, &cand) {
                return;
            }
            f(Offer { d, s, cand, act, key });
        });
    }
}
