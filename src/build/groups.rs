//! Independent groups (docs/design.md, "Groups"): robots whose motions never
//! collide are separate problems. The interaction graph joins robots i and
//! j when any pair of their motions collides, as their pairwise table
//! records it; each connected component is solved on its own, exactly as if
//! it were alone, and the fleet's Pareto set is the product of the groups'
//! sets (every loss belongs to one group, so no group's choice constrains
//! another's).

use std::time::Instant;

use super::coordinate::{coordinate, Coordinated, DEFAULT_GROUP_SIZE};
use super::{solve_in, space_of, BuildOptions, Built, Space};
use crate::cspace::fixed_path::{clear_bits, CSpace, CspaceStats};
use crate::cspace::roadmap::RoadmapSpace;
use crate::model::scenario::{Scenario, MAX_STATES, MAX_TABLE_ROBOTS};
use crate::progress::Progress;
use crate::solver::SolveError;

/// One independent group of a fleet, solved alone.
#[derive(Debug)]
pub struct Group {
    /// The group's robots: indices into the scenario's robots, ascending.
    pub robots: Vec<usize>,
    /// The group's table, built from the scenario cut down to these robots
    /// ([`Scenario::subset`]): its robot k is the scenario's `robots[k]`.
    pub built: Built,
}

/// A fleet built group by group.
#[derive(Debug)]
pub struct Groups {
    /// The groups, ordered by their first robot.
    pub groups: Vec<Group>,
    /// Seconds spent on the whole fleet's pairwise tables (a group's own
    /// build reports none: its tables were cut from the fleet's).
    pub cspace_seconds: f64,
    /// What computing the whole fleet's pairwise tables took.
    pub cspace_stats: CspaceStats,
}

/// Whether robots `i` and `j` (i < j) of `space` interact: some joint state
/// of the two has their bodies overlapping, or some pair of their motions
/// collides.
pub fn interacts(space: &Space, i: usize, j: usize) -> bool {
    match space {
        Space::FixedPaths(cs) => fixed_paths_interact(cs, i, j),
        // Motion-pair bits start set and are cleared where a pair collides
        // (the padding past the last pair stays set).
        Space::Roadmaps(rs) => rs.pair(i, j).bits.iter().any(|w| *w != u64::MAX),
    }
}

fn fixed_paths_interact(cs: &CSpace, i: usize, j: usize) -> bool {
    let pair = cs.pair(i, j);
    let (last_i, last_j) = (cs.robots[i].last as usize, cs.robots[j].last as usize);
    pair.bits.chunks(pair.cols).enumerate().any(|(ci, row)| {
        row.iter()
            .enumerate()
            .any(|(cj, &bits)| bits != clear_bits(ci, cj, last_i, last_j))
    })
}

