//! The joint states where no robot hinders another, found before the
//! roadmap DP so that its label-setting works only where robots interact.
//!
//! Robot i's loss from cell c is at least `togo_i(c)`, its stages to its
//! goal along its own cell graph (a stage away from the goal costs one). The
//! vector of those bounds, the state's *ideal point*, is reached exactly
//! when every robot not at its goal takes a shortest step every stage and
//! every robot at its goal halts there, with pairwise valid motions, from
//! this state and from every state the plan passes. Where it is reached it
//! dominates every other loss vector, so the state's minimal set is that one
//! label (M(s) = {ideal}), and the DP would find nothing else there.
//!
//! Which joint action the DP keeps for that label: every way to the ideal
//! point moves the same robots one stage closer each, so the tie key is the
//! same for all of them and the rule falls to the lexicographically smallest
//! action bytes (docs/design.md, "The roadmap DP"). [`IdealSteps::first`]
//! returns that one; its continuation is the successor's only entry (0).
//!
//! States are visited in lexicographic order of their vectors of stages to
//! go (each robot's cells sorted by stages to go, robot 0 outermost): an
//! ideal step lowers every positive component by one, so the successor's
//! vector is smaller and was decided first.
//!
//! Only for single goal cells (roadmaps): a free-motion goal set makes some
//! stages free inside it and the ideal point is then not this simple; there
//! the set is empty and the DP works everywhere.

use crate::cspace::roadmap::RoadmapSpace;
use crate::progress::Progress;

use super::joint::{pair_index, States};

/// Which joint states reach their ideal point, and an index of the others.
pub(super) struct IdealStates {
    /// One bit per joint state: set where the state reaches its ideal point.
    bits: Vec<u64>,
    /// Per word of `bits`, the states before it that do not.
    before: Vec<u32>,
    /// States that do not (the DP's states).
    others: usize,
}

impl IdealStates {
    /// No state is taken out of the DP.
    pub(super) fn none(states: usize) -> Self {
        let words = states.div_ceil(64);
        let mut me = IdealStates {
            bits: vec![0; words],
            before: vec![0; words],
            others: 0,
        };
        me.index(states);
        me
    }

    /// Finds the states of `space` that reach their ideal point (`togo`:
    /// each robot's stages to go from each cell).
    pub(super) fn find<const N: usize>(
        space: &RoadmapSpace,
        st: &States<N>,
        togo: &[Vec<u32>],
        progress: &dyn Progress,
    ) -> Self {
        let mut me = IdealStates::none(st.count);
        if space.goal_sets.iter().any(|g| g.len() != 1) {
            return me;
        }
        let steps = IdealSteps::<N>::new(space, togo);
        // Each robot's cells that can reach the goal, by stages to go.
        let order: Vec<Vec<u32>> = (0..N)
            .map(|i| {
                let mut c: Vec<u32> = (0..togo[i].len() as u32)
                    .filter(|c| togo[i][*c as usize] != u32::MAX)
                    .collect();
                c.sort_by_key(|c| togo[i][*c as usize]);
                c
            })
            .collect();
        if order.iter().any(|o| o.is_empty()) {
            return me;
        }
        let total: u64 = order.iter().map(|o| o.len() as u64).product();
        progress.start("states without interaction (visited)", total);
        let mut idx = [0usize; N];
        let mut done = 0u64;
        loop {
            let cells: [u32; N] = std::array::from_fn(|i| order[i][idx[i]]);
            let s: usize = (0..N).map(|i| cells[i] as usize * st.strides[i]).sum();
            let ideal = if s == st.goal {
                space.state_free(&cells)
            } else {
                steps.first(&cells, st, |s2| me.is_ideal(s2)).is_some()
            };
            if ideal {
                me.bits[s >> 6] |= 1 << (s & 63);
            }
            done += 1;
            if done & 0xFFFF == 0 {
                progress.inc(0x10000);
            }
            // Next state, the last robot fastest.
            let mut r = N;
            loop {
                if r == 0 {
                    progress.inc(done & 0xFFFF);
                    progress.finish();
                    me.index(st.count);
                    return me;
                }
                r -= 1;
                idx[r] += 1;
                if idx[r] < order[r].len() {
                    break;
                }
                idx[r] = 0;
            }
        }
    }

