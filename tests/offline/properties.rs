//! Correctness properties of the fixed-path table (issue 2, "Correct").
//!
//! Random small instances (2–3 robots, 4 with 3–4 cells, and 5–8 with 3–4
//! cells from `support::random_crowd`; discs and convex
//! polygons, polylines of 2–4 waypoints, optional headings so polygons turn,
//! both collision models, 3–8 cells per robot) are built with paracord and
//! judged against independent references in `tests/support`:
//!
//! - a forward multi-objective label-correcting brute force over joint states
//!   that never calls paracord's solver, fed either by paracord's pairwise
//!   tables (exact comparison) or by its own densely sampled geometry
//!   (one-sided comparison: sampling can only miss collisions);
//! - an own geometry (polyline poses, cell layout, SAT signed distances) plus
//!   parry2d-f64 queried directly, to check every returned schedule;
//! - the pairwise tables bit by bit against dense sampling with a Lipschitz
//!   margin (sound: no allowed bit collides; complete: no certainly-free bit
//!   is rejected);
//! - path-class signatures in the 2-D coordination space (Prop. 3).
//!
//! Random cases come from a fixed proptest seed (set `PROPTEST_RNG_SEED` to
//! explore, `PROPTEST_CASES` to change the count). A failure prints the
//! scenario JSON, which reproduces it with `paracord::model::scenario::parse`.

use crate::support::instances as support;

use paracord::build::{build, BuildOptions, Built};
use paracord::cspace::fixed_path::{BOTH_MOVE, I_MOVES, J_MOVES, STATE_FREE};
use paracord::model::scenario::{self, Scenario};
use paracord::progress::Silent;
use paracord::table::select;
use paracord::table::{self, TableView};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use support::{
    brute_pareto, obstacle_components, random_crowd, random_spec, signature, table_ok, Body, GenOptions, Geo,
    Model, Rng, RobotSpec, Sampled, Spec, PEN_TOL,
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

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x7061_7261_636f_7264);
    }
    // Cases are drawn from a seed: shrinking the seed gives unrelated
    // instances, and the failure message carries the scenario anyway.
    c.max_shrink_iters = 0;
    c.failure_persistence = None;
    c
}

/// One built instance: the generator's spec, paracord's scenario, build and table bytes.
struct Case {
    spec: Spec,
    scen: Scenario,
    built: Built,
    bytes: Vec<u8>,
}

impl Case {
    fn new(spec: Spec, scen: Scenario) -> Case {
        let built = build(&scen, BuildOptions { threads: 1 }, &Silent).expect("build");
        let bytes = table::to_bytes(built.parts());
        Case {
            spec,
            scen,
            built,
            bytes,
        }
    }

    fn from_json(text: &str) -> Case {
        let scen = scenario::parse("inline", text).expect("valid scenario");
        Case::new(Spec::from_json(text), scen)
    }

    fn random(seed: u64, robots: usize, model: Model, max_cells: usize) -> Case {
        let mut rng = Rng::new(seed);
        let (spec, scen) = random_spec(
            &mut rng,
            GenOptions {
                robots,
                model,
                max_cells,
            },
        );
        Case::new(spec, scen)
    }

    /// 5 to 8 robots with `min_last..=max_last` steps each ([`random_crowd`]).
    fn crowd(seed: u64, robots: usize, model: Model, min_last: usize, max_last: usize) -> Case {
        let mut rng = Rng::new(seed);
        let (spec, scen) = random_crowd(&mut rng, robots, model, min_last, max_last);
        Case::new(spec, scen)
    }

    fn view(&self) -> TableView<'_> {
        TableView::parse(&self.bytes).expect("table parses")
    }

    fn geo(&self) -> Geo<'_> {
        Geo::new(&self.spec, &self.scen)
    }

    fn lasts(&self) -> Vec<u32> {
        self.built
            .cspace()
            .expect("fixed paths")
            .robots
            .iter()
            .map(|r| r.last)
            .collect()
    }

    fn table_brute(&self, from: &[u32]) -> Vec<Vec<u32>> {
        brute_pareto(&self.lasts(), from, |c, m| {
            table_ok(self.built.cspace().expect("fixed paths"), c, m)
        })
    }

    /// Runs `check`, adding the scenario to any failure.
    fn run(&self, check: impl FnOnce(&Case) -> Result<(), String>) -> Result<(), String> {
        check(self).map_err(|e| format!("{e}\nscenario: {}", self.spec.json()))
    }
}

fn model_of(delay_robust: bool) -> Model {
    if delay_robust {
        Model::DelayRobust
    } else {
        Model::Synchronous
    }
}

/// The loss vectors of M(state), in table order.
fn dp_list(view: &TableView<'_>, state: u64) -> Vec<Vec<u32>> {
    view.entry_range(state)
        .expect("entry range")
        .map(|g| view.losses(g))
        .collect()
}

