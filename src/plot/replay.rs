//! The replay page: an animation of a [`Trace`] (its file format is in [`crate::fleet::trace`]).
//!
//! [`html`] writes one self-contained HTML page (inline CSS, JavaScript and
//! SVG; no network access) that animates the robots of a [`Trace`]: play and
//! pause, a stage slider, playback speed, and the robots held during the
//! current stage outlined in red. A trace comes either from a strategy of the
//! table ([`trace_of_strategy`]: the robots move along their paths, or
//! along their roadmaps' edges, at their speeds, one stage per `dt`) or from
//! a recorded run of the executive ([`Trace::from_recording`], written by
//! `paracord demo --trace RUN`). On roadmap tables the page draws every
//! roadmap's edges and nodes (each distinct roadmap once) instead of a path.
//! In free motion it draws the lattices faint (by the rule of
//! [`super::free`]), the goal sets, and, when the scenario is known, the
//! bounds (`id="bounds"`), the obstacles (`class="obstacle"`) and the goal
//! regions (`class="goal-region"`).
//!
//! # The page
//!
//! `#stage=K` in the address sets the slider to stage K on load (and on
//! change): the robots are drawn where they were when stage K ended (K = 0:
//! the start). The page marks `<body data-ready="1">` when it has drawn, and
//! writes any script error into `<pre id="errors">`. Robot i's body is the
//! element `id="robot-i"`, placed by its `transform` attribute in metres.

use serde_json::json;

use super::{free, hex, roadmap, robot_colour, PlotError, Scene};
use crate::fleet::trace::{Decision, Trace, TracePose, TraceRobot, TraceStage, TRACE_FORMAT, TRACE_VERSION};
use crate::model::free::GoalRegion;
use crate::model::geometry;
use crate::table::ShapeMeta;

/// Poses sampled per stage of a moving robot in [`trace_of_strategy`].
pub const SAMPLES_PER_STAGE: usize = 8;

/// The trace of strategy `k` of a scene executed exactly: stage s spans
/// [(s−1)·dt, s·dt]; a robot that advances moves along its path at its
/// speed ([`SAMPLES_PER_STAGE`] poses per stage), one that halts stays.
pub fn trace_of_strategy(scene: &Scene, k: usize) -> Result<Trace, PlotError> {
    let meta = &scene.meta;
    let s = &scene.strategies[k];
    let dt = meta.dt;
    let mut robots = Vec::new();
    let shape_err = |r: &crate::table::RobotMeta, error: super::BodyError| PlotError::Shape {
        file: scene.source.clone(),
        robot: r.name.clone(),
        error,
    };
    for (i, r) in meta.robots.iter().enumerate() {
        let per_stage = r.speed * dt;
        let pose = |t: f64, p: [f64; 3]| TracePose {
            t,
            x: p[0],
            y: p[1],
            theta: p[2],
        };
        let mut poses = vec![pose(0.0, scene.poses[i][s.cells[0][i] as usize])];
        // Where robot i is a fraction u of the way through stage st.
        let along: Box<dyn Fn(usize, f64) -> [f64; 3]> = match &scene.roadmaps {
            None => {
                let waypoints: Vec<Vec<f64>> = r.path.iter().map(|p| p.to_vec()).collect();
                let path = geometry::Path::from_waypoints(&waypoints)
                    .map_err(|(_, error)| shape_err(r, super::BodyError::Path(error)))?;
                let (last, length) = (r.cells - 1, path.length());
                let arc = move |c: u32| crate::model::cells::cell_arc(c, last, length, per_stage);
                Box::new(move |st: usize, u: f64| {
                    let (a0, a1) = (arc(s.cells[st - 1][i]), arc(s.cells[st][i]));
                    path.pose_at(a0 + (u * per_stage).min(a1 - a0)).to_array()
                })
            }
            Some(maps) => {
                let g = &maps[i];
                let paths = roadmap::edge_paths(g).map_err(|error| shape_err(r, error.into()))?;
                Box::new(move |st: usize, u: f64| {
                    let (c0, c1) = (s.cells[st - 1][i], s.cells[st][i]);
                    match roadmap::step(g, c0, c1) {
                        Some(step) => roadmap::pose_along(&paths, step, u * per_stage),
                        // Not neighbours (a corrupted table): jump at the stage's end.
                        None => scene.poses[i][c0 as usize],
                    }
                })
            }
        };
        for st in 1..=s.stages() {
            let (c0, c1) = (s.cells[st - 1][i], s.cells[st][i]);
            let t0 = (st - 1) as f64 * dt;
            if c0 != c1 {
                for m in 1..SAMPLES_PER_STAGE {
                    let u = m as f64 / SAMPLES_PER_STAGE as f64;
                    poses.push(pose(t0 + u * dt, along(st, u)));
                }
            }
            poses.push(pose(st as f64 * dt, scene.poses[i][c1 as usize]));
        }
        robots.push(TraceRobot {
            name: r.name.clone(),
            poses,
        });
    }
    let stages = (1..=s.stages())
        .map(|st| {
            let decisions: Vec<Decision> = (0..meta.robots.len())
                .map(|i| {
                    if s.moves(i, st) {
                        Decision::Move
                    } else {
                        Decision::Halt
                    }
                })
                .collect();
            let held = (0..meta.robots.len())
                .filter(|&i| !s.moves(i, st) && s.cells[st - 1][i] != scene.goal_cell(i))
                .map(|i| meta.robots[i].name.clone())
                .collect();
            TraceStage {
                stage: st as u64,
                t_start: (st - 1) as f64 * dt,
                t_end: st as f64 * dt,
                decisions,
                held,
            }
        })
        .collect();
    Ok(Trace {
        format: TRACE_FORMAT.to_string(),
        version: TRACE_VERSION,
        scenario: meta.scenario.clone(),
        scenario_hash: Some(format!("{:016x}", meta.scenario_hash)),
        dt,
        robots,
        stages,
    })
}

fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The self-contained replay page of `trace` on the robots of `scene`;
/// `what` says what is replayed (shown under the title).
pub fn html(scene: &Scene, trace: &Trace, what: &str) -> Result<String, PlotError> {
    let robots: Vec<serde_json::Value> = scene
        .meta
        .robots
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let shape = match &r.shape {
                ShapeMeta::Disc(radius) => json!({ "disc": radius }),
                ShapeMeta::Polygon(v) => json!({ "polygon": v }),
            };
            json!({
                "name": r.name,
                "colour": hex(robot_colour(i)),
                "shape": shape,
                "path": r.path.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>(),
                "start": scene.poses[i][scene.start_cell(i) as usize],
                "goal": scene.poses[i][scene.goal_cell(i) as usize],
            })
        })
        .collect();
    let maps = scene.roadmaps.as_deref().unwrap_or(&[]);
    let lattice = scene.free.is_some();
    let roadmaps: Vec<serde_json::Value> = roadmap::shared(maps)
        .into_iter()
        .map(|fleet| {
            let g = &maps[fleet[0]];
            let colour = match fleet.as_slice() {
                [only] => hex(robot_colour(*only)),
                _ => "#787878".to_string(),
            };
            // A lattice as the workspace figure draws it (super::free's rule).
            let points = !lattice || g.nodes.len() <= free::MAX_DRAWN_POINTS;
            let steps = points && (!lattice || g.edges.len() <= free::MAX_DRAWN_STEPS);
            json!({
                "robots": fleet,
                "colour": colour,
                "lattice": lattice,
                "edges": g.edges.iter().filter(|_| steps)
                    .map(|e| e.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>())
                    .collect::<Vec<_>>(),
                "nodes": g.nodes.iter().zip(&g.node_at).filter(|_| points)
                    .map(|(n, at)| json!({ "name": n, "at": at }))
                    .collect::<Vec<_>>(),
            })
        })
        .collect();
    // Free motion: the workspace and goal regions (when the scenario is
    // known) and the goal sets.
    let free_motion = scene.free.as_ref().map(|f| {
        let regions: Vec<serde_json::Value> = f
            .goal_regions
            .iter()
            .map(|g| match g {
                GoalRegion::Disc { center, radius } => json!({ "disc": { "center": center, "radius": radius } }),
                GoalRegion::Polygon(v) => json!({ "polygon": v }),
            })
            .collect();
        let sets: Vec<Vec<[f64; 2]>> = f
            .goal_sets
            .iter()
            .enumerate()
            .map(|(i, set)| {
                set.iter()
                    .filter_map(|&c| scene.poses[i].get(c as usize))
                    .map(|p| [p[0], p[1]])
                    .collect()
            })
            .collect();
        json!({
            "bounds": f.workspace.as_ref().map(|w| w.bounds),
            "obstacles": f.workspace.as_ref().map(|w| w.obstacles.iter().map(|o| o.vertices.clone()).collect::<Vec<_>>()).unwrap_or_default(),
            "goal_regions": regions,
            "goal_sets": sets,
        })
    });
    let data = json!({
        "scenario": scene.meta.scenario,
        "what": what,
        "robots": robots,
        "roadmaps": roadmaps,
        "free_motion": free_motion,
        "trace": trace,
    });
    let text = serde_json::to_string(&data).map_err(|e| PlotError::Draw {
        what: "replay data",
        error: e.to_string(),
    })?;
    // `<` only occurs inside JSON strings, where \u003c means the same, and
    // then no `</script>` can end the data block early.
    let text = text.replace('<', "\\u003c");
    let title = format!("paracord replay: {}", scene.meta.scenario);
    Ok(fill(
        PAGE,
        &[
            ("__TITLE__", &escape_html(&title)),
            ("__WHAT__", &escape_html(what)),
            ("__DATA__", &text),
        ],
    ))
}

/// Replaces each placeholder of `template` in one pass, so a value that
/// happens to contain a placeholder's name is left alone.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    loop {
        let next = values
            .iter()
            .filter_map(|(k, v)| rest.find(k).map(|at| (at, *k, *v)))
            .min_by_key(|(at, _, _)| *at);
        match next {
            Some((at, k, v)) => {
                out.push_str(&rest[..at]);
                out.push_str(v);
                rest = &rest[at + k.len()..];
            }
            None => {
                out.push_str(rest);
                return out;
            }
        }
    }
}

const PAGE: &str = include_str!("replay.html");
