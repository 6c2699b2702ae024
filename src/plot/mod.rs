//! Pictures of what a table holds (the paper's figures): the coordination
//! space with its invalid set and the minimal strategies drawn through it
//! ([`cspace`]), timing diagrams of who moves and who waits ([`timing`]), the
//! robots to scale on their paths ([`workspace`]), and a self-contained HTML
//! page that animates a strategy or a recorded run ([`replay`]).
//!
//! Drawing code lives here and nowhere else: this module reads tables,
//! coordination spaces and geometry and never changes them. Figures are SVG
//! drawn with `plotters`; every part a reader (or a test) may want to find is
//! wrapped in a `<g class=".." data-..>` group naming what it shows, e.g.
//! `<g class="strategy" data-strategy="1" data-losses="14,10">`.
//!
//! Fixed-path tables (docs/design.md, "The model") and roadmap tables (§2.2) are drawn;
//! for roadmaps the scene keeps every robot's cell graph
//! ([`Scene::roadmaps`]) and the figures draw the roadmaps' edges instead of
//! a path, the robots' routes through them, and coordination planes over
//! the cells the chosen strategy visits ([`cspace`]). Free-motion tables are
//! roadmap tables whose cell graphs are lattices; their scenes also carry
//! the workspace, goal regions and goal sets ([`Scene::free`], [`free`]).
//! For two robots, [`cost_to_go`] colours every cell of one robot by the
//! cost of the joint state with the other held at one cell (the paper's
//! Fig. 15 in spirit). The `match`es on [`ProblemKind`] make sure a new
//! problem class is not drawn as one of these by accident.

pub mod cost_to_go;
pub mod cspace;
mod fleet;
pub mod free;
pub mod replay;
pub mod roadmap;
mod svg;
pub mod timing;
pub mod workspace;

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

use plotters::style::{HSLColor, RGBColor};

use crate::build::{self, BuildOptions, Space};
use crate::cspace::fixed_path::STATE_FREE;
use crate::model::cells::RoadmapGeometry;
use crate::model::scenario::{self, LossConvention, ScenarioError};
use crate::progress::{Progress, Silent};
use crate::solver::SolveError;
use crate::table::select::{self, WeightsError};
use crate::table::{
    self, FleetBuf, ProblemKind, TableBuf, TableFileError, TableLookupError, TableMeta, TableView,
};

pub(crate) use crate::fleet::trace::{Trace, TraceError};

/// Which figure `paracord plot` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlotKind {
    /// The coordination space: invalid set shaded, every minimal strategy from the start.
    Cspace,
    /// One row per robot, one column per stage: moving and waiting, one panel per strategy.
    Timing,
    /// The robots to scale on their paths, the chosen strategy as a fading trail.
    Workspace,
    /// Two robots: one held at a cell (`--fix`), each cell of the other coloured by its cost.
    CostToGo,
}

impl PlotKind {}

/// How the strategy a figure singles out is chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum Choice {
    /// The one minimising Σ βᵢ·Lᵢ for these weights (`--weights`, or the table's defaults).
    Weights(Vec<f64>),
    /// Entry K of M(start), as listed by `paracord solve` (`--strategy K`).
    Strategy(usize),
}