fn no_worse(a: &[u32], b: &[u32]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

fn weighted(l: &[u32], w: &[f64]) -> f64 {
    // Same order of operations as `select::select`.
    let mut sum = 0.0;
    for (x, b) in l.iter().zip(w) {
        sum += *x as f64 * b;
    }
    sum
}

/// Random joint states: about half of them valid (all pairs free), the rest anything.
fn random_states(case: &Case, rng: &mut Rng, count: usize) -> Vec<Vec<u32>> {
    let lasts = case.lasts();
    let mut out = Vec::new();
    for k in 0..count {
        let mut cells: Vec<u32> = lasts.iter().map(|l| rng.int(0, *l as usize) as u32).collect();
        if k % 2 == 0 {
            for _ in 0..200 {
                if table_ok(case.built.cspace().expect("fixed paths"), &cells, 0) {
                    break;
                }
                cells = lasts.iter().map(|l| rng.int(0, *l as usize) as u32).collect();
            }
        }
        out.push(cells);
    }
    out
}

/// Random states from which the table has at least one strategy.
fn states_with_entries(case: &Case, rng: &mut Rng, count: usize) -> Vec<u64> {
    let view = case.view();
    let mut out = Vec::new();
    for _ in 0..50 * count {
        if out.len() == count {
            break;
        }
        let s = rng.below(view.states() as usize) as u64;
        if view.entry_count(s).unwrap_or(0) > 0 && !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

/// The stages the plans of M(state) take in all, read from the table alone:
/// on fixed paths a plan takes as many stages as its largest loss.
fn plan_stages(view: &TableView<'_>, state: u64) -> usize {
    view.entry_range(state)
        .expect("entry range")
        .map(|g| view.losses(g).into_iter().max().unwrap_or(0) as usize)
        .sum()
}

// ---------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------

/// The cell layout and poses paracord stores agree with the own layout and poses.
fn check_layout(case: &Case) -> Result<(), String> {
    let geo = case.geo();
    let view = case.view();
    for (i, l) in geo.layouts.iter().enumerate() {
        let cs = &case.built.cspace().expect("fixed paths").robots[i];
        ensure!(
            l.last() == cs.last,
            "robot {i}: own layout has last cell {}, paracord {}",
            l.last(),
            cs.last
        );
        for (c, s) in l.arcs.iter().enumerate() {
            let own = case.spec.pose(i, *s);
            let stored = view.pose(i, c as u32);
            let lib = case.scen.robots[i]
                .path()
                .expect("fixed path")
                .pose_at(*s)
                .to_array();
            for k in 0..3 {
                ensure!(
                    (own[k] - stored[k]).abs() <= 1e-9 && (own[k] - lib[k]).abs() <= 1e-9,
                    "robot {i} cell {c}: own pose {own:?}, table pose {stored:?}, Path::pose_at {lib:?}"
                );
            }
        }
    }
    Ok(())
}

/// The pairwise tables against dense own sampling, bit by bit: a bit that is
/// set must have no sample penetrating deeper than [`PEN_TOL`] (soundness);
/// a bit whose samples all clear the Lipschitz margin must be set
/// (completeness: the transition is certainly free, so rejecting it would
/// lose plans). Returns how many bits the completeness side decided.
fn check_pairs_against_sampling(case: &Case, k: usize) -> Result<usize, String> {
    let geo = case.geo();
    let lasts = geo.lasts();
    let mut decided = 0;
    for p in &case.built.cspace().expect("fixed paths").pairs {
        let (i, j) = (p.i, p.j);
        for ci in 0..=lasts[i] {
            for cj in 0..=lasts[j] {
                let bits = p.get(ci as usize, cj as usize);
                for (mi, mj, bit) in [
                    (false, false, STATE_FREE),
                    (true, false, I_MOVES),
                    (false, true, J_MOVES),
                    (true, true, BOTH_MOVE),
                ] {
                    if (mi && ci == lasts[i]) || (mj && cj == lasts[j]) {
                        ensure!(
                            bits & bit == 0,
                            "pair ({i}, {j}) cells ({ci}, {cj}): bit {bit} set past a goal"
                        );
                        continue;
                    }
                    let (min, margin) = geo.sample_pair(i, j, ci, cj, mi, mj, k);
                    let what = format!(
                        "pair ({i}, {j}) cells ({ci}, {cj}) moves ({mi}, {mj}): bits {bits:04b}, sampled min sd {min:e}, margin {margin:e}"
                    );
                    if bits & bit != 0 {
                        ensure!(min >= -PEN_TOL, "{what}: allowed but samples collide");
                    } else if min > margin + 1e-7 {
                        return Err(format!("{what}: rejected but certainly free"));
                    }
                    decided += (min > margin + 1e-7) as usize;
                }
            }
        }
    }
    Ok(decided)
}

/// Property 1 (pairwise tables): DP's Pareto set equals the brute force's,
/// from the start and from random other states (`--from`).
fn check_dp_equals_table_brute_force(case: &Case, rng: &mut Rng) -> Result<(), String> {
    check_layout(case)?;
    let view = case.view();
    let n = case.spec.n();
    let mut froms = vec![vec![0u32; n]];
    if n == 2 {
        // Every state: a table is complete only if it answers from anywhere.
        froms.extend((1..view.states()).map(|s| view.cells(s)));
    } else {
        froms.extend(random_states(case, rng, 8));
    }
    for from in froms {
        let s = view.state_index(&from).map_err(|e| e.to_string())?;
        let dp = dp_list(&view, s);
        ensure!(
            dp.windows(2).all(|w| w[0] < w[1]),
            "from {from:?}: table entries are not strictly ascending: {dp:?}"
        );
        let bf = case.table_brute(&from);
        ensure!(
            dp == bf,
            "from {from:?}: DP Pareto set {dp:?}, brute force {bf:?}"
        );
    }
    Ok(())
}

/// Property 1 (own sampled geometry): every DP minimal vector is achievable
/// under sampling, i.e. dominated-or-equal by a sampled brute-force vector.
/// Returns how many comparisons were exactly equal.
fn check_dp_achievable_under_sampling(case: &Case, rng: &mut Rng) -> Result<(usize, usize), String> {
    let geo = case.geo();
    let sampled = Sampled::new(&geo, 96, 24);
    let view = case.view();
    let lasts = geo.lasts();
    let mut froms = vec![view.start_state()];
    froms.extend(states_with_entries(case, rng, 3));
    let mut equal = 0;
    for &s in &froms {
        let from = view.cells(s);
        let dp = dp_list(&view, s);
        let bf = brute_pareto(&lasts, &from, |c, m| sampled.ok(c, m));
        for v in &dp {
            ensure!(
                bf.iter().any(|b| no_worse(b, v)),
                "from {from:?}: DP vector {v:?} is not achievable under sampled geometry (sampled set {bf:?}, DP {dp:?})"
            );
        }
        equal += (dp == bf) as usize;
    }
    Ok((equal, froms.len()))
}

/// Property 2: every schedule the table returns from `state` is a walk of
/// single steps to the goal, with robots at their goal staying, its claimed
/// losses equal to the recomputed ones, each continuation's losses one stage
/// less for robots still away, and every stage collision-free under the
/// independent geometry (`sync + 1` instants; `(grid + 1)^2` instant pairs
/// for two moving robots in the delay-robust model).
fn check_schedules(case: &Case, state: u64, sync: usize, grid: usize) -> Result<usize, String> {
    let view = case.view();
    let geo = case.geo();
    let lasts = case.lasts();
    let n = lasts.len();
    let walks = select::all_from(&view, state).map_err(|e| e.to_string())?;
    let count = view.entry_count(state).map_err(|e| e.to_string())? as usize;
    ensure!(
        walks.len() == count,
        "all_from gave {} walks, M(s) has {count}",
        walks.len()
    );
    let mut stages = 0;
    for (e, w) in walks.iter().enumerate() {
        let tag = format!("from {:?}, entry {e} ({:?})", view.cells(state), w.losses);
        // Follow the entry by hand: same states, losses drop by the stage's costs.
        let (mut s, mut en) = (state, e as u64);
        let mut visited = vec![state];
        let mut losses = view.losses(view.entry_index(s, en).map_err(|x| x.to_string())?);
        ensure!(
            losses == w.losses,
            "{tag}: walk losses differ from the entry's {losses:?}"
        );
        while let Some((s2, e2)) = view.follow(s, en).map_err(|x| format!("{tag}: {x}"))? {
            let away: Vec<u32> = (0..n).map(|i| (view.cell_of(s, i) < lasts[i]) as u32).collect();
            let l2 = view.losses(view.entry_index(s2, e2).map_err(|x| x.to_string())?);
            let expect: Vec<u32> = losses
                .iter()
                .zip(&away)
                .map(|(l, a)| l.wrapping_sub(*a))
                .collect();
            ensure!(
                l2 == expect,
                "{tag}: continuation at {:?} has losses {l2:?}, expected {expect:?}",
                view.cells(s2)
            );
            visited.push(s2);
            (s, en, losses) = (s2, e2, l2);
        }
        ensure!(
            visited == w.states,
            "{tag}: walk states differ from following entries"
        );
        let cells: Vec<Vec<u32>> = w.states.iter().map(|s| view.cells(*s)).collect();
        ensure!(
            cells[cells.len() - 1] == lasts,
            "{tag}: ends at {:?}",
            cells[cells.len() - 1]
        );
        for k in 0..cells.len() - 1 {
            let (a, b) = (&cells[k], &cells[k + 1]);
            let mut mask = 0u32;
            for i in 0..n {
                ensure!(
                    b[i] == a[i] || b[i] == a[i] + 1,
                    "{tag}: stage {k} takes robot {i} from {} to {}",
                    a[i],
                    b[i]
                );
                ensure!(
                    a[i] < lasts[i] || b[i] == a[i],
                    "{tag}: robot {i} leaves its goal"
                );
                mask |= (b[i] - a[i]) << i;
            }
            ensure!(mask != 0, "{tag}: stage {k} halts every robot away from the goal");
            geo.check_stage(a, mask, sync, grid)
                .map_err(|x| format!("{tag}: {x}"))?;
            stages += 1;
        }
        // Recomputed losses: the stage after which each robot is at its last cell for good.
        let recomputed: Vec<u32> = (0..n)
            .map(|i| {
                let mut k = cells.len() - 1;
                while k > 0 && cells[k - 1][i] == lasts[i] {
                    k -= 1;
                }
                k as u32
            })
            .collect();
        ensure!(recomputed == w.losses, "{tag}: recomputed losses {recomputed:?}");
    }
    Ok(stages)
}

/// [`check_schedules`], which must have checked as many stages as the plans
/// of M(state) take according to the table.
fn checked_every_stage(case: &Case, state: u64, sync: usize, grid: usize) -> Result<(), String> {
    let stages = check_schedules(case, state, sync, grid)?;
    let expected = plan_stages(&case.view(), state);
    ensure!(
        stages == expected,
        "from {:?}: {stages} stages checked, the table's plans take {expected}",
        case.view().cells(state)
    );
    Ok(())
}

/// Property 3 (Prop. 2): the selected entry is in the brute-force Pareto set,
/// no weighted sum of a brute-force vector is smaller, and it is the first
/// entry (lexicographically smallest) among equal sums.
fn check_weighted_selection(case: &Case, rng: &mut Rng) -> Result<(), String> {
    let view = case.view();
    let n = case.spec.n();
    let mut froms = vec![view.start_state()];
    froms.extend(states_with_entries(case, rng, 2));
    for &s in &froms {
        let from = view.cells(s);
        let bf = case.table_brute(&from);
        for round in 0..10 {
            let w: Vec<f64> = (0..n)
                .map(|_| {
                    if round < 3 {
                        rng.int(1, 3) as f64
                    } else {
                        (rng.range(-3.0, 3.0f64)).exp()
                    }
                })
                .collect();
            let picked = select::select(&view, s, &w).map_err(|e| e.to_string())?;
            let Some(e) = picked else {
                ensure!(
                    bf.is_empty(),
                    "from {from:?}: select found nothing, brute force {bf:?}"
                );
                continue;
            };
            let range = view.entry_range(s).map_err(|e| e.to_string())?;
            let l = view.losses(range.start + e);
            ensure!(
                bf.contains(&l),
                "from {from:?}, weights {w:?}: picked {l:?} not in {bf:?}"
            );
            let h = weighted(&l, &w);
            for b in &bf {
                let hb = weighted(b, &w);
                ensure!(
                    h <= hb + 1e-9 * (1.0 + hb.abs()),
                    "from {from:?}, weights {w:?}: picked {l:?} (H = {h}) but {b:?} has H = {hb}"
                );
            }
            for g in range.start..range.start + e {
                ensure!(
                    weighted(&view.losses(g), &w) > h,
                    "from {from:?}, weights {w:?}: an earlier entry ties with the picked one"
                );
            }
            // Re-selecting at every state of the walk picks the continuation.
            let (mut st, mut en) = (s, e);
            while let Some((s2, e2)) = view.follow(st, en).map_err(|x| x.to_string())? {
                let again = select::select(&view, s2, &w).map_err(|x| x.to_string())?;
                ensure!(
                    again == Some(e2),
                    "from {from:?}, weights {w:?}: at {:?} the walk continues with entry {e2}, select picks {again:?}",
                    view.cells(s2)
                );
                (st, en) = (s2, e2);
            }
        }
    }
    Ok(())
}

/// The 2-D path of a 2-robot walk.
fn cell_path(view: &TableView<'_>, w: &select::Walk) -> Vec<(u32, u32)> {
    w.states
        .iter()
        .map(|s| (view.cell_of(*s, 0), view.cell_of(*s, 1)))
        .collect()
}

/// Property 4 (Prop. 3) for 2 robots: from `state`, no two minimal strategies
/// share a class signature. Returns the signatures in table order.
fn class_signatures(case: &Case, state: u64) -> Result<Vec<Vec<Option<bool>>>, String> {
    let view = case.view();
    let comps = obstacle_components(case.built.cspace().expect("fixed paths"));
    let walks = select::all_from(&view, state).map_err(|e| e.to_string())?;
    let mut sigs = Vec::new();
    for w in &walks {
        let sig = signature(&cell_path(&view, w), &comps)?;
        ensure!(
            !sigs.contains(&sig),
            "from {:?}: two minimal strategies share the class signature {sig:?} (losses {:?})",
            view.cells(state),
            walks.iter().map(|w| w.losses.clone()).collect::<Vec<_>>()
        );
        sigs.push(sig);
    }
    Ok(sigs)
}

// ---------------------------------------------------------------------------
// Instance families with a known number of path classes
// ---------------------------------------------------------------------------

fn class_body(rng: &mut Rng) -> (Body, bool, f64) {
    // Translating bodies only: the obstacle of two straight paths is then
    // convex. Bodies contain their reference point, so two robots whose
    // reference points meet do collide.
    if rng.chance(0.5) {
        (Body::Disc(rng.range(0.2, 0.4)), false, 0.0)
    } else {
        let th = if rng.chance(0.5) {
            rng.range(-3.0, 3.0)
        } else {
            0.0
        };
        let k = rng.int(3, 6);
        let rho = rng.range(0.2, 0.4);
        let aspect = rng.range(0.7, 1.3);
        let phase = rng.range(0.0, std::f64::consts::TAU);
        let verts = (0..k)
            .map(|m| {
                let a = phase + m as f64 * std::f64::consts::TAU / k as f64;
                [rho * aspect * a.cos(), rho / aspect * a.sin()]
            })
            .collect();
        (Body::Polygon(verts), true, th)
    }
}

fn rigid(p: [f64; 2], psi: f64, o: [f64; 2]) -> [f64; 2] {
    let (s, c) = psi.sin_cos();
    [o[0] + c * p[0] - s * p[1], o[1] + s * p[0] + c * p[1]]
}

/// Two translating convex bodies on straight paths that cross once, timed so
/// that both would reach the crossing together at full speed. The obstacle in
/// (s_0, s_1) is one convex blob in the way of the full-speed plan; starts and
/// goals are clear of the other path, so either robot can go first.
fn single_crossing(rng: &mut Rng, model: Model) -> (Spec, Scenario) {
    use std::f64::consts::PI;
    loop {
        let (ba, ha, tha) = class_body(rng);
        let (bb, hb, thb) = class_body(rng);
        let r = ba.reach() + bb.reach();
        let psi = rng.range(0.0, 2.0 * PI);
        let alpha = rng.range(PI / 3.0, 2.0 * PI / 3.0) * if rng.chance(0.5) { 1.0 } else { -1.0 };
        let x = [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)];
        let mut d = || rng.range(1.2 * r + 0.5, 1.2 * r + 1.2);
        let (da, ea, db, eb) = (d(), d(), d(), d());
        let ua = [psi.cos(), psi.sin()];
        let ub = [(psi + alpha).cos(), (psi + alpha).sin()];
        let va = rng.range(0.6, 1.4);
        let vb = db * va / da;
        let dt = (0.5 * r / va).min(0.5 * r / vb) * rng.range(0.6, 1.0);
        let line = |u: [f64; 2], back: f64, fwd: f64, th: f64| {
            vec![
                [x[0] - back * u[0], x[1] - back * u[1], th],
                [x[0] + fwd * u[0], x[1] + fwd * u[1], th],
            ]
        };
        let spec = Spec {
            dt,
            model,
            robots: vec![
                RobotSpec {
                    body: ba,
                    speed: va,
                    waypoints: line(ua, da, ea, tha),
                    headings: ha,
                },
                RobotSpec {
                    body: bb,
                    speed: vb,
                    waypoints: line(ub, db, eb, thb),
                    headings: hb,
                },
            ],
        };
        if let Ok(scen) = spec.scenario() {
            return (spec, scen);
        }
    }
}

/// Robot 0 on a straight line; robot 1 on a U-shaped polyline that crosses
/// that line twice, far apart: down at x = -a, along y = -d, up at x = +a.
/// Two separate obstacles in (s_0, s_1). Timed so the full-speed plan hits
/// the first one; starts and goals are clear of the other path.
fn double_crossing(rng: &mut Rng, model: Model) -> (Spec, Scenario) {
    use std::f64::consts::PI;
    loop {
        let (ba, ha, tha) = class_body(rng);
        let (bb, hb, thb) = class_body(rng);
        let r = ba.reach() + bb.reach();
        let a = r + rng.range(0.4, 0.9);
        let d = r + rng.range(0.3, 0.7);
        let h0 = r + rng.range(0.4, 0.9);
        let h1 = r + rng.range(0.4, 0.9);
        let l = a + r + rng.range(0.4, 0.9);
        let va = rng.range(0.6, 1.4);
        // Robot 1 reaches the line at x = -a when robot 0 does.
        let vb = h0 * va / (l - a);
        let dt = (0.5 * r / va).min(0.5 * r / vb) * rng.range(0.7, 1.0);
        let psi = rng.range(0.0, 2.0 * PI);
        let o = [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)];
        let place = |pts: &[[f64; 2]], th: f64| -> Vec<[f64; 3]> {
            pts.iter()
                .map(|p| {
                    let q = rigid(*p, psi, o);
                    [q[0], q[1], th + psi]
                })
                .collect()
        };
        let spec = Spec {
            dt,
            model,
            robots: vec![
                RobotSpec {
                    body: ba,
                    speed: va,
                    waypoints: place(&[[-l, 0.0], [l, 0.0]], tha),
                    headings: ha || psi != 0.0,
                },
                RobotSpec {
                    body: bb,
                    speed: vb,
                    waypoints: place(&[[-a, h0], [-a, -d], [a, -d], [a, h1]], thb),
                    headings: hb || psi != 0.0,
                },
            ],
        };
        if let Ok(scen) = spec.scenario() {
            return (spec, scen);
        }
    }
}

// ---------------------------------------------------------------------------
// Random properties
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(64))]

    /// 1a. DP == brute force over paracord's pairwise tables, from the start
    /// and from random other states; the stored layout and poses match the
    /// own layout and poses.
    #[test]
    fn dp_pareto_sets_equal_brute_force_over_pairwise_tables(
        seed in any::<u64>(), three in any::<bool>(), dr in any::<bool>()
    ) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, model_of(dr), 8);
        let mut rng = Rng::new(seed ^ 1);
        let r = case.run(|c| check_dp_equals_table_brute_force(c, &mut rng));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 1a, four robots (other DP monomorphisation and pair indexing), 3–4 cells each.
    #[test]
    fn dp_pareto_sets_equal_brute_force_with_four_robots(seed in any::<u64>(), dr in any::<bool>()) {
        let case = Case::random(seed, 4, model_of(dr), 4);
        let mut rng = Rng::new(seed ^ 6);
        let r = case.run(|c| check_dp_equals_table_brute_force(c, &mut rng));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 1c. The pairwise tables the DP reads are sound and complete against
    /// dense own sampling with a Lipschitz margin.
    #[test]
    fn pairwise_tables_agree_with_dense_sampling(
        seed in any::<u64>(), three in any::<bool>(), dr in any::<bool>()
    ) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, model_of(dr), 8);
        let r = case.run(|c| {
            let decided = check_pairs_against_sampling(c, 64)?;
            // The completeness side is not vacuous: some bits were certainly free.
            ensure!(decided > 0, "no bit was decided by the completeness check");
            Ok(())
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 1b. Every DP minimal vector is achievable under the own sampled
    /// geometry (DP-valid ⊆ sampled-valid, so the sampled Pareto set
    /// dominates-or-equals it), from the start and random states with entries.
    #[test]
    fn dp_pareto_vectors_are_achievable_under_sampled_geometry(
        seed in any::<u64>(), three in any::<bool>(), dr in any::<bool>()
    ) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, model_of(dr), if three { 6 } else { 8 });
        let mut rng = Rng::new(seed ^ 2);
        let r = case.run(|c| {
            let (_, compared) = check_dp_achievable_under_sampling(c, &mut rng)?;
            // The start and three random states with strategies.
            ensure!(compared == 4, "compared from {compared} states, expected 4");
            Ok(())
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 2. Every schedule from the start and from random states is a valid,
    /// collision-free walk with correct losses.
    #[test]
    fn every_returned_schedule_is_a_valid_collision_free_walk(
        seed in any::<u64>(), three in any::<bool>(), dr in any::<bool>()
    ) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, model_of(dr), 8);
        let mut rng = Rng::new(seed ^ 3);
        let mut froms = vec![0u64];
        froms.extend(states_with_entries(&case, &mut rng, 2));
        for s in froms {
            let r = case.run(|c| checked_every_stage(c, s, 64, 16));
            prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        }
    }

    /// 3. Prop. 2: weighted selection lands on a brute-force minimal vector of
    /// least weighted sum.
    #[test]
    fn weighted_selection_is_pareto_optimal_and_minimises_the_weighted_sum(
        seed in any::<u64>(), three in any::<bool>(), dr in any::<bool>()
    ) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, model_of(dr), 8);
        let mut rng = Rng::new(seed ^ 4);
        let r = case.run(|c| check_weighted_selection(c, &mut rng));
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 5. Delay-robust strategies stay collision-free whatever the robots'
    /// relative timing within a stage: every stage in which two robots both
    /// move is sampled over a 65 × 65 grid of independent instants.
    #[test]
    fn delay_robust_strategies_survive_late_robots(seed in any::<u64>(), three in any::<bool>()) {
        let robots = if three { 3 } else { 2 };
        let case = Case::random(seed, robots, Model::DelayRobust, 8);
        let mut rng = Rng::new(seed ^ 5);
        let mut froms = vec![0u64];
        froms.extend(states_with_entries(&case, &mut rng, 1));
        for s in froms {
            let r = case.run(|c| checked_every_stage(c, s, 64, 64));
            prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        }
    }

    /// The delay-robust model is stricter: every delay-robust transition is a
    /// synchronous one, so every delay-robust minimal vector is
    /// dominated-or-equal by a synchronous one.
    #[test]
    fn delay_robust_never_beats_synchronous(seed in any::<u64>(), three in any::<bool>()) {
        let robots = if three { 3 } else { 2 };
        let dr = Case::random(seed, robots, Model::DelayRobust, 8);
        let mut spec = dr.spec.clone();
        spec.model = Model::Synchronous;
        let scen = spec.scenario().expect("same geometry");
        let sync = Case::new(spec, scen);
        let r = dr.run(|dr| {
            for (p, q) in dr.built.cspace().expect("fixed paths").pairs.iter().zip(&sync.built.cspace().expect("fixed paths").pairs) {
                for (k, (a, b)) in p.bits.iter().zip(&q.bits).enumerate() {
                    ensure!(
                        a & !b == 0,
                        "pair ({}, {}) cells ({}, {}): delay-robust bits {a:04b}, synchronous {b:04b}",
                        p.i, p.j, k / p.cols, k % p.cols
                    );
                }
            }
            let (vd, vs) = (dr.view(), sync.view());
            let (ld, ls) = (dp_list(&vd, 0), dp_list(&vs, 0));
            for v in &ld {
                ensure!(ls.iter().any(|b| no_worse(b, v)), "delay-robust {v:?} beats synchronous {ls:?}");
            }
            Ok(())
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}

/// 1a and 2 with 5 to 8 robots: the DP's kernels for them (wider action
/// sets: 64 joint actions and more, two and four 64-bit words of them for 7
/// and 8 robots) against the brute force over the pairwise tables, from the
/// start and 8 random states, and every schedule from the start checked
/// against the own geometry. Few cells per robot (3 or 4; at most 4^8 joint
/// states) keep the brute force quick. Not vacuous: every robot
/// count is drawn, and many cases have a plan from the start, some more
/// than one.
#[test]
fn dp_pareto_sets_equal_brute_force_with_five_to_eight_robots() {
    // Per robot count 5..=8: cases, cases with a plan from the start, with 2 or more.
    let tally = std::cell::RefCell::new([[0usize; 3]; 4]);
    let mut runner = TestRunner::new(config(64));
    let result = runner.run(&(any::<u64>(), any::<bool>()), |(seed, dr)| {
        let robots = 5 + (seed % 4) as usize;
        let case = Case::crowd(seed, robots, model_of(dr), 2, 3);
        let mut rng = Rng::new(seed ^ 8);
        let r = case.run(|c| {
            ensure!(
                c.view().meta().robots.len() == robots,
                "built {} robots",
                c.view().meta().robots.len()
            );
            check_dp_equals_table_brute_force(c, &mut rng)?;
            checked_every_stage(c, 0, 32, 8)
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        let plans = case.view().entry_count(0).unwrap_or(0);
        let mut t = tally.borrow_mut();
        let row = &mut t[robots - 5];
        row[0] += 1;
        row[1] += (plans >= 1) as usize;
        row[2] += (plans >= 2) as usize;
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let t = tally.into_inner();
    eprintln!("5..=8 robots: [cases, with a plan, with >= 2 plans] per robot count: {t:?}");
    if std::env::var_os("PROPTEST_CASES").is_none() {
        for (k, row) in t.iter().enumerate() {
            assert!(row[0] >= 6, "only {} cases with {} robots: {t:?}", row[0], k + 5);
        }
        let (cases, plans, choices) = t
            .iter()
            .fold((0, 0, 0), |a, r| (a.0 + r[0], a.1 + r[1], a.2 + r[2]));
        assert!(
            4 * plans >= cases,
            "only {plans} of {cases} cases have a plan from the start"
        );
        assert!(
            choices >= 4,
            "only {choices} of {cases} cases have 2 or more minimal strategies"
        );
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// 4a. Prop. 3, one obstacle: two bodies whose straight paths cross once,
    /// timed to meet. The obstacle is one convex blob blocking the full-speed
    /// plan, and each robot can pass first, so the geometry forces exactly 2
    /// minimal strategies from the start (one per side, robot 0 first having
    /// L_0 = n_0) with different class signatures. From every other state no
    /// two minimal strategies share a class.
    #[test]
    fn prop3_single_crossing_has_exactly_two_classes(seed in any::<u64>(), dr in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let (spec, scen) = single_crossing(&mut rng, model_of(dr));
        let case = Case::new(spec, scen);
        let r = case.run(|c| {
            let (_, comps, _) = obstacle_components(c.built.cspace().expect("fixed paths"));
            ensure!(comps == 1, "expected one obstacle component, found {comps}");
            let view = c.view();
            let lasts = c.lasts();
            let sigs = class_signatures(c, 0)?;
            let losses = dp_list(&view, 0);
            ensure!(losses.len() == 2, "expected exactly 2 minimal strategies, got {losses:?}");
            for (sig, l) in sigs.iter().zip(&losses) {
                // Robot 0 first (never waits) <=> the obstacle lies above the path.
                ensure!(
                    (sig[0] == Some(true)) == (l[0] == lasts[0]),
                    "strategy {l:?} has signature {sig:?}"
                );
            }
            ensure!(losses == c.table_brute(&[0, 0]), "DP differs from brute force");
            for s in 0..view.states() {
                if view.entry_count(s).unwrap_or(0) > 1 {
                    class_signatures(c, s)?;
                }
            }
            Ok(())
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// 4b. Prop. 3, two obstacles: a straight path against a U-shaped one that
    /// crosses it twice far apart. Two obstacle components, so at most 2^2 = 4
    /// classes; the conflict at the first crossing forces at least 2 (robot 0
    /// never waiting and robot 1 never waiting cannot both hold). Signatures
    /// must be distinct, from the start and from every other state, and the
    /// two lexicographic minima present, each passing first at the first
    /// crossing.
    #[test]
    fn prop3_double_crossing_has_two_to_four_classes(seed in any::<u64>(), dr in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let (spec, scen) = double_crossing(&mut rng, model_of(dr));
        let case = Case::new(spec, scen);
        let r = case.run(|c| {
            let (_, comps, _) = obstacle_components(c.built.cspace().expect("fixed paths"));
            ensure!(comps == 2, "expected two obstacle components, found {comps}");
            let view = c.view();
            let lasts = c.lasts();
            let sigs = class_signatures(c, 0)?;
            let losses = dp_list(&view, 0);
            ensure!((2..=4).contains(&losses.len()), "expected 2..=4 minimal strategies, got {losses:?}");
            // The lexicographic minima: robot 0 never waits, robot 1 never waits.
            // Both would reach the first crossing (component 0) together at full
            // speed, so whoever never waits passes it first.
            ensure!(
                sigs.iter().zip(&losses).any(|(s, l)| l[0] == lasts[0] && s[0] == Some(true)),
                "no strategy where robot 0 never waits and passes first: {losses:?} {sigs:?}"
            );
            ensure!(
                sigs.iter().zip(&losses).any(|(s, l)| l[1] == lasts[1] && s[0] == Some(false)),
                "no strategy where robot 1 never waits and passes first: {losses:?} {sigs:?}"
            );
            ensure!(losses == c.table_brute(&[0, 0]), "DP differs from brute force");
            for s in 0..view.states() {
                if view.entry_count(s).unwrap_or(0) > 1 {
                    class_signatures(c, s)?;
                }
            }
            Ok(())
        });
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}

// ---------------------------------------------------------------------------
// Hand-made regressions
// ---------------------------------------------------------------------------

/// Full independent treatment of one hand-made case: DP == table brute
/// force from the start, achievable under sampling, schedules verified.
fn full_check(case: &Case) {
    let mut rng = Rng::new(7);
    case.run(|c| check_dp_equals_table_brute_force(c, &mut rng))
        .unwrap();
    case.run(|c| {
        // Hand-made cases are far from sampling's blind spots: exact agreement.
        let (equal, compared) = check_dp_achievable_under_sampling(c, &mut rng)?;
        ensure!(
            equal == compared && compared >= 1,
            "the sampled brute force equals the DP in {equal} of {compared} comparisons"
        );
        Ok(())
    })
    .unwrap();
    case.run(|c| {
        let decided = check_pairs_against_sampling(c, 64)?;
        ensure!(
            decided > 0 || c.spec.n() < 2,
            "no bit was decided by the completeness check"
        );
        Ok(())
    })
    .unwrap();
    case.run(|c| checked_every_stage(c, 0, 128, 64)).unwrap();
}

fn right_angle_crossing(model: &str) -> String {
    format!(
        r#"{{
  "name": "right-angle", "dt": 0.5, "collision_model": "{model}",
  "robots": [
    {{ "name": "a", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[-2, 0], [2, 0]] }},
    {{ "name": "b", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[0, -2], [0, 2]] }}
  ]
}}"#
    )
}

/// Two equal discs crossing at right angles at equal speeds: exactly two
/// minimal strategies, mirror images of each other, one per side.
#[test]
fn right_angle_crossing_has_two_mirror_strategies() {
    for model in ["synchronous", "delay_robust"] {
        let case = Case::from_json(&right_angle_crossing(model));
        full_check(&case);
        let view = case.view();
        let l = dp_list(&view, 0);
        assert_eq!(l.len(), 2, "{model}: {l:?}");
        assert_eq!(
            l[0],
            vec![l[1][1], l[1][0]],
            "{model}: not mirror-symmetric: {l:?}"
        );
        assert_eq!(l[0][0], 8, "{model}: robot a first should not wait: {l:?}");
        assert!(l[0][1] > 8, "{model}: {l:?}");
        let sigs = class_signatures(&case, 0).unwrap();
        assert_ne!(sigs[0], sigs[1]);
    }
}

/// Robots that never come near each other: one strategy, nobody waits.
#[test]
fn far_apart_robots_have_one_strategy() {
    let case = Case::from_json(
        r#"{
  "name": "apart", "dt": 0.5,
  "robots": [
    { "name": "a", "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0, "path": [[-2, 0], [2, 0]] },
    { "name": "b", "shape": { "polygon": { "vertices": [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]] } },
      "speed": 0.7, "path": [[-2, 3, 0], [0, 3, 1.0], [2, 4, -1.0]] }
  ]
}"#,
    );
    full_check(&case);
    let l = dp_list(&case.view(), 0);
    let lasts = case.lasts();
    assert_eq!(l, vec![lasts.clone()]);
}

/// Touching is not a collision: discs on parallel lines exactly one sum of
/// radii apart, and squares whose edges slide along each other, pass at full
/// speed in both models.
#[test]
fn touching_robots_pass_at_full_speed() {
    let square = r#"{ "polygon": { "vertices": [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]] } }"#;
    let disc = r#"{ "disc": { "radius": 0.3 } }"#;
    for shape in [disc, square] {
        for model in ["synchronous", "delay_robust"] {
            let case = Case::from_json(&format!(
                r#"{{
  "name": "touch", "dt": 0.5, "collision_model": "{model}",
  "robots": [
    {{ "name": "a", "shape": {shape}, "speed": 1.0, "path": [[-2, 0], [2, 0]] }},
    {{ "name": "b", "shape": {shape}, "speed": 1.0, "path": [[2, 0.6], [-2, 0.6]] }}
  ]
}}"#
            ));
            full_check(&case);
            assert_eq!(dp_list(&case.view(), 0), vec![vec![8, 8]], "{model} {shape}");
        }
    }
}

/// The independent checks hold paracord to its promise (docs/design.md,
/// "Collision models": a transition called free never overlaps by more than
/// 1e-7 m), not to a looser tolerance. Two discs pass each other on parallel
/// lines whose gap falls short of the sum of their radii by `d`: with d =
/// 2e-8 they touch (one plan, full speed, every check passes); with d =
/// 2e-7 they collide whenever they pass, so there is no plan, and the own
/// stage check rejects the passing stage. (paracord counts overlaps up to
/// 5e-8 as touching, `TOUCH_TOLERANCE`; 5e-8 itself already fails to
/// rounding.)
#[test]
fn independent_checks_hold_paracord_to_its_1e7_overlap_promise() {
    let json = |d: f64| {
        format!(
            r#"{{
  "name": "graze", "dt": 0.5,
  "robots": [
    {{ "name": "a", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[-2, 0], [2, 0]] }},
    {{ "name": "b", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[2, {g}], [-2, {g}]] }}
  ]
}}"#,
            g = 0.6 - d
        )
    };
    let touch = Case::from_json(&json(2e-8));
    full_check(&touch);
    assert_eq!(dp_list(&touch.view(), 0), vec![vec![8, 8]]);
    let deep = Case::from_json(&json(2e-7));
    full_check(&deep);
    assert_eq!(
        deep.view().entry_count(0).unwrap(),
        0,
        "{:?}",
        dp_list(&deep.view(), 0)
    );
    // Both reach x = 0 at the end of stage 4 (from cells 3 to 4).
    let err = deep.geo().check_stage(&[3, 3], 0b11, 64, 0).unwrap_err();
    assert!(err.contains("overlap"), "{err}");
    assert!(touch.geo().check_stage(&[3, 3], 0b11, 64, 0).is_ok());
}

