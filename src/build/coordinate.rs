//! Groups within one component too large for a table, coordinated as the
//! paper suggests (docs/design.md, "Coordinated groups"): the component is
//! cut into groups of at most G robots, each group is solved exactly alone,
//! its selected strategy becomes the fixed path of a *super-robot* (its
//! cells are the strategy's joint states; advancing one cell runs one stage
//! of the strategy, halting halts all its robots), and the super-robots are
//! coordinated by the fixed-path DP over pairwise tables composed from the
//! robots' own pairwise tables.
//!
//! What holds: every joint motion of the plan is valid in the scenario's
//! collision model, pair by pair of robots (within a group by the group's
//! own table, across groups by the composed tables, which require every
//! robot pair across the two groups to be free in the state and in the
//! motion the stage makes); each group's strategy is Pareto-optimal for the
//! group alone, and the super-level strategies are Pareto-optimal for the
//! super-robots' losses (stages until each group's plan is done) given
//! those strategies. Not globally optimal: robots of two groups never
//! interleave finer than whole stages of their groups' plans.
//!
//! Robots on fixed paths or on roadmaps: a super-robot's plan is its
//! robots' cells at every boundary either way, and two robots' motions over
//! a stage are checked by their own pairwise table ([`Pairs`]). A
//! coordinated *table* holds fixed-path robots only (its state lookup needs
//! cells that only grow along a plan); roadmap components are solved here,
//! and `build` refuses them before solving (`groups::build_fleet`, with
//! `Coordination::tables`).

use super::groups::Group;
use super::{solve_in, BuildOptions, Built, Space};
use crate::cspace::fixed_path::{
    clear_bits, CSpace, PairTable, RobotCells, BOTH_MOVE, I_MOVES, J_MOVES, STATE_FREE,
};
use crate::cspace::roadmap::RoadmapSpace;
use crate::model::pareto::weighted;
use crate::model::scenario::CollisionModel;
use crate::model::scenario::{Scenario, MAX_STATES, MAX_TABLE_ROBOTS};
use crate::progress::Progress;
use crate::solver::{fixed_path, Solution, SolveError, NO_NEXT};
use crate::table::{ProblemKind, TableBody, TableMeta, TableParts, UnitPlan};

/// Most robots in one coordinated group (`--group-size`).
pub const MAX_GROUP_SIZE: usize = 4;

/// Default robots per coordinated group.
pub const DEFAULT_GROUP_SIZE: usize = 3;

/// One group of a coordinated component, solved alone.
#[derive(Debug)]
pub struct Member {
    /// Its robots (scenario indices, ascending) and its table, as for an
    /// independent group.
    pub group: Group,
    /// Its selected strategy from the start: the group's cells (in the
    /// order of `robots`) at every stage boundary, to its goal.
    pub plan: Vec<Vec<u32>>,
}

/// One minimal strategy of the super-robots from the start.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// Per group: stages before its plan is done.
    pub losses: Vec<u32>,
    /// At every stage boundary, per group: how many stages of its plan it has run.
    pub at: Vec<Vec<u32>>,
}

/// A super-robot: robots that move as one along a plan, halting together.
#[derive(Clone, Debug)]
pub struct Unit {
    /// Its robots (scenario indices, in the order of the plan's columns).
    pub robots: Vec<usize>,
    /// Its robots' cells at every stage boundary of its plan, to its goal.
    pub plan: Vec<Vec<u32>>,
}

/// A component solved as coordinated groups.
#[derive(Debug)]
pub struct Coordinated {
    /// The component's robots (scenario indices, ascending).
    pub robots: Vec<usize>,
    /// Per robot of the component: its cells (along its path, or of its
    /// roadmap), and the pose `[x, y, theta]` of each.
    pub poses: Vec<Vec<[f64; 3]>>,
    /// Pairwise collision checks the whole fleet's build made.
    pub collision_checks: u64,
    /// The groups, ordered by their first robot.
    pub members: Vec<Member>,
    /// The super-robots at each level, from the groups up (level 0 is the
    /// groups, each later level's super-robots are unions of the previous
    /// level's, coordinated alone with their selected schedule); the last
    /// level's are the ones `schedules` coordinate.
    pub levels: Vec<Vec<Vec<usize>>>,
    /// The last level's super-robots.
    pub units: Vec<Unit>,
    /// The last level's minimal strategies from the start, by ascending
    /// loss vector.
    pub schedules: Vec<Schedule>,
    /// Index of the schedule the weights select (the super-robots' weights summed).
    pub selected: usize,
    /// Joint states of every coordination solved, at every level.
    pub level_states: u64,
    /// The last level's coordination: every minimal strategy of the
    /// super-robots from every joint state of their plans.
    pub solution: Solution,
    /// Seconds the whole coordination took (the groups' and every level's DP).
    pub seconds: f64,
}