/// Why a robot's recorded body or route cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// The body.
    #[error(transparent)]
    Shape(#[from] crate::table::ShapeMetaError),
    /// The fixed path.
    #[error("path: {0}")]
    Path(String),
    /// A roadmap edge.
    #[error("roadmap {0}")]
    Edge(#[from] crate::model::cells::RoadmapGeometryError),
}

/// Why a figure or replay page could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A kind of table these drawings do not cover yet.
    #[error("{file}: {what}")]
    Unsupported {
        /// File name.
        file: String,
        /// What cannot be drawn.
        what: String,
    },
    /// The input file could not be read.
    #[error("{file}: cannot read: {error}")]
    Read {
        /// File name.
        file: String,
        /// I/O error.
        error: std::io::Error,
    },
    /// The input is a bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scenario in this file could not be solved.
    #[error("{file}: {error}")]
    Solve {
        /// File name.
        file: String,
        /// Why.
        error: SolveError,
    },
    /// The input is a bad table file.
    #[error(transparent)]
    TableFile(#[from] TableFileError),
    /// Following the table's indices failed (a corrupted table).
    #[error("{file}: {error}")]
    Lookup {
        /// File name.
        file: String,
        /// What went wrong.
        error: TableLookupError,
    },
    /// A recorded robot shape that geometry cannot use.
    #[error("{file}: robot {robot}: unusable shape: {error}")]
    Shape {
        /// File name.
        file: String,
        /// Robot name.
        robot: String,
        /// Why.
        error: BodyError,
    },
    /// `--strategy K` beyond the start state's list.
    #[error("--strategy {given}: {}", strategy_range(*.count))]
    Strategy {
        /// The index given.
        given: usize,
        /// Minimal strategies from the start.
        count: usize,
    },
    /// Unusable `--weights`.
    #[error("--weights {text}: {error}")]
    Weights {
        /// The text given.
        text: String,
        /// Why it was rejected.
        error: WeightsError,
    },
    /// `-o` names a file of another kind than the command writes.
    #[error("-o {file}: {what} writes {format}; give a file name ending in .{ext}")]
    OutputName {
        /// The file given.
        file: String,
        /// The command.
        what: &'static str,
        /// What it writes.
        format: &'static str,
        /// The extension expected.
        ext: &'static str,
    },
    /// The output could not be written.
    #[error("-o {file}: cannot write: {error}")]
    Write {
        /// File name.
        file: String,
        /// I/O error.
        error: std::io::Error,
    },
    /// There is nothing to draw.
    #[error("{scenario}: no collision-free plan takes every robot to its goal from the start, so there is no {what}")]
    NoPlan {
        /// Scenario name.
        scenario: String,
        /// What could not be drawn.
        what: &'static str,
    },
    /// A `--trace` file that cannot be replayed on this table.
    #[error("--trace {file}: {error}")]
    Trace {
        /// File name.
        file: String,
        /// What is wrong with it.
        error: TraceError,
    },
    /// A flag's value that cannot be used (`--fix`, `--scenario`, or a flag
    /// the figure asked for does not take).
    #[error("{flag}: {what}")]
    Flag {
        /// The flag and its value as given, e.g. `--fix 0=99`.
        flag: String,
        /// Why it was refused.
        what: String,
    },
    /// The plotting crate failed (a bug, not bad input).
    #[error("drawing the {what}: {error}")]
    Draw {
        /// What was being drawn.
        what: &'static str,
        /// The plotting crate's message.
        error: String,
    },
}

fn strategy_range(count: usize) -> String {
    match count {
        0 => "the start state has no minimal strategies (no collision-free plan)".to_string(),
        1 => "the start state has 1 minimal strategy (give 0)".to_string(),
        n => format!("the start state has {n} minimal strategies (give 0 to {})", n - 1),
    }
}

/// A drawing error from `plotters`, tagged with what was being drawn.
pub(crate) fn draw_err<E: fmt::Display>(what: &'static str) -> impl Fn(E) -> PlotError {
    move |e| PlotError::Draw {
        what,
        error: e.to_string(),
    }
}

/// Why a scenario or table given on the command line could not be loaded
/// (`paracord solve`, `plot` and `replay` take either).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("{file}: cannot read: {error}")]
    Read {
        /// File name.
        file: String,
        /// I/O error.
        error: std::io::Error,
    },
    /// The input is a bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scenario could not be solved.
    #[error("{file}: {error}")]
    Solve {
        /// File name.
        file: String,
        /// Why.
        error: SolveError,
    },
    /// The input is a bad table file (or the freshly built table is).
    #[error(transparent)]
    TableFile(#[from] TableFileError),
}

impl From<InputError> for PlotError {
    fn from(e: InputError) -> PlotError {
        match e {
            InputError::Read { file, error } => PlotError::Read { file, error },
            InputError::Scenario(e) => PlotError::Scenario(e),
            InputError::Solve { file, error } => PlotError::Solve { file, error },
            InputError::TableFile(e) => PlotError::TableFile(e),
        }
    }
}

/// What a file given as "scenario or table" holds, told by its first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A table file (it starts with [`table::MAGIC`]).
    Table,
    /// Anything else, to be read as a scenario.
    Scenario,
}

/// A scenario or table file, loaded as a verified table.
#[derive(Debug)]
pub struct Input {
    /// The table: read from the file, or built from the scenario.
    pub table: TableBuf,
    /// The coordination space, when the table was built here from a scenario.
    pub space: Option<Space>,
}

/// What a scenario or table file loads as: one table, or a table set (a
/// table set file, or a scenario of several groups too large for one table).
#[derive(Debug)]
pub(crate) enum Loaded {
    /// One table (an exact or a coordinated one); boxed, it holds the
    /// coordination space.
    One(Box<Input>),
    /// One table per group.
    Set(FleetBuf),
}

impl InputKind {
    /// Reads the first bytes of `input`.
    pub(crate) fn of(input: &Path) -> Result<InputKind, InputError> {
        let head = head_of(input)?;
        // A table set reads as a table: whatever reads one table names it.
        Ok(if head == table::MAGIC || head == table::SET_MAGIC {
            InputKind::Table
        } else {
            InputKind::Scenario
        })
    }