/// One robot alone: one strategy, straight to the goal, even with a short last step.
#[test]
fn a_single_robot_goes_straight_to_its_goal() {
    let case = Case::from_json(
        r#"{ "name": "solo", "dt": 0.3, "robots": [
    { "name": "a", "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0, "path": [[0, 0], [1, 0], [1, 1]] } ] }"#,
    );
    full_check(&case);
    // 2 m at 0.3 m per stage: 6 full steps and a short one.
    assert_eq!(dp_list(&case.view(), 0), vec![vec![7]]);
}

/// Head-on on one line: neither can pass the other, so no plan exists from
/// the start, and the brute force agrees.
#[test]
fn head_on_swap_has_no_plan() {
    let case = Case::from_json(
        r#"{
  "name": "head-on", "dt": 0.5,
  "robots": [
    { "name": "a", "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0, "path": [[-2, 0], [2, 0]] },
    { "name": "b", "shape": { "disc": { "radius": 0.3 } }, "speed": 1.0, "path": [[2, 0], [-2, 0]] }
  ]
}"#,
    );
    assert_eq!(case.view().entry_count(0).unwrap(), 0);
    assert!(case.table_brute(&[0, 0]).is_empty());
    full_check(&case);
}

/// A convoy: b follows a along one line one metre behind, at the same speed.
/// In the synchronous model both drive at full speed; delay-robust forbids
/// stepping together (b's sweep would reach into a's), so it must lose.
#[test]
fn convoy_is_free_synchronously_but_not_delay_robust() {
    let json = |model: &str| {
        format!(
            r#"{{
  "name": "convoy", "dt": 0.5, "collision_model": "{model}",
  "robots": [
    {{ "name": "a", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[0, 0], [4, 0]] }},
    {{ "name": "b", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[-1, 0], [3, 0]] }}
  ]
}}"#
        )
    };
    let sync = Case::from_json(&json("synchronous"));
    let dr = Case::from_json(&json("delay_robust"));
    full_check(&sync);
    full_check(&dr);
    assert_eq!(dp_list(&sync.view(), 0), vec![vec![8, 8]]);
    // The lateness check has teeth: judged with independent clocks, the
    // synchronous convoy collides (b done with its step while a has not started).
    let mut late = sync.spec.clone();
    late.model = Model::DelayRobust;
    let geo = Geo::new(&late, &sync.scen);
    let err = geo.check_stage(&[0, 0], 0b11, 64, 64).unwrap_err();
    assert!(err.contains("overlap"), "{err}");
    let l = dp_list(&dr.view(), 0);
    assert!(
        !l.is_empty() && l.iter().all(|v| v != &vec![8, 8] && no_worse(&[8, 8], v)),
        "{l:?}"
    );
}