impl Coordinated {
    /// The component's coordinated table (docs/design.md, "Coordinated
    /// groups"): its robots, with their cells and poses along their paths,
    /// and the last level's strategies over the super-robots, whose plans
    /// are its "units" section. Weights choose among those strategies while
    /// the robots run; each group's strategy and every lower level's
    /// schedule were chosen at build time.
    pub fn table_parts<'a>(&'a self, scenario: &Scenario) -> TableParts<'a> {
        let sub = scenario.subset(&self.robots);
        let cells: Vec<u32> = self.poses.iter().map(|p| p.len() as u32).collect();
        let local = |r: usize| self.robots.binary_search(&r).map_or(0, |i| i as u32);
        TableParts {
            meta: TableMeta {
                collision_checks: self.collision_checks,
                build_seconds: self.seconds,
                ..crate::build::table_meta(&sub, ProblemKind::FixedPaths, &cells)
            },
            arrays: TableBody::Strategies(crate::build::table_arrays(&self.solution)),
            poses: self.poses.clone(),
            roadmaps: None,
            goal_sets: None,
            units: Some(
                self.units
                    .iter()
                    .map(|u| UnitPlan {
                        robots: u.robots.iter().map(|&r| local(r)).collect(),
                        plan: u.plan.clone(),
                    })
                    .collect(),
            ),
        }
    }

    /// The selected joint plan: at every stage boundary, each robot's cell,
    /// for the robots of every group (indexed by scenario robot; robots of
    /// other components are left 0).
    pub fn joint_cells(&self, robots: usize) -> Vec<Vec<u32>> {
        let s = &self.schedules[self.selected];
        s.at.iter()
            .map(|at| {
                let mut cells = vec![0u32; robots];
                for (u, &k) in self.units.iter().zip(at) {
                    for (local, &r) in u.robots.iter().enumerate() {
                        cells[r] = u.plan[k as usize][local];
                    }
                }
                cells
            })
            .collect()
    }
}

/// The pairwise interaction weight of two fixed-path robots: how many of
/// their cell pairs are blocked or have a blocked move.
fn weight(cs: &CSpace, i: usize, j: usize) -> u64 {
    let p = cs.pair(i.min(j), i.max(j));
    let (li, lj) = (cs.robots[p.i].last as usize, cs.robots[p.j].last as usize);
    let mut w = 0;
    for (ci, row) in p.bits.chunks(p.cols).enumerate() {
        for (cj, &bits) in row.iter().enumerate() {
            if bits != clear_bits(ci, cj, li, lj) {
                w += 1;
            }
        }
    }
    w
}