/// The connected components of the interaction graph: each a list of robot
/// indices, ascending; the components ordered by their first robot.
pub fn components(space: &Space) -> Vec<Vec<usize>> {
    let n = space.robots();
    // Each robot's component label: the smallest robot it is joined to so far.
    let mut label: Vec<usize> = (0..n).collect();
    fn root(label: &mut [usize], mut r: usize) -> usize {
        while label[r] != r {
            label[r] = label[label[r]];
            r = label[r];
        }
        r
    }
    for i in 0..n {
        for j in i + 1..n {
            if interacts(space, i, j) {
                let (a, b) = (root(&mut label, i), root(&mut label, j));
                let (low, high) = (a.min(b), a.max(b));
                label[high] = low;
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of_root = vec![usize::MAX; n];
    for r in 0..n {
        let top = root(&mut label, r);
        if group_of_root[top] == usize::MAX {
            group_of_root[top] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of_root[top]].push(r);
    }
    groups
}

/// The robots of one group by name.
fn names_of(scenario: &Scenario, group: &[usize]) -> Vec<String> {
    group.iter().map(|&r| scenario.robots[r].name.clone()).collect()
}

/// The groups' robots by name.
pub fn names(scenario: &Scenario, groups: &[Vec<usize>]) -> Vec<Vec<String>> {
    groups.iter().map(|g| names_of(scenario, g)).collect()
}

/// Builds a fleet group by group: the coordination space once, its
/// independent groups ([`components`]), then one table per group. A fleet
/// that is one group gets the same table as [`super::build`]. A scenario
/// with an `objective` (one weighted navigation function for the whole
/// fleet) is not split.
///
/// A group larger than a table holds is refused, naming its robots (a
/// fleet that is one group: with the fleet's joint-state count).
pub fn build_groups(
    scenario: &Scenario,
    options: BuildOptions,
    progress: &dyn Progress,
) -> Result<Groups, SolveError> {
    build_fleet(scenario, options, None, progress).map(|(groups, _)| groups)
}

/// How [`build_fleet`] treats a component of robots that meet.
#[derive(Clone, Copy, Debug)]
pub struct Coordination<'w> {
    /// Cut every component of more robots than this into coordinated
    /// groups; `None`: only components one table cannot hold, into groups
    /// of [`DEFAULT_GROUP_SIZE`].
    pub group_size: Option<usize>,
    /// One weight per scenario robot: they select each coordinated group's
    /// strategy and the super-robots' schedule.
    pub weights: &'w [f64],
    /// The caller writes tables (`build`, `demo`): a component that would be
    /// coordinated but can have no coordinated table (robots on roadmaps)
    /// is refused before it is solved ([`no_roadmap_table`]).
    pub tables: bool,
}

/// [`build_groups`], and with `coordination` the components that one table
/// cannot hold (or larger than the group size asked for) solved as
/// coordinated groups ([`super::coordinate`]) instead of refused. Returns
/// the independent groups solved exactly and the coordinated components.
pub fn build_fleet(
    scenario: &Scenario,
    options: BuildOptions,
    coordination: Option<Coordination<'_>>,
    progress: &dyn Progress,
) -> Result<(Groups, Vec<Coordinated>), SolveError> {
    let t0 = Instant::now();
    let space = space_of(scenario, options, progress)?;
    let cspace_seconds = t0.elapsed().as_secs_f64();
    let cspace_stats = match &space {
        Space::FixedPaths(cs) => cs.stats,
        Space::Roadmaps(rs) => rs.stats,
    };
    let groups = match scenario.objective {
        Some(_) => vec![(0..space.robots()).collect()],
        None => components(&space),
    };
    let whole = groups.len() == 1;
    // Per component: the group size to cut it into, when it is coordinated.
    let mut cut = Vec::with_capacity(groups.len());
    for g in &groups {
        let fits = check_fits(scenario, &space, g, whole);
        // Cut only what cutting makes smaller: a component of more robots
        // than the group size, asked for or one table cannot hold.
        let size = match coordination {
            // Fixed paths and roadmaps; not free motion with goal regions
            // (a plan's end is not one goal cell per robot).
            Some(c) if scenario.objective.is_none() && one_goal_cell_each(&space) => {
                let size = c.group_size.unwrap_or(DEFAULT_GROUP_SIZE);
                (g.len() > size && (c.group_size.is_some() || fits.is_err())).then_some(size)
            }
            _ => None,
        };
        if size.is_none() {
            fits?;
        }
        if size.is_some() && coordination.is_some_and(|c| c.tables) && matches!(space, Space::Roadmaps(_)) {
            return Err(no_roadmap_table(scenario, g));
        }
        cut.push(size);
    }
    if whole && cut[0].is_none() {
        let robots = groups.into_iter().next().unwrap_or_default();
        let built = solve_in(scenario, space, options, progress, t0)?;
        return Ok((
            Groups {
                groups: vec![Group { robots, built }],
                cspace_seconds,
                cspace_stats,
            },
            Vec::new(),
        ));
    }
    let mut built = Vec::with_capacity(groups.len());
    let mut coordinated = Vec::new();
    for (robots, size) in groups.into_iter().zip(cut) {
        if let (Some(size), Some(c)) = (size, coordination) {
            coordinated.push(coordinate(
                scenario, &space, &robots, size, c.weights, options, progress,
            )?);
            continue;
        }
        let t0 = Instant::now();
        let sub = space.restrict(&robots);
        let group = solve_in(&scenario.subset(&robots), sub, options, progress, t0)?;
        built.push(Group { robots, built: group });
    }
    Ok((
        Groups {
            groups: built,
            cspace_seconds,
            cspace_stats,
        },
        coordinated,
    ))
}

/// Why a component of robots on roadmaps gets no coordinated table: it is
/// solved as coordinated groups, but a coordinated table's state lookup
/// finds each super-robot's boundary from its robots' cells, which only grow
/// along a fixed path.
fn no_roadmap_table(scenario: &Scenario, robots: &[usize]) -> SolveError {
    SolveError::CannotCoordinate {
        robots: names_of(scenario, robots),
        why: "they move on roadmaps and are solved as coordinated groups (`paracord solve` plans them), but a coordinated table holds robots on fixed paths only".into(),
    }
}

/// Whether every robot's goal is one cell (on fixed paths and roadmaps;
/// not a free-motion goal region of several).
fn one_goal_cell_each(space: &Space) -> bool {
    match space {
        Space::FixedPaths(_) => true,
        Space::Roadmaps(rs) => rs.goal_sets.iter().all(|g| g.len() == 1),
    }
}

/// The table set of a fleet built group by group: each group's table (as
/// [`crate::table::to_bytes`] writes it) under the scenario's robot names.
pub fn table_set<'a>(scenario: &Scenario, groups: impl IntoIterator<Item = &'a Group>) -> Vec<u8> {
    let names: Vec<String> = scenario.robots.iter().map(|r| r.name.clone()).collect();
    let tables: Vec<(Vec<usize>, Vec<u8>)> = groups
        .into_iter()
        .map(|g| (g.robots.clone(), crate::table::to_bytes(g.built.parts())))
        .collect();
    crate::table::set_to_bytes(&scenario.name, scenario.hash, &names, &tables)
}

/// The tables of a fleet built by [`build_fleet`]: one per independent
/// group and one coordinated table per coordinated component, as a table
/// set ordered by first robot; a fleet that is one of them gets that table
/// alone.
pub fn fleet_tables(scenario: &Scenario, groups: &[Group], coordinated: &[Coordinated]) -> Vec<u8> {
    let mut tables: Vec<(Vec<usize>, Vec<u8>)> = groups
        .iter()
        .map(|g| (g.robots.clone(), crate::table::to_bytes(g.built.parts())))
        .chain(
            coordinated
                .iter()
                .map(|c| (c.robots.clone(), crate::table::to_bytes(c.table_parts(scenario)))),
        )
        .collect();
    tables.sort_by_key(|t| t.0[0]);
    if tables.len() == 1 {
        return tables.remove(0).1;
    }
    let names: Vec<String> = scenario.robots.iter().map(|r| r.name.clone()).collect();
    crate::table::set_to_bytes(&scenario.name, scenario.hash, &names, &tables)
}

/// The bytes of the tables `build` writes for `scenario` ([`fleet_tables`]):
/// [`build_fleet`] with the scenario's weights, components cut into
/// coordinated groups as `group_size` says (`None`: only those one exact
/// table cannot hold).
pub fn fleet_bytes(
    scenario: &Scenario,
    options: BuildOptions,
    group_size: Option<usize>,
    progress: &dyn Progress,
) -> Result<Vec<u8>, SolveError> {
    let coordination = Coordination {
        group_size,
        weights: &scenario.weights,
        tables: true,
    };
    let (groups, coordinated) = build_fleet(scenario, options, Some(coordination), progress)?;
    Ok(fleet_tables(scenario, &groups.groups, &coordinated))
}

/// Refuses a group (the whole fleet when `whole`) with more robots or joint
/// states than one table holds; the whole fleet is judged by its joint
/// states first, a group of several by its robots first.
fn check_fits(scenario: &Scenario, space: &Space, group: &[usize], whole: bool) -> Result<(), SolveError> {
    let too_many_robots = (group.len() > MAX_TABLE_ROBOTS).then(|| match scenario.objective {
        // One navigation function for the whole fleet: not a group.
        Some(_) => SolveError::TooManyRobots { robots: group.len() },
        None => SolveError::GroupTooManyRobots {
            robots: names_of(scenario, group),
        },
    });
    let states = group
        .iter()
        .fold(1u64, |s, &r| s.saturating_mul(space.cells(r) as u64));
    let too_large = (states > MAX_STATES).then(|| match whole {
        true => SolveError::TooManyStates { states },
        false => SolveError::GroupTooLarge {
            robots: names_of(scenario, group),
            states,
        },
    });
    let first = match whole {
        true => too_large.or(too_many_robots),
        false => too_many_robots.or(too_large),
    };
    first.map_or(Ok(()), Err)
}

impl Space {
    /// The coordination space of `robots` alone (indices ascending): their
    /// cells and the tables of their pairs, as a build of the scenario cut
    /// down to them would compute. The counts of collision checks are not
    /// split by pair, so the restriction reports none.
    pub(crate) fn restrict(&self, robots: &[usize]) -> Space {
        let pairs_of = |n: usize| {
            let mut pairs = Vec::new();
            for a in 0..n {
                for b in a + 1..n {
                    pairs.push((a, b));
                }
            }
            pairs
        };
        match self {
            Space::FixedPaths(cs) => Space::FixedPaths(CSpace {
                model: cs.model,
                robots: robots.iter().map(|&r| cs.robots[r].clone()).collect(),
                pairs: pairs_of(robots.len())
                    .into_iter()
                    .map(|(a, b)| {
                        let mut t = cs.pair(robots[a], robots[b]).clone();
                        (t.i, t.j) = (a, b);
                        t
                    })
                    .collect(),
                stats: Default::default(),
            }),
            Space::Roadmaps(rs) => Space::Roadmaps(RoadmapSpace {
                model: rs.model,
                robots: robots.iter().map(|&r| rs.robots[r].clone()).collect(),
                goal_sets: robots.iter().map(|&r| rs.goal_sets[r].clone()).collect(),
                pairs: pairs_of(robots.len())
                    .into_iter()
                    .map(|(a, b)| {
                        let mut t = rs.pair(robots[a], robots[b]).clone();
                        (t.i, t.j) = (a, b);
                        t
                    })
                    .collect(),
                reach: robots.iter().map(|&r| rs.reach[r]).collect(),
                stats: Default::default(),
            }),
        }
    }
}