    /// Loads `input` as this kind: a table or table set as it is, a scenario
    /// built on the spot with `threads` threads for the pairwise tables
    /// (0 = all cores): one table when one table holds it, else the tables
    /// `build` writes for it (a coordinated table, or a table set).
    pub(crate) fn load(
        self,
        input: &Path,
        threads: usize,
        progress: &dyn Progress,
    ) -> Result<Loaded, InputError> {
        let invalid = |error| TableFileError::Invalid {
            file: input.display().to_string(),
            error,
        };
        match self {
            InputKind::Table if is_table_set(input)? => Ok(Loaded::Set(FleetBuf::load(input)?)),
            InputKind::Table => Ok(Loaded::One(Box::new(Input {
                table: TableBuf::load(input)?,
                space: None,
            }))),
            InputKind::Scenario => {
                let sc = scenario::load(input)?;
                let solve_err = |error| InputError::Solve {
                    file: input.display().to_string(),
                    error,
                };
                let built = match build::build(&sc, BuildOptions { threads }, progress) {
                    Ok(built) => built,
                    // Too large for one exact table: drawn from the tables
                    // `build` writes, one coordinated table for one
                    // component, a table set for several groups.
                    Err(
                        SolveError::TooManyStates { .. }
                        | SolveError::TooManyRobots { .. }
                        | SolveError::SplitsIntoGroups { .. },
                    ) => {
                        let bytes = build::groups::fleet_bytes(&sc, BuildOptions { threads }, None, progress)
                            .map_err(solve_err)?;
                        if bytes.starts_with(&table::SET_MAGIC) {
                            return Ok(Loaded::Set(FleetBuf::from_bytes(bytes).map_err(invalid)?));
                        }
                        let table = TableBuf::from_bytes(bytes).map_err(invalid)?;
                        return Ok(Loaded::One(Box::new(Input { table, space: None })));
                    }
                    Err(error) => return Err(solve_err(error)),
                };
                let table = TableBuf::from_bytes(table::to_bytes(built.parts())).map_err(invalid)?;
                Ok(Loaded::One(Box::new(Input {
                    table,
                    space: Some(built.space),
                })))
            }
        }
    }
}

/// The first 8 bytes of `input` (fewer when it is shorter).
fn head_of(input: &Path) -> Result<Vec<u8>, InputError> {
    let mut head = Vec::with_capacity(8);
    std::fs::File::open(input)
        .and_then(|f| f.take(8).read_to_end(&mut head))
        .map_err(|error| InputError::Read {
            file: input.display().to_string(),
            error,
        })?;
    Ok(head)
}

/// Whether `input` starts as a table set does.
fn is_table_set(input: &Path) -> Result<bool, InputError> {
    Ok(head_of(input)? == table::SET_MAGIC)
}

/// One minimal strategy from the start, walked out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Strategy {
    /// Loss vector, in stages.
    pub losses: Vec<u32>,
    /// Joint state (one cell per robot) at every stage boundary, start to goal.
    pub cells: Vec<Vec<u32>>,
}

impl Strategy {
    /// Stages from the start to the goal.
    pub(crate) fn stages(&self) -> usize {
        self.cells.len().saturating_sub(1)
    }

    /// Whether robot `robot` moves (changes cell) during stage `stage` (1-based).
    pub(crate) fn moves(&self, robot: usize, stage: usize) -> bool {
        self.cells[stage][robot] != self.cells[stage - 1][robot]
    }

    /// Whether stage `stage` (1-based) costs robot `robot`, whose goal cell is
    /// `goal`, one unit of loss under `loss` (docs/reference.md): with `time_away`
    /// every stage costs unless the robot begins it at its goal and stays;
    /// with `arrival` such a stage costs too when the robot leaves its goal
    /// later. The stages that cost are the robot's loss.
    pub fn costs(&self, robot: usize, stage: usize, goal: u32, loss: LossConvention) -> bool {
        let at_goal = |k: usize| self.cells[k][robot] == goal;
        let rests = at_goal(stage - 1) && at_goal(stage);
        let for_good = || (stage..self.cells.len()).all(at_goal);
        !(rests && (loss == LossConvention::TimeAway || for_good()))
    }
}

/// The 2-D invalid set of one pair of robots: cells (ci, cj) where their
/// bodies overlap (the pairwise table's [`STATE_FREE`] bit is clear). On
/// roadmaps row a and column b are the a-th and b-th cells of the robots'
/// axes ([`Scene::axes`]), not cell numbers.
#[derive(Clone, Debug)]
pub struct PairGrid {
    /// First robot.
    pub i: usize,
    /// Second robot (i < j).
    pub j: usize,
    /// Cells (roadmaps: axis cells) of robot i.
    pub rows: usize,
    /// Cells (roadmaps: axis cells) of robot j.
    pub cols: usize,
    /// `invalid[ci * cols + cj]`.
    pub invalid: Vec<bool>,
}

