//! Seeded synthetic scenarios for benchmarks and property tests: robots on
//! straight paths that all cross a common centre, like the spokes of a star
//! ([`crossing_star`], [`rotating_star`]); and fleets of any size on the
//! aisles of a warehouse ([`warehouse`], for the scale benchmark).
//!
//! Every generator promises:
//!
//! - the same arguments give the same [`ScenarioFile`], bit for bit, on every
//!   machine (a self-contained splitmix64 generator, no global state);
//! - every robot has exactly `cells_per_robot` steps, so the coordination space
//!   has `(cells_per_robot + 1)^robots` joint states;
//! - the robots really interact: every pair of paths crosses near the centre
//!   and the bodies are large enough that each pairwise table has obstacles;
//! - starts and goals are clear of each other, so the file validates for 1 to
//!   [`MAX_ROBOTS`](crate::model::scenario::MAX_ROBOTS) robots whenever the joint
//!   states fit in [`MAX_STATES`](crate::model::scenario::MAX_STATES).
//!
//! The geometry is fixed in metres (paths about [`PATH_LENGTH`] long, bodies
//! about a metre across) and `dt` shrinks as `cells_per_robot` grows, so a
//! finer discretisation of the same scene is what a larger size measures.
//!
//! ```
//! use paracord::cspace::fixed_path::{self as cspace, STATE_FREE};
//! use paracord::progress::Silent;
//! use paracord::model::scenario::CollisionModel;
//! use paracord::model::synthetic;
//!
//! let file = synthetic::crossing_star(3, 40, 7, CollisionModel::Synchronous);
//! let scenario = synthetic::validated(&file)?;
//! let cs = cspace::build(&scenario, 1, &Silent).expect("fixed paths");
//! assert_eq!(cs.states(), 41 * 41 * 41);
//! assert!(cs.robots.iter().all(|r| r.last == 40));
//! // Every pair has cell pairs where the robots overlap.
//! assert!(cs.pairs.iter().all(|p| p.bits.iter().any(|b| b & STATE_FREE == 0)));
//! # Ok::<(), paracord::model::scenario::ScenarioError>(())
//! ```

use std::f64::consts::{FRAC_PI_2, PI};

use crate::model::scenario::{
    self, CollisionModel, DiscFile, PolygonFile, RobotFile, Scenario, ScenarioError, ScenarioFile, ShapeFile,
};

/// Nominal path length in metres; each robot's path is this long scaled by
/// its speed relative to [`NOMINAL_SPEED`].
pub const PATH_LENGTH: f64 = 10.0;

/// Nominal speed in metres per second; robots' speeds vary by ±10 % around it.
pub const NOMINAL_SPEED: f64 = 1.0;

/// Nominal disc radius in metres (varies by ±10 % per robot).
const DISC_RADIUS: f64 = 0.5;
/// Half-length and half-width of the nominal rectangle of [`rotating_star`].
const BAR_HALF: [f64; 2] = [0.5, 0.2];
/// Paths are shortened by this fraction of a step so that rounding can never
/// add a cell: `ceil(length / (speed * dt))` is exactly the cell count asked for.
const SHORTEN: f64 = 1e-6;

/// `robots` discs on straight paths through the centre at evenly spread
/// angles, each angle, offset from the centre, speed and radius perturbed by
/// `seed`; every robot has exactly `cells_per_robot` steps (at least 1).
pub fn crossing_star(robots: usize, cells_per_robot: u32, seed: u64, model: CollisionModel) -> ScenarioFile {
    star(robots, cells_per_robot, seed, model, Body::Disc)
}

/// Like [`crossing_star`], but the robots are rectangles (1 m × 0.4 m,
/// scaled ±10 %) that turn a quarter turn along their path, so every stage
/// motion rotates and the pairwise tables need the rotating-body checks.
pub fn rotating_star(robots: usize, cells_per_robot: u32, seed: u64, model: CollisionModel) -> ScenarioFile {
    star(robots, cells_per_robot, seed, model, Body::RotatingBar)
}

