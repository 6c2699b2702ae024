//! Correctness properties of the roadmap table (docs/design.md, "The roadmap DP").
//!
//! Random small roadmap scenarios (2 and 3 robots, and 4 with at most 14
//! cells each; one shared roadmap, a roadmap each, named or inline, or
//! mixed; straight and polyline edges; discs and translating convex
//! polygons; both collision models; both loss conventions) are built with
//! paracord and judged against independent references in
//! `tests/support/roadmap_search.rs`:
//!
//! - the pairwise motion bits against the own geometry, densely sampled;
//!
//! - a forward multi-objective label-setting search (Martins) from the start,
//!   or any other state, over paracord's cell graphs and pairwise motion bits
//!   (never its backward DP), with a per-robot "done" bit for `arrival`;
//! - an own reading of the scenario JSON: own cell layout, own stage motion
//!   along the edge polylines and own signed distances, to check every
//!   returned schedule densely;
//! - a deterministic crossroads where a minimal strategy takes more stages
//!   than the fewest possible (the caution of docs/design.md, "The model"), and a
//!   `time_away` strategy with more stages than its largest loss;
//! - the bundled H map (two symmetric minimal strategies);
//! - a classic MAPF sum-of-costs search on random grids, written on grid
//!   coordinates alone.
//!
//! Random cases come from a fixed proptest seed (set `PROPTEST_RNG_SEED` to
//! explore, `PROPTEST_CASES` to change the count). A failure prints the
//! scenario JSON, which reproduces it with `paracord::model::scenario::parse`.

use crate::support::roadmap_search;

use std::cell::Cell;

use paracord::build::{build, BuildOptions, Built};
use paracord::cspace::roadmap::RoadmapSpace;
use paracord::model::scenario;
use paracord::progress::Silent;
use paracord::table::select;
use paracord::table::{self, TableView};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use roadmap_search::{
    mapf_sum_of_costs, random_mapf, random_spec, random_spec_within, schedule_losses, Joint, Kinds, Loss,
    Model, OwnGeo, Rng, Spec, MAX_CELLS, PEN_TOL,
};

// ---------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        let ok: bool = $cond;
        if !ok {
            return Err(format!($($fmt)+));
        }
    };
}

fn config(cases: u32, seed: u64) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(seed);
    }
    // Cases are drawn from a seed: shrinking the seed gives unrelated
    // instances, and the failure message carries the scenario anyway.
    c.max_shrink_iters = 0;
    c.failure_persistence = None;
    c
}