impl PairGrid {
    /// Whether the robots overlap at (ci, cj).
    pub fn get(&self, ci: usize, cj: usize) -> bool {
        self.invalid[ci * self.cols + cj]
    }
}

/// Everything a figure shows, read once from a table (and from the
/// coordination space too when the input was a scenario).
#[derive(Debug)]
pub struct Scene {
    /// The table's self-description (robots, shapes, paths, dt).
    pub meta: TableMeta,
    /// Each robot's cell graph, for roadmap tables (`meta.robots[i].path`
    /// is empty there).
    pub roadmaps: Option<Vec<RoadmapGeometry>>,
    /// `[x, y, theta]` of every robot's every cell.
    pub poses: Vec<Vec<[f64; 3]>>,
    /// The minimal strategies from the start, in the table's order.
    pub strategies: Vec<Strategy>,
    /// Index into `strategies` of the chosen one (none when there are none).
    pub chosen: Option<usize>,
    /// How it was chosen.
    pub choice: Choice,
    /// Where the data came from (file name), for messages.
    pub source: String,
    /// Free motion: goal sets, and the workspace and goal regions when the
    /// scenario is known ([`free`]); `None` for other tables.
    pub free: Option<free::FreeMotion>,
    space: Option<Space>,
}

impl Scene {
    /// A scene from a table view; `space` (when the table was just built
    /// from a scenario) saves recomputing the invalid sets.
    pub(crate) fn from_view(
        view: &TableView<'_>,
        space: Option<Space>,
        choice: Choice,
        source: &str,
    ) -> Result<Scene, PlotError> {
        let meta = view.meta().clone();
        let roadmaps = match meta.problem {
            ProblemKind::FixedPaths => None,
            ProblemKind::Roadmaps => match view.roadmaps() {
                Some(g) if g.len() == meta.robots.len() => Some(g.to_vec()),
                _ => {
                    return Err(PlotError::Unsupported {
                        file: source.to_string(),
                        what: "a roadmap table without one cell graph per robot".into(),
                    })
                }
            },
        };
        let lookup = |error| PlotError::Lookup {
            file: source.to_string(),
            error,
        };
        let start = view.start_state();
        let walks = select::all_from(view, start).map_err(lookup)?;
        let strategies: Vec<Strategy> = walks
            .iter()
            .map(|w| Strategy {
                losses: w.losses.clone(),
                cells: w.states.iter().map(|s| view.cells(*s)).collect(),
            })
            .collect();
        let chosen = match &choice {
            Choice::Strategy(k) => {
                if *k >= strategies.len() {
                    return Err(PlotError::Strategy {
                        given: *k,
                        count: strategies.len(),
                    });
                }
                Some(*k)
            }
            Choice::Weights(w) => select::select(view, start, w)
                .map_err(lookup)?
                .map(|e| e as usize),
        };
        let poses = meta
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| (0..r.cells).map(|c| view.pose(i, c)).collect())
            .collect();
        let free = match &roadmaps {
            Some(maps) if view.goal_sets().is_some() || free::is_lattice(maps, &meta) => {
                Some(free::FreeMotion {
                    workspace: None,
                    goal_regions: Vec::new(),
                    goal_sets: match view.goal_sets() {
                        Some(sets) => sets.to_vec(),
                        None => maps.iter().map(|g| vec![g.goal]).collect(),
                    },
                })
            }
            _ => None,
        };
        Ok(Scene {
            meta,
            roadmaps,
            poses,
            strategies,
            chosen,
            choice,
            source: source.to_string(),
            free,
            space,
        })
    }

    /// Loads a scenario (built on the spot) or a table file ([`InputKind`]),
    /// and picks the strategy `choice` names. `weights` of [`Choice::Weights`]
    /// are checked against the robot count; `None` weights mean the table's
    /// defaults.
    pub(crate) fn load(
        input: &Path,
        strategy: Option<usize>,
        weights: Option<&str>,
    ) -> Result<Scene, PlotError> {
        Scene::load_with(input, strategy, weights, None).map(|(_, scene)| scene)
    }

    /// [`Scene::load`], also returning the loaded table (none for a table
    /// set, drawn as a whole fleet: [`fleet`]); `scenario` is the
    /// free-motion scenario a table was built from (`--scenario`), whose
    /// workspace and goal regions the figures then draw (a free-motion
    /// scenario given as `input` is read for them itself).
    pub(crate) fn load_with(
        input: &Path,
        strategy: Option<usize>,
        weights: Option<&str>,
        scenario: Option<&Path>,
    ) -> Result<(Option<Input>, Scene), PlotError> {
        let file = input.display().to_string();
        let kind = InputKind::of(input)?;
        let weights_err = |text: &str| {
            let text = text.to_string();
            move |error| PlotError::Weights { text, error }
        };
        // Malformed weights are refused before a scenario is built.
        let parsed_weights = weights
            .map(|text| select::parse_weights(text).map_err(weights_err(text)))
            .transpose()?;
        let scenario_flag = |s: &Path| format!("--scenario {}", s.display());
        if let (Some(s), InputKind::Scenario) = (scenario, kind) {
            return Err(PlotError::Flag {
                flag: scenario_flag(s),
                what: format!("{file} is a scenario itself; --scenario goes with a table file"),
            });
        }
        let Input { table, space } = match kind.load(input, 0, &Silent)? {
            Loaded::One(input) => *input,
            // A table set file, or a scenario of several groups no one
            // table holds: drawn as a whole fleet.
            Loaded::Set(set) => {
                let is = match kind {
                    InputKind::Table => "is a table set".to_string(),
                    InputKind::Scenario => format!(
                        "builds as a table set of {} groups (too large for one table)",
                        set.layout().groups().len()
                    ),
                };
                return Ok((None, fleet::scene(&set, &file, &is, strategy, weights, scenario)?));
            }
        };
        let view = table.view();
        let meta = view.meta();
        let choice = match (strategy, parsed_weights, weights) {
            (Some(k), _, _) => Choice::Strategy(k),
            (None, Some(w), Some(text)) => {
                select::check_weights(&w, meta.robots.len()).map_err(weights_err(text))?;
                Choice::Weights(w)
            }
            _ => Choice::Weights(meta.weights.clone()),
        };
        let extras = match (kind, scenario) {
            (InputKind::Scenario, _) => free::read_extras(input)?,
            (InputKind::Table, None) => None,
            (InputKind::Table, Some(s)) => {
                let bad = |what: String| PlotError::Flag {
                    flag: scenario_flag(s),
                    what,
                };
                let extras = free::read_extras(s)?
                    .ok_or_else(|| bad("not a free-motion scenario (it has no workspace)".to_string()))?;
                if extras.hash != meta.scenario_hash {
                    return Err(bad(format!(
                        "{file} was built from another scenario (the table records scenario hash {:016x}, this file hashes to {:016x})",
                        meta.scenario_hash, extras.hash
                    )));
                }
                Some(extras)
            }
        };
        let mut scene = Scene::from_view(&view, space, choice, &file)?;
        if let (Some(f), Some(x)) = (scene.free.as_mut(), extras) {
            f.workspace = Some(x.workspace);
            f.goal_regions = x.goal_regions;
        }
        // The coordination space went into the scene.
        Ok((Some(Input { table, space: None }), scene))
    }

    /// Number of robots.
    pub(crate) fn robots(&self) -> usize {
        self.meta.robots.len()
    }

    /// Whether the robots are on roadmaps.
    pub(crate) fn is_roadmap(&self) -> bool {
        self.roadmaps.is_some()
    }

    /// The last cell of robot `i` (its goal on a fixed path).
    pub(crate) fn last_cell(&self, i: usize) -> u32 {
        self.meta.robots[i].cells - 1
    }

    /// The start cell of robot `i`.
    pub(crate) fn start_cell(&self, i: usize) -> u32 {
        match &self.roadmaps {
            Some(g) => g[i].start,
            None => 0,
        }
    }

    /// The goal cell of robot `i`.
    pub(crate) fn goal_cell(&self, i: usize) -> u32 {
        match &self.roadmaps {
            Some(g) => g[i].goal,
            None => self.last_cell(i),
        }
    }

    /// The axes of the coordination planes, one list of cells per robot:
    /// on fixed paths every cell in order; on roadmaps the cells robot i
    /// visits in the chosen strategy, in order of first visit (its route
    /// through its cell graph), or every cell in cell-number order when
    /// there is no strategy.
    pub fn axes(&self) -> Vec<Vec<u32>> {
        (0..self.robots())
            .map(|i| match (self.is_roadmap(), self.chosen_strategy()) {
                (true, Some(s)) => roadmap::first_visits(s, i),
                _ => (0..self.meta.robots[i].cells).collect(),
            })
            .collect()
    }

    /// The chosen strategy, if any.
    pub(crate) fn chosen_strategy(&self) -> Option<&Strategy> {
        self.chosen.map(|k| &self.strategies[k])
    }

    /// The invalid set of every pair i < j, in the order (0,1), (0,2), .., (1,2), ..,
    /// over the cells of [`Scene::axes`]: from the coordination space when
    /// there is one (fixed paths: the pairwise table's free bit; roadmaps:
    /// the motion table's bit for both robots standing still), else
    /// recomputed from the shapes and cell poses the table records (the
    /// same static check).
    pub(crate) fn pair_grids(&self) -> Result<Vec<PairGrid>, PlotError> {
        let axes = self.axes();
        let n = self.robots();
        let cells: usize = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .map(|(i, j)| axes[i].len() * axes[j].len())
            .sum();
        if cells > MAX_PLANE_CELLS {
            return Err(PlotError::Unsupported {
                file: self.source.clone(),
                what: format!(
                    "the coordination planes would hold {cells} cells (at most {MAX_PLANE_CELLS} are drawn)"
                ),
            });
        }
        match &self.space {
            Some(Space::FixedPaths(cs)) => {
                return Ok(cs
                    .pairs
                    .iter()
                    .map(|p| PairGrid {
                        i: p.i,
                        j: p.j,
                        rows: cs.robots[p.i].len(),
                        cols: p.cols,
                        invalid: p.bits.iter().map(|b| b & STATE_FREE == 0).collect(),
                    })
                    .collect())
            }
            Some(Space::Roadmaps(rs)) => {
                return Ok(rs
                    .pairs
                    .iter()
                    .map(|p| {
                        let (ai, aj) = (&axes[p.i], &axes[p.j]);
                        PairGrid {
                            i: p.i,
                            j: p.j,
                            rows: ai.len(),
                            cols: aj.len(),
                            invalid: ai
                                .iter()
                                .flat_map(|&ci| aj.iter().map(move |&cj| !p.ok(ci as usize, cj as usize)))
                                .collect(),
                        }
                    })
                    .collect())
            }
            None => {}
        }
        let shapes = self
            .meta
            .robots
            .iter()
            .map(|r| {
                r.shape.shape().map_err(|error| PlotError::Shape {
                    file: self.source.clone(),
                    robot: r.name.clone(),
                    error: error.into(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let pose = |i: usize, c: u32| {
            let [x, y, theta] = self.poses[i][c as usize];
            crate::model::geometry::Pose { x, y, theta }
        };
        let mut grids = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (rows, cols) = (axes[i].len(), axes[j].len());
                let mut invalid = Vec::with_capacity(rows * cols);
                for &ci in &axes[i] {
                    let pi = pose(i, ci);
                    for &cj in &axes[j] {
                        invalid.push(!crate::model::geometry::static_clear(
                            &shapes[i],
                            &pi,
                            &shapes[j],
                            &pose(j, cj),
                        ));
                    }
                }
                grids.push(PairGrid {
                    i,
                    j,
                    rows,
                    cols,
                    invalid,
                });
            }
        }
        Ok(grids)
    }

    /// One line saying which strategy is chosen and why, for captions.
    pub(crate) fn choice_text(&self) -> String {
        match (self.chosen, &self.choice) {
            (None, _) => "no minimal strategy from the start".to_string(),
            (Some(k), Choice::Strategy(_)) => {
                format!(
                    "strategy {k} (--strategy), losses {:?}",
                    self.strategies[k].losses
                )
            }
            (Some(k), Choice::Weights(w)) => format!(
                "strategy {k}, losses {:?}, chosen by weights {}",
                self.strategies[k].losses,
                list(w)
            ),
        }
    }
}

/// At most this many cells, summed over the pairs, go into the coordination
/// planes (a roadmap table without a plan has every cell on its axes).
pub(crate) const MAX_PLANE_CELLS: usize = 50_000_000;

/// The data of a figure's outermost group: what it is and of what.
pub(crate) fn figure_data(scene: &Scene, kind: &str) -> Vec<(&'static str, String)> {
    vec![
        ("kind", kind.to_string()),
        ("scenario", scene.meta.scenario.clone()),
        ("problem", problem_name(scene).to_string()),
        ("robots", scene.robots().to_string()),
        ("strategies", scene.strategies.len().to_string()),
        ("chosen", scene.chosen.map(|k| k.to_string()).unwrap_or_default()),
    ]
}

/// `fixed-paths`, `roadmaps` or (a roadmap table of lattices) `free-motion`.
pub(crate) fn problem_name(scene: &Scene) -> &'static str {
    match (scene.meta.problem, &scene.free) {
        (ProblemKind::FixedPaths, _) => "fixed-paths",
        (ProblemKind::Roadmaps, None) => "roadmaps",
        (ProblemKind::Roadmaps, Some(_)) => "free-motion",
    }
}

/// "on fixed paths", "on roadmaps" or "in free motion", for descriptions.
fn on_what(scene: &Scene) -> &'static str {
    match (scene.meta.problem, &scene.free) {
        (ProblemKind::FixedPaths, _) => "on fixed paths",
        (ProblemKind::Roadmaps, None) => "on roadmaps",
        (ProblemKind::Roadmaps, Some(_)) => "in free motion",
    }
}

