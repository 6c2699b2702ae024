//! Bad input through the real `paracord` binary (docs/reference.md, "Errors"):
//! every case exits non-zero, never panics or prints a backtrace, and says on
//! one stderr line which file, which field and which value is wrong.
//!
//! Scenario fixtures live in `tests/data/bad/`; the binary runs with
//! `tests/data` as its working directory so messages name them
//! `bad/<fixture>.json`. Tables are built at test time into a private
//! temporary directory and then damaged.

use crate::support::harness;

use std::path::{Path, PathBuf};
use std::time::Duration;

use harness::{Output, TestCommand, TestDir};
use paracord::table::{TableLoadError, TableView, FORMAT_VERSION, HEADER_LEN, MAGIC};

/// Generous deadline for one run of the binary: a watchdog against hangs, not
/// a performance assertion.
const WATCHDOG: Duration = Duration::from_secs(120);

fn data_dir() -> PathBuf {
    harness::root().join("tests").join("data")
}

fn scenarios_dir() -> PathBuf {
    harness::root().join("scenarios")
}

/// Runs the binary with `args` in `cwd`, with backtraces enabled so that any
/// panic would show one; kills it and fails the test after [`WATCHDOG`].
fn run_in(cwd: &Path, args: &[&str]) -> Output {
    TestCommand::paracord()
        .args(args)
        .current_dir(cwd)
        .env("RUST_BACKTRACE", "1")
        .deadline(WATCHDOG)
        .run()
}

/// Runs the binary in `tests/data`.
fn run(args: &[&str]) -> Output {
    run_in(&data_dir(), args)
}

/// Assertions on a run of bad input.
trait Rejection {
    /// Asserts a clean rejection: a normal non-zero exit, no panic and no
    /// backtrace, and one stderr line containing every one of `needles`.
    fn assert_rejected(&self, needles: &[&str]) -> &Self;
    /// Asserts that one stderr line contains every one of `needles`.
    fn assert_line(&self, needles: &[&str]) -> &Self;
}

impl Rejection for Output {
    fn assert_rejected(&self, needles: &[&str]) -> &Self {
        match self.code() {
            Some(0) => panic!("bad input was accepted:\n{}", self.describe()),
            None => panic!("killed by a signal instead of exiting:\n{}", self.describe()),
            Some(_) => {}
        }
        for marker in ["panicked", "RUST_BACKTRACE", "stack backtrace", "backtrace:"] {
            assert!(
                !self.stderr.contains(marker),
                "stderr shows a panic or backtrace ({marker:?}):\n{}",
                self.describe()
            );
        }
        self.assert_line(needles)
    }

    fn assert_line(&self, needles: &[&str]) -> &Self {
        assert!(
            self.stderr
                .lines()
                .any(|line| needles.iter().all(|n| line.contains(n))),
            "no stderr line contains all of {needles:?}:\n{}",
            self.describe()
        );
        self
    }
}

/// `paracord solve bad/<fixture> --json` must be rejected with a line that
/// starts with the file name and contains `needles`.
fn solve_fixture_is_rejected(fixture: &str, needles: &[&str]) {
    let file = format!("bad/{fixture}");
    assert!(data_dir().join(&file).is_file(), "fixture {file} is missing");
    let out = run(&["solve", &file, "--json"]);
    let prefix = format!("{file}: ");
    let mut all = vec![prefix.as_str()];
    all.extend_from_slice(needles);
    out.assert_rejected(&all);
    assert!(
        out.stderr.lines().any(|l| l.starts_with(&prefix)),
        "no stderr line starts with the file name {prefix:?}:\n{}",
        out.describe()
    );
}

/// Builds `scenarios/crossing.json` into `dir/name` and returns its bytes.
fn build_crossing(dir: &Path, name: &str) -> Vec<u8> {
    let scenario = scenarios_dir().join("crossing.json");
    let out = run_in(
        dir,
        &[
            "build",
            scenario.to_str().expect("utf-8 path"),
            "-o",
            name,
            "--json",
        ],
    );
    assert_eq!(
        out.code(),
        Some(0),
        "building the table failed:\n{}",
        out.describe()
    );
    std::fs::read(dir.join(name)).expect("the built table is readable")
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().expect("four bytes"))
}

/// CRC-32 (IEEE 802.3, reflected, the one `crc32fast` computes), bit by bit.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Writes a damaged table and checks `inspect`, `inspect --json` and `solve`
/// all reject it with a line naming the file and containing `needles`.
fn damaged_table_is_rejected(dir: &Path, name: &str, bytes: &[u8], needles: &[&str]) {
    std::fs::write(dir.join(name), bytes).expect("write the damaged table");
    let prefix = format!("{name}: ");
    let mut all = vec![prefix.as_str()];
    all.extend_from_slice(needles);
    for args in [
        vec!["inspect", name],
        vec!["inspect", name, "--json"],
        vec!["solve", name, "--json"],
    ] {
        let out = run_in(dir, &args);
        out.assert_rejected(&all);
        assert!(
            out.stdout.is_empty(),
            "a rejected table printed output:\n{}",
            out.describe()
        );
    }
}

// ---------------------------------------------------------------- numbers

#[test]
fn negative_speed_is_rejected_naming_the_robot_and_value() {
    solve_fixture_is_rejected(
        "negative-speed.json",
        &["robots[1].speed", "must be > 0", "got -1"],
    );
}

#[test]
fn zero_dt_is_rejected_naming_dt_and_its_value() {
    solve_fixture_is_rejected("zero-dt.json", &["dt: ", "must be > 0", "got 0"]);
}

#[test]
fn nan_dt_written_as_a_string_is_a_type_error_naming_dt() {
    solve_fixture_is_rejected("nan-dt.json", &["dt: ", "invalid type", "\"NaN\""]);
}

#[test]
fn zero_disc_radius_is_rejected_naming_the_radius() {
    solve_fixture_is_rejected(
        "zero-radius.json",
        &["robots[1].shape.disc.radius", "must be > 0", "got 0"],
    );
}

#[test]
fn negative_disc_radius_is_rejected_naming_the_radius() {
    solve_fixture_is_rejected(
        "negative-radius.json",
        &["robots[1].shape.disc.radius", "got -0.5"],
    );
}

// ---------------------------------------------------------------- paths