/// A long bar that turns a quarter circle while it crosses a disc's path:
/// the checks must follow the rotation, not just the reference point.
#[test]
fn rotating_bar_against_a_disc() {
    for model in ["synchronous", "delay_robust"] {
        let case = Case::from_json(&format!(
            r#"{{
  "name": "bar", "dt": 0.4, "collision_model": "{model}",
  "robots": [
    {{ "name": "bar", "shape": {{ "polygon": {{ "vertices": [[-0.8, -0.1], [0.8, -0.1], [0.8, 0.1], [-0.8, 0.1]] }} }},
      "speed": 1.0, "path": [[-2, 0.6, 0], [0, 0.6, 1.5707963], [2, 0.6, 1.5707963]] }},
    {{ "name": "disc", "shape": {{ "disc": {{ "radius": 0.25 }} }}, "speed": 1.2, "path": [[0.3, -1.5], [0.3, 2.5]] }}
  ]
}}"#
        ));
        full_check(&case);
        assert!(case.view().entry_count(0).unwrap() >= 2, "{model}");
    }
}

/// Prop. 3 with two obstacles and a specific timing: the U robot (3 m/s)
/// reaches the first crossing together with the line robot (1 m/s). If it
/// lets the line robot pass there, it gets to the second crossing while the
/// line robot is in it, so one of them waits again: (line first, line first)
/// and (line first, U first) are both minimal. If the U robot passes first
/// at the first crossing it is long gone from the second one when the line
/// robot arrives, so (U first, U first) is minimal and (U first, line first)
/// is dominated by it (the U robot would wait for nothing). Exactly 3 classes.
#[test]
fn double_crossing_with_a_fast_u_robot_has_three_classes() {
    for model in ["synchronous", "delay_robust"] {
        let case = Case::from_json(&format!(
            r#"{{
  "name": "double", "dt": 0.1, "collision_model": "{model}",
  "robots": [
    {{ "name": "line", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 1.0, "path": [[-2.5, 0], [3, 0]] }},
    {{ "name": "u", "shape": {{ "disc": {{ "radius": 0.3 }} }}, "speed": 3.0,
      "path": [[-1.5, 3], [-1.5, -1.3], [1.5, -1.3], [1.5, 1.5]] }}
  ]
}}"#
        ));
        let mut rng = Rng::new(9);
        case.run(|c| check_dp_equals_table_brute_force(c, &mut rng))
            .unwrap();
        case.run(|c| checked_every_stage(c, 0, 64, 32)).unwrap();
        let (_, comps, _) = obstacle_components(case.built.cspace().expect("fixed paths"));
        assert_eq!(comps, 2);
        let sigs = class_signatures(&case, 0).unwrap();
        let l = dp_list(&case.view(), 0);
        assert_eq!(l.len(), 3, "{model}: {l:?} {sigs:?}");
        let mut got: Vec<Vec<Option<bool>>> = sigs.clone();
        got.sort();
        let t = Some(true);
        let f = Some(false);
        assert_eq!(
            got,
            vec![vec![f, f], vec![t, f], vec![t, t]],
            "{model}: {l:?} {sigs:?}"
        );
    }
}