/// Runs `check` on `cases` seeds drawn by proptest; panics with the first failure.
fn run_cases(cases: u32, seed: u64, check: impl Fn(u64) -> Result<(), String>) {
    let mut runner = TestRunner::new(config(cases, seed));
    let result = runner.run(&any::<u64>(), |s| {
        let r = check(s);
        prop_assert!(r.is_ok(), "seed {s}: {}", r.unwrap_err());
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// One built roadmap scenario: its JSON, the test's own reading of it,
/// paracord's build and table bytes.
struct Case {
    json: String,
    spec: Spec,
    built: Built,
    bytes: Vec<u8>,
}

impl Case {
    /// Parses and builds; `Err` if paracord rejects the scenario.
    fn new(json: &str) -> Result<Case, String> {
        let scen = scenario::parse("roadmap-prop", json).map_err(|e| e.to_string())?;
        let built = build(&scen, BuildOptions { threads: 1 }, &Silent)
            .unwrap_or_else(|e| panic!("build failed: {e}\nscenario: {json}"));
        let bytes = table::to_bytes(built.parts());
        Ok(Case {
            json: json.to_string(),
            spec: Spec::from_json(json),
            built,
            bytes,
        })
    }

    fn view(&self) -> TableView<'_> {
        TableView::parse(&self.bytes).expect("table parses")
    }

    fn space(&self) -> &RoadmapSpace {
        self.built.roadmap_space().expect("a roadmap build")
    }

    fn joint(&self) -> Joint<'_> {
        Joint::new(self.space())
    }

    fn loss(&self) -> Loss {
        self.spec.loss()
    }

    /// Runs `check`, adding the scenario to any failure.
    fn run<T>(&self, check: impl FnOnce(&Case) -> Result<T, String>) -> Result<T, String> {
        check(self).map_err(|e| format!("{e}\nscenario: {}", self.json))
    }
}

/// Loss vectors of every minimal strategy from `state`, as `select::all_from` walks them.
fn dp_losses(view: &TableView<'_>, state: u64) -> Result<Vec<Vec<u32>>, String> {
    Ok(select::all_from(view, state)
        .map_err(|e| e.to_string())?
        .into_iter()
        .map(|w| w.losses)
        .collect())
}

// ---------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------

/// The cell graphs paracord laid out (and the table stores) agree with the
/// own layout from the scenario text: same cells in the same order at the
/// same positions (heading 0), same steps with the same arcs, same start
/// and goal cells.
fn check_layout(case: &Case) -> Result<(), String> {
    let own = OwnGeo::new(&case.spec);
    let view = case.view();
    for (i, (g, lib)) in own.graphs.iter().zip(&case.space().robots).enumerate() {
        let geo = &lib.geometry;
        ensure!(
            geo.cells() as usize == g.cells.len(),
            "robot {i}: paracord has {} cells, own layout {}",
            geo.cells(),
            g.cells.len()
        );
        ensure!(
            (geo.start, geo.goal) == (g.start, g.goal) && view.goal_cell(i) == g.goal,
            "robot {i}: paracord start/goal cells ({}, {}), own ({}, {})",
            geo.start,
            geo.goal,
            g.start,
            g.goal
        );
        for (c, p) in g.cells.iter().enumerate() {
            let stored = view.pose(i, c as u32);
            let pose = lib.poses[c];
            ensure!(
                (stored[0] - p[0]).abs() <= 1e-9
                    && (stored[1] - p[1]).abs() <= 1e-9
                    && stored[2] == 0.0
                    && (pose.x - p[0]).abs() <= 1e-9
                    && (pose.y - p[1]).abs() <= 1e-9,
                "robot {i} cell {c}: own position {p:?}, table pose {stored:?}, cell graph pose {pose:?}"
            );
        }
        ensure!(
            geo.steps.len() == g.steps.len(),
            "robot {i}: paracord has {} steps, own layout {}",
            geo.steps.len(),
            g.steps.len()
        );
        for c in 0..geo.cells() {
            for s in geo.steps_from(c) {
                let o = g.step(c, s.to);
                ensure!(
                    o.is_some_and(|o| o.edge == s.edge as usize
                        && (o.from_arc - s.from_arc).abs() <= 1e-9
                        && (o.to_arc - s.to_arc).abs() <= 1e-9),
                    "robot {i}: paracord step {s:?} from cell {c}, own {o:?}"
                );
            }
        }
    }
    Ok(())
}

/// Property 1c: every pair's motion bits against the own geometry, sampled
/// densely along the own cell graphs (as `tests/offline/properties.rs` checks the
/// fixed-path tables): a set bit (the two motions may share a stage) has no
/// sample overlapping deeper than [`PEN_TOL`] (soundness); a cleared bit
/// does not have every sample clear of the Lipschitz margin (completeness:
/// the motions certainly can share the stage, so rejecting them would lose
/// plans). Motion m of a robot is holding at cell m for m < cells, else the
/// (m - cells)-th step of its cell graph. Returns how many bits the
/// completeness side decided.
fn check_motion_bits_against_sampling(case: &Case, k: usize) -> Result<usize, String> {
    let own = OwnGeo::new(&case.spec);
    let space = case.space();
    // Per robot, per motion: the cells it goes from and to.
    let motions: Vec<Vec<(u32, u32)>> = space
        .robots
        .iter()
        .map(|g| {
            let geo = &g.geometry;
            let mut v: Vec<(u32, u32)> = (0..geo.cells()).map(|c| (c, c)).collect();
            for c in 0..geo.cells() {
                v.extend(geo.steps_from(c).iter().map(|s| (c, s.to)));
            }
            v
        })
        .collect();
    let mut decided = 0;
    for p in &space.pairs {
        let (i, j) = (p.i, p.j);
        ensure!(
            p.cols == motions[j].len() && p.bits.len() * 64 >= motions[i].len() * p.cols,
            "pair ({i}, {j}): table of {} columns, robot {j} has {} motions",
            p.cols,
            motions[j].len()
        );
        for (mi, &a) in motions[i].iter().enumerate() {
            for (mj, &b) in motions[j].iter().enumerate() {
                let (min, margin) = own.sample_motions(i, a, j, b, k).ok_or_else(|| {
                    format!("motions {a:?} of robot {i} or {b:?} of robot {j} are not own steps")
                })?;
                let what = format!(
                    "pair ({i}, {j}) motions {mi} {a:?} and {mj} {b:?}: sampled min clearance {min:e}, margin {margin:e}"
                );
                let free = min > margin + 1e-7;
                if p.ok(mi, mj) {
                    ensure!(min >= -PEN_TOL, "{what}: allowed but samples collide");
                } else {
                    ensure!(!free, "{what}: rejected but certainly free");
                }
                decided += free as usize;
            }
        }
    }
    Ok(decided)
}

/// Property 1: M(s) from the table (one walk per entry, strictly ascending
/// loss vectors) equals the forward search's Pareto set, from the start and
/// from `extra` random free states (every free state when `extra` is
/// `usize::MAX`); states in collision have no strategy. Returns |M(start)|.
fn check_dp_equals_forward(case: &Case, rng: &mut Rng, extra: usize) -> Result<usize, String> {
    let view = case.view();
    let joint = case.joint();
    let own = OwnGeo::new(&case.spec);
    let start = view.start_state();
    ensure!(
        view.cells(start) == own.starts(),
        "start state {:?}, own start cells {:?}",
        view.cells(start),
        own.starts()
    );
    ensure!(
        view.cells(view.goal_state()) == own.goals(),
        "goal state {:?}, own goal cells {:?}",
        view.cells(view.goal_state()),
        own.goals()
    );
    let mut froms = vec![start];
    let mut colliding = Vec::new();
    if extra == usize::MAX {
        froms.extend((0..view.states()).filter(|&s| s != start && joint.free(&view.cells(s))));
    }
    for _ in 0..400 {
        if froms.len() > extra && colliding.len() >= 2 {
            break;
        }
        let s = rng.below(view.states() as usize) as u64;
        if joint.free(&view.cells(s)) {
            if froms.len() <= extra && !froms.contains(&s) {
                froms.push(s);
            }
        } else if colliding.len() < 2 {
            colliding.push(s);
        }
    }
    let mut at_start = 0;
    for &s in &froms {
        let from = view.cells(s);
        let dp = dp_losses(&view, s)?;
        ensure!(
            dp.windows(2).all(|w| w[0] < w[1]),
            "from {from:?}: strategies not strictly ascending: {dp:?}"
        );
        let fw = joint.pareto(case.loss(), &from);
        ensure!(
            dp == fw,
            "from {from:?} ({}): table M(s) {dp:?}, forward search {fw:?}",
            case.loss().name()
        );
        if s == start {
            at_start = dp.len();
        }
    }
    for s in colliding {
        let count = view.entry_count(s).map_err(|e| e.to_string())?;
        ensure!(
            count == 0,
            "state {:?} is in collision but has {count} strategies",
            view.cells(s)
        );
    }
    Ok(at_start)
}

/// Property 2: every schedule the table returns from `state` starts there,
/// ends at the goal state, makes only valid joint transitions of the
/// pairwise tables, only real steps of the own cell graphs, is collision-free
/// under own dense sampling (`samples + 1` shared instants per stage;
/// `(grid + 1)^2` independent instant pairs for two moving robots in the
/// delay-robust model), and has the losses recomputed from it. Returns the
/// number of stages checked.
fn check_schedules(case: &Case, state: u64, samples: usize, grid: usize) -> Result<usize, String> {
    let view = case.view();
    let joint = case.joint();
    let own = OwnGeo::new(&case.spec);
    let goals = own.goals();
    let walks = select::all_from(&view, state).map_err(|e| e.to_string())?;
    let mut stages = 0;
    for (e, w) in walks.iter().enumerate() {
        let tag = format!("from {:?}, strategy {e} {:?}", view.cells(state), w.losses);
        let cells: Vec<Vec<u32>> = w.states.iter().map(|s| view.cells(*s)).collect();
        ensure!(w.states[0] == state, "{tag}: walk starts at {:?}", cells[0]);
        ensure!(
            cells[cells.len() - 1] == goals,
            "{tag}: walk ends at {:?}, goal {goals:?}",
            cells[cells.len() - 1]
        );
        for k in 0..cells.len() - 1 {
            let (a, b) = (&cells[k], &cells[k + 1]);
            ensure!(
                joint.transition_ok(a, b),
                "{tag}: stage {k} {a:?} -> {b:?} is not a valid transition of the pairwise tables"
            );
            own.check_stage(a, b, samples, grid)
                .map_err(|x| format!("{tag}: stage {k}: {x}"))?;
            stages += 1;
        }
        let recomputed = schedule_losses(&cells, &goals, case.loss());
        ensure!(
            recomputed == w.losses,
            "{tag}: losses recomputed from the schedule {cells:?} under {} are {recomputed:?}",
            case.loss().name()
        );
    }
    Ok(stages)
}

// ---------------------------------------------------------------------------
// 1, 2. Random roadmap scenarios
// ---------------------------------------------------------------------------

/// What a batch of random scenarios covered.
#[derive(Default)]
struct Tally {
    drawn: Cell<usize>,
    accepted: Cell<usize>,
    nontrivial: Cell<usize>,
    shared: Cell<usize>,
    separate: Cell<usize>,
    inline: Cell<usize>,
    polyline: Cell<usize>,
    polygon: Cell<usize>,
    delay_robust: Cell<usize>,
    arrival: Cell<usize>,
    most_cells: Cell<usize>,
}

fn bump(c: &Cell<usize>, yes: bool) {
    c.set(c.get() + yes as usize);
}

impl Tally {
    fn count(&self, case: &Case, kinds: &Kinds, strategies: usize) {
        bump(&self.accepted, true);
        bump(&self.nontrivial, strategies >= 2);
        bump(&self.shared, kinds.shared);
        bump(&self.separate, !kinds.shared);
        bump(&self.inline, kinds.inline);
        bump(&self.polyline, kinds.polyline);
        bump(&self.polygon, kinds.polygon);
        bump(&self.delay_robust, case.spec.model == Model::DelayRobust);
        bump(&self.arrival, case.loss() == Loss::Arrival);
        let most = case
            .space()
            .robots
            .iter()
            .map(|r| r.cells() as usize)
            .max()
            .unwrap_or(0);
        self.most_cells.set(self.most_cells.get().max(most));
    }

    /// Nothing vacuous: most drawn scenarios valid, a good share with a
    /// choice of strategies, every kind of scenario represented.
    fn assert_coverage(&self, what: &str) {
        let (drawn, acc) = (self.drawn.get(), self.accepted.get());
        eprintln!(
            "{what}: {drawn} drawn, {acc} accepted, {} with >= 2 minimal strategies; shared {}, separate {}, \
             inline {}, polyline {}, polygon {}, delay_robust {}, arrival {}; most cells per robot {}",
            self.nontrivial.get(),
            self.shared.get(),
            self.separate.get(),
            self.inline.get(),
            self.polyline.get(),
            self.polygon.get(),
            self.delay_robust.get(),
            self.arrival.get(),
            self.most_cells.get()
        );
        if std::env::var_os("PROPTEST_CASES").is_some() && drawn < 20 {
            return;
        }
        assert!(
            acc * 10 >= drawn * 6,
            "{what}: only {acc} of {drawn} scenarios were valid"
        );
        assert!(
            self.nontrivial.get() * 5 >= acc,
            "{what}: only {} of {acc} scenarios had 2 or more minimal strategies",
            self.nontrivial.get()
        );
        for (kind, c) in [
            ("shared", &self.shared),
            ("separate", &self.separate),
            ("inline", &self.inline),
            ("polyline", &self.polyline),
            ("polygon", &self.polygon),
            ("delay_robust", &self.delay_robust),
            ("arrival", &self.arrival),
        ] {
            assert!(
                c.get() * 8 >= acc,
                "{what}: only {} of {acc} accepted scenarios are {kind}",
                c.get()
            );
        }
        assert!(
            acc - self.delay_robust.get() >= acc / 8 && acc - self.arrival.get() >= acc / 8,
            "{what}: too few synchronous or time_away scenarios"
        );
    }
}

/// Runs property 1 on `cases` random scenarios of robots with at most
/// `max_cells` cells each, each compared from the start and `extra` random
/// free states, or from every free state for one seed in `all_every` when
/// given.
fn dp_matches_forward_search(
    robots: usize,
    max_cells: usize,
    cases: u32,
    seed: u64,
    extra: usize,
    all_every: Option<u64>,
) {
    let tally = Tally::default();
    run_cases(cases, seed, |s| {
        let mut rng = Rng::new(s);
        let (spec, kinds) = random_spec_within(&mut rng, robots, max_cells);
        bump(&tally.drawn, true);
        let Ok(case) = Case::new(&spec.json()) else {
            return Ok(());
        };
        let strategies = case.run(|c| {
            check_layout(c)?;
            check_dp_equals_forward(
                c,
                &mut rng,
                match all_every {
                    Some(k) if s % k == 0 => usize::MAX,
                    _ => extra,
                },
            )
        })?;
        tally.count(&case, &kinds, strategies);
        Ok(())
    });
    tally.assert_coverage(&format!("{robots} robots, DP vs forward search"));
}

/// Property 1, two robots: the table's M(s) equals the forward search's Pareto set
/// from the start and from 4 random free states, and from every free state
/// in about half of the scenarios.
#[test]
fn two_robots_table_equals_forward_search() {
    dp_matches_forward_search(2, MAX_CELLS, 500, 0x726f_6164_0002, 4, Some(2));
}

/// Property 1, three robots: the same, from the start and 12 random free states.
#[test]
fn three_robots_table_equals_forward_search() {
    dp_matches_forward_search(3, MAX_CELLS, 300, 0x726f_6164_0003, 12, None);
}

/// Property 1, four robots (another DP kernel, and the forward search at
/// its largest labels), at most 14 cells each: the same, from the start and
/// 8 random free states.
#[test]
fn four_robots_table_equals_forward_search() {
    dp_matches_forward_search(4, 14, 120, 0x726f_6164_0007, 8, None);
}

/// Property 1c: the pairwise motion bits are sound and complete against own
/// dense sampling, for 2 and 3 robots.
#[test]
fn motion_bits_agree_with_dense_sampling() {
    let tally = Tally::default();
    run_cases(120, 0x726f_6164_0006, |s| {
        let mut rng = Rng::new(s);
        let robots = if s % 3 == 0 { 3 } else { 2 };
        let (spec, kinds) = random_spec(&mut rng, robots);
        bump(&tally.drawn, true);
        let Ok(case) = Case::new(&spec.json()) else {
            return Ok(());
        };
        case.run(|c| {
            check_layout(c)?;
            let decided = check_motion_bits_against_sampling(c, 32)?;
            ensure!(decided > 0, "no motion bit was decided by the completeness check");
            Ok(())
        })?;
        let strategies = case.view().entry_count(case.view().start_state()).unwrap_or(0) as usize;
        tally.count(&case, &kinds, strategies);
        Ok(())
    });
    tally.assert_coverage("motion bits vs sampling");
}

/// Property 2: every schedule from the start and from random states with strategies
/// is a real, collision-free walk of the own geometry with the right losses.
#[test]
fn every_schedule_is_a_collision_free_walk_with_its_losses() {
    let tally = Tally::default();
    let stages = Cell::new(0usize);
    run_cases(300, 0x726f_6164_0004, |s| {
        let mut rng = Rng::new(s);
        let robots = if s % 3 == 0 { 3 } else { 2 };
        let (spec, kinds) = random_spec(&mut rng, robots);
        bump(&tally.drawn, true);
        let Ok(case) = Case::new(&spec.json()) else {
            return Ok(());
        };
        let view = case.view();
        let mut froms = vec![view.start_state()];
        for _ in 0..200 {
            if froms.len() == 4 {
                break;
            }
            let st = rng.below(view.states() as usize) as u64;
            if view.entry_count(st).unwrap_or(0) > 0 && !froms.contains(&st) {
                froms.push(st);
            }
        }
        for &st in &froms {
            let k = case.run(|c| check_schedules(c, st, 64, 24))?;
            stages.set(stages.get() + k);
        }
        let strategies = view.entry_count(view.start_state()).unwrap_or(0) as usize;
        tally.count(&case, &kinds, strategies);
        Ok(())
    });
    eprintln!("schedules: {} stages checked", stages.get());
    tally.assert_coverage("schedules");
}

// ---------------------------------------------------------------------------
// 3. A minimal strategy longer than the fewest stages
// ---------------------------------------------------------------------------

/// A crossroads: a short road s (0, -1.5) -> o (0, 0) -> n (0, 1.5) and a
/// long one w (-1, 0) -> o -> e (6, 0). Robot r0 crosses from s to n, robot
/// r1 drives from w to e; they meet at o. If r1 goes first, r0 waits a
/// little and everything is over when r1 arrives: the fewest stages. If r0
/// goes first, r0 rushes home while r1 is held up and arrives later: a
/// minimal strategy with more stages than the fewest possible (docs/design.md, "The model").
const CROSSROADS: &str = r#"{
  "name": "crossroads",
  "dt": 1.0,
  "loss": "LOSS",
  "roadmaps": {
    "X": {
      "nodes": { "o": [0, 0], "n": [0, 1.5], "s": [0, -1.5], "w": [-1, 0], "e": [6, 0] },
      "edges": [["s", "o"], ["o", "n"], ["w", "o"], ["o", "e"]]
    }
  },
  "robots": [
    { "name": "r0", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0,
      "roadmap": "X", "start": "s", "goal": "n" },
    { "name": "r1", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0,
      "roadmap": "X", "start": "w", "goal": "e" }
  ]
}"#;

