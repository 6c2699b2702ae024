//! The single-query baseline for roadmap tables: joint-space A* from one
//! start state for the equal-weight sum of losses (for `arrival` losses, the
//! multi-agent path finding sum of costs), over the same coordination space
//! (cell graphs and pairwise motion tables) the table is built from.
//!
//! It answers one weighting from one start state with one plan; the table
//! answers every weighting from every state with the whole Pareto set. The
//! heuristic is the sum over robots of their own stages to goal, which never
//! overestimates. States are (joint cells, set of robots done): under
//! `arrival` a robot at its goal may declare itself done and then halts there
//! for good at no cost; every robot not done pays one per stage. Under
//! `time_away` a robot pays one per stage unless it begins at its goal and
//! halts, and no robot is ever "done" before the goal state.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use crate::cspace::roadmap::RoadmapSpace;
use crate::model::scenario::LossConvention;

/// What one A* query found: the optimal sum and the states it expanded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueryResult {
    /// Minimal sum of the robots' losses, `None` when no plan exists.
    pub sum: Option<u32>,
    /// Search nodes expanded.
    pub expanded: u64,
}

/// Joint-space A* from `start` (one cell per robot) for the minimal sum of losses.
pub fn min_sum(space: &RoadmapSpace, loss: LossConvention, start: &[u32]) -> QueryResult {
    let n = space.robots.len();
    let togo: Vec<Vec<u32>> = space.robots.iter().map(|g| g.stages_to_goal()).collect();
    let goal: Vec<u32> = space.robots.iter().map(|g| g.geometry.goal).collect();
    let cells: Vec<u64> = space.robots.iter().map(|g| g.cells() as u64).collect();
    let encode = |c: &[u32], done: u32| -> u64 {
        let mut k = 0u64;
        for i in 0..n {
            k = k * cells[i] + c[i] as u64;
        }
        (k << n) | done as u64
    };
    let h = |c: &[u32], done: u32| -> u32 {
        (0..n)
            .filter(|i| done >> i & 1 == 0)
            .map(|i| togo[i][c[i] as usize])
            .sum()
    };
    let mut best: HashMap<u64, u32> = HashMap::new();
    let mut heap = BinaryHeap::new();
    let all = (1u32 << n) - 1;
    let start_done = 0u32;
    best.insert(encode(start, start_done), 0);
    heap.push(Reverse((h(start, start_done), 0u32, start.to_vec(), start_done)));
    let mut expanded = 0u64;
    // Each robot's options at its cell: (motion index, cell after).
    let options = |i: usize, c: u32| -> Vec<(usize, u32)> {
        let g = &space.robots[i];
        let base = g.cells() as usize + g.geometry.step_offsets[c as usize] as usize;
        std::iter::once((c as usize, c))
            .chain(
                g.geometry
                    .steps_from(c)
                    .iter()
                    .enumerate()
                    .map(|(k, s)| (base + k, s.to)),
            )
            .collect()
    };
    while let Some(Reverse((_, g_cost, c, done))) = heap.pop() {
        if best.get(&encode(&c, done)).is_some_and(|b| *b < g_cost) {
            continue;
        }
        let at_goal = (0..n).all(|i| c[i] == goal[i]);
        if (loss == LossConvention::Arrival && done == all) || (loss == LossConvention::TimeAway && at_goal) {
            return QueryResult {
                sum: Some(g_cost),
                expanded,
            };
        }
        expanded += 1;
        // Under `arrival`, robots at their goal may first declare themselves done.
        let may_finish: Vec<usize> = match loss {
            LossConvention::Arrival => (0..n)
                .filter(|&i| done >> i & 1 == 0 && c[i] == goal[i])
                .collect(),
            LossConvention::TimeAway => Vec::new(),
        };
        for sub in 0..(1u32 << may_finish.len()) {
            let mut d = done;
            for (b, &i) in may_finish.iter().enumerate() {
                if sub >> b & 1 == 1 {
                    d |= 1 << i;
                }
            }
            if loss == LossConvention::Arrival && d == all {
                let key = encode(&c, d);
                if best.get(&key).is_none_or(|b| g_cost < *b) {
                    best.insert(key, g_cost);
                    heap.push(Reverse((g_cost, g_cost, c.clone(), d)));
                }
                continue;
            }
            let opts: Vec<Vec<(usize, u32)>> = (0..n)
                .map(|i| {
                    if d >> i & 1 == 1 {
                        vec![(c[i] as usize, c[i])]
                    } else {
                        options(i, c[i])
                    }
                })
                .collect();
            let mut pick = vec![0usize; n];
            'combos: loop {
                let valid = (0..n)
                    .all(|j| (0..j).all(|i| space.pair(i, j).ok(opts[i][pick[i]].0, opts[j][pick[j]].0)));
                if valid {
                    let next: Vec<u32> = (0..n).map(|i| opts[i][pick[i]].1).collect();
                    let moving = (0..n).any(|i| pick[i] != 0);
                    if moving {
                        let step: u32 = (0..n)
                            .filter(|&i| d >> i & 1 == 0)
                            .filter(|&i| {
                                !(loss == LossConvention::TimeAway && pick[i] == 0 && c[i] == goal[i])
                            })
                            .count() as u32;
                        let g2 = g_cost + step;
                        let key = encode(&next, d);
                        if best.get(&key).is_none_or(|b| g2 < *b) {
                            best.insert(key, g2);
                            heap.push(Reverse((g2 + h(&next, d), g2, next, d)));
                        }
                    }
                }
                let mut i = n;
                loop {
                    if i == 0 {
                        break 'combos;
                    }
                    i -= 1;
                    pick[i] += 1;
                    if pick[i] < opts[i].len() {
                        break;
                    }
                    pick[i] = 0;
                }
            }
        }
    }
    QueryResult { sum: None, expanded }
}