    /// Counts, per word, the states before it that are not ideal.
    fn index(&mut self, states: usize) {
        let mut n = 0usize;
        for (w, (bits, before)) in self.bits.iter().zip(self.before.iter_mut()).enumerate() {
            *before = n as u32;
            let in_word = (states - w * 64).min(64);
            n += in_word - bits.count_ones() as usize;
        }
        self.others = n;
    }

    /// Whether state `s` reaches its ideal point.
    #[inline]
    pub(super) fn is_ideal(&self, s: usize) -> bool {
        self.bits[s >> 6] >> (s & 63) & 1 == 1
    }

    /// The index of non-ideal state `s` among the non-ideal states.
    #[inline]
    pub(super) fn dense(&self, s: usize) -> usize {
        let w = s >> 6;
        let below = (1u64 << (s & 63)) - 1;
        self.before[w] as usize + (s & 63) - (self.bits[w] & below).count_ones() as usize
    }

    /// States that do not reach their ideal point.
    pub(super) fn others(&self) -> usize {
        self.others
    }

    /// States that do.
    pub(super) fn count(&self, states: usize) -> usize {
        states - self.others
    }
}

/// Each robot's shortest steps out of each cell, and the pair tables.
pub(super) struct IdealSteps<'s, const N: usize> {
    space: &'s RoadmapSpace,
    /// Per robot and cell: (action, motion, to) of each step that lowers
    /// the stages to go by one, or the halt at the goal.
    options: Vec<Vec<Vec<(u8, u32, u32)>>>,
    pair_of: [[usize; N]; N],
}

impl<'s, const N: usize> IdealSteps<'s, N> {
    pub(super) fn new(space: &'s RoadmapSpace, togo: &[Vec<u32>]) -> Self {
        let options = space
            .robots
            .iter()
            .zip(togo)
            .map(|(g, t)| {
                let cells = g.cells();
                (0..cells)
                    .map(|c| {
                        let here = t[c as usize];
                        if here == 0 {
                            return vec![(0u8, c, c)];
                        }
                        if here == u32::MAX {
                            return Vec::new();
                        }
                        let base = g.geometry.step_offsets[c as usize];
                        g.geometry
                            .steps_from(c)
                            .iter()
                            .enumerate()
                            .filter(|(_, s)| t[s.to as usize] == here - 1)
                            .map(|(k, s)| ((k + 1) as u8, cells + base + k as u32, s.to))
                            .collect()
                    })
                    .collect()
            })
            .collect();
        IdealSteps {
            space,
            options,
            pair_of: pair_index::<N>(space),
        }
    }

    /// The lexicographically smallest joint action of shortest steps (and
    /// halts at the goal) out of `cells` whose motions are pairwise valid
    /// and whose successor `ideal` accepts.
    pub(super) fn first(
        &self,
        cells: &[u32; N],
        st: &States<N>,
        ideal: impl Fn(usize) -> bool,
    ) -> Option<[u8; N]> {
        let lists: [&[(u8, u32, u32)]; N] =
            std::array::from_fn(|i| self.options[i][cells[i] as usize].as_slice());
        if lists.iter().any(|l| l.is_empty()) {
            return None;
        }
        let mut idx = [0usize; N];
        let mut r = 0usize;
        loop {
            if idx[r] == lists[r].len() {
                if r == 0 {
                    return None;
                }
                r -= 1;
                idx[r] += 1;
                continue;
            }
            let (_, motion, _) = lists[r][idx[r]];
            let good = (0..r).all(|q| {
                self.space.pairs[self.pair_of[q][r]].ok(lists[q][idx[q]].1 as usize, motion as usize)
            });
            if !good {
                idx[r] += 1;
                continue;
            }
            if r + 1 < N {
                r += 1;
                idx[r] = 0;
                continue;
            }
            let s2: usize = (0..N).map(|i| lists[i][idx[i]].2 as usize * st.strides[i]).sum();
            if ideal(s2) {
                return Some(std::array::from_fn(|i| lists[i][idx[i]].0));
            }
            idx[r] += 1;
        }
    }
}