/// Property 3, docs/design.md, "The model"'s caution: at the crossroads some minimal strategy from
/// the start takes more stages than another minimal strategy and than the
/// fewest stages any plan needs (so its first step leads to a state of a
/// later breadth-first wavefront from the goal); the table still holds every
/// minimal strategy, from every free state, and each is collision-free.
#[test]
fn a_minimal_strategy_may_take_more_stages_than_the_fewest() {
    for loss in [Loss::Arrival, Loss::TimeAway] {
        let case = Case::new(&CROSSROADS.replace("LOSS", loss.name())).expect("valid scenario");
        let r = case.run(|c| {
            check_layout(c)?;
            let view = c.view();
            let joint = c.joint();
            let start = view.start_state();
            let walks = select::all_from(&view, start).map_err(|e| e.to_string())?;
            let stages: Vec<usize> = walks.iter().map(|w| w.states.len() - 1).collect();
            let fewest = joint.fewest_stages(&view.cells(start)).ok_or("goal unreachable")? as usize;
            let losses: Vec<&Vec<u32>> = walks.iter().map(|w| &w.losses).collect();
            eprintln!(
                "crossroads ({}): minimal strategies {losses:?} take {stages:?} stages; fewest possible {fewest}",
                loss.name()
            );
            let (lo, hi) = (
                *stages.iter().min().ok_or("no strategy")?,
                *stages.iter().max().ok_or("no strategy")?,
            );
            ensure!(
                walks.len() >= 2 && hi > lo && hi > fewest,
                "expected a minimal strategy longer than another one and than the fewest stages ({fewest}): \
                 {losses:?} take {stages:?}"
            );
            let mut compared = 0;
            for s in 0..view.states() {
                let from = view.cells(s);
                if joint.free(&from) {
                    let (dp, fw) = (dp_losses(&view, s)?, joint.pareto(c.loss(), &from));
                    ensure!(dp == fw, "from {from:?}: table M(s) {dp:?}, forward search {fw:?}");
                    check_schedules(c, s, 64, 24)?;
                    compared += 1;
                }
            }
            eprintln!("crossroads ({}): {compared} free states compared", loss.name());
            Ok(())
        });
        if let Err(e) = r {
            panic!("{e}");
        }
    }
}