/// `[1, 2.5, 1]` without trailing `.0`s.
pub(crate) fn list<T: fmt::Display>(xs: &[T]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| x.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// The colour of minimal strategy `k` (distinct for every k: ten
/// well-separated hues, then golden-angle steps around the colour wheel).
pub(crate) fn strategy_colour(k: usize) -> RGBColor {
    const TAB10: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(127, 127, 127),
    ];
    if k < TAB10.len() {
        return TAB10[k];
    }
    let hue = ((k as f64) * 0.618_033_988_75).fract();
    hsl_to_rgb(HSLColor(hue, 0.7, 0.4))
}

/// The colour of robot `i` in workspace, timing and replay pictures.
pub(crate) fn robot_colour(i: usize) -> RGBColor {
    const ROBOTS: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(86, 180, 233),
        RGBColor(230, 159, 0),
        RGBColor(120, 94, 240),
        RGBColor(100, 100, 100),
    ];
    ROBOTS[i % ROBOTS.len()]
}

fn hsl_to_rgb(c: HSLColor) -> RGBColor {
    use plotters::style::Color;
    let (r, g, b) = c.rgb();
    RGBColor(r, g, b)
}

/// `#RRGGBB` of a colour, as the SVG backend writes it.
pub(crate) fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// What a plot or replay command wrote.
#[derive(Clone, Debug)]
pub(crate) struct Written {
    /// The output file.
    pub file: PathBuf,
    /// Its size in bytes.
    pub bytes: u64,
    /// What it shows, in one line.
    pub description: String,
}

