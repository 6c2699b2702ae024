//! Reading JSON in the tests: what the binary prints, the bundled scenarios
//! and the lists of them. A module of `harness.rs` (`harness::json`).

#![allow(dead_code)]

use serde_json::Value;

use super::harness::root;

/// `text` parsed as JSON, or a failure showing it.
pub fn parse(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}):\n{text}"))
}

/// The JSON file at `rel`, relative to the crate root.
pub fn read(rel: &str) -> Value {
    let text = std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("cannot read {rel}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{rel} is not JSON: {e}"))
}

/// A number.
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// An array of whole numbers (cells, losses).
pub fn u32s(v: &Value) -> Vec<u32> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_u64().unwrap_or_else(|| panic!("not a whole number: {x}")) as u32)
        .collect()
}

/// Whether the scenario at `rel` has robots on roadmaps (each robot has
/// either a path or a roadmap).
pub fn is_roadmap(rel: &str) -> bool {
    read(rel)["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .any(|r| r.get("roadmap").is_some())
}

/// Whether scenario file `rel` is a free-motion scenario (a robot starts at a point `[x, y]`).
pub fn is_free_motion(rel: &str) -> bool {
    read(rel)["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .any(|r| r["start"].is_array())
}

/// The bundled scenarios (`scenarios/*.json`, as paths relative to the crate
/// root, sorted) on roadmaps (`roadmap`) or on fixed paths (`!roadmap`);
/// free-motion scenarios are in neither list (`tests/offline/free_motion.rs`).
pub fn bundled_scenarios(roadmap: bool) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .expect("scenarios/ exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            format!(
                "scenarios/{}",
                p.file_name().and_then(|n| n.to_str()).expect("utf-8 name")
            )
        })
        .filter(|p| !is_free_motion(p) && is_roadmap(p) == roadmap)
        .collect();
    v.sort();
    v
}

/// The strategy a `solve --json` output selects.
pub fn selected(solution: &Value) -> &Value {
    let k = solution["selected"]
        .as_u64()
        .unwrap_or_else(|| panic!("nothing selected in {solution}"));
    &solution["strategies"][k as usize]
}

/// The joint cells of a strategy of `solve --json`, stage by stage.
pub fn cells(strategy: &Value) -> Vec<Vec<u32>> {
    strategy["cells"]
        .as_array()
        .unwrap_or_else(|| panic!("no cells in {strategy}"))
        .iter()
        .map(u32s)
        .collect()
}