/// Under `time_away` a plan can take more stages than its largest loss: here
/// r0 starts at its goal j, waits there for free, steps into the pocket p
/// while r1 passes on its way from w to e, and comes back after r1 has
/// arrived. Losses [4, 6], 7 stages. The table must hand that strategy out.
const STEP_ASIDE: &str = r#"{
  "name": "step-aside",
  "dt": 1.0,
  "roadmaps": {
    "C": {
      "nodes": { "w": [-5, 0], "j": [0, 0], "e": [1, 0], "p": [0, 1.2] },
      "edges": [["w", "j"], ["j", "e"], ["j", "p"]]
    }
  },
  "robots": [
    { "name": "r0", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0,
      "roadmap": "C", "start": "j", "goal": "j" },
    { "name": "r1", "shape": { "disc": { "radius": 0.4 } }, "speed": 1.0,
      "roadmap": "C", "start": "w", "goal": "e" }
  ]
}"#;

/// Property 3b: a `time_away` strategy with more stages than its largest loss is
/// walked out by `select::all_from` (not reported as a corrupt table), equals
/// the forward search, and is collision-free with the losses it claims.
#[test]
fn a_time_away_strategy_may_take_more_stages_than_its_largest_loss() {
    let case = Case::new(STEP_ASIDE).expect("valid scenario");
    let r = case.run(|c| {
        let view = c.view();
        let start = view.start_state();
        let fw = c.joint().pareto(Loss::TimeAway, &view.cells(start));
        ensure!(fw == vec![vec![4, 6]], "forward search {fw:?}, expected [[4, 6]]");
        let walks = select::all_from(&view, start).map_err(|e| format!("select::all_from: {e}"))?;
        let dp: Vec<&Vec<u32>> = walks.iter().map(|w| &w.losses).collect();
        ensure!(dp == vec![&fw[0]], "table M(start) {dp:?}, forward search {fw:?}");
        ensure!(
            walks[0].states.len() - 1 == 7,
            "expected 7 stages, got {}",
            walks[0].states.len() - 1
        );
        check_schedules(c, start, 128, 32)?;
        Ok(())
    });
    if let Err(e) = r {
        panic!("{e}");
    }
}