#[test]
fn empty_path_is_rejected_with_its_waypoint_count() {
    solve_fixture_is_rejected(
        "empty-path.json",
        &["robots[1].path: ", "at least two waypoints", "got 0"],
    );
}

#[test]
fn one_point_path_is_rejected_with_its_waypoint_count() {
    solve_fixture_is_rejected(
        "one-point-path.json",
        &["robots[1].path: ", "at least two waypoints", "got 1"],
    );
}

#[test]
fn waypoint_with_four_numbers_is_rejected_naming_the_waypoint() {
    solve_fixture_is_rejected(
        "waypoint-with-four-numbers.json",
        &["robots[1].path[1]", "got 4 numbers"],
    );
}

#[test]
fn repeated_waypoint_is_rejected_as_a_zero_length_segment() {
    solve_fixture_is_rejected(
        "repeated-waypoint.json",
        &["robots[1].path[2]", "repeats waypoint 1", "zero-length segment"],
    );
}

// ---------------------------------------------------------------- shapes

#[test]
fn clockwise_polygon_is_rejected_naming_its_vertices() {
    solve_fixture_is_rejected(
        "clockwise-polygon.json",
        &["robots[1].shape.polygon.vertices", "clockwise"],
    );
}

#[test]
fn non_convex_polygon_is_rejected_naming_the_reflex_vertex() {
    solve_fixture_is_rejected(
        "non-convex-polygon.json",
        &[
            "robots[1].shape.polygon.vertices",
            "not convex",
            "vertex 2",
            "[0.0, 0.0]",
        ],
    );
}

#[test]
fn self_intersecting_star_polygon_is_rejected_as_non_convex() {
    solve_fixture_is_rejected(
        "star-polygon.json",
        &["robots[1].shape.polygon.vertices", "crosses itself"],
    );
}

#[test]
fn polygon_with_two_vertices_is_rejected_with_its_vertex_count() {
    solve_fixture_is_rejected(
        "two-vertex-polygon.json",
        &["robots[1].shape.polygon.vertices", "at least 3 vertices", "got 2"],
    );
}

#[test]
fn unknown_shape_kind_is_rejected_naming_the_shape_and_kind() {
    solve_fixture_is_rejected("unknown-shape.json", &["robots[1].shape", "`square`"]);
}

// ---------------------------------------------------------------- robots

#[test]
fn duplicate_robot_names_are_rejected_naming_both_robots() {
    solve_fixture_is_rejected(
        "duplicate-robot-names.json",
        &["robots[1].name", "duplicate robot name \"r0\"", "robots[0]"],
    );
}

#[test]
fn overlapping_starts_are_rejected_naming_both_robots() {
    solve_fixture_is_rejected(
        "overlapping-starts.json",
        &["robots r0 and r1", "overlap", "start"],
    );
}

#[test]
fn overlapping_goals_are_rejected_naming_both_robots() {
    solve_fixture_is_rejected("overlapping-goals.json", &["robots r0 and r1", "overlap", "goal"]);
}

#[test]
fn empty_robot_list_is_rejected_naming_robots() {
    solve_fixture_is_rejected("empty-robots.json", &["robots: ", "at least one robot"]);
}

#[test]
fn sixty_five_robots_are_rejected_naming_the_limit_and_the_count() {
    solve_fixture_is_rejected(
        "sixty-five-robots.json",
        &["robots: ", "at most 64 robots are supported, got 65"],
    );
}

#[test]
fn nine_robots_that_meet_build_as_coordinated_groups_and_one_joint_table_of_them_is_refused() {
    // Eight lanes and one robot crossing them all: one group of nine, more
    // than one exact table holds. `build` cuts it into coordinated groups
    // (one coordinated table); `--joint` asks for one exact table and is
    // refused with the limit, writing nothing.
    let dir = TestDir::new("nine-robots-meet");
    let table = dir.arg("nine.table");
    let out = run(&["build", "groups/nine-robots-meet.json", "-o", &table, "--json"]);
    let summary = out.assert_success().stdout_json();
    assert_eq!(
        summary["group_tables"][0]["exact"],
        serde_json::json!(false),
        "{summary}"
    );
    let joint = dir.arg("joint.table");
    let out = run(&["build", "groups/nine-robots-meet.json", "-o", &joint, "--joint"]);
    out.assert_rejected(&[
        "groups/nine-robots-meet.json: ",
        "the solvers handle 1 to 8 robots, got 9",
    ]);
    assert!(
        !std::path::Path::new(&joint).exists(),
        "a refused build wrote {joint}"
    );
}

#[test]
fn too_many_joint_states_are_rejected_with_the_count_and_the_limit() {
    // Three robots with 2001 cells each (200 m at 1 m/s, dt 0.1): 2001^3 joint states.
    solve_fixture_is_rejected(
        "too-many-states.json",
        &[
            "robots: ",
            "the coordination space has 8012006001 joint states",
            "at most 2147483648 are supported",
            "raise dt or shorten paths",
        ],
    );
}

#[test]
fn a_group_with_too_many_joint_states_is_rejected_naming_its_robots() {
    // r0, r1 and r2 meet (2001 cells each); `far` meets nobody and is a group
    // of its own, so the refusal names the group of three.
    solve_fixture_is_rejected(
        "group-too-many-states.json",
        &[
            "robots: ",
            "r0, r1, r2 meet, so they form one group",
            "8012006001 joint states",
            "at most 2147483648 are supported",
        ],
    );
}

// ---------------------------------------------------------------- structure

#[test]
fn unknown_top_level_field_is_rejected_naming_the_field() {
    solve_fixture_is_rejected(
        "unknown-top-level-field.json",
        &["horizon: ", "unknown field `horizon`"],
    );
}

#[test]
fn unknown_robot_field_is_rejected_naming_the_robot_and_field() {
    solve_fixture_is_rejected(
        "unknown-robot-field.json",
        &["robots[1].colour", "unknown field `colour`"],
    );
}

#[test]
fn speed_of_the_wrong_type_is_rejected_naming_the_field_and_value() {
    solve_fixture_is_rejected(
        "speed-wrong-type.json",
        &["robots[1].speed", "invalid type", "\"fast\""],
    );
}

#[test]
fn unknown_collision_model_is_rejected_naming_the_value() {
    solve_fixture_is_rejected(
        "unknown-collision-model.json",
        &["collision_model", "`optimistic`"],
    );
}