impl fmt::Display for Written {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} ({} bytes)",
            self.file.display(),
            self.description,
            self.bytes
        )
    }
}

fn check_output(
    output: &Path,
    what: &'static str,
    format: &'static str,
    exts: &[&'static str],
) -> Result<(), PlotError> {
    let ok = output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)));
    if ok {
        Ok(())
    } else {
        Err(PlotError::OutputName {
            file: output.display().to_string(),
            what,
            format,
            ext: exts[0],
        })
    }
}

fn write_output(output: &Path, text: &str) -> Result<u64, PlotError> {
    std::fs::write(output, text).map_err(|error| PlotError::Write {
        file: output.display().to_string(),
        error,
    })?;
    Ok(text.len() as u64)
}

/// Draws figure `kind` of a scene as an SVG document. The cost-to-go
/// figure reads the table as well, so it is drawn by `paracord plot` only.
pub fn svg(scene: &Scene, kind: PlotKind) -> Result<String, PlotError> {
    match kind {
        PlotKind::Cspace => cspace::svg(scene),
        PlotKind::Timing => timing::svg(scene),
        PlotKind::Workspace => workspace::svg(scene),
        PlotKind::CostToGo => Err(PlotError::Unsupported {
            file: scene.source.clone(),
            what: "the cost-to-go figure reads the table; draw it with `paracord plot --kind cost-to-go`"
                .into(),
        }),
    }
}

