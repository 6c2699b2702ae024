//! Prioritised planning on fixed paths, the usual alternative to a joint
//! plan and a baseline for it (docs/design.md, "Coordinated groups"):
//! robots are planned one at a time in a priority order, each in space-time
//! (its cell at every stage) against the plans of the robots before it,
//! which hold their goals once there; each gets its earliest arrival. It
//! knows nothing of the robots after it, so it fails when an earlier robot's
//! plan runs over a later robot's start or a robot's goal lies on an earlier
//! robot's path at a time it must be there.
//!
//! Validity is judged with the same pairwise tables as the dynamic program,
//! so a plan it returns is collision-free in the scenario's collision model.

use crate::cspace::fixed_path::CSpace;

/// Why prioritised planning found no plan.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("prioritised planning found no plan for robot {robot} (priority {rank}) within {horizon} stages of the robots planned before it")]
pub struct Unplanned {
    /// Index of the robot.
    pub robot: usize,
    /// Its place in the order (0 = planned first).
    pub rank: usize,
    /// Stages searched.
    pub horizon: usize,
}

/// Plans the robots of `cs` in `order` (robot indices, each once); returns
/// the joint plan: at every stage boundary, each robot's cell (a robot
/// whose plan ends first holds its goal).
pub fn plan(cs: &CSpace, order: &[usize]) -> Result<Vec<Vec<u32>>, Unplanned> {
    let n = cs.robots.len();
    let mut plans: Vec<Option<Vec<u32>>> = vec![None; n];
    // No robot needs longer than all robots one after the other, plus its own path.
    let horizon: usize = cs.robots.iter().map(|r| r.len()).sum::<usize>() + 1;
    for (rank, &r) in order.iter().enumerate() {
        let last = cs.robots[r].last;
        let planned: Vec<(usize, &Vec<u32>)> = plans
            .iter()
            .enumerate()
            .filter_map(|(q, p)| p.as_ref().map(|p| (q, p)))
            .collect();
        let at = |p: &Vec<u32>, t: usize| p[t.min(p.len() - 1)];
        // Robot r moving from `c` at stage t (t → t+1) is clear of every planned robot.
        let step_ok = |c: u32, moves: bool, t: usize| {
            planned.iter().all(|&(q, p)| {
                let (cq, nq) = (at(p, t), at(p, t + 1));
                cs.clear(r, c, moves, q, cq, nq != cq)
            })
        };
        // Once every planned robot is home for good, a robot holding its goal stays clear.
        let settled = planned.iter().map(|(_, p)| p.len()).max().unwrap_or(1);
        // Breadth-first over stages: reachable cells at each boundary, with the parent.
        let cells = last as usize + 1;
        let mut parent: Vec<Vec<u32>> = Vec::new();
        let mut reach = vec![false; cells];
        let start_ok = planned
            .iter()
            .all(|&(q, p)| cs.clear(r, 0, false, q, at(p, 0), false));
        reach[0] = start_ok;
        let mut found = None;
        for t in 0..horizon {
            // Holding the goal from t on, through the others' remaining stages.
            if reach[last as usize] && (t..settled.max(t + 1)).all(|u| step_ok(last, false, u)) {
                found = Some(t);
                break;
            }
            let mut next = vec![false; cells];
            let mut from = vec![u32::MAX; cells];
            for c in 0..cells {
                if !reach[c] {
                    continue;
                }
                let c32 = c as u32;
                if c32 < last && step_ok(c32, true, t) && from[c + 1] == u32::MAX {
                    next[c + 1] = true;
                    from[c + 1] = c32;
                }
                if step_ok(c32, false, t) && from[c] == u32::MAX {
                    next[c] = true;
                    from[c] = c32;
                }
            }
            parent.push(from);
            reach = next;
            if !reach.iter().any(|&b| b) {
                break;
            }
        }
        let Some(t) = found else {
            return Err(Unplanned {
                robot: r,
                rank,
                horizon,
            });
        };
        let mut path = vec![last; t + 1];
        for k in (0..t).rev() {
            path[k] = parent[k][path[k + 1] as usize];
        }
        plans[r] = Some(path);
    }
    let plans: Vec<Vec<u32>> = plans.into_iter().map(|p| p.unwrap_or_default()).collect();
    let stages = plans.iter().map(Vec::len).max().unwrap_or(1);
    Ok((0..stages)
        .map(|k| {
            plans
                .iter()
                .enumerate()
                .map(|(r, p)| p.get(k).copied().unwrap_or(cs.robots[r].last))
                .collect()
        })
        .collect())
}