/// The own checks are not vacuous: at the crossroads they reject a stage in
/// which the robots collide, a jump between cells that no step joins, and
/// recompute losses of a hand-made schedule under both conventions.
#[test]
fn own_checks_reject_bad_stages() {
    let spec = Spec::from_json(&CROSSROADS.replace("LOSS", "arrival"));
    let own = OwnGeo::new(&spec);
    // Cells in name order: e 0, n 1, o 2, s 3, w 4; then s-o's interior cell 5
    // at (0, -0.5), o-n's cell 6 at (0, 0.5), o-e's cells 7..=11.
    let (s, o, w, e, so) = (3, 2, 4, 0, 5);
    assert_eq!(
        (own.graphs[0].start, own.graphs[0].goal, own.graphs[1].start),
        (s, 1, w)
    );
    assert_eq!(own.graphs[0].cells[so as usize], [0.0, -0.5]);
    assert!(own.check_stage(&[s, w], &[s, w], 64, 24).is_ok());
    assert!(own.check_stage(&[s, w], &[so, w], 64, 24).is_ok());
    // r1 reaches o while r0 is half a metre below it: the discs overlap.
    let crash = own.check_stage(&[s, w], &[so, o], 64, 24);
    assert!(crash.as_ref().is_err_and(|m| m.contains("overlap")), "{crash:?}");
    // s to o is two steps.
    let jump = own.check_stage(&[s, w], &[o, w], 64, 24);
    assert!(jump.as_ref().is_err_and(|m| m.contains("not a step")), "{jump:?}");
    // r1 halts at its goal, steps out to o-e's last interior cell 11 and
    // back; r0 crosses and arrives at stage 4.
    let goals = [1, e];
    let schedule = vec![vec![s, e], vec![so, e], vec![o, 11], vec![6, e], vec![1, e]];
    for k in 0..schedule.len() - 1 {
        assert!(own.check_stage(&schedule[k], &schedule[k + 1], 64, 24).is_ok());
    }
    assert_eq!(schedule_losses(&schedule, &goals, Loss::Arrival), vec![4, 3]);
    assert_eq!(schedule_losses(&schedule, &goals, Loss::TimeAway), vec![4, 2]);
}

/// The own checks hold paracord to its promise (docs/design.md, "Collision
/// models": a transition called free never overlaps by more than 1e-7 m):
/// two discs pass each other on parallel one-edge roadmaps whose gap falls
/// short of the sum of their radii by `d`. With d = 2e-8 they touch: one
/// plan at full speed, and its passing stage passes the own check; with d =
/// 2e-7 they overlap whenever they pass: no plan, and the own check rejects
/// that stage.
#[test]
fn own_checks_hold_paracord_to_its_1e7_overlap_promise() {
    let json = |d: f64| {
        let g = 0.6 - d;
        format!(
            r#"{{
  "name": "graze", "dt": 0.5,
  "robots": [
    {{ "name": "r0", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0,
      "roadmap": {{ "nodes": {{ "a0": [-2, 0], "b0": [2, 0] }}, "edges": [["a0", "b0"]] }},
      "start": "a0", "goal": "b0" }},
    {{ "name": "r1", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0,
      "roadmap": {{ "nodes": {{ "a1": [2, {g}], "b1": [-2, {g}] }}, "edges": [["a1", "b1"]] }},
      "start": "a1", "goal": "b1" }}
  ]
}}"#
        )
    };
    // Cells: a 0, b 1, then the edge's interior cells 2..=8 at 0.5 m steps
    // from a; both reach x = 0 (arc 2) going from cell 4 to cell 5.
    let touch = Case::new(&json(2e-8)).expect("valid scenario");
    let view = touch.view();
    assert_eq!(dp_losses(&view, view.start_state()).unwrap(), vec![vec![8, 8]]);
    touch
        .run(|c| check_schedules(c, c.view().start_state(), 64, 24))
        .unwrap();
    let own = OwnGeo::new(&touch.spec);
    assert!(own.check_stage(&[4, 4], &[5, 5], 64, 24).is_ok());
    let deep = Case::new(&json(2e-7)).expect("valid scenario");
    let view = deep.view();
    assert_eq!(view.entry_count(view.start_state()).unwrap(), 0);
    let own = OwnGeo::new(&deep.spec);
    let err = own.check_stage(&[4, 4], &[5, 5], 64, 24);
    assert!(err.as_ref().is_err_and(|m| m.contains("overlap")), "{err:?}");
}