/// What `paracord plot` is asked for, beside its input and output.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlotRequest<'a> {
    /// Which figure.
    pub kind: PlotKind,
    /// `--strategy K`.
    pub strategy: Option<usize>,
    /// `--weights BETAS`.
    pub weights: Option<&'a str>,
    /// `--fix ROBOT=CELL` (cost-to-go only).
    pub fix: Option<&'a str>,
    /// `--scenario FILE`: the free-motion scenario a table input was built from.
    pub scenario: Option<&'a Path>,
}

/// `paracord plot INPUT --kind K [--strategy K] [--weights ..] [--fix R=C]
/// [--scenario FILE] -o FILE.svg`: loads a scenario or table, draws the
/// figure and writes it.
pub(crate) fn plot_command(input: &Path, req: PlotRequest<'_>, output: &Path) -> Result<Written, PlotError> {
    let kind = req.kind;
    check_output(output, "plot", "SVG", &["svg"])?;
    match (kind, req.fix, req.strategy) {
        (PlotKind::CostToGo, _, Some(k)) => {
            return Err(PlotError::Flag {
                flag: format!("--strategy {k}"),
                what: "the cost-to-go figure colours every cell by the strategy the weights select there; give --weights instead".into(),
            })
        }
        (PlotKind::CostToGo, _, None) | (_, None, _) => {}
        (_, Some(fix), _) => {
            return Err(PlotError::Flag {
                flag: format!("--fix {fix}"),
                what: "only --kind cost-to-go holds a robot at a cell".into(),
            })
        }
    }
    let (loaded, scene) = Scene::load_with(input, req.strategy, req.weights, req.scenario)?;
    let (text, what) = match kind {
        PlotKind::CostToGo => {
            let Some(loaded) = loaded else {
                return Err(PlotError::Unsupported {
                    file: scene.source.clone(),
                    what: "a table set: the cost-to-go figure is of two robots of one table; build those robots alone".into(),
                });
            };
            cost_to_go::check_robots(&scene)?;
            let fix = cost_to_go::parse_fix(req.fix, &scene)?;
            let costs = cost_to_go::compute(&loaded.table.view(), &scene, fix)?;
            let meta = &scene.meta;
            let what = format!(
                "cost-to-go of {}'s {} cells with {} held at cell {}, weights {}",
                meta.robots[costs.robot].name,
                costs.cells.len(),
                meta.robots[fix.robot].name,
                fix.cell,
                list(&costs.weights)
            );
            (cost_to_go::svg(&scene, &costs)?, what)
        }
        _ => (svg(&scene, kind)?, String::new()),
    };
    let bytes = write_output(output, &text)?;
    let what = match kind {
        PlotKind::Cspace => match (scene.robots(), scene.is_roadmap()) {
            (0 | 1, _) => "coordination space (one robot: no pairs to draw)".to_string(),
            (2, false) => "coordination square".to_string(),
            (3, false) => "coordination cube with the pairwise cylinders".to_string(),
            (n, false) => format!("{} pairwise coordination planes", n * (n - 1) / 2),
            (n, true) => format!(
                "{} pairwise coordination planes over the cells {}",
                n * (n - 1) / 2,
                match scene.chosen {
                    Some(_) => "the chosen strategy visits",
                    None => "of the robots' cell graphs (no plan)",
                }
            ),
        },
        PlotKind::Timing => format!("timing diagram, {} panels", scene.strategies.len()),
        PlotKind::Workspace => match &scene.free {
            Some(f) if !f.has_scenario() => {
                "workspace with the chosen strategy's trail (from the table alone: no bounds, obstacles or goal regions; give --scenario FILE to draw them)".to_string()
            }
            _ => "workspace with the chosen strategy's trail".to_string(),
        },
        PlotKind::CostToGo => {
            return Ok(Written {
                file: output.to_path_buf(),
                bytes,
                description: format!(
                    "{what} of {} ({} robots {})",
                    scene.meta.scenario,
                    scene.robots(),
                    on_what(&scene)
                ),
            })
        }
    };
    Ok(Written {
        file: output.to_path_buf(),
        bytes,
        description: format!(
            "{what} of {} ({} robots {}), {} minimal strategies from the start; {}",
            scene.meta.scenario,
            scene.robots(),
            on_what(&scene),
            scene.strategies.len(),
            scene.choice_text()
        ),
    })
}

