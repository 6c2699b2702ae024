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
//! Entries are written straight into the table's arrays: each state's block
//! is appended in reverse, and the whole arrays are reversed once at the end,
//! which leaves blocks in state order and each block sorted by loss vector.

use crate::cspace::fixed_path::{CSpace, BOTH_MOVE, I_MOVES, J_MOVES, STATE_FREE};
use crate::model::pareto::no_worse;
use crate::progress::Progress;

use super::{Solution, SolveError, NO_NEXT};

/// States between two progress reports.
const PROGRESS_CHUNK: usize = 1 << 16;

/// Solves the DP over the coordination space `cs`.
pub fn solve(cs: &CSpace, progress: &dyn Progress) -> Result<Solution, SolveError> {
    match cs.robots.len() {
        1 => kernel::<1, 1>(cs, progress),
        2 => kernel::<2, 1>(cs, progress),
        3 => kernel::<3, 1>(cs, progress),
        4 => kernel::<4, 1>(cs, progress),
        5 => kernel::<5, 1>(cs, progress),
        6 => kernel::<6, 1>(cs, progress),
        7 => kernel::<7, 2>(cs, progress),
        8 => kernel::<8, 4>(cs, progress),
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

fn kernel<const N: usize, const W: usize>(
    cs: &CSpace,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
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
    let states: usize = dims.iter().product();
    let masks = 1usize << N;

    // For every pair and every value of its 4 bits: which joint actions it allows.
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
    // For every set of robots not at their goal: the non-empty actions that move only them.
    let mut movable: Vec<MaskSet<W>> = vec![[0u64; W]; masks];
    for (free, set) in movable.iter_mut().enumerate() {
        for m in 1..masks {
            if m & !free == 0 {
                set[m / 64] |= 1 << (m % 64);
            }
        }
    }
    let delta: Vec<usize> = (0..masks)
        .map(|m| (0..N).filter(|i| m >> i & 1 == 1).map(|i| strides[i]).sum())
        .collect();

    // During the sweep `offsets[s]` holds where state s's block starts in
    // processing order; its block ends where state s-1's starts.
    let mut offsets = vec![0u32; states + 1];
    let guess = states + states / 4;
    let mut losses: Vec<u32> = Vec::with_capacity(guess * N);
    let mut next: Vec<u16> = Vec::with_capacity(guess);
    let mut actions: Vec<u8> = Vec::with_capacity(guess * N);
    let mut kept: Vec<Candidate<N>> = Vec::with_capacity(16);
    let mut valid_states = 0u64;
    let mut max_entries = 0usize;

    progress.start("dynamic program", states as u64);
    let mut c = last;
    let mut s = states - 1;
    loop {
        let total = next.len();
        if total >= u32::MAX as usize {
            return Err(SolveError::TooManyEntries {
                entries: total as u64,
            });
        }
        offsets[s] = total as u32;

        let mut free_state = true;
        let mut nongoal = 0usize;
        for i in 0..N {
            if c[i] < last[i] {
                nongoal |= 1 << i;
            }
        }
        let mut allow = movable[nongoal];
        for (p, &(i, j, cols, bits)) in pairs.iter().enumerate() {
            let nib = bits[c[i] * cols + c[j]];
            if nib & STATE_FREE == 0 {
                free_state = false;
                break;
            }
            let a = &allowed[p][nib as usize];
            for w in 0..W {
                allow[w] &= a[w];
            }
        }

        if free_state {
            valid_states += 1;
            if nongoal == 0 {
                // The goal: M(goal) = {(halt-all, 0, -)}.
                losses.extend_from_slice(&[0; N]);
                actions.extend_from_slice(&[0; N]);
                next.push(NO_NEXT);
                max_entries = max_entries.max(1);
            } else {
                // Insert every successor entry into the running minimal set.
                kept.clear();
                // Larger joint moves first: they usually dominate, so fewer
                // kept candidates have to be removed again.
                for (w, word) in allow.iter().enumerate().rev() {
                    let mut bitsleft = *word;
                    while bitsleft != 0 {
                        let top = 63 - bitsleft.leading_zeros() as usize;
                        let m = w * 64 + top;
                        bitsleft &= !(1u64 << top);
                        let s2 = s + delta[m];
                        let start = offsets[s2] as usize;
                        let end = offsets[s2 - 1] as usize;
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
                            insert_minimal(&mut kept, cand);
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
                if kept.len() >= NO_NEXT as usize {
                    return Err(SolveError::TooManyStrategies {
                        state: coords(&c),
                        count: kept.len(),
                    });
                }
                max_entries = max_entries.max(kept.len());
                for k in kept.iter().rev() {
                    for i in (0..N).rev() {
                        let pays = (nongoal >> i & 1) as u32;
                        losses.push(k.losses[i] + pays);
                        actions.push((k.mask >> i & 1) as u8);
                    }
                    next.push(k.next);
                }
            }
        }

        if s.is_multiple_of(PROGRESS_CHUNK) {
            progress.inc(PROGRESS_CHUNK.min(states - s) as u64);
        }
        if s == 0 {
            break;
        }
        s -= 1;
        // Odometer: step the coordinates down to state s.
        let mut i = N - 1;
        loop {
            if c[i] > 0 {
                c[i] -= 1;
                break;
            }
            c[i] = last[i];
            i -= 1;
        }
    }
    progress.finish();

    // Reverse into state order and turn block starts into final offsets.
    let entries = next.len();
    losses.reverse();
    actions.reverse();
    next.reverse();
    for k in (1..=states).rev() {
        offsets[k] = (entries as u32) - offsets[k - 1];
    }
    offsets[0] = 0;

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