/// The sampled brute force and the DP agree exactly, from the start and
/// three random states of each of 16 seeded cases (2 and 3 robots, both
/// models). They could differ only where sampling misses a collision the
/// continuous checks catch; on these seeds it never does, so any difference
/// is a DP (or pairwise-table) fault: a DP that threw plans away, or
/// rejected transitions that are certainly free, shows up here.
#[test]
fn sampled_brute_force_equals_dp() {
    let mut eq = 0;
    let mut total = 0;
    for seed in 0..16u64 {
        let robots = if seed % 4 < 2 { 2 } else { 3 };
        let case = Case::random(
            seed,
            robots,
            model_of(seed % 2 == 1),
            if robots == 3 { 6 } else { 8 },
        );
        let mut rng = Rng::new(seed);
        let (e, t) = check_dp_achievable_under_sampling(&case, &mut rng)
            .map_err(|e| format!("{e}\nscenario: {}", case.spec.json()))
            .unwrap();
        assert_eq!(
            e,
            t,
            "seed {seed}: the sampled brute force differs from the DP in {} of {t} comparisons\nscenario: {}",
            t - e,
            case.spec.json()
        );
        eq += e;
        total += t;
    }
    eprintln!("sampled brute force equals DP in {eq} of {total} comparisons");
    assert_eq!(total, 16 * 4, "every case compared from 4 states");
}