#[test]
fn missing_robot_speed_is_rejected_naming_the_robot_and_field() {
    solve_fixture_is_rejected("missing-speed.json", &["robots[1]", "missing field `speed`"]);
}

#[test]
fn missing_scenario_name_is_rejected_naming_the_field() {
    solve_fixture_is_rejected("missing-name.json", &["missing field `name`"]);
}

#[test]
fn invalid_json_syntax_is_rejected_with_its_line_and_column() {
    solve_fixture_is_rejected("invalid-json-syntax.json", &["line 6 column 3"]);
}

#[test]
fn trailing_text_after_the_json_is_rejected() {
    solve_fixture_is_rejected("trailing-text.json", &["trailing characters"]);
}

#[test]
fn scenario_written_as_an_array_is_rejected() {
    solve_fixture_is_rejected("scenario-as-array.json", &["a scenario is a JSON object"]);
}

#[test]
fn nonexistent_scenario_is_rejected_by_every_command_naming_the_file() {
    for args in [
        vec!["solve", "bad/no-such-scenario.json", "--json"],
        vec!["build", "bad/no-such-scenario.json", "-o", "never-written.tbl"],
    ] {
        run(&args).assert_rejected(&["bad/no-such-scenario.json: ", "cannot read"]);
    }
    assert!(!data_dir().join("never-written.tbl").exists());
    run(&["inspect", "bad/no-such-table.tbl"]).assert_rejected(&["bad/no-such-table.tbl: ", "cannot read"]);
}

#[test]
fn nonexistent_file_error_states_the_os_error_once() {
    for args in [
        vec!["solve", "bad/no-such-scenario.json", "--json"],
        vec!["build", "bad/no-such-scenario.json", "-o", "never-written.tbl"],
        vec!["inspect", "bad/no-such-table.tbl"],
    ] {
        let out = run(&args);
        out.assert_rejected(&["cannot read"]);
        let line = out
            .stderr
            .lines()
            .find(|l| l.contains("cannot read"))
            .unwrap_or_default();
        assert_eq!(line.matches("(os error").count(), 1, "{}", out.describe());
    }
}

#[test]
fn every_bad_fixture_is_rejected_by_build_without_writing_a_table() {
    let dir = TestDir::new("every-bad-fixture");
    let mut fixtures: Vec<PathBuf> = std::fs::read_dir(data_dir().join("bad"))
        .expect("tests/data/bad exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    fixtures.sort();
    assert!(
        fixtures.len() >= 20,
        "expected the bad fixtures, found {fixtures:?}"
    );
    for fixture in fixtures {
        let name = fixture.file_name().and_then(|n| n.to_str()).expect("utf-8 name");
        let file = format!("bad/{name}");
        let table = dir.join("out.tbl");
        let out = run(&["build", &file, "-o", table.to_str().expect("utf-8 path")]);
        out.assert_rejected(&[&format!("{file}: ")]);
        assert!(!table.exists(), "build wrote a table for {file}");
    }
}

// ---------------------------------------------------------------- weights

#[test]
fn scenario_weights_of_the_wrong_length_are_rejected_with_both_counts() {
    solve_fixture_is_rejected(
        "weights-wrong-length.json",
        &["weights: ", "one weight per robot (2)", "got 3"],
    );
}

#[test]
fn negative_scenario_weight_is_rejected_naming_its_index_and_value() {
    solve_fixture_is_rejected(
        "weights-non-positive.json",
        &["weights[1]", "must be > 0", "got -2"],
    );
}

#[test]
fn zero_scenario_weight_is_rejected_naming_its_index_and_value() {
    solve_fixture_is_rejected("weights-zero.json", &["weights[0]", "must be > 0", "got 0"]);
}

#[test]
fn weights_flag_with_the_wrong_count_is_rejected_with_both_counts() {
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--weights",
        "1,2,3",
    ]);
    out.assert_rejected(&["weights", "(2)", "got 3"]);
}

#[test]
fn weights_flag_with_a_non_number_is_rejected_naming_the_text() {
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--weights",
        "1,abc",
    ]);
    out.assert_rejected(&["--weights 1,abc", "weight 1", "not a number", "\"abc\""]);
}

#[test]
fn weights_flag_with_a_zero_is_rejected_naming_its_index() {
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--weights",
        "1,0",
    ]);
    out.assert_rejected(&["--weights 1,0", "weight 1", "must be > 0", "got 0"]);
}

#[test]
fn weights_flag_errors_name_the_flag() {
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--weights",
        "1,2,3",
    ]);
    out.assert_rejected(&["--weights", "got 3"]);
}

// ---------------------------------------------------------------- --from

/// `--from` errors are exact: a clean rejection whose whole stderr is `line`.
fn assert_only_line(out: &Output, line: &str) {
    out.assert_rejected(&[line]);
    assert_eq!(out.stderr, format!("{line}\n"), "{}", out.describe());
    assert!(
        out.stdout.is_empty(),
        "a rejected --from printed output:\n{}",
        out.describe()
    );
}

#[test]
fn from_flag_with_the_wrong_arity_is_rejected_with_both_counts() {
    for (cells, got) in [("1", 1), ("0,0,0", 3)] {
        let out = run(&[
            "solve",
            "../../scenarios/crossing.json",
            "--json",
            "--from",
            cells,
        ]);
        assert_only_line(
            &out,
            &format!("--from: a joint state of this table has 2 cells, got {got}"),
        );
    }
}

#[test]
fn from_flag_with_an_out_of_range_cell_is_rejected_naming_the_robot_and_cell() {
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--from",
        "0,999",
    ]);
    assert_only_line(&out, "--from: robot 1 (r1) has cells 0..=10, got 999");
    // The last cell is in range: the same state answers.
    let ok = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--from",
        "0,10",
    ]);
    assert_eq!(ok.code(), Some(0), "{}", ok.describe());
    let out = run(&[
        "solve",
        "../../scenarios/crossing.json",
        "--json",
        "--from",
        "0,11",
    ]);
    assert_only_line(&out, "--from: robot 1 (r1) has cells 0..=10, got 11");
}

