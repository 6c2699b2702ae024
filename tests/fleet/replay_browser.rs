//! The replay page in a real browser: Debian's headless `chromium` (installed
//! by `.ci/run`) loads the page written by `paracord replay`, and the DOM it
//! dumps shows no script errors and the robots where the data says they are
//! at the stage the slider was moved to (`#stage=K` sets the slider through
//! its own input handler), for fixed paths and roadmaps, strategies and
//! recorded runs. Without chromium these tests fail, saying so.

use crate::support::harness;

use std::path::{Path, PathBuf};
use std::time::Duration;

use harness::json::cells;
use harness::{paracord_ok as paracord, root, TestCommand, TestDir};
use serde_json::{json, Value};

/// Chromium gets this long per page before it is killed and the test fails.
const WATCHDOG: Duration = Duration::from_secs(60);

/// A `paracord demo` run (a few seconds; this is against hangs).
const DEMO_WATCHDOG: Duration = Duration::from_secs(90);

fn solve(input: &str) -> Value {
    harness::solve_json(input, &[])
}

/// The browser: Debian's `chromium` on the PATH.
fn chromium() -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return candidate;
            }
        }
    }
    panic!(
        "chromium is not installed, so the replay page cannot be tested in a browser: \
         install Debian's package with `apt-get install -y chromium` (.ci/run does)"
    );
}

/// Loads `page#fragment` in headless chromium with a fresh profile and
/// returns the DOM after the page's scripts ran.
fn dump_dom(page: &Path, fragment: &str) -> String {
    let browser = chromium();
    // A profile of its own for every start: the tests run in parallel and load the
    // same fragments, and chromium refuses a profile in use (exit status 21).
    let profile = TestDir::new(&format!("profile-{}", fragment.replace(['=', '&'], "-")));
    let url = format!("file://{}#{fragment}", page.display());
    // The harness kills chromium's whole process group after the deadline.
    let out = TestCommand::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.join("data").display()))
        .arg("--dump-dom")
        .arg(&url)
        .deadline(WATCHDOG)
        .run();
    let (dom, log) = (&out.stdout, &out.stderr);
    assert!(out.success(), "chromium failed on {url} ({}): {log}", out.status);
    assert!(!dom.trim().is_empty(), "chromium dumped no DOM for {url}: {log}");
    out.stdout
}

/// The opening tag of the element with `id`.
fn tag<'a>(dom: &'a str, id: &str) -> &'a str {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element id={id:?} in the DOM"));
    let start = dom[..at].rfind('<').expect("tag start");
    let end = at + dom[at..].find('>').expect("tag end");
    &dom[start..=end]
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let at = tag.find(&key)? + key.len();
    let end = tag[at..].find('"')?;
    Some(tag[at..at + end].to_string())
}

struct Shown {
    stage: usize,
    /// `(x, y, degrees)` of every robot.
    poses: Vec<(f64, f64, f64)>,
    /// Whether each robot is drawn as held.
    held: Vec<bool>,
}

/// Checks the page loaded cleanly and reads where it drew the robots.
fn shown(dom: &str, robots: usize) -> Shown {
    let body = tag(dom, "errors");
    let errors_at = dom.find(body).expect("errors element") + body.len();
    let errors = &dom[errors_at..errors_at + dom[errors_at..].find("</pre>").expect("</pre>")];
    assert!(
        errors.trim().is_empty(),
        "the page reported script errors: {errors}"
    );
    let body_tag = &dom[dom.find("<body").expect("<body")..];
    let body_tag = &body_tag[..=body_tag.find('>').expect(">")];
    assert_eq!(
        attribute(body_tag, "data-ready").as_deref(),
        Some("1"),
        "the page's script did not finish: {body_tag}"
    );
    assert_eq!(
        attribute(body_tag, "data-errors"),
        None,
        "script errors: {errors}"
    );
    let html_tag = &dom[dom.find("<html").expect("<html")..];
    let html_tag = &html_tag[..=html_tag.find('>').expect(">")];
    let stage = attribute(html_tag, "data-stage")
        .expect("data-stage")
        .parse()
        .expect("stage number");
    let mut poses = Vec::new();
    let mut held = Vec::new();
    for i in 0..robots {
        let t = tag(dom, &format!("robot-{i}"));
        let transform = attribute(t, "transform").unwrap_or_else(|| panic!("robot {i} not placed: {t}"));
        let nums: Vec<f64> = transform
            .split(['(', ')'])
            .skip(1)
            .step_by(2)
            .flat_map(|args| args.split([' ', ',']))
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse()
                    .unwrap_or_else(|_| panic!("bad number {s:?} in {transform:?}"))
            })
            .collect();
        assert!(
            transform.starts_with("translate(") && nums.len() == 3,
            "robot {i}: {transform:?}"
        );
        poses.push((nums[0], nums[1], nums[2]));
        held.push(
            attribute(t, "class")
                .unwrap_or_default()
                .split(' ')
                .any(|c| c == "held"),
        );
    }
    Shown { stage, poses, held }
}