/// Validates a generated file into a [`Scenario`], labelled by its name.
///
/// Fails only when the coordination space is too large
/// ([`MAX_STATES`](crate::model::scenario::MAX_STATES)) or there are no robots or too
/// many ([`MAX_ROBOTS`](crate::model::scenario::MAX_ROBOTS)).
pub fn validated(file: &ScenarioFile) -> Result<Scenario, ScenarioError> {
    scenario::validate(&file.name, file)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Body {
    Disc,
    RotatingBar,
}

fn star(robots: usize, cells_per_robot: u32, seed: u64, model: CollisionModel, body: Body) -> ScenarioFile {
    let cells = cells_per_robot.max(1);
    let dt = PATH_LENGTH / (cells as f64 * NOMINAL_SPEED);
    let mut rng = SplitMix64::new(seed);
    let spacing = PI / robots.max(1) as f64;
    let robots_out = (0..robots)
        .map(|k| {
            // Draw order is part of the promise that a seed names one scenario.
            let angle = k as f64 * spacing + 0.2 * spacing * rng.centred();
            let size = 1.0 + 0.2 * rng.centred();
            let offset = 0.5 * DISC_RADIUS * rng.centred();
            let speed = NOMINAL_SPEED * (1.0 + 0.2 * rng.centred());
            let length = cells as f64 * speed * dt * (1.0 - SHORTEN);
            let (dir_x, dir_y) = (angle.cos(), angle.sin());
            // The line runs through the point `offset` metres off the centre, across the path.
            let (mid_x, mid_y) = (-dir_y * offset, dir_x * offset);
            let half = 0.5 * length;
            let start = [mid_x - dir_x * half, mid_y - dir_y * half];
            let goal = [mid_x + dir_x * half, mid_y + dir_y * half];
            let (shape, path) = match body {
                Body::Disc => (
                    ShapeFile::Disc(DiscFile {
                        radius: DISC_RADIUS * size,
                    }),
                    vec![start.to_vec(), goal.to_vec()],
                ),
                Body::RotatingBar => {
                    let (a, b) = (BAR_HALF[0] * size, BAR_HALF[1] * size);
                    (
                        ShapeFile::Polygon(PolygonFile {
                            vertices: vec![[-a, -b], [a, -b], [a, b], [-a, b]],
                        }),
                        vec![
                            vec![start[0], start[1], angle],
                            vec![goal[0], goal[1], angle + FRAC_PI_2],
                        ],
                    )
                }
            };
            RobotFile {
                name: format!("r{k}"),
                shape,
                speed,
                path: Some(path),
                roadmap: None,
                start: None,
                goal: None,
            }
        })
        .collect();
    let kind = match body {
        Body::Disc => "crossing-star",
        Body::RotatingBar => "rotating-star",
    };
    fixed_paths(
        format!("{kind}-{robots}x{cells}-seed{seed}"),
        dt,
        model,
        robots_out,
    )
}

/// Spacing of a [`warehouse`]'s aisles and cross aisles, metres.
pub const AISLE_SPACING: f64 = 2.0;

/// A warehouse of `robots` discs (radius 0.3 m, 1 m/s, dt 0.5 s) on fixed
/// paths along a grid of K = ⌈robots / 2⌉ aisles (running east, y = 2a m)
/// and K cross aisles (running north, x = 2c m). Robot `e{a}` enters aisle a
/// from the west, runs east to cross aisle K−1−a and north out of the grid;
/// robot `n{c}` enters cross aisle c from the south, runs north to aisle
/// K−1−c and east out of the grid (robots alternate e0, n0, e1, n1, …).
/// Every motion runs east or north, so no two robots ever meet head-on; the
/// paths meet only where they cross (e{a} crosses every cross aisle west of
/// its turn that an n-robot still runs along, and n{c} every aisle below
/// its turn), so the robots form one component of interacting robots. No
/// robot's start or goal lies on another robot's path. Deterministic: no seed.
pub fn warehouse(robots: usize) -> ScenarioFile {
    let k = robots.div_ceil(2).max(1);
    let s = AISLE_SPACING;
    let far = s * (k - 1) as f64 + 2.0;
    let robots_out = (0..robots)
        .map(|i| {
            let lane = i / 2;
            let turn = (k - 1 - lane) as f64 * s;
            let at = lane as f64 * s;
            let (name, path) = if i % 2 == 0 {
                (
                    format!("e{lane}"),
                    vec![vec![-2.0, at], vec![turn, at], vec![turn, far]],
                )
            } else {
                (
                    format!("n{lane}"),
                    vec![vec![at, -2.0], vec![at, turn], vec![far, turn]],
                )
            };
            disc(name, path)
        })
        .collect();
    fixed_paths(
        format!("warehouse-{robots}"),
        0.5,
        CollisionModel::Synchronous,
        robots_out,
    )
}

/// `2k` discs (r 0.3, 1 m/s, dt 0.5) on a grid of straight lanes 2 m
/// apart: k run east (`h0`..) and k north (`v0`..), each 2 m past the grid
/// at both ends, so every east lane crosses every north lane and the robots
/// form one component; starts and goals lie clear of the other lanes. With
/// k = 6 it is `tests/data/groups/crossing-grid.json`.
pub fn crossing_grid(k: usize) -> ScenarioFile {
    let far = 2.0 * k.saturating_sub(1) as f64 + 2.0;
    let lane = disc;
    let robots = (0..k)
        .map(|i| {
            lane(
                format!("h{i}"),
                vec![vec![-2.0, 2.0 * i as f64], vec![far, 2.0 * i as f64]],
            )
        })
        .chain((0..k).map(|i| {
            lane(
                format!("v{i}"),
                vec![vec![2.0 * i as f64, -2.0], vec![2.0 * i as f64, far]],
            )
        }))
        .collect();
    fixed_paths("crossing-grid".into(), 0.5, CollisionModel::Synchronous, robots)
}

/// A disc robot (r 0.3, 1 m/s) on the polyline `path`.
fn disc(name: String, path: Vec<Vec<f64>>) -> RobotFile {
    RobotFile {
        name,
        shape: ShapeFile::Disc(DiscFile { radius: 0.3 }),
        speed: 1.0,
        path: Some(path),
        roadmap: None,
        start: None,
        goal: None,
    }
}

/// A fixed-path scenario file of `robots`, every optional field left out.
fn fixed_paths(name: String, dt: f64, model: CollisionModel, robots: Vec<RobotFile>) -> ScenarioFile {
    ScenarioFile {
        name,
        dt,
        collision_model: model,
        robots,
        weights: None,
        roadmaps: None,
        loss: None,
        workspace: None,
        lattice: None,
        objective: None,
    }
}

/// Steele, Lea and Flood's splitmix64: tiny, fast, and good enough to perturb
/// geometry and draw benchmark inputs reproducibly (the same sequence for a
/// seed on every run and machine). The benchmarks' `Rng` is this type.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-0.5, 0.5).
    pub(crate) fn centred(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64) - 0.5
    }

    /// Uniform in `0..n` (`n > 0`), by the high half of a 128-bit product.
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::{warehouse, SplitMix64};

    /// `scenarios/scale/warehouse-sixteen.json` is `warehouse(16)` as written by
    /// serde (regenerate: `PARACORD_BLESS=1 cargo test --lib bundled_warehouse`).
    #[test]
    fn the_bundled_warehouse_is_the_generators_sixteen_robots() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scale/warehouse-sixteen.json");
        let mut text = serde_json::to_string_pretty(&warehouse(16)).expect("serialises");
        text.push('\n');
        if std::env::var_os("PARACORD_BLESS").is_some() {
            std::fs::write(&path, &text).expect("writes");
        }
        let bundled = std::fs::read_to_string(&path).expect("bundled scenario");
        assert!(
            bundled == text,
            "{} differs from warehouse(16); regenerate it with PARACORD_BLESS=1 cargo test --lib bundled_warehouse",
            path.display()
        );
        // It validates, and its robots all meet (one component).
        let scenario = super::validated(&warehouse(16)).expect("valid");
        assert_eq!(scenario.robots.len(), 16);
    }

    #[test]
    fn the_crossing_grid_of_six_is_the_test_fixtures_twelve_robots() {
        let text = include_str!("../../tests/data/groups/crossing-grid.json");
        let fixture = crate::model::scenario::parse("crossing-grid.json", text).expect("fixture");
        let made = super::validated(&super::crossing_grid(6)).expect("valid");
        assert_eq!(format!("{:?}", made.robots), format!("{:?}", fixture.robots));
        assert_eq!(
            (made.dt, made.collision_model),
            (fixture.dt, fixture.collision_model)
        );
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence_for_seed_zero() {
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn centred_draws_stay_in_half_open_unit_interval() {
        let mut rng = SplitMix64::new(42);
        assert!((0..10_000)
            .map(|_| rng.centred())
            .all(|u| (-0.5..0.5).contains(&u)));
    }

    #[test]
    fn below_stays_below_its_bound_and_takes_the_high_half() {
        let mut rng = SplitMix64::new(0);
        // The reference's first draw, 0xE220_A839_7B1D_CDAF, scaled into 0..1000.
        assert_eq!(rng.below(1000), ((0xE220_A839_7B1D_CDAFu128 * 1000) >> 64) as u64);
        assert!((0..10_000).all(|_| rng.below(7) < 7));
    }
}
