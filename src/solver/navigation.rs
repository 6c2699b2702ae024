//! The paper's weighted navigation function (§V, eqs. 20–22): for one
//! weight vector β, the least weighted loss Σ βᵢ·Lᵢ from every joint state
//! of the roadmap coordination space to the joint goal, and the joint action
//! to take there. It is the scalarised problem the paper solved where the
//! full Pareto table does not fit: 6 bytes per joint state (a `u32` cost and
//! a `u16` joint action) instead of one loss vector per minimal strategy.
//!
//! The search is Dijkstra's, backwards from the goal over the same joint
//! transitions as the label-setting DP ([`super::joint`]), with the stage
//! costs of `time_away` weighted: a stage costs Σ βᵢ over the robots that do
//! not begin and end it inside their goal sets. The weights are positive
//! integers, so every cost is an integer and the queue is a ring of
//! Σ βᵢ + 1 buckets (Dial's algorithm). Roots, goal sets and ties follow the
//! label-setting DP exactly: the designated joint goal state first, the
//! other joint goal states once every cost-0 state has been reached from it;
//! among joint actions of equal cost the one that brings the robots most
//! stages closer to their goals, then the one that moves fewer robots, then
//! the lexicographically smaller action bytes. So a navigation function's
//! strategy from a state is one of the Pareto table's minimal strategies
//! that minimise Σ βᵢ·Lᵢ there.
//!
//! `arrival` is not offered: whether a robot inside its goal set pays for a
//! stage depends on whether it leaves the set later, which a cost per joint
//! state cannot tell.

use crate::cspace::roadmap::RoadmapSpace;
use crate::model::scenario::LossConvention;
use crate::progress::Progress;

use super::joint::{tie_key, States, WaysIn};
use super::SolveError;

/// The cost of a joint state from which no plan reaches the joint goal.
pub const UNREACHABLE: u32 = u32::MAX;

pub use crate::model::scenario::MAX_NAV_WEIGHT as MAX_WEIGHT;

/// A navigation function over every joint state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NavSolution {
    /// Number of robots N.
    pub robots: usize,
    /// Cells per robot.
    pub cells: Vec<u32>,
    /// The weights it was built for.
    pub weights: Vec<u32>,
    /// Per robot, the radix its action takes in a packed joint action.
    pub radices: Vec<u32>,
    /// Per joint state, Σ βᵢ·Lᵢ of its best strategy ([`UNREACHABLE`] if none).
    pub cost: Vec<u32>,
    /// Per joint state, the joint action to take, packed: Σ aᵢ·Πₖ₍ₖ>ᵢ₎ radixₖ
    /// (0 = every robot halts: at a joint goal state, or where unreachable).
    pub policy: Vec<u16>,
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// States with a strategy.
    pub reached: u64,
}

/// Builds the navigation function of `space` for `weights`.
pub fn solve(
    space: &RoadmapSpace,
    loss: LossConvention,
    weights: &[u32],
    progress: &dyn Progress,
) -> Result<NavSolution, SolveError> {
    if loss != LossConvention::TimeAway {
        return Err(SolveError::Unsupported(
            "a navigation function needs loss \"time_away\": with \"arrival\" whether a robot inside its goal set pays for a stage depends on whether it leaves the set later, which a cost per joint state cannot record (build the Pareto table instead)".into(),
        ));
    }
    let n = space.robots.len();
    if weights.len() != n {
        return Err(SolveError::Unsupported(format!(
            "a navigation function needs one weight per robot ({n}), got {}",
            weights.len()
        )));
    }
    if let Some((i, w)) = weights
        .iter()
        .enumerate()
        .find(|(_, w)| **w == 0 || **w > MAX_WEIGHT)
    {
        return Err(SolveError::Unsupported(format!(
            "weights[{i}] = {w}: a navigation function takes whole weights 1..={MAX_WEIGHT}"
        )));
    }
    match n {
        1 => kernel::<1>(space, weights, progress),
        2 => kernel::<2>(space, weights, progress),
        3 => kernel::<3>(space, weights, progress),
        4 => kernel::<4>(space, weights, progress),
        5 => kernel::<5>(space, weights, progress),
        6 => kernel::<6>(space, weights, progress),
        7 => kernel::<7>(space, weights, progress),
        8 => kernel::<8>(space, weights, progress),
        n => Err(SolveError::TooManyRobots { robots: n }),
    }
}