// ---------------------------------------------------------------------------
// 4. The H map
// ---------------------------------------------------------------------------

/// Property 4: the bundled H map (paper Fig. 9): exactly two minimal strategies,
/// symmetric (losses [a, b] and [b, a], a != b), matching the forward search,
/// both collision-free.
#[test]
fn h_map_has_two_symmetric_minimal_strategies() {
    let case = Case::new(include_str!("../../scenarios/h-map.json")).expect("h-map parses");
    let r = case.run(|c| {
        check_layout(c)?;
        let view = c.view();
        let dp = dp_losses(&view, view.start_state())?;
        eprintln!("h-map: minimal strategies {dp:?}");
        ensure!(dp.len() == 2, "expected 2 minimal strategies, got {dp:?}");
        ensure!(
            dp[0].len() == 2 && dp[0][0] != dp[0][1] && dp[1] == vec![dp[0][1], dp[0][0]],
            "expected losses [a, b] and [b, a], got {dp:?}"
        );
        let fw = c.joint().pareto(c.loss(), &view.cells(view.start_state()));
        ensure!(dp == fw, "table M(start) {dp:?}, forward search {fw:?}");
        check_schedules(c, view.start_state(), 128, 32)?;
        Ok(())
    });
    if let Err(e) = r {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------
// 5. Multi-agent path finding
// ---------------------------------------------------------------------------

/// Property 5: on random 4-connected grids imported as roadmaps (discs of radius 0.3,
/// unit edges, speed 1, dt 1, synchronous, arrival), the least loss sum over
/// the table's minimal strategies is the MAPF optimal sum of costs, and the
/// table's M(start) equals the forward search's.
#[test]
fn grid_roadmaps_reach_the_mapf_optimal_sum_of_costs() {
    let checked = Cell::new(0usize);
    let nontrivial = Cell::new(0usize);
    let coupled = Cell::new(0usize);
    let log = std::cell::RefCell::new(Vec::new());
    run_cases(40, 0x726f_6164_0005, |s| {
        let mut rng = Rng::new(s);
        let (w, h) = (rng.int(4, 5), rng.int(4, 5));
        let agents = rng.int(2, 3);
        let (grid, starts, goals) = random_mapf(&mut rng, w, h, agents);
        let json = grid.scenario_json(&starts, &goals);
        let soc = mapf_sum_of_costs(&grid, &starts, &goals);
        let case = Case::new(&json).map_err(|e| format!("grid scenario rejected: {e}\nscenario: {json}"))?;
        case.run(|c| {
            let view = c.view();
            let dp = dp_losses(&view, view.start_state())?;
            let best = dp.iter().map(|l| l.iter().sum::<u32>()).min();
            ensure!(
                best == soc,
                "least loss sum over M(start) {best:?} ({dp:?}), MAPF optimum {soc:?}"
            );
            let fw = c.joint().pareto(Loss::Arrival, &view.cells(view.start_state()));
            ensure!(dp == fw, "table M(start) {dp:?}, forward search {fw:?}");
            let walls = grid.free.iter().filter(|f| !**f).count();
            // Each agent alone: a lower bound that the optimum exceeds when the agents interact.
            let alone: u32 = starts.iter().zip(&goals).map(|(a, b)| grid.distance(*a, *b).unwrap_or(0)).sum();
            let line = format!(
                "{w}x{h} grid, {walls} walls, {agents} agents {:?} -> {:?}: SOC {soc:?} (agents alone {alone}), M(start) {dp:?}",
                starts.iter().map(|&p| grid.name(p)).collect::<Vec<_>>(),
                goals.iter().map(|&p| grid.name(p)).collect::<Vec<_>>()
            );
            log.borrow_mut().push(line);
            bump(&checked, soc.is_some());
            bump(&nontrivial, dp.len() >= 2);
            bump(&coupled, soc.is_some_and(|v| v > alone));
            Ok(())
        })
    });
    for line in log.borrow().iter() {
        eprintln!("mapf: {line}");
    }
    eprintln!(
        "mapf: {} instances with a solution checked, {} where the agents must interact (SOC above the \
         agents-alone bound), {} with >= 2 minimal strategies",
        checked.get(),
        coupled.get(),
        nontrivial.get()
    );
    if std::env::var_os("PROPTEST_CASES").is_none() {
        assert!(
            checked.get() >= 30,
            "only {} solvable MAPF instances",
            checked.get()
        );
        assert!(
            coupled.get() >= 8,
            "only {} MAPF instances where the agents interact",
            coupled.get()
        );
    }
}

/// The pass that settles the joint states where no robot hinders another
/// (src/solver/ideal.rs) changes nothing: the DP with it gives the same
/// arrays, entry for entry, as the label-setting alone, on random roadmap
/// scenarios of 2 to 4 robots (both models, both loss conventions), random
/// MAPF grids, and every bundled roadmap and free-motion scenario.
#[test]
fn settling_interaction_free_states_first_leaves_every_entry_as_the_label_setting_alone() {
    use paracord::solver::roadmap::{solve, solve_plain};
    let compared = Cell::new(0usize);
    let same = |space: &RoadmapSpace, loss: scenario::LossConvention, what: &str| -> Result<(), String> {
        let fast = solve(space, loss, &Silent).map_err(|e| format!("{what}: {e}"))?;
        let plain = solve_plain(space, loss, &Silent).map_err(|e| format!("{what}: {e}"))?;
        ensure!(fast.offsets == plain.offsets, "{what}: entry offsets differ");
        ensure!(fast.losses == plain.losses, "{what}: loss vectors differ");
        ensure!(
            fast.actions == plain.actions,
            "{what}: actions differ (a tie broken otherwise)"
        );
        ensure!(fast.next == plain.next, "{what}: next-indices differ");
        ensure!(fast == plain, "{what}: solutions differ");
        bump(&compared, true);
        Ok(())
    };
    for robots in 2..=4 {
        let max_cells = if robots == 4 { 14 } else { MAX_CELLS };
        run_cases(60, 0x726f_6164_0100 + robots as u64, |s| {
            let mut rng = Rng::new(s);
            let (spec, _) = random_spec_within(&mut rng, robots, max_cells);
            let Ok(case) = Case::new(&spec.json()) else {
                return Ok(());
            };
            let loss = scenario::parse("roadmap-prop", &case.json)
                .map_err(|e| e.to_string())?
                .loss;
            case.run(|c| same(c.space(), loss, "random scenario"))
        });
    }
    // 20 grids: each takes about a second of label-setting alone on 4 agents.
    run_cases(20, 0x726f_6164_0105, |s| {
        let mut rng = Rng::new(s);
        let (w, h) = (rng.int(4, 5), rng.int(4, 5));
        let agents = rng.int(2, 4);
        let (grid, starts, goals) = random_mapf(&mut rng, w, h, agents);
        let json = grid.scenario_json(&starts, &goals);
        let case = Case::new(&json).map_err(|e| format!("grid scenario rejected: {e}\nscenario: {json}"))?;
        case.run(|c| same(c.space(), scenario::LossConvention::Arrival, "MAPF grid"))
    });
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in [
        "scenarios/h-map.json",
        "scenarios/three-roadmaps.json",
        "scenarios/warehouse-four.json",
        "scenarios/two-rooms.json",
        "benches/data/open-8x8-three.json",
        "tests/data/fleet/bay-swap.json",
        "tests/data/fleet/step-aside.json",
        "tests/data/fleet/free-rooms.json",
    ] {
        let scen = scenario::load(&root.join(file)).unwrap_or_else(|e| panic!("{e}"));
        let built =
            build(&scen, BuildOptions { threads: 0 }, &Silent).unwrap_or_else(|e| panic!("{file}: {e}"));
        let space = built
            .roadmap_space()
            .unwrap_or_else(|| panic!("{file}: not a roadmap or free-motion scenario"));
        same(space, scen.loss, file).unwrap_or_else(|e| panic!("{e}"));
    }
    assert!(
        compared.get() >= 150,
        "only {} solutions compared",
        compared.get()
    );
}

/// The same on four robots on an 8×8 grid with 12 shelf cells (7.3 M joint
/// states; about two minutes, most of it the label-setting alone).
#[test]
#[ignore = "about two minutes: run with --ignored"]
fn settling_interaction_free_states_first_leaves_the_four_robot_room_table_as_it_was() {
    use paracord::solver::roadmap::{solve, solve_plain};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scen =
        scenario::load(&root.join("benches/data/room-8x8-four.json")).unwrap_or_else(|e| panic!("{e}"));
    let space = paracord::cspace::roadmap::build(&scen, 0, &Silent);
    let fast = solve(&space, scen.loss, &Silent).unwrap_or_else(|e| panic!("{e}"));
    let plain = solve_plain(&space, scen.loss, &Silent).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(fast.offsets, plain.offsets, "entry offsets differ");
    assert!(fast == plain, "solutions differ");
}

// ---------------------------------------------------------------------------
// 6. Coordinated groups on roadmaps
// ---------------------------------------------------------------------------

/// What one coordinated roadmap fleet showed.
#[derive(Default)]
struct Coordinations {
    /// Fleets planned as coordinated groups and checked.
    planned: usize,
    /// Of those, where the plan's loss sum is above the exact optimum.
    above_optimum: usize,
    /// Fleets refused (groups that cannot pass each other, or no schedule
    /// of their selected strategies).
    refused: usize,
}

/// A roadmap fleet that is one component, cut into coordinated groups of
/// at most `size`: its selected joint plan starts at the starts, ends at the
/// goals and passes the own geometric check at every stage; each group's
/// minimal loss vectors from its start are exactly those of the group built
/// alone; the plan's loss sum is never below the exact table's optimum;
/// and `build` has no coordinated table for it (refused, naming why).
/// `Ok(false)`: not one component of every robot, nothing to check.
fn check_coordinated_roadmap(
    case_json: &str,
    size: usize,
    exact: bool,
    tally: &mut Coordinations,
) -> Result<bool, String> {
    use paracord::build::groups::{build_fleet, fleet_bytes, Coordination};
    let scen = scenario::parse("roadmap-coordinated", case_json).map_err(|e| e.to_string())?;
    let spec = Spec::from_json(case_json);
    let n = scen.robots.len();
    let coordination = Coordination {
        group_size: Some(size),
        weights: &scen.weights,
        tables: false,
    };
    let (_, coordinated) = match build_fleet(&scen, BuildOptions { threads: 1 }, Some(coordination), &Silent)
    {
        Ok(built) => built,
        // A refusal naming the robots (no plan, never one that collides).
        Err(paracord::solver::SolveError::CannotCoordinate { .. }) => {
            tally.refused += 1;
            return Ok(true);
        }
        Err(e) => return Err(format!("coordinating failed: {e}")),
    };
    let [c] = &coordinated[..] else {
        return Ok(false);
    };
    if c.robots.len() != n {
        return Ok(false);
    }
    let own = OwnGeo::new(&spec);
    let cells = c.joint_cells(n);
    ensure!(
        cells.first() == Some(&own.starts()),
        "the plan starts at {:?}, the starts are {:?}",
        cells.first(),
        own.starts()
    );
    ensure!(
        cells.last() == Some(&own.goals()),
        "the plan ends at {:?}, the goals are {:?}",
        cells.last(),
        own.goals()
    );
    for w in cells.windows(2) {
        own.check_stage(&w[0], &w[1], 32, 8)
            .map_err(|e| format!("coordinated plan {cells:?}: {e}"))?;
    }
    for m in &c.members {
        ensure!(
            m.group.robots.len() <= size,
            "a group of {} robots",
            m.group.robots.len()
        );
        let alone = build(
            &scen.subset(&m.group.robots),
            BuildOptions { threads: 1 },
            &Silent,
        )
        .map_err(|e| format!("group {:?} alone: {e}", m.group.robots))?;
        let bytes = [
            table::to_bytes(m.group.built.parts()),
            table::to_bytes(alone.parts()),
        ];
        let [in_fleet, by_itself] = bytes
            .each_ref()
            .map(|b| TableView::parse(b).expect("table parses"));
        ensure!(
            dp_losses(&in_fleet, in_fleet.start_state())? == dp_losses(&by_itself, by_itself.start_state())?,
            "group {:?}: its minimal loss vectors differ from the group built alone",
            m.group.robots
        );
    }
    let losses = schedule_losses(&cells, &own.goals(), spec.loss());
    let sum: u32 = losses.iter().sum();
    if exact {
        let whole = Case::new(case_json)?;
        let view = whole.view();
        let best = dp_losses(&view, view.start_state())?
            .iter()
            .map(|l| l.iter().sum::<u32>())
            .min()
            .ok_or("the exact table has no plan, the coordinated groups one")?;
        ensure!(
            sum >= best,
            "coordinated groups' loss sum {sum} beats the exact optimum {best}"
        );
        tally.above_optimum += (sum > best) as usize;
    }
    match fleet_bytes(&scen, BuildOptions { threads: 1 }, Some(size), &Silent) {
        Err(e)
            if e.to_string()
                .contains("a coordinated table holds robots on fixed paths only") => {}
        Err(e) => return Err(format!("build refused it otherwise: {e}")),
        Ok(_) => return Err("build wrote a coordinated roadmap table".into()),
    }
    tally.planned += 1;
    Ok(true)
}

/// Property 6: roadmap components as coordinated groups, on random MAPF
/// grids of 4 agents in groups of 2 (against the exact table) and on random
/// roadmap scenarios of 3 robots (both collision models, polygons and
/// polylines) in groups of 1.
#[test]
fn roadmap_components_cut_into_coordinated_groups_plan_collision_free_from_each_groups_pareto_set() {
    let grids = std::cell::RefCell::new(Coordinations::default());
    run_cases(40, 0x726f_6164_0600, |s| {
        let mut rng = Rng::new(s);
        let (grid, starts, goals) = random_mapf(&mut rng, 4, 4, 4);
        let json = grid.scenario_json(&starts, &goals);
        check_coordinated_roadmap(&json, 2, true, &mut grids.borrow_mut())
            .map(|_| ())
            .map_err(|e| format!("{e}\nscenario: {json}"))
    });
    let roadmaps = std::cell::RefCell::new(Coordinations::default());
    run_cases(100, 0x726f_6164_0601, |s| {
        let mut rng = Rng::new(s);
        let (spec, _) = random_spec(&mut rng, 3);
        let json = spec.json();
        if scenario::parse("roadmap-coordinated", &json).is_err() {
            return Ok(());
        }
        check_coordinated_roadmap(&json, 1, false, &mut roadmaps.borrow_mut())
            .map(|_| ())
            .map_err(|e| format!("{e}\nscenario: {json}"))
    });
    let (g, r) = (grids.borrow(), roadmaps.borrow());
    eprintln!(
        "coordinated roadmap fleets: MAPF grids (groups of 2): {} planned and checked ({} above the exact optimum), {} refused; \
         random roadmaps (groups of 1): {} planned and checked, {} refused",
        g.planned, g.above_optimum, g.refused, r.planned, r.refused
    );
    if std::env::var_os("PROPTEST_CASES").is_none() {
        assert!(
            g.planned >= 15,
            "only {} MAPF grids planned as coordinated groups",
            g.planned
        );
        assert!(
            r.planned >= 15,
            "only {} random roadmap fleets planned as coordinated groups",
            r.planned
        );
    }
}

/// The bundled three-roadmaps scenario in groups of one through the real
/// binary: `solve --json` lists three coordinated groups and a joint plan
/// that passes the own geometric check at every stage, with the losses the
/// plan gives, valid against the solve schema; `build` and `demo` refuse it
/// (a coordinated table holds fixed-path robots only) and write nothing.
#[test]
fn solve_plans_a_roadmap_fleet_as_coordinated_groups_and_build_refuses_its_table() {
    use crate::support::harness::{self, root, TestDir};
    use crate::support::json;
    use crate::support::output_schema::{assert_valid, output_validator};
    use paracord::cli::schema::Output;
    let file = root().join("scenarios/three-roadmaps.json");
    let file = file.to_str().expect("a UTF-8 path");
    let out = harness::paracord(&["solve", file, "--group-size", "1", "--json"]);
    let solved = out.assert_success().stdout_json();
    assert_valid(
        &output_validator(Output::Solve),
        Output::Solve,
        &solved,
        &out.command,
    );
    let groups = solved["groups"].as_array().expect("groups");
    assert_eq!(groups.len(), 3, "{solved}");
    assert!(groups.iter().all(|g| g["exact"] == false), "{solved}");
    assert_eq!(
        solved["coordinations"][0]["groups"],
        serde_json::json!([["r0"], ["r1"], ["r2"]])
    );
    let plan = &solved["strategies"][0];
    let cells = json::cells(plan);
    let text = std::fs::read_to_string(file).expect("the scenario");
    let spec = Spec::from_json(&text);
    let own = OwnGeo::new(&spec);
    assert_eq!(cells.first(), Some(&own.starts()));
    assert_eq!(cells.last(), Some(&own.goals()));
    for w in cells.windows(2) {
        own.check_stage(&w[0], &w[1], 32, 8)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let losses = json::u32s(&plan["losses"]);
    assert_eq!(losses, schedule_losses(&cells, &own.goals(), spec.loss()));
    let dir = TestDir::new("roadmap-coordinated");
    let table = dir.arg("t.table");
    for args in [
        vec!["build", file, "--group-size", "1", "-o", &table],
        vec!["demo", file, "--group-size", "1"],
    ] {
        let out = harness::paracord(&args);
        assert!(
            out.assert_failure()
                .stderr
                .contains("robots: r0, r1, r2: they move on roadmaps and are solved as coordinated groups"),
            "{}",
            out.describe()
        );
    }
    assert!(
        !std::path::Path::new(&table).exists(),
        "a refused build wrote {table}"
    );
}