fn pose(v: &Value) -> (f64, f64, f64) {
    let a: Vec<f64> = v
        .as_array()
        .expect("pose")
        .iter()
        .map(|x| x.as_f64().expect("num"))
        .collect();
    (a[0], a[1], a[2].to_degrees())
}

/// Robots told to halt before their goal during stage `st` (1-based).
fn held_in(cells: &[Vec<u32>], st: usize) -> Vec<bool> {
    let last = &cells[cells.len() - 1];
    (0..last.len())
        .map(|i| cells[st][i] == cells[st - 1][i] && cells[st - 1][i] != last[i])
        .collect()
}

fn assert_poses(label: &str, got: &Shown, want: &[(f64, f64, f64)]) {
    for (i, (g, w)) in got.poses.iter().zip(want).enumerate() {
        assert!(
            (g.0 - w.0).abs() < 1e-3 && (g.1 - w.1).abs() < 1e-3 && (g.2 - w.2).abs() < 1e-2,
            "{label}: robot {i} drawn at {g:?}, expected {w:?}"
        );
    }
}

#[test]
fn replay_page_loads_without_script_errors_and_the_slider_moves_the_robots() {
    // r1 of crossing.json is a rectangle that turns as it goes: headings count.
    let input = "scenarios/crossing.json";
    let dir = TestDir::new("strategy");
    let page = dir.join("replay.html");
    paracord(&["replay", input, "-o", page.to_str().expect("path")]);
    let sol = solve(input);
    let s = harness::json::selected(&sol);
    let c = cells(s);
    let poses = s["poses"].as_array().expect("poses");
    let n = c[0].len();
    let held_stage = (1..c.len())
        .find(|&st| held_in(&c, st).contains(&true))
        .expect("the selected strategy holds a robot somewhere");
    let mut seen = Vec::new();
    for k in [0, held_stage, c.len() - 1] {
        let dom = dump_dom(&page, &format!("stage={k}"));
        let got = shown(&dom, n);
        assert_eq!(got.stage, k, "the slider is at stage {k}");
        let want: Vec<_> = (0..n).map(|i| pose(&poses[k][i])).collect();
        assert_poses(&format!("stage {k}"), &got, &want);
        let held = if k == 0 { vec![false; n] } else { held_in(&c, k) };
        assert_eq!(got.held, held, "stage {k}: the held robots are highlighted");
        seen.push(got.poses);
    }
    assert!(
        seen[0] != seen[1] && seen[1] != seen[2],
        "moving the slider moves the robots"
    );
}