fn kernel<const N: usize>(
    space: &RoadmapSpace,
    weights: &[u32],
    progress: &dyn Progress,
) -> Result<NavSolution, SolveError> {
    let st = States::<N>::new(space);
    let (dims, strides, states) = (st.dims, st.strides, st.count);
    if states > u32::MAX as usize {
        return Err(SolveError::Unsupported(format!(
            "{states} joint states: a navigation function indexes at most {}",
            u32::MAX
        )));
    }
    let radices: Vec<u32> = space.robots.iter().map(|r| r.geometry.action_radix()).collect();
    let joint_actions: u64 = radices.iter().map(|r| *r as u64).product();
    if joint_actions > 1 << 16 {
        return Err(SolveError::Unsupported(format!(
            "the robots' actions combine into {joint_actions} joint actions (per robot {radices:?}); a navigation function packs at most 65536 into its u16"
        )));
    }
    let mut place = [1u32; N];
    for i in (0..N.saturating_sub(1)).rev() {
        place[i] = place[i + 1] * radices[i + 1];
    }
    let w: [u32; N] = std::array::from_fn(|i| weights[i]);
    let ring = w.iter().sum::<u32>() as usize + 1;
    let in_goal = &st.in_goal;
    let togo: Vec<Vec<u32>> = space.robots.iter().map(|g| g.stages_to_goal()).collect();
    let ways_in = WaysIn::<N>::new(space);
    // The tie key of packed joint action `p` taken at state `s` (0 for a
    // root's halt-all), as the search computed it when it chose `p`.
    let key_of = |p: u16, s: usize| -> u16 {
        if p == 0 {
            return 0;
        }
        let (mut moving, mut ahead) = (0u32, 0i32);
        for i in 0..N {
            let a = (p as u32 / place[i]) % radices[i];
            if a == 0 {
                continue;
            }
            let from = ((s / strides[i]) % dims[i]) as u32;
            let to = space.robots[i].geometry.steps_from(from)[a as usize - 1].to;
            moving += 1;
            ahead += togo[i][from as usize] as i32 - togo[i][to as usize] as i32;
        }
        tie_key(ahead, moving)
    };

    let mut cost = vec![UNREACHABLE; states];
    let mut policy = vec![0u16; states];
    let mut done = vec![0u64; states.div_ceil(64)];
    let is_done = |done: &[u64], s: usize| done[s >> 6] >> (s & 63) & 1 == 1;
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); ring];
    let mut pending = 0usize;
    if space.state_free(&st.goal_cells) {
        cost[st.goal] = 0;
        buckets[0].push(st.goal as u32);
        pending += 1;
    }

    progress.start("navigation function (states reached)", states as u64);
    let (mut reached, mut reported) = (0u64, 0u64);
    let mut d = 0u32;
    let mut other_roots_added = false;
    let mut overflow = false;
    loop {
        if overflow {
            return Err(SolveError::Unsupported(format!(
                "a weighted cost passes {} (weights {weights:?}): lower the weights",
                u32::MAX - 1
            )));
        }
        let slot = d as usize % ring;
        let bucket = std::mem::take(&mut buckets[slot]);
        if bucket.is_empty() {
            if d == 0 && !other_roots_added {
                other_roots_added = true;
                // Every joint goal state that no cost-0 stage reached
                // becomes a root: cost 0, every robot halts.
                st.each_goal_state(space, |s| {
                    if cost[s] != 0 {
                        cost[s] = 0;
                        policy[s] = 0;
                        buckets[0].push(s as u32);
                        pending += 1;
                    }
                });
                continue;
            }
            if pending == 0 {
                break;
            }
            d += 1;
            continue;
        }
        pending -= bucket.len();
        for s2 in bucket {
            let s2 = s2 as usize;
            if is_done(&done, s2) || cost[s2] != d {
                continue;
            }
            done[s2 >> 6] |= 1 << (s2 & 63);
            reached += 1;
            if reached - reported >= 1 << 16 {
                progress.inc(reached - reported);
                reported = reached;
            }
            let c2 = st.cells(s2);
            ways_in.each(&c2, |ways| {
                let mut s = 0usize;
                let mut packed = 0u32;
                let mut stage = 0u32;
                let mut moving = 0u32;
                let mut ahead = 0i32;
                for i in 0..N {
                    let way = ways[i];
                    s += way.from as usize * strides[i];
                    packed += way.action as u32 * place[i];
                    if way.action != 0 {
                        moving += 1;
                        ahead += togo[i][way.from as usize] as i32 - togo[i][c2[i] as usize] as i32;
                    }
                    let free = in_goal[i][way.from as usize] && in_goal[i][c2[i] as usize];
                    stage += (!free) as u32 * w[i];
                }
                if moving == 0 || is_done(&done, s) {
                    return;
                }
                let Some(cand) = d.checked_add(stage).filter(|c| *c != UNREACHABLE) else {
                    overflow = true;
                    return;
                };
                let packed = packed as u16;
                let better = cand < cost[s]
                    || (cand == cost[s] && {
                        // A tie: the tie key of the action held is recomputed
                        // rather than stored (2 bytes a state fewer).
                        let held = key_of(policy[s], s);
                        (tie_key(ahead, moving), std::cmp::Reverse(packed))
                            > (held, std::cmp::Reverse(policy[s]))
                    });
                if better {
                    if cand < cost[s] {
                        buckets[cand as usize % ring].push(s as u32);
                        pending += 1;
                    }
                    cost[s] = cand;
                    policy[s] = packed;
                }
            });
        }
    }
    progress.inc(reached - reported);
    progress.finish();

    let valid_states = st.valid(space);
    Ok(NavSolution {
        robots: N,
        cells: dims.iter().map(|d| *d as u32).collect(),
        weights: weights.to_vec(),
        radices,
        cost,
        policy,
        valid_states,
        reached,
    })
}