/// `paracord replay INPUT [--trace RUN] -o FILE.html`: writes a self-contained
/// page animating the strategy the table's default weights select, or the
/// recorded run in `trace` (format: [`Trace`]).
pub(crate) fn replay_command(
    input: &Path,
    trace: Option<&Path>,
    output: &Path,
) -> Result<Written, PlotError> {
    check_output(output, "replay", "an HTML page", &["html", "htm"])?;
    let scene = Scene::load(input, None, None)?;
    let (trace, what) = match trace {
        Some(file) => {
            let label = file.display().to_string();
            let t = Trace::load(file, &scene.meta).map_err(|error| PlotError::Trace {
                file: label.clone(),
                error,
            })?;
            let what = format!("recorded run {label} ({} stages)", t.stages.len());
            (t, what)
        }
        None => {
            let k = scene.chosen.ok_or_else(|| PlotError::NoPlan {
                scenario: scene.meta.scenario.clone(),
                what: "strategy to replay",
            })?;
            (
                replay::trace_of_strategy(&scene, k)?,
                format!(
                    "{} ({} stages)",
                    scene.choice_text(),
                    scene.strategies[k].stages()
                ),
            )
        }
    };
    let html = replay::html(&scene, &trace, &what)?;
    let bytes = write_output(output, &html)?;
    Ok(Written {
        file: output.to_path_buf(),
        bytes,
        description: format!(
            "replay of {} ({} robots {}): {what}",
            scene.meta.scenario,
            scene.robots(),
            on_what(&scene)
        ),
    })
}