#[test]
fn replay_of_a_recorded_run_shows_the_recorded_poses_at_each_stage_end() {
    let input = "scenarios/fig6-s-curves.json";
    let dir = TestDir::new("trace");
    let sol = solve(input);
    let s = &sol["strategies"][0];
    let c = cells(s);
    let poses = s["poses"].as_array().expect("poses");
    let names: Vec<&str> = sol["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| r.as_str().expect("name"))
        .collect();
    let n = names.len();
    // Robot 1 is 0.3 s late on every stage; the others wait for it at the barrier.
    let (dt, late, delay) = (sol["dt"].as_f64().expect("dt"), 1, 0.3);
    let len = dt + delay;
    let robots: Vec<Value> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut v = Vec::new();
            for (b, p) in poses.iter().enumerate() {
                let (x, y, deg) = pose(&p[i]);
                let theta = deg.to_radians();
                if i != late && b > 0 {
                    v.push(json!({ "t": b as f64 * len - delay, "x": x, "y": y, "theta": theta }));
                }
                v.push(json!({ "t": b as f64 * len, "x": x, "y": y, "theta": theta }));
            }
            json!({ "name": name, "poses": v })
        })
        .collect();
    let stages: Vec<Value> = (1..c.len())
        .map(|st| {
            let held: Vec<&str> = held_in(&c, st)
                .iter()
                .enumerate()
                .filter(|(_, h)| **h)
                .map(|(i, _)| names[i])
                .collect();
            let decisions: Vec<&str> = (0..n)
                .map(|i| if c[st][i] != c[st - 1][i] { "move" } else { "halt" })
                .collect();
            json!({ "stage": st, "t_start": (st - 1) as f64 * len, "t_end": st as f64 * len,
                    "decisions": decisions, "held": held })
        })
        .collect();
    let trace = json!({ "format": "paracord-trace", "version": 1, "scenario": sol["scenario"], "dt": dt,
                        "robots": robots, "stages": stages });
    let run = dir.join("run.json");
    std::fs::write(&run, trace.to_string()).expect("trace");
    let page = dir.join("replay.html");
    paracord(&[
        "replay",
        input,
        "--trace",
        run.to_str().expect("path"),
        "-o",
        page.to_str().expect("path"),
    ]);
    let mut seen = Vec::new();
    for k in [3, 12] {
        let got = shown(&dump_dom(&page, &format!("stage={k}")), n);
        assert_eq!(got.stage, k);
        let want: Vec<_> = (0..n).map(|i| pose(&poses[k][i])).collect();
        assert_poses(&format!("trace stage {k}"), &got, &want);
        assert_eq!(got.held, held_in(&c, k), "stage {k}: held robots from the trace");
        seen.push(got.poses);
    }
    assert!(seen[0] != seen[1], "moving the slider moves the robots");
}

/// How many elements of `class` the DOM holds.
fn count_class(dom: &str, class: &str) -> usize {
    dom.matches(&format!("class=\"{class}\"")).count()
}

#[test]
fn roadmap_replay_draws_the_edges_and_the_slider_moves_the_robots_to_the_strategys_cells() {
    // Four robots on one warehouse grid: the strategy the default weights select holds one.
    let input = "scenarios/warehouse-four.json";
    let dir = TestDir::new("roadmap");
    let page = dir.join("replay.html");
    paracord(&["replay", input, "-o", page.to_str().expect("path")]);
    let sol = solve(input);
    let s = harness::json::selected(&sol);
    let c = cells(s);
    let poses = s["poses"].as_array().expect("poses");
    let n = c[0].len();
    let spec = harness::json::read(input);
    let edges = spec["roadmaps"]["warehouse"]["edges"]
        .as_array()
        .expect("edges")
        .len();
    let held_stage = (1..c.len())
        .find(|&st| held_in(&c, st).contains(&true))
        .expect("the selected strategy holds a robot somewhere");
    let mut seen = Vec::new();
    for k in [0, held_stage, c.len() - 1] {
        let dom = dump_dom(&page, &format!("stage={k}"));
        let got = shown(&dom, n);
        assert_eq!(got.stage, k, "the slider is at stage {k}");
        assert_eq!(
            count_class(&dom, "roadmap"),
            1,
            "the shared roadmap is drawn once"
        );
        assert_eq!(count_class(&dom, "edge"), edges, "one polyline per roadmap edge");
        assert_eq!(count_class(&dom, "path"), 0, "no fixed path is drawn");
        let want: Vec<_> = (0..n).map(|i| pose(&poses[k][i])).collect();
        assert_poses(&format!("stage {k}"), &got, &want);
        let held = if k == 0 { vec![false; n] } else { held_in(&c, k) };
        assert_eq!(got.held, held, "stage {k}: the held robots are highlighted");
        seen.push(got.poses);
    }
    assert!(
        seen[0] != seen[1] && seen[1] != seen[2],
        "moving the slider moves the robots"
    );
}