#[test]
fn from_flag_with_a_non_number_is_rejected_naming_the_text() {
    for (cells, text) in [("0,x", "\"x\""), ("0,-1", "\"-1\""), ("", "\"\"")] {
        let arg = format!("--from={cells}");
        let out = run(&["solve", "../../scenarios/crossing.json", "--json", &arg]);
        assert_only_line(
            &out,
            &format!("--from: not a cell index: {text} (expected e.g. 3,0,5)"),
        );
    }
}

#[test]
fn from_flag_in_a_colliding_state_is_rejected_naming_both_robots() {
    // two-discs: east runs y = 0, north runs x = 0; at cell 8 both are at the origin.
    let out = run(&[
        "solve",
        "../../scenarios/two-discs.json",
        "--json",
        "--from",
        "8,8",
    ]);
    assert_only_line(
        &out,
        "--from 8,8: robots east and north overlap in that joint state",
    );
}

#[test]
fn from_flag_in_a_colliding_state_of_a_table_is_rejected() {
    let dir = TestDir::new("colliding-from-table");
    let scenario = scenarios_dir().join("two-discs.json");
    let built = run_in(
        &dir,
        &[
            "build",
            scenario.to_str().expect("utf-8 path"),
            "-o",
            "t.tbl",
            "--json",
        ],
    );
    assert_eq!(built.code(), Some(0), "{}", built.describe());
    let out = run_in(&dir, &["solve", "t.tbl", "--json", "--from", "8,8"]);
    assert_only_line(
        &out,
        "--from 8,8: robots east and north overlap in that joint state",
    );
}

// ---------------------------------------------------------------- tables

#[test]
fn truncated_table_is_rejected_with_its_length() {
    let dir = TestDir::new("truncated-table");
    let bytes = build_crossing(&dir, "good.tbl");
    let cut = bytes.len() - 100;
    let have = cut.to_string();
    let need = bytes.len().to_string();
    damaged_table_is_rejected(&dir, "truncated.tbl", &bytes[..cut], &["truncated", &have, &need]);
    damaged_table_is_rejected(&dir, "header-only.tbl", &bytes[..40], &["truncated", "40", "64"]);
}

#[test]
fn table_with_trailing_bytes_is_rejected_with_their_count() {
    let dir = TestDir::new("trailing-bytes");
    let mut bytes = build_crossing(&dir, "good.tbl");
    bytes.extend_from_slice(&[0u8; 8]);
    damaged_table_is_rejected(&dir, "trailing.tbl", &bytes, &["8 unexpected bytes"]);
}

#[test]
fn bit_flipped_in_the_body_is_reported_as_a_body_checksum_mismatch() {
    let dir = TestDir::new("body-bit-flip");
    let mut bytes = build_crossing(&dir, "good.tbl");
    let at = bytes.len() - 5; // inside the last section ("poses")
    bytes[at] ^= 0x10;
    damaged_table_is_rejected(
        &dir,
        "body-flip.tbl",
        &bytes,
        &["body checksum mismatch", "corrupted"],
    );
}

#[test]
fn bit_flipped_in_the_metadata_is_reported_as_a_metadata_checksum_mismatch() {
    let dir = TestDir::new("meta-bit-flip");
    let mut bytes = build_crossing(&dir, "good.tbl");
    bytes[HEADER_LEN + 6] ^= 0x01;
    damaged_table_is_rejected(&dir, "meta-flip.tbl", &bytes, &["metadata checksum mismatch"]);
}