/// The robots' own pairwise tables, as coordination reads them: fixed
/// paths (cell pairs) or roadmaps (motion pairs).
#[derive(Clone, Copy)]
enum Pairs<'a> {
    Paths(&'a CSpace),
    Roadmaps(&'a RoadmapSpace),
}

impl Pairs<'_> {
    /// Whether robot `r` moving from cell `from_r` to `to_r` in one stage
    /// (the same cell: it halts) and robot `q` moving from `from_q` to
    /// `to_q` are clear of each other, as their pair table records it. On a
    /// roadmap with two steps between the same cells, both must be clear.
    fn clear(&self, r: usize, (from_r, to_r): (u32, u32), q: usize, (from_q, to_q): (u32, u32)) -> bool {
        match self {
            Pairs::Paths(cs) => cs.clear(r, from_r, to_r != from_r, q, from_q, to_q != from_q),
            Pairs::Roadmaps(rs) => {
                let ((lo, lo_move), (hi, hi_move)) = match r < q {
                    true => ((r, (from_r, to_r)), (q, (from_q, to_q))),
                    false => ((q, (from_q, to_q)), (r, (from_r, to_r))),
                };
                let (ms_lo, ms_hi) = (motions(rs, lo, lo_move), motions(rs, hi, hi_move));
                let pair = rs.pair(lo, hi);
                !ms_lo.is_empty()
                    && !ms_hi.is_empty()
                    && ms_lo.iter().all(|&mi| ms_hi.iter().all(|&mj| pair.ok(mi, mj)))
            }
        }
    }

    /// How much robots `i` and `j` interact: their blocked cell pairs on
    /// fixed paths, their colliding motion pairs on roadmaps.
    fn weight(&self, i: usize, j: usize) -> u64 {
        match self {
            Pairs::Paths(cs) => weight(cs, i, j),
            Pairs::Roadmaps(rs) => {
                let (lo, hi) = (i.min(j), i.max(j));
                let pair = rs.pair(lo, hi);
                let count = |r: usize| rs.robots[r].cells() as usize + rs.robots[r].geometry.steps.len();
                let (rows, cols) = (count(lo), count(hi));
                (0..rows)
                    .map(|mi| (0..cols).filter(|&mj| !pair.ok(mi, mj)).count() as u64)
                    .sum()
            }
        }
    }

    fn cells(&self, r: usize) -> u64 {
        match self {
            Pairs::Paths(cs) => cs.robots[r].len() as u64,
            Pairs::Roadmaps(rs) => rs.robots[r].cells() as u64,
        }
    }

    fn model(&self) -> CollisionModel {
        match self {
            Pairs::Paths(cs) => cs.model,
            Pairs::Roadmaps(rs) => rs.model,
        }
    }

    /// Robot `r`'s pose `[x, y, theta]` at each of its cells.
    fn poses(&self, r: usize) -> Vec<[f64; 3]> {
        match self {
            Pairs::Paths(cs) => cs.robots[r].poses.iter().map(|p| p.to_array()).collect(),
            Pairs::Roadmaps(rs) => rs.robots[r].poses.iter().map(|p| p.to_array()).collect(),
        }
    }

    fn collision_checks(&self) -> u64 {
        match self {
            Pairs::Paths(cs) => cs.stats.collision_checks,
            Pairs::Roadmaps(rs) => rs.stats.collision_checks,
        }
    }

    /// The cell robot `r` reaches from `cell` with `action` (as the
    /// solvers number actions: 0 halts; on a fixed path 1 advances, on a
    /// roadmap k ≥ 1 takes the k-th step out of the cell).
    fn target(&self, r: usize, cell: u32, action: u8) -> u32 {
        match (self, action) {
            (_, 0) => cell,
            (Pairs::Paths(_), a) => cell + a as u32,
            (Pairs::Roadmaps(rs), a) => rs.robots[r]
                .geometry
                .steps_from(cell)
                .get(a as usize - 1)
                .map_or(cell, |step| step.to),
        }
    }
}

/// Robot `r`'s motions (roadmap numbering: motion `c` holds at cell `c`,
/// motion `cells + k` is step `k`) that take it from cell `from` to `to`.
fn motions(rs: &RoadmapSpace, r: usize, (from, to): (u32, u32)) -> Vec<usize> {
    if from == to {
        return vec![from as usize];
    }
    let g = &rs.robots[r].geometry;
    let first = g.step_offsets.get(from as usize).map_or(0, |&o| o as usize);
    g.steps_from(from)
        .iter()
        .enumerate()
        .filter(|(_, step)| step.to == to)
        .map(|(k, _)| g.cells() as usize + first + k)
        .collect()
}

/// Cuts `component` into groups of at most `size` robots, cutting as little
/// interaction as a greedy merge finds: pairs are joined heaviest first
/// (ties by robot index) while the joined group stays within `size`; then
/// the smallest groups are joined while they fit. Groups are ordered by
/// their first robot.
pub fn partition(cs: &CSpace, component: &[usize], size: usize) -> Vec<Vec<usize>> {
    partition_by(&|i, j| weight(cs, i, j), component, size)
}

