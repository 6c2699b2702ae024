//! Joint transitions into (or out of) a state of the roadmap coordination
//! space: the backward step both roadmap solvers take (the label-setting DP
//! in [`super::roadmap`] and the navigation function in
//! [`super::navigation`]), and the forward step with which the DP collects
//! the labels of the interaction-free states next to the others.
//!
//! Robot i gets into cell c by halting there (action 0, motion c) or by the
//! k-th step out of a neighbouring cell p that ends at c (action k + 1); it
//! gets out of cell c by halting or by the k-th step out of c. A joint way is
//! one way per robot whose motions are pairwise valid in the space's motion
//! tables. Robots whose cells are farther apart than their
//! bodies can reach in one stage cannot meet, whatever they do: their pair
//! is not looked up (the tables say the same, they are built that way).

use crate::cspace::roadmap::RoadmapSpace;
use crate::model::math::{Real, TOUCH_TOLERANCE};

/// A way into a cell (from cell `from`) or out of it (to cell `from`), by
/// action `action` (0 = halt, taken at `from` for a way in, at the cell
/// itself for a way out), as motion `motion`.
#[derive(Clone, Copy)]
pub(super) struct Into {
    /// The other end of the stage: where it begins for a way in, where it
    /// ends for a way out.
    pub from: u32,
    pub action: u8,
    pub motion: u32,
}

/// Every robot's ways into each of its cells, and what the pair checks need.
pub(super) struct WaysIn<'s, const N: usize> {
    space: &'s RoadmapSpace,
    off: Vec<Vec<u32>>,
    into: Vec<Vec<Into>>,
    pair_of: [[usize; N]; N],
    /// Per robot, each cell's position.
    at: Vec<Vec<[Real; 2]>>,
    /// Per pair (q, r): cells farther apart than this cannot meet in a stage.
    apart: [[Real; N]; N],
}

impl<'s, const N: usize> WaysIn<'s, N> {
    /// Lists the ways in of every robot of `space` (which has N robots).
    pub(super) fn new(space: &'s RoadmapSpace) -> Self {
        Self::listed(space, false)
    }

    /// Lists the ways out instead: [`WaysIn::each`] then calls `f` for every
    /// joint way out of the state, `from` holding where each robot ends.
    pub(super) fn out_of(space: &'s RoadmapSpace) -> Self {
        Self::listed(space, true)
    }

    fn listed(space: &'s RoadmapSpace, out: bool) -> Self {
        let mut off: Vec<Vec<u32>> = Vec::with_capacity(N);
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
                    let (at, other) = if out { (p, s.to) } else { (s.to, p) };
                    lists[at as usize].push(Into {
                        from: other,
                        action: (k + 1) as u8,
                        motion: cells as u32 + base + k as u32,
                    });
                }
            }
            let mut o = vec![0u32];
            let mut flat = Vec::new();
            for l in lists {
                flat.extend(l);
                o.push(flat.len() as u32);
            }
            off.push(o);
            into.push(flat);
        }
        let pair_of = pair_index::<N>(space);
        let at: Vec<Vec<[Real; 2]>> = space
            .robots
            .iter()
            .map(|g| g.poses.iter().map(|p| [p.x, p.y]).collect())
            .collect();
        // How far from its cell a robot's body reaches during a stage that
        // begins or ends there: its reach plus its longest step.
        let far: Vec<Real> = space
            .robots
            .iter()
            .zip(&space.reach)
            .map(|(g, reach)| {
                let step = g.motions.iter().map(|m| 2.0 * m.bounds().1).fold(0.0, Real::max);
                reach + step
            })
            .collect();
        let mut apart = [[Real::INFINITY; N]; N];
        for q in 0..N {
            for r in 0..N {
                if q != r {
                    apart[q][r] = far[q] + far[r] + 2.0 * TOUCH_TOLERANCE;
                }
            }
        }
        WaysIn {
            space,
            off,
            into,
            pair_of,
            at,
            apart,
        }
    }

    /// Robot `robot`'s ways into `cell`.
    #[inline]
    pub(super) fn of(&self, robot: usize, cell: u32) -> &[Into] {
        let o = &self.off[robot];
        &self.into[robot][o[cell as usize] as usize..o[cell as usize + 1] as usize]
    }

    /// Calls `f(ways)` for every joint way into the state with cells `c2`
    /// whose motions are pairwise valid, the last robot's way varying
    /// fastest, each robot's ways in the order of [`WaysIn::of`].
    #[inline]
    pub(super) fn each(&self, c2: &[u32; N], mut f: impl FnMut(&[Into; N])) {
        // Which pairs can meet at all.
        let mut check = [[false; N]; N];
        for q in 0..N {
            let a = self.at[q][c2[q] as usize];
            for r in q + 1..N {
                let b = self.at[r][c2[r] as usize];
                let d = (a[0] - b[0]).hypot(a[1] - b[1]);
                check[q][r] = d <= self.apart[q][r];
            }
        }
        let lists: [&[Into]; N] = std::array::from_fn(|i| self.of(i, c2[i]));
        let mut idx = [0usize; N];
        let mut ways = [Into {
            from: 0,
            action: 0,
            motion: 0,
        }; N];
        let mut r = 0usize;
        loop {
            if idx[r] == lists[r].len() {
                if r == 0 {
                    break;
                }
                r -= 1;
                idx[r] += 1;
                continue;
            }
            let way = lists[r][idx[r]];
            let mut good = true;
            for q in 0..r {
                if check[q][r]
                    && !self.space.pairs[self.pair_of[q][r]].ok(ways[q].motion as usize, way.motion as usize)
                {
                    good = false;
                    break;
                }
            }
            if !good {
                idx[r] += 1;
                continue;
            }
            ways[r] = way;
            if r + 1 < N {
                r += 1;
                idx[r] = 0;
                continue;
            }
            f(&ways);
            idx[r] += 1;
        }
    }
}