/// Found by the `table` fuzz target (CI, 2026-12-15): a table whose
/// checksums are right but whose metadata holds a NaN polygon vertex parsed,
/// and a tracker would have followed a body it cannot compute with.
#[test]
fn table_whose_metadata_holds_a_nan_is_rejected_naming_the_field() {
    let dir = TestDir::new("meta-nan");
    let mut bytes = build_crossing(&dir, "good.tbl");
    let meta_len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes")) as usize;
    let meta = HEADER_LEN..HEADER_LEN + meta_len;
    // Robot r1's polygon is [[-0.3, -0.2], [0.3, -0.2], ...]: the first
    // -0.2 in the metadata is vertex 0's y.
    let needle = (-0.2f64).to_le_bytes();
    let at = bytes[meta.clone()]
        .windows(8)
        .position(|w| w == needle)
        .expect("the crossing's metadata holds r1's polygon")
        + HEADER_LEN;
    bytes[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let meta_crc = crc32(&bytes[meta]);
    bytes[40..44].copy_from_slice(&meta_crc.to_le_bytes());
    let crc = crc32(&bytes[..60]);
    bytes[60..64].copy_from_slice(&crc.to_le_bytes());
    damaged_table_is_rejected(
        &dir,
        "meta-nan.tbl",
        &bytes,
        &["robots[1].shape.polygon[0][1] = NaN"],
    );
}

#[test]
fn bit_flipped_in_the_header_is_reported_as_a_header_checksum_mismatch() {
    let dir = TestDir::new("header-bit-flip");
    let mut bytes = build_crossing(&dir, "good.tbl");
    bytes[20] ^= 0x04; // metadata length, covered by the header CRC
    damaged_table_is_rejected(&dir, "header-flip.tbl", &bytes, &["header checksum mismatch"]);
}

#[test]
fn table_of_another_format_version_is_rejected_naming_both_versions() {
    let dir = TestDir::new("format-version");
    let mut bytes = build_crossing(&dir, "good.tbl");
    assert_eq!(
        crc32(&bytes[..60]),
        u32_at(&bytes, 60),
        "the test's CRC-32 disagrees with the table's header CRC"
    );
    let other = FORMAT_VERSION + 1;
    bytes[8..12].copy_from_slice(&other.to_le_bytes());
    let crc = crc32(&bytes[..60]);
    bytes[60..64].copy_from_slice(&crc.to_le_bytes());
    let found = format!("version {other}");
    let supported = format!("reads version {FORMAT_VERSION}");
    damaged_table_is_rejected(&dir, "version.tbl", &bytes, &[&found, &supported]);
}

#[test]
fn format_version_is_checked_before_the_header_checksum() {
    let dir = TestDir::new("version-before-crc");
    let mut bytes = build_crossing(&dir, "good.tbl");
    bytes[8..12].copy_from_slice(&7u32.to_le_bytes()); // header CRC left stale
    assert_eq!(
        TableView::parse(&bytes).err(),
        Some(TableLoadError::UnsupportedVersion {
            found: 7,
            supported: FORMAT_VERSION
        })
    );
}

#[test]
fn file_that_is_not_a_table_is_rejected_by_inspect() {
    let dir = TestDir::new("not-a-table");
    let text = b"hello, this is plain text and certainly not a paracord table\n".repeat(4);
    std::fs::write(dir.join("text.tbl"), &text).expect("write");
    for args in [vec!["inspect", "text.tbl"], vec!["inspect", "text.tbl", "--json"]] {
        run_in(&dir, &args).assert_rejected(&["text.tbl: ", "not a paracord table"]);
    }
    // `solve` takes anything without the magic bytes for a scenario.
    run_in(&dir, &["solve", "text.tbl", "--json"])
        .assert_rejected(&["text.tbl: ", "a scenario is a JSON object"]);
    // The magic alone is not enough.
    let mut fake = MAGIC.to_vec();
    fake.extend_from_slice(&[0xAB; 100]);
    damaged_table_is_rejected(&dir, "fake.tbl", &fake, &["version"]);
}

#[test]
fn empty_file_is_rejected_as_a_table_and_as_a_scenario() {
    let dir = TestDir::new("empty-file");
    std::fs::write(dir.join("empty.tbl"), b"").expect("write");
    for args in [
        vec!["inspect", "empty.tbl"],
        vec!["inspect", "empty.tbl", "--json"],
    ] {
        run_in(&dir, &args).assert_rejected(&["empty.tbl: ", "not a paracord table"]);
    }
    run_in(&dir, &["solve", "empty.tbl", "--json"]).assert_rejected(&["empty.tbl: ", "the file is empty"]);
}

#[test]
fn table_errors_are_stated_once() {
    let dir = TestDir::new("stated-once");
    let bytes = build_crossing(&dir, "good.tbl");
    std::fs::write(dir.join("cut.tbl"), &bytes[..bytes.len() - 1]).expect("write");
    let out = run_in(&dir, &["inspect", "cut.tbl"]);
    out.assert_rejected(&["truncated"]);
    assert_eq!(out.stderr.matches("truncated").count(), 1, "{}", out.describe());
}

// ---------------------------------------------------------------- roadmaps

#[test]
fn roadmap_edge_to_an_unknown_node_is_rejected_naming_the_edge_and_node() {
    solve_fixture_is_rejected(
        "roadmap-unknown-edge-node.json",
        &["roadmaps.H.edges[5]", "unknown node \"x9\"", "nodes: a, b"],
    );
}

#[test]
fn roadmap_start_that_is_not_a_node_is_rejected_naming_the_robot() {
    solve_fixture_is_rejected(
        "roadmap-unknown-start.json",
        &["robots[1].start", "unknown node \"zz\"", "roadmaps.H"],
    );
}

#[test]
fn roadmap_goal_unreachable_from_the_start_is_rejected_naming_both_nodes() {
    solve_fixture_is_rejected(
        "roadmap-unreachable-goal.json",
        &["robots[0].goal", "\"far\" cannot be reached", "start node \"a\""],
    );
}

#[test]
fn roadmap_edge_of_zero_length_is_rejected_naming_the_edge() {
    solve_fixture_is_rejected(
        "roadmap-zero-length-edge.json",
        &["roadmaps.H.edges[4]", "zero-length segment", "\"m1\""],
    );
}

#[test]
fn duplicate_roadmap_edge_is_rejected_naming_both_edges() {
    solve_fixture_is_rejected(
        "roadmap-duplicate-edge.json",
        &["roadmaps.H.edges[5]", "duplicate edge", "roadmaps.H.edges[0]"],
    );
}

#[test]
fn roadmap_robots_overlapping_at_their_starts_are_rejected_naming_the_pair() {
    solve_fixture_is_rejected(
        "roadmap-overlapping-starts.json",
        &["robots r0 and r1 overlap at their start positions"],
    );
}

#[test]
fn robot_with_both_a_path_and_a_roadmap_is_rejected() {
    solve_fixture_is_rejected(
        "roadmap-and-path.json",
        &["robots[0]: ", "both a path and a roadmap"],
    );
}

#[test]
fn robot_with_neither_a_path_nor_a_roadmap_is_rejected() {
    solve_fixture_is_rejected(
        "roadmap-neither-path-nor-roadmap.json",
        &["robots[0]: ", "needs a `path`", "`roadmap`"],
    );
}

#[test]
fn unknown_roadmap_name_is_rejected_listing_the_declared_ones() {
    solve_fixture_is_rejected(
        "roadmap-unknown-name.json",
        &["robots[1].roadmap", "unknown roadmap \"Q\"", "roadmaps: H"],
    );
}

#[test]
fn roadmap_robot_without_a_goal_is_rejected_naming_the_field() {
    solve_fixture_is_rejected(
        "roadmap-missing-goal.json",
        &["robots[0].goal", "needs a goal node"],
    );
}

#[test]
fn roadmap_edge_with_one_node_is_rejected_with_the_edge_forms() {
    solve_fixture_is_rejected(
        "roadmap-edge-one-node.json",
        &["roadmaps.H.edges[5]", "[from, to] or [from, to, [[x, y], ...]]"],
    );
}

#[test]
fn roadmap_edge_from_a_node_to_itself_is_rejected() {
    solve_fixture_is_rejected(
        "roadmap-self-loop.json",
        &["roadmaps.H.edges[5]", "\"b\" to itself"],
    );
}

#[test]
fn unknown_loss_convention_is_rejected_listing_the_known_ones() {
    solve_fixture_is_rejected(
        "roadmap-unknown-loss.json",
        &["loss: ", "unknown variant `fastest`", "`time_away` or `arrival`"],
    );
}

// ---------------------------------------------------------------- movingai import

/// `paracord import movingai` on fixture files written into a scratch dir.
fn import_fixture(test: &str, map: &str, scen: &str, agents: &str) -> (Output, TestDir) {
    import_fixture_with(test, map, scen, agents, &[])
}

/// [`import_fixture`] with `extra` arguments.
fn import_fixture_with(test: &str, map: &str, scen: &str, agents: &str, extra: &[&str]) -> (Output, TestDir) {
    let dir = TestDir::new(test);
    std::fs::write(dir.join("m.map"), map).expect("write map");
    std::fs::write(dir.join("m.scen"), scen).expect("write scen");
    let mut args = vec![
        "import", "movingai", "m.map", "m.scen", "--agents", agents, "-o", "out.json",
    ];
    args.extend_from_slice(extra);
    let out = run_in(&dir, &args);
    (out, dir)
}

/// An open `width` x `height` map and a `.scen` of `agents` agents along its
/// first row, each going one cell down.
fn open_instance(width: usize, height: usize, agents: usize) -> (String, String) {
    let mut map = format!("type octile\nheight {height}\nwidth {width}\nmap\n");
    for _ in 0..height {
        map.push_str(&".".repeat(width));
        map.push('\n');
    }
    let mut scen = String::from("version 1\n");
    for x in 0..agents {
        scen.push_str(&format!("0\tm.map\t{width}\t{height}\t{x}\t0\t{x}\t1\t1\n"));
    }
    (map, scen)
}

const TINY_MAP: &str = "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n";

#[test]
fn movingai_map_with_a_bad_width_is_rejected_naming_the_line_and_value() {
    let (out, dir) = import_fixture(
        "movingai-width",
        "type octile\nheight 2\nwidth x\nmap\n...\n...\n",
        "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\t2\n",
        "1",
    );
    out.assert_rejected(&["m.map: line 3", "width", "\"x\""]);
    assert!(!dir.join("out.json").exists(), "a scenario was written");
}

#[test]
fn movingai_start_on_a_wall_is_rejected_naming_the_agent_and_cell() {
    let (out, dir) = import_fixture(
        "movingai-wall",
        TINY_MAP,
        "version 1\n0\tm.map\t3\t2\t1\t1\t2\t0\t2\n",
        "1",
    );
    out.assert_rejected(&["m.scen: line 2", "a0", "x=1, y=1", "blocked"]);
    assert!(!dir.join("out.json").exists(), "a scenario was written");
}

#[test]
fn movingai_asking_for_more_agents_than_listed_is_rejected() {
    let (out, _) = import_fixture(
        "movingai-agents",
        TINY_MAP,
        "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\t2\n",
        "3",
    );
    out.assert_rejected(&["m.scen", "3"]);
}

#[test]
fn movingai_agents_flag_that_is_not_a_number_is_rejected() {
    let (out, _) = import_fixture("movingai-flag", TINY_MAP, "version 1\n", "many");
    out.assert_rejected(&["--agents", "many"]);
}

#[test]
fn movingai_free_import_with_more_lattice_cells_than_supported_is_rejected_naming_the_limit() {
    // Each agent has its own lattice over the 182 x 182 = 33124 free cells:
    // 2 agents hold 66248 cells in all, above MAX_FREE_CELLS = 65536.
    let (map, scen) = open_instance(182, 182, 2);
    let (out, dir) = import_fixture_with("movingai-free-cells", &map, &scen, "2", &["--free"]);
    out.assert_rejected(&[
        "m.map",
        "--free",
        "2 x 33124 = 66248 cells",
        "65536 (MAX_FREE_CELLS)",
        "take 1 agent",
    ]);
    assert!(!dir.join("out.json").exists(), "a scenario was written");
    // The agents share one roadmap: the same instance imports without --free.
    let (out, _) = import_fixture_with("movingai-free-cells-roadmap", &map, &scen, "2", &[]);
    assert_eq!(out.code(), Some(0), "{}", out.describe());
}

#[test]
fn movingai_free_import_of_a_map_too_wide_for_a_lattice_is_rejected_naming_the_limit() {
    // A 1 x 2100 corridor over a 1000-row map of walls: (1000 + 4) * (2100 + 5)
    // lattice points, above MAX_LATTICE_POINTS = 2^21.
    let (w, h) = (2100, 1000);
    let mut map = format!("type octile\nheight {h}\nwidth {w}\nmap\n");
    map.push_str(&".".repeat(w));
    map.push('\n');
    for _ in 1..h {
        map.push_str(&"@".repeat(w));
        map.push('\n');
    }
    let scen = format!("version 1\n0\tm.map\t{w}\t{h}\t0\t0\t5\t0\t5\n");
    let (out, _) = import_fixture_with("movingai-free-points", &map, &scen, "1", &["--free"]);
    out.assert_rejected(&[
        "m.map",
        "--free",
        "2113420 lattice points over the 2100x1000 map",
        "2097152 (MAX_LATTICE_POINTS)",
    ]);
}

#[test]
fn movingai_free_import_with_too_many_joint_states_is_rejected_naming_the_limit() {
    let (map, scen) = open_instance(40, 40, 3);
    let (out, _) = import_fixture_with("movingai-free-states", &map, &scen, "3", &["--free"]);
    out.assert_rejected(&[
        "m.map",
        "--free",
        "3 agents on 1600 cells make 4096000000 joint states",
        "2147483648 (MAX_STATES)",
    ]);
}

// ---------------------------------------------------------------- free motion

#[test]
fn free_start_outside_the_bounds_is_rejected_naming_the_start_and_the_bounds() {
    solve_fixture_is_rejected(
        "free-start-outside-bounds.json",
        &[
            "robots[0].start",
            "[0.1, 0.5] is not a cell",
            "not inside the workspace bounds",
        ],
    );
}

#[test]
fn free_start_on_an_obstacle_is_rejected_naming_the_obstacle() {
    solve_fixture_is_rejected(
        "free-start-in-obstacle.json",
        &[
            "robots[1].start",
            "[4.0, 0.5] is not a cell",
            "overlaps workspace.obstacles[0]",
        ],
    );
}

#[test]
fn free_goal_region_without_a_cell_is_rejected_naming_the_nearest_cell() {
    solve_fixture_is_rejected(
        "free-goal-no-cell.json",
        &[
            "robots[0].goal",
            "no cell of a's lattice",
            "radius 0.2",
            "nearest cell, at [6.5, 4.5]",
        ],
    );
}

#[test]
fn free_goal_set_unreachable_from_the_start_is_rejected_for_each_robot() {
    solve_fixture_is_rejected(
        "free-goal-unreachable.json",
        &[
            "robots[0].goal",
            "none of the 1 cells of the goal region",
            "can be reached from the start [0.5, 0.5]",
            "18 of its 36 cells",
        ],
    );
    solve_fixture_is_rejected(
        "free-goal-unreachable.json",
        &["robots[1].goal", "can be reached from the start [7.5, 0.5]"],
    );
}

#[test]
fn free_clockwise_obstacle_is_rejected_naming_the_obstacle() {
    solve_fixture_is_rejected(
        "free-obstacle-clockwise.json",
        &["workspace.obstacles[1]", "clockwise"],
    );
}

#[test]
fn free_non_convex_obstacle_is_rejected_naming_the_vertex() {
    solve_fixture_is_rejected(
        "free-obstacle-non-convex.json",
        &[
            "workspace.obstacles[0]",
            "not convex at vertex 3 [4.0, 1.0]",
            "several convex ones",
        ],
    );
}

#[test]
fn free_inverted_bounds_are_rejected_with_their_value() {
    solve_fixture_is_rejected(
        "free-bounds-inverted.json",
        &["workspace.bounds", "xmin < xmax", "[[8.0, 6.0], [0.0, 0.0]]"],
    );
}

#[test]
fn free_joint_lattice_too_large_is_rejected_with_the_count_and_each_robots_cells() {
    solve_fixture_is_rejected(
        "free-too-many-states.json",
        &[
            "robots: ",
            "3317760000 joint states",
            "a: 57600 cells",
            "b: 57600 cells",
            "2147483648",
        ],
    );
}

#[test]
fn free_lattice_spanning_too_many_points_is_rejected_before_it_is_laid_out() {
    solve_fixture_is_rejected(
        "free-lattice-too-large.json",
        &[
            "robots[0]: ",
            "spacing speed * dt = 0.001",
            "56812212 points",
            "2097152",
        ],
    );
}

#[test]
fn free_robot_beside_a_fixed_path_robot_is_refused_naming_both() {
    solve_fixture_is_rejected(
        "free-mixed-with-path.json",
        &[
            "robots: ",
            "free-motion robots (a)",
            "fixed paths or roadmaps (b)",
        ],
    );
}

#[test]
fn free_robots_without_a_workspace_are_rejected() {
    solve_fixture_is_rejected(
        "free-missing-workspace.json",
        &["workspace: ", "missing", "bounds"],
    );
}

#[test]
fn free_goal_disc_without_a_radius_is_rejected_naming_the_forms() {
    solve_fixture_is_rejected(
        "free-goal-disc-without-radius.json",
        &["robots[0].goal", "\"center\"", "\"radius\"", "\"polygon\""],
    );
}

#[test]
fn free_goal_given_as_a_node_name_is_rejected() {
    solve_fixture_is_rejected(
        "free-goal-node-name.json",
        &["robots[0].goal", "got the node name \"d\""],
    );
}

#[test]
fn free_unknown_lattice_is_rejected_naming_the_known_ones() {
    solve_fixture_is_rejected("free-unknown-lattice.json", &["lattice", "grid8", "grid4", "hex"]);
}

#[test]
fn workspace_without_free_motion_robots_is_rejected() {
    solve_fixture_is_rejected(
        "free-workspace-without-free-robots.json",
        &["workspace: ", "only free-motion robots"],
    );
    solve_fixture_is_rejected(
        "free-workspace-without-free-robots.json",
        &["lattice: ", "only free-motion robots"],
    );
}

#[test]
fn free_lattices_with_more_cells_than_a_table_records_are_rejected_with_the_counts() {
    solve_fixture_is_rejected(
        "free-too-many-cells.json",
        &["robots: ", "90000 cells in all", "r0: 90000", "at most 65536"],
    );
}

#[test]
fn navigation_objective_weights_that_are_not_whole_are_rejected_naming_the_weight() {
    solve_fixture_is_rejected(
        "nav-weight-not-whole.json",
        &["objective.weights[1]", "whole number 1..=10000", "got 2.5"],
    );
    solve_fixture_is_rejected("nav-weight-zero.json", &["objective.weights[0]", "got 0"]);
}

#[test]
fn navigation_objective_with_the_wrong_weight_count_is_rejected_with_both_counts() {
    solve_fixture_is_rejected(
        "nav-weight-count.json",
        &["objective.weights", "one weight per robot (2), got 1"],
    );
}

#[test]
fn navigation_objective_with_arrival_or_fixed_paths_is_rejected_saying_why() {
    solve_fixture_is_rejected("nav-arrival.json", &["objective", "needs loss \"time_away\""]);
    solve_fixture_is_rejected(
        "nav-fixed-paths.json",
        &["objective", "needs robots on roadmaps or in free motion"],
    );
    solve_fixture_is_rejected(
        "nav-objective-unknown-field.json",
        &["objective.beta", "unknown field"],
    );
}

#[test]
fn build_weights_flag_rejects_bad_values_naming_the_flag() {
    let dir = harness::TestDir::new("nav-flags");
    let out = dir.arg("x.table");
    for (weights, scenario, needles) in [
        ("1,x", "two-rooms.json", &["--weights 1,x", "not a number"][..]),
        (
            "1,1.5",
            "two-rooms.json",
            &["--weights 1,1.5", "whole number", "1.5"][..],
        ),
        (
            "1",
            "two-rooms.json",
            &["--weights 1", "one weight per robot (2), got 1"][..],
        ),
        ("1,0", "two-rooms.json", &["--weights 1,0", "must be > 0"][..]),
        ("1,1", "crossing.json", &["--weights 1,1", "fixed paths"][..]),
    ] {
        let s = scenarios_dir().join(scenario).display().to_string();
        run(&["build", &s, "-o", &out, "--weights", weights]).assert_rejected(needles);
        assert!(
            !dir.join("x.table").exists(),
            "--weights {weights}: a table was written"
        );
    }
}

#[test]
fn navigation_table_with_a_damaged_policy_or_cost_is_refused_by_solve() {
    let dir = harness::TestDir::new("nav-damage");
    let t = dir.arg("nav.table");
    let s = scenarios_dir().join("two-rooms.json").display().to_string();
    run(&["build", &s, "-o", &t, "--weights", "1,2"]).assert_success();
    let bytes = std::fs::read(&t).expect("table");
    let view = paracord::table::TableView::parse(&bytes).expect("table parses");
    let section = |name: &str| {
        view.meta()
            .sections
            .iter()
            .find(|x| x.name == name)
            .map(|x| x.offset as usize)
            .expect("section")
    };
    let body = u64::from_le_bytes(bytes[24..32].try_into().expect("8 bytes")) as usize;
    let start = view.start_state() as usize;
    // The start state's joint action turned into one no cell has (every
    // robot's radix - 1 in each digit), and its cost lowered by one: each is
    // found by the walk even with the checksums made right again.
    for (what, at, value, needles) in [
        (
            "policy",
            section("policy") + 2 * start,
            u16::MAX as u32,
            &["corrupted table"][..],
        ),
        (
            "cost",
            section("cost") + 4 * start,
            0,
            &["corrupted table", "navigation function steps from cost"][..],
        ),
    ] {
        let mut damaged = bytes.clone();
        let at = body + at;
        if what == "policy" {
            damaged[at..at + 2].copy_from_slice(&(value as u16).to_le_bytes());
        } else {
            let old = u32_at(&damaged, at);
            damaged[at..at + 4].copy_from_slice(&(old - 1 + value).to_le_bytes());
        }
        let fixed = refresh_checksums(damaged, body);
        let name = format!("nav-{what}.table");
        std::fs::write(dir.join(&name), &fixed).expect("write");
        run(&["solve", &dir.arg(&name), "--json"]).assert_rejected(needles);
    }
}

/// `bytes` with the body and header checksums made right again (the body at `body`).
fn refresh_checksums(mut bytes: Vec<u8>, body: usize) -> Vec<u8> {
    let body_crc = crc32(&bytes[body..]);
    bytes[44..48].copy_from_slice(&body_crc.to_le_bytes());
    let crc = crc32(&bytes[..60]);
    bytes[60..64].copy_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn ros_flags_reject_bad_values_naming_the_flag() {
    // Checked before anything starts, with or without the ros2 feature.
    let tracker = ["ros-tracker", "--fleet", "f", "--robot", "r1"];
    for (extra, needles) in [
        (
            &["--namespace", "r1"][..],
            &["--namespace", "\"r1\"", "must start with '/'"][..],
        ),
        (
            &["--namespace", "/robot-1"],
            &["--namespace", "'-' is not allowed"],
        ),
        (
            &["--goal-topic", "/a//goal"],
            &["--goal-topic", "\"/a//goal\"", "empty part"],
        ),
        (
            &["--pose-topic", "/1pose"],
            &["--pose-topic", "starts with a digit"],
        ),
        (
            &["--tolerance=-0.1"],
            &["--tolerance", "must be a number > 0", "-0.1"],
        ),
        (&["--tolerance", "NaN"], &["--tolerance", "NaN"]),
        (&["--start-tolerance", "0"], &["--start-tolerance", "> 0"]),
        (
            &["--republish-hz", "5000"],
            &["--republish-hz", "at most 1000", "5000"],
        ),
        (&["--odom-timeout", "inf"], &["--odom-timeout", "inf"]),
        (&["--domain", "233"], &["--domain", "0..=232", "233"]),
        (&["--dds-network", "lo"], &["--dds-network", "lo"]),
        (&["--frame", " "], &["--frame", "must name a frame"]),
    ] {
        let mut args = tracker.to_vec();
        args.extend_from_slice(extra);
        run(&args).assert_rejected(needles);
    }
    let out = run(&[
        "ros-tracker",
        "--fleet",
        "f",
        "--robot",
        "r1",
        "--odom-topic",
        "/o",
        "--pose-topic",
        "/p",
    ]);
    out.assert_rejected(&["--odom-topic", "--pose-topic"]);
    let t = scenarios_dir().join("crossing.json").display().to_string();
    for (extra, needles) in [
        (
            &["--start", "1,2"][..],
            &["--start 1,2", "three finite numbers"][..],
        ),
        (&["--start", "1,x,0"], &["--start 1,x,0", "X,Y,THETA"]),
        (&["--rate", "0"], &["--rate", "> 0"]),
    ] {
        let mut args = vec!["ros-sim", "--table", &t, "--robot", "east"];
        args.extend_from_slice(extra);
        run(&args).assert_rejected(needles);
    }
}

#[test]
fn a_table_too_big_for_dev_shm_is_refused_naming_the_bytes_not_a_bus_error() {
    // A private mount namespace with a 2 MiB tmpfs on /dev/shm (root, as
    // the tests run; nothing of it is seen outside this command).
    let dir = harness::TestDir::new("shm-room");
    let table = dir.arg("big.table");
    let s = scenarios_dir().join("four-crossing.json").display().to_string();
    run(&["build", &s, "-o", &table]).assert_success();
    let size = std::fs::metadata(dir.join("big.table")).unwrap().len();
    assert!(size > 2 << 20, "the table ({size} bytes) must not fit in 2 MiB");
    let script = format!(
        "mount -t tmpfs -o size=2m tmpfs /dev/shm && exec '{}' publish '{table}' --fleet shm-room-{}",
        harness::BIN,
        std::process::id()
    );
    let out = TestCommand::new("unshare")
        .args(["-m", "sh", "-c", &script])
        .deadline(WATCHDOG)
        .run();
    assert_eq!(
        out.code(),
        Some(1),
        "refused with exit 1, not a SIGBUS:\n{}",
        out.describe()
    );
    out.assert_rejected(&[
        &format!("publishing a {size}-byte table into /dev/shm"),
        "bytes of shared memory and /dev/shm has",
        "--shm-size",
    ]);
}

// ---------------------------------------------------------------- iceoryx2 root

#[test]
fn a_bad_ipc_root_is_rejected_naming_the_flag_or_the_variable_and_the_value() {
    run(&["stop", "--fleet", "x", "--ipc-root", "relative/root"])
        .assert_rejected(&["--ipc-root \"relative/root\"", "must be an absolute path"]);
    let long = format!("/dev/shm/{}", "r".repeat(130));
    run(&["stop", "--fleet", "x", "--ipc-root", &long]).assert_rejected(&[
        "--ipc-root",
        "is 140 bytes long",
        "at most 128",
    ]);
    TestCommand::paracord()
        .args(["stop", "--fleet", "x"])
        .env("PARACORD_IPC_ROOT", "rel")
        .current_dir(data_dir())
        .deadline(WATCHDOG)
        .run()
        .assert_rejected(&["PARACORD_IPC_ROOT \"rel\"", "must be an absolute path"]);
    // Refused before anything is created.
    assert!(!data_dir().join("relative").exists() && !data_dir().join("rel").exists());
}