/// [`partition`] by any interaction weight of two robots.
fn partition_by(weight: &dyn Fn(usize, usize) -> u64, component: &[usize], size: usize) -> Vec<Vec<usize>> {
    let mut edges = Vec::new();
    for (a, &i) in component.iter().enumerate() {
        for &j in &component[a + 1..] {
            let w = weight(i, j);
            if w > 0 {
                edges.push((w, i, j));
            }
        }
    }
    edges.sort_by(|x, y| y.0.cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut group_of: std::collections::BTreeMap<usize, usize> =
        component.iter().enumerate().map(|(k, &r)| (r, k)).collect();
    let mut groups: Vec<Vec<usize>> = component.iter().map(|&r| vec![r]).collect();
    for (_, i, j) in edges {
        let (gi, gj) = (group_of[&i], group_of[&j]);
        if gi == gj || groups[gi].len() + groups[gj].len() > size {
            continue;
        }
        let moved = std::mem::take(&mut groups[gj]);
        for &r in &moved {
            group_of.insert(r, gi);
        }
        groups[gi].extend(moved);
        groups[gi].sort_unstable();
    }
    let mut groups: Vec<Vec<usize>> = groups.into_iter().filter(|g| !g.is_empty()).collect();
    // Fewer super-robots make a smaller coordination space: the smallest
    // groups are joined while they fit, interacting or not (a group of
    // robots that never meet costs its own table little).
    loop {
        groups.sort_by_key(|g| (g.len(), g[0]));
        let Some((a, b)) = (1..groups.len())
            .find(|&b| groups[0].len() + groups[b].len() <= size)
            .map(|b| (0, b))
        else {
            break;
        };
        let moved = groups.remove(b);
        groups[a].extend(moved);
        groups[a].sort_unstable();
    }
    groups.sort();
    groups
}

/// The pairwise table of two super-robots: for super cells (a, b), every
/// robot pair across the two groups must be free in the state, and in each
/// move the two plans make from it (one group running a stage while the
/// other holds, or both).
fn super_pair(pairs: Pairs<'_>, a: &Unit, b: &Unit, ia: usize, ib: usize) -> PairTable {
    let (ta, tb) = (a.plan.len(), b.plan.len());
    let mut bits = vec![0u8; ta * tb];
    for x in 0..ta {
        for y in 0..tb {
            let mut cell = 0u8;
            for (bit, adv_a, adv_b) in [
                (STATE_FREE, false, false),
                (I_MOVES, true, false),
                (J_MOVES, false, true),
                (BOTH_MOVE, true, true),
            ] {
                if (adv_a && x + 1 >= ta) || (adv_b && y + 1 >= tb) {
                    continue;
                }
                let all = a.robots.iter().enumerate().all(|(ka, &r)| {
                    let cr = a.plan[x][ka];
                    let nr = if adv_a { a.plan[x + 1][ka] } else { cr };
                    b.robots.iter().enumerate().all(|(kb, &q)| {
                        let cq = b.plan[y][kb];
                        let nq = if adv_b { b.plan[y + 1][kb] } else { cq };
                        pairs.clear(r, (cr, nr), q, (cq, nq))
                    })
                });
                if all {
                    cell |= bit;
                }
            }
            bits[x * tb + y] = cell;
        }
    }
    PairTable {
        i: ia,
        j: ib,
        cols: tb,
        bits,
    }
}

/// The coordination space of the super-robots `members` (in order).
fn super_space(robots: Pairs<'_>, members: &[&Unit]) -> CSpace {
    let mut pairs = Vec::new();
    for a in 0..members.len() {
        for b in a + 1..members.len() {
            pairs.push(super_pair(robots, members[a], members[b], a, b));
        }
    }
    CSpace {
        model: robots.model(),
        robots: members
            .iter()
            .map(|m| RobotCells {
                last: (m.plan.len() - 1) as u32,
                arc: Vec::new(),
                poses: Vec::new(),
                steps: Vec::new(),
            })
            .collect(),
        pairs,
        stats: Default::default(),
    }
}

/// The strategy `entry` of `sol` (a fixed-path solution) from state 0
/// walked to the goal: the cells at every boundary.
fn walk(sol: &Solution, entry: usize) -> Vec<Vec<u32>> {
    walk_from(sol, 0, entry, &|_, cell, action| cell + action as u32)
}

/// The strategy `entry` of `sol` from state `start` walked to the goal,
/// each robot's action taking it to `target(robot, cell, action)`: the
/// cells at every boundary.
fn walk_from(
    sol: &Solution,
    start: usize,
    entry: usize,
    target: &dyn Fn(usize, u32, u8) -> u32,
) -> Vec<Vec<u32>> {
    let n = sol.robots;
    let mut strides = vec![1usize; n];
    for i in (0..n.saturating_sub(1)).rev() {
        strides[i] = strides[i + 1] * sol.cells[i + 1] as usize;
    }
    let cells_of = |s: usize| -> Vec<u32> {
        (0..n)
            .map(|i| ((s / strides[i]) % sol.cells[i] as usize) as u32)
            .collect()
    };
    let (mut s, mut e) = (start, entry);
    let mut out = vec![cells_of(s)];
    // A walk never visits a state twice (every stage advances some robot);
    // the bound only guards against a corrupted solution.
    for _ in 0..=sol.offsets.len() {
        if sol.next[e] == NO_NEXT {
            break;
        }
        let cells: Vec<u32> = cells_of(s)
            .iter()
            .enumerate()
            .map(|(i, &c)| target(i, c, sol.actions[e * n + i]))
            .collect();
        s = cells.iter().zip(&strides).map(|(&c, &k)| c as usize * k).sum();
        e = sol.offsets[s] as usize + sol.next[e] as usize;
        out.push(cells);
    }
    out
}

/// The entry at state 0 minimising Σ wᵢ·Lᵢ (the first of equal sums, i.e.
/// the smallest loss vector: the rule of [`crate::table::select`]).
fn select(sol: &Solution, weights: &[f64]) -> Option<usize> {
    select_at(sol, 0, weights)
}

/// [`select`] at state `state`.
fn select_at(sol: &Solution, state: usize, weights: &[f64]) -> Option<usize> {
    let n = sol.robots;
    let (lo, hi) = (sol.offsets[state] as usize, sol.offsets[state + 1] as usize);
    let mut best: Option<(usize, f64)> = None;
    for e in lo..hi {
        let h = weighted(&sol.losses[e * n..(e + 1) * n], weights);
        if best.is_none_or(|(_, b)| h < b - 1e-9 * b.abs().max(1.0)) {
            best = Some((e, h));
        }
    }
    best.map(|(e, _)| e)
}

/// Solves `component` (robots of `space`, a fixed-path space) as groups of
/// at most `size` robots coordinated by super-robots; `weights` (one per
/// scenario robot) select each group's strategy and the schedule.
pub fn coordinate(
    scenario: &Scenario,
    space: &Space,
    component: &[usize],
    size: usize,
    weights: &[f64],
    options: BuildOptions,
    progress: &dyn Progress,
) -> Result<Coordinated, SolveError> {
    let names = |g: &[usize]| {
        g.iter()
            .map(|&r| scenario.robots[r].name.clone())
            .collect::<Vec<_>>()
    };
    let t0 = std::time::Instant::now();
    let pairs = match space {
        Space::FixedPaths(cs) => Pairs::Paths(cs),
        Space::Roadmaps(rs) => Pairs::Roadmaps(rs),
    };
    let mut members = Vec::new();
    for robots in partition_by(&|i, j| pairs.weight(i, j), component, size) {
        let states = robots.iter().fold(1u64, |s, &r| s.saturating_mul(pairs.cells(r)));
        if states > MAX_STATES {
            return Err(SolveError::GroupTooLarge {
                robots: names(&robots),
                states,
            });
        }
        let t1 = std::time::Instant::now();
        let built = solve_in(
            &scenario.subset(&robots),
            space.restrict(&robots),
            options,
            progress,
            t1,
        )?;
        let sol = strategies(&built)?;
        let w: Vec<f64> = robots.iter().map(|&r| weights[r]).collect();
        // The group's own start state (state 0 on fixed paths).
        let start = built.start_state() as usize;
        let Some(entry) = select_at(sol, start, &w) else {
            return Err(SolveError::CannotCoordinate {
                robots: names(&robots),
                why: "this group has no collision-free plan even alone".into(),
            });
        };
        // The group's robot k is the component's `robots[k]`.
        let plan = walk_from(sol, start, entry, &|k, cell, action| {
            pairs.target(robots[k], cell, action)
        });
        members.push(Member {
            group: Group { robots, built },
            plan,
        });
    }
    let mut units: Vec<Unit> = members
        .iter()
        .map(|m| Unit {
            robots: m.group.robots.clone(),
            plan: m.plan.clone(),
        })
        .collect();
    let unit_weight = |u: &Unit| u.robots.iter().map(|&r| weights[r]).sum::<f64>();
    let mut levels = vec![units.iter().map(|u| u.robots.clone()).collect::<Vec<_>>()];
    // Levels: while one coordination of every super-robot would be too
    // large, the super-robots are cut into groups of at most `size` (at
    // least 2, so every level halves or better), each coordinated alone and
    // its selected schedule made the plan of a super-robot one level up.
    let level_size = size.max(2);
    let mut level_states = 0u64;
    while !fits_one_level(&units) {
        let all: Vec<&Unit> = units.iter().collect();
        let everyone: Vec<usize> = (0..units.len()).collect();
        let level = super_space(pairs, &all);
        let parts = partition(&level, &everyone, level_size);
        if parts.len() >= units.len() {
            break;
        }
        let mut next = Vec::with_capacity(parts.len());
        for part in &parts {
            let chosen: Vec<&Unit> = part.iter().map(|&u| &units[u]).collect();
            if let [one] = chosen[..] {
                next.push(one.clone());
                continue;
            }
            let sol = solve_level(pairs, &chosen, &names, options.threads, progress)?;
            level_states += sol.offsets.len() as u64 - 1;
            let w: Vec<f64> = chosen.iter().map(|u| unit_weight(u)).collect();
            let entry = select(&sol, &w).unwrap_or(sol.offsets[0] as usize);
            let plan = walk(&sol, entry)
                .iter()
                .map(|at| {
                    chosen
                        .iter()
                        .zip(at)
                        .flat_map(|(u, &k)| u.plan[k as usize].iter().copied())
                        .collect()
                })
                .collect();
            next.push(Unit {
                robots: chosen.iter().flat_map(|u| u.robots.iter().copied()).collect(),
                plan,
            });
        }
        units = next;
        levels.push(units.iter().map(|u| sorted(&u.robots)).collect());
    }
    let all: Vec<&Unit> = units.iter().collect();
    let sol = solve_level(pairs, &all, &names, options.threads, progress)?;
    level_states += sol.offsets.len() as u64 - 1;
    let start = sol.offsets[0] as usize..sol.offsets[1] as usize;
    let k = units.len();
    let schedules: Vec<Schedule> = start
        .clone()
        .map(|e| Schedule {
            losses: sol.losses[e * k..(e + 1) * k].to_vec(),
            at: walk(&sol, e),
        })
        .collect();
    let unit_weights: Vec<f64> = units.iter().map(unit_weight).collect();
    let selected = select(&sol, &unit_weights).map_or(0, |e| e - start.start);
    let robots = sorted(component);
    Ok(Coordinated {
        poses: robots.iter().map(|&r| pairs.poses(r)).collect(),
        collision_checks: pairs.collision_checks(),
        robots,
        members,
        levels,
        units,
        schedules,
        selected,
        level_states,
        solution: sol,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Most joint states one level coordinates at once; past it, the level's
/// super-robots are cut into groups (a fixed-path DP over 2^24 states takes
/// a few seconds here; 2^31, a table's limit, would take many minutes).
pub const LEVEL_STATES: u64 = 1 << 24;

/// Whether `units` are few enough, and their coordination space small
/// enough, to coordinate in one DP.
fn fits_one_level(units: &[Unit]) -> bool {
    let states = units
        .iter()
        .fold(1u64, |s, u| s.saturating_mul(u.plan.len() as u64));
    units.len() <= MAX_TABLE_ROBOTS && states <= LEVEL_STATES
}

fn sorted(robots: &[usize]) -> Vec<usize> {
    let mut v = robots.to_vec();
    v.sort_unstable();
    v
}

/// The fixed-path DP over the super-robots `units`; refused, naming the
/// robots, when it is too large or no schedule leaves the start (naming the
/// first two super-robots that cannot pass each other alone).
fn solve_level(
    pairs: Pairs<'_>,
    units: &[&Unit],
    names: &dyn Fn(&[usize]) -> Vec<String>,
    threads: usize,
    progress: &dyn Progress,
) -> Result<Solution, SolveError> {
    let everyone: Vec<usize> = units.iter().flat_map(|u| u.robots.iter().copied()).collect();
    let states = units
        .iter()
        .fold(1u64, |s, u| s.saturating_mul(u.plan.len() as u64));
    if units.len() > MAX_TABLE_ROBOTS || states > MAX_STATES {
        return Err(SolveError::CannotCoordinate {
            robots: names(&sorted(&everyone)),
            why: format!(
                "{} groups whose coordination space has {} joint states; one coordination holds at most {MAX_TABLE_ROBOTS} groups and {MAX_STATES} states (try a larger --group-size)",
                units.len(),
                crate::solver::count(states)
            ),
        });
    }
    let sol = fixed_path::solve(&super_space(pairs, units), threads, progress)?;
    if sol.offsets[0] != sol.offsets[1] {
        return Ok(sol);
    }
    for a in 0..units.len() {
        for b in a + 1..units.len() {
            let two = super_space(pairs, &[units[a], units[b]]);
            let s = fixed_path::solve(&two, 1, &crate::progress::Silent)?;
            if s.offsets[0] == s.offsets[1] {
                let mut robots = units[a].robots.clone();
                robots.extend(&units[b].robots);
                return Err(SolveError::CannotCoordinate {
                    robots: names(&sorted(&robots)),
                    why: format!(
                        "groups {} and {} cannot pass each other with their selected strategies (e.g. one parks at its goal on the other's path)",
                        names(&sorted(&units[a].robots)).join(", "),
                        names(&sorted(&units[b].robots)).join(", ")
                    ),
                });
            }
        }
    }
    Err(SolveError::CannotCoordinate {
        robots: names(&sorted(&everyone)),
        why: "the groups' selected strategies cannot all be coordinated".into(),
    })
}

/// A group's Pareto solution (a fixed-path group always has one).
fn strategies(built: &Built) -> Result<&Solution, SolveError> {
    match &built.solution {
        super::Solved::Strategies(s) => Ok(s),
        super::Solved::Navigation(_) => Err(SolveError::Unsupported(
            "a navigation function is one plan for the whole fleet; it is not coordinated by groups".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::groups::{build_fleet, Coordination};
    use crate::progress::Silent;
    use crate::table::{TableLoadError, TableLookupError, TableView};

    /// The twelve-robot crossing grid (tests/data/groups/crossing-grid.json),
    /// one component, coordinated in groups of `size`.
    fn grid(size: Option<usize>) -> (Scenario, Coordinated) {
        let text = include_str!("../../tests/data/groups/crossing-grid.json");
        let sc = crate::model::scenario::parse("crossing-grid.json", text).expect("scenario");
        let weights = sc.weights.clone();
        let coordination = Coordination {
            group_size: size,
            weights: &weights,
            tables: true,
        };
        let (groups, mut coordinated) =
            build_fleet(&sc, BuildOptions::default(), Some(coordination), &Silent).expect("coordinated");
        assert!(groups.groups.is_empty(), "one component");
        (sc, coordinated.remove(0))
    }

    /// The selected strategy of `view` from its start under `weights`
    /// walked to the goal: the joint states at every boundary, and the entry
    /// at the start.
    fn walk_view(view: &TableView<'_>, weights: &[f64]) -> (Vec<u64>, u64) {
        let start = view.start_state();
        let entry = crate::table::select::select(view, start, weights)
            .expect("lookup")
            .expect("a strategy");
        let (mut s, mut e, mut states) = (start, entry, vec![start]);
        while let Some((s2, e2)) = view.follow(s, e).expect("follow") {
            // Re-selecting at the successor continues the same strategy.
            assert_eq!(
                crate::table::select::select(view, s2, weights).expect("lookup"),
                Some(e2)
            );
            (s, e) = (s2, e2);
            states.push(s);
        }
        (states, entry)
    }

    #[test]
    fn a_coordinated_table_walks_the_selected_plan_with_each_robots_loss() {
        for size in [None, Some(1)] {
            let (sc, c) = grid(size);
            let bytes = crate::table::to_bytes(c.table_parts(&sc));
            let view = TableView::parse(&bytes).expect("parses");
            view.verify_body().expect("checksum");
            assert_eq!(view.robots(), 12);
            assert_eq!(view.unit_plans().map(|u| u.len()), Some(c.units.len()));
            let (states, entry) = walk_view(&view, &sc.weights);
            let cells: Vec<Vec<u32>> = states.iter().map(|&s| view.cells(s)).collect();
            // The plan `solve` selects for the scenario, boundary by boundary.
            assert_eq!(cells, c.joint_cells(12), "{size:?}");
            assert!(view.is_goal_state(*states.last().expect("a walk")));
            let goals: Vec<u32> = (0..12).map(|r| view.goal_cell(r)).collect();
            let g = view.entry_index(view.start_state(), entry).expect("entry");
            assert_eq!(
                view.entry_losses(g).expect("losses"),
                crate::solver::arrivals(&cells, &goals)
            );
            // Cells and states map to each other on the plan (the
            // executor's decisions along it: `fleet::stage` tests).
            for (s, at) in states.iter().zip(&cells) {
                assert_eq!(view.state_index(at), Ok(*s));
            }
        }
    }

    #[test]
    fn run_time_weights_choose_among_the_super_robots_strategies_by_their_robots_summed_weights() {
        let (sc, c) = grid(None);
        let bytes = crate::table::to_bytes(c.table_parts(&sc));
        let view = TableView::parse(&bytes).expect("parses");
        let plans = view.unit_plans().expect("coordinated").to_vec();
        let start = view.start_state();
        let range = view.entry_range(start).expect("start");
        assert!(range.end - range.start > 1, "several schedules to choose from");
        // Per start entry, each super-robot's stages to the end of its plan
        // (the last stage any of its robots moves), from the walked losses.
        let unit_losses = |e: u64| -> Vec<u32> {
            let l = view.entry_losses(range.start + e).expect("losses");
            plans
                .iter()
                .map(|p| p.robots.iter().map(|&r| l[r as usize]).max().unwrap_or(0))
                .collect()
        };
        for (k, p) in plans.iter().enumerate() {
            // Its robots weigh 100, the others 1: the selected schedule
            // finishes this super-robot as early as any schedule does.
            let mut w = vec![1.0; 12];
            for &r in &p.robots {
                w[r as usize] = 100.0;
            }
            let e = crate::table::select::select(&view, start, &w)
                .expect("lookup")
                .expect("a strategy");
            let best = (0..range.end - range.start).map(|e| unit_losses(e)[k]).min();
            assert_eq!(Some(unit_losses(e)[k]), best, "super-robot {k}");
        }
        // And some two weightings select different schedules.
        let chosen: std::collections::BTreeSet<u64> = plans
            .iter()
            .map(|p| {
                let mut w = vec![1.0; 12];
                for &r in &p.robots {
                    w[r as usize] = 100.0;
                }
                crate::table::select::select(&view, start, &w)
                    .expect("lookup")
                    .expect("a strategy")
            })
            .collect();
        assert!(chosen.len() > 1, "weights change nothing: {chosen:?}");
    }

    #[test]
    fn cells_off_every_groups_plan_are_refused_naming_the_groups_robots() {
        let (sc, c) = grid(None);
        let bytes = crate::table::to_bytes(c.table_parts(&sc));
        let view = TableView::parse(&bytes).expect("parses");
        // One robot of the first group two cells ahead at the start: no
        // boundary of its group's plan has that.
        let mut cells = vec![0u32; 12];
        let first = c.units[0].robots[0];
        cells[first] = 2;
        let names: Vec<&str> = c.units[0]
            .robots
            .iter()
            .map(|&r| sc.robots[r].name.as_str())
            .collect();
        match view.state_index(&cells) {
            Err(TableLookupError::OffPlan { robots, cells: at }) => {
                assert_eq!(robots, names.join(", "));
                assert_eq!(at[0], 2);
            }
            other => panic!("expected OffPlan, got {other:?}"),
        }
    }

    #[test]
    fn a_units_section_that_does_not_hold_together_is_refused() {
        let (sc, c) = grid(None);
        let refused = |edit: &dyn Fn(&mut Vec<UnitPlan>), needle: &str| {
            let mut parts = c.table_parts(&sc);
            edit(parts.units.as_mut().expect("units"));
            let bytes = crate::table::to_bytes(parts);
            match TableView::parse(&bytes) {
                Err(TableLoadError::Inconsistent(msg)) => assert!(msg.contains(needle), "{msg}"),
                other => panic!("{needle:?}: expected a refusal, got {:?}", other.map(|_| ())),
            }
        };
        // A robot jumping two cells in one stage.
        refused(&|u| u[0].plan[1][0] = u[0].plan[0][0] + 2, "at boundary 1");
        // A robot in two super-robots (and so another in none).
        refused(&|u| u[1].robots[0] = u[0].robots[0], "is in super-robots 0 and 1");
        // A plan that ends before every robot is at its goal.
        refused(
            &|u| {
                let last = u[0].plan.len() - 1;
                u[0].plan[last][0] -= 1;
            },
            "at boundary",
        );
        // A stage where every robot of a plan halts.
        refused(
            &|u| {
                let row = u[0].plan[1].clone();
                u[0].plan.insert(1, row);
            },
            "halts every robot at boundary 2",
        );
        // A robot index past the table's robots.
        refused(&|u| u[0].robots[0] = 12, "names robot 12 of 12");
    }
}