#[test]
fn replay_of_a_recorded_roadmap_demo_shows_the_robots_at_their_cells() {
    // A 2-robot roadmap with dt 0.2 s: the whole demo takes about 3 s.
    let input = "tests/data/plots/tiny-roadmap.json";
    let dir = TestDir::new("roadmap-demo");
    let run = dir.join("run.json");
    let one = harness::one_fleet_at_a_time();
    let fleet = one.fleet_name("replay-demo");
    let _logs = TestDir::at(harness::demo_log_dir(&fleet));
    TestCommand::paracord()
        .args([
            "demo",
            input,
            "--trace",
            run.to_str().expect("path"),
            "--fleet",
            &fleet,
        ])
        .current_dir(root())
        .deadline(DEMO_WATCHDOG)
        .run()
        .assert_success();
    drop(one);
    let trace: Value =
        serde_json::from_str(&std::fs::read_to_string(&run).expect("trace")).expect("trace JSON");
    let page = dir.join("replay.html");
    let out = paracord(&[
        "replay",
        input,
        "--trace",
        run.to_str().expect("path"),
        "-o",
        page.to_str().expect("path"),
    ]);
    assert!(out.contains("recorded run"), "{out}");
    // Undisturbed, the run follows the strategy the default weights select.
    let sol = solve(input);
    let s = harness::json::selected(&sol);
    let c = cells(s);
    let poses = s["poses"].as_array().expect("poses");
    let n = c[0].len();
    let stages = trace["stages"].as_array().expect("stages");
    assert_eq!(
        stages.len(),
        c.len() - 1,
        "one recorded stage per stage of the strategy"
    );
    let held_stage = (1..c.len())
        .find(|&st| held_in(&c, st).contains(&true))
        .expect("the strategy holds a robot");
    let mut seen = Vec::new();
    for k in [held_stage, c.len() - 1] {
        let got = shown(&dump_dom(&page, &format!("stage={k}")), n);
        assert_eq!(got.stage, k);
        for (i, (g, w)) in got
            .poses
            .iter()
            .zip((0..n).map(|i| pose(&poses[k][i])))
            .enumerate()
        {
            assert!(
                (g.0 - w.0).abs() < 0.01 && (g.1 - w.1).abs() < 0.01,
                "recorded stage {k}: robot {i} drawn at {g:?}, its cell is at {w:?}"
            );
        }
        let names: Vec<&str> = sol["robots"]
            .as_array()
            .expect("robots")
            .iter()
            .map(|r| r.as_str().expect("name"))
            .collect();
        let recorded: Vec<bool> = names
            .iter()
            .map(|name| {
                stages[k - 1]["held"]
                    .as_array()
                    .expect("held")
                    .iter()
                    .any(|h| h == name)
            })
            .collect();
        assert_eq!(
            recorded,
            held_in(&c, k),
            "stage {k}: the trace holds whom the strategy holds"
        );
        assert_eq!(got.held, recorded, "stage {k}: held robots from the trace");
        seen.push(got.poses);
    }
    assert!(seen[0] != seen[1], "moving the slider moves the robots");
}

#[test]
fn free_motion_replay_draws_the_workspace_and_the_slider_moves_the_robots_to_the_strategys_cells() {
    // Three robots through one doorway, one of them a rectangle with a polygon goal.
    let input = "scenarios/doorway-three.json";
    let dir = TestDir::new("free");
    let page = dir.join("replay.html");
    paracord(&["replay", input, "-o", page.to_str().expect("path")]);
    let sol = solve(input);
    let s = harness::json::selected(&sol);
    let c = cells(s);
    let poses = s["poses"].as_array().expect("poses");
    let n = c[0].len();
    let spec = harness::json::read(input);
    let obstacles = spec["workspace"]["obstacles"]
        .as_array()
        .expect("obstacles")
        .len();
    let mut seen = Vec::new();
    for k in [0, c.len() / 2, c.len() - 1] {
        let dom = dump_dom(&page, &format!("stage={k}"));
        let got = shown(&dom, n);
        assert_eq!(got.stage, k, "the slider is at stage {k}");
        assert_eq!(count_class(&dom, "bounds"), 1, "the bounds are drawn");
        assert_eq!(
            count_class(&dom, "obstacle"),
            obstacles,
            "every obstacle is drawn"
        );
        assert_eq!(count_class(&dom, "goal-region"), n, "every goal region is drawn");
        assert!(
            count_class(&dom, "roadmap lattice") >= 1,
            "the lattices are drawn"
        );
        let want: Vec<_> = (0..n).map(|i| pose(&poses[k][i])).collect();
        assert_poses(&format!("stage {k}"), &got, &want);
        seen.push(got.poses);
    }
    assert!(
        seen[0] != seen[1] && seen[1] != seen[2],
        "moving the slider moves the robots"
    );
}