/// Per robot pair q < r, the index of its motion table in `space.pairs`.
pub(super) fn pair_index<const N: usize>(space: &RoadmapSpace) -> [[usize; N]; N] {
    let mut pair_of = [[usize::MAX; N]; N];
    for (k, p) in space.pairs.iter().enumerate() {
        pair_of[p.i][p.j] = k;
    }
    pair_of
}

/// Tie-break key of a joint action that makes `progress` stages towards the
/// robots' goals in total and moves `moving` robots: higher is preferred.
#[inline]
pub(super) fn tie_key(progress: i32, moving: u32) -> u16 {
    (((progress + 1024) as u16) << 4) | (15 - moving as u16)
}

/// How the roadmap solvers index joint states (robot 0 most significant),
/// and what they ask of every robot's goal set.
pub(super) struct States<const N: usize> {
    /// Cells per robot.
    pub dims: [usize; N],
    /// State index stride per robot.
    pub strides: [usize; N],
    /// Joint states.
    pub count: usize,
    /// Every robot at its designated goal cell.
    pub goal_cells: [u32; N],
    /// The index of that joint goal state.
    pub goal: usize,
    /// Per robot and cell: inside the goal set (one cell on roadmaps, a goal
    /// region's cells in free motion).
    pub in_goal: Vec<Vec<bool>>,
}

impl<const N: usize> States<N> {
    pub(super) fn new(space: &RoadmapSpace) -> Self {
        let dims: [usize; N] = std::array::from_fn(|i| space.robots[i].cells() as usize);
        let mut strides = [1usize; N];
        for i in (0..N.saturating_sub(1)).rev() {
            strides[i] = strides[i + 1] * dims[i + 1];
        }
        let goal_cells: [u32; N] = std::array::from_fn(|i| space.robots[i].geometry.goal);
        let goal = (0..N).map(|i| goal_cells[i] as usize * strides[i]).sum();
        let in_goal = (0..N)
            .map(|i| {
                (0..space.robots[i].cells())
                    .map(|c| space.in_goal(i, c))
                    .collect()
            })
            .collect();
        States {
            dims,
            strides,
            count: dims.iter().product(),
            goal_cells,
            goal,
            in_goal,
        }
    }

    /// The cells of joint state `s`.
    #[inline]
    pub(super) fn cells(&self, s: usize) -> [u32; N] {
        let mut c = [0u32; N];
        let mut rest = s;
        for (ci, stride) in c.iter_mut().zip(&self.strides) {
            *ci = (rest / stride) as u32;
            rest %= stride;
        }
        c
    }

    /// Joint states whose robots are pairwise clear.
    pub(super) fn valid(&self, space: &RoadmapSpace) -> u64 {
        (0..self.count)
            .filter(|s| space.state_free(&self.cells(*s)))
            .count() as u64
    }

    /// Calls `f(s)` for every joint goal state `s` (every robot in its goal
    /// set, robots pairwise clear), the last robot's cell varying fastest.
    pub(super) fn each_goal_state(&self, space: &RoadmapSpace, mut f: impl FnMut(usize)) {
        let sets: Vec<&[u32]> = space.goal_sets.iter().map(|s| s.as_slice()).collect();
        if sets.iter().any(|s| s.is_empty()) {
            return;
        }
        let mut idx = [0usize; N];
        loop {
            let cells: [u32; N] = std::array::from_fn(|i| sets[i][idx[i]]);
            if space.state_free(&cells) {
                f((0..N).map(|i| cells[i] as usize * self.strides[i]).sum());
            }
            let mut r = N;
            loop {
                if r == 0 {
                    return;
                }
                r -= 1;
                idx[r] += 1;
                if idx[r] < sets[r].len() {
                    break;
                }
                idx[r] = 0;
            }
        }
    }
}
