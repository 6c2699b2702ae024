//! Table sets (src/table/set.rs) built from a fleet of independent groups:
//! each group's table held byte for byte, and a set inconsistent with its
//! tables refused naming why.

use std::path::Path;

use paracord::build::groups::{build_groups, table_set};
use paracord::model::scenario::{self, Scenario};
use paracord::progress::Silent;
use paracord::table::{self, set_to_bytes, FleetLayout, TableLayout, TableLoadError};

fn clusters() -> Scenario {
    let file = format!("{}/tests/data/groups/clusters.json", env!("CARGO_MANIFEST_DIR"));
    scenario::load(Path::new(&file)).expect("clusters.json")
}

/// Per group, its robots and its table's bytes.
type Tables = Vec<(Vec<usize>, Vec<u8>)>;

/// The set of clusters.json and each group's table bytes built alone.
fn set_and_tables() -> (Vec<u8>, Tables) {
    let sc = clusters();
    let groups = build_groups(&sc, Default::default(), &Silent)
        .expect("builds")
        .groups;
    let tables = groups
        .iter()
        .map(|g| (g.robots.clone(), table::to_bytes(g.built.parts())))
        .collect();
    (table_set(&sc, &groups), tables)
}

fn names() -> Vec<String> {
    clusters().robots.iter().map(|r| r.name.clone()).collect()
}

#[test]
fn a_set_holds_each_groups_table_byte_for_byte() {
    let (set, tables) = set_and_tables();
    let f = FleetLayout::parse(&set).expect("parses");
    f.verify(&set).expect("verifies");
    assert!(f.is_set());
    assert_eq!(f.robot_names(), names());
    assert_eq!(f.groups().len(), 3);
    for (k, (robots, bytes)) in tables.iter().enumerate() {
        assert_eq!(&f.groups()[k].robots, robots);
        assert_eq!(f.table_bytes(&set, k), bytes.as_slice(), "group {k}");
        assert_eq!(f.groups()[k].range.start % 8, 0);
    }
    let robots: Vec<String> = names();
    assert_eq!(f.group_of(&robots[1]), Some(1), "b0 is in the second group");
    assert_eq!(f.group_of("nobody"), None);
    let fleet = f.fleet_meta();
    let listed: Vec<&str> = fleet.robots.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(listed, robots);
    let states: u64 = f.groups().iter().map(|g| g.layout.meta().states).sum();
    assert_eq!(fleet.states, states);
}

#[test]
fn a_single_table_is_a_fleet_of_one_group() {
    let (_, tables) = set_and_tables();
    let bytes = &tables[0].1;
    let f = FleetLayout::parse(bytes).expect("parses");
    assert!(!f.is_set());
    assert_eq!(f.groups().len(), 1);
    assert_eq!(f.groups()[0].robots, vec![0, 1]);
    assert_eq!(f.fleet_meta(), *TableLayout::parse(bytes).expect("table").meta());
}

#[test]
fn a_corrupted_group_table_fails_its_own_checksum() {
    let (mut set, _) = set_and_tables();
    let f = FleetLayout::parse(&set).expect("parses");
    let last = f.groups()[1].range.end - 1;
    set[last] ^= 0x5a;
    let f = FleetLayout::parse(&set).expect("the body is not read by parse");
    let e = f.verify(&set).expect_err("group 1's body changed");
    assert!(matches!(e, TableLoadError::Checksum { part: "body", .. }), "{e}");
}

#[test]
fn a_set_inconsistent_with_its_tables_is_refused_naming_why() {
    let (_, tables) = set_and_tables();
    let n = names();
    let hash = TableLayout::parse(&tables[0].1).expect("t").meta().scenario_hash;
    let cases: Vec<(Tables, &str)> = vec![
        // Group 0's table is a0, a1; the set says a0 and b0.
        (
            vec![
                (vec![0, 1], tables[0].1.clone()),
                (vec![2, 3, 4, 5], tables[1].1.clone()),
            ],
            "group 0's table has robots",
        ),
        // The group of c0 left out.
        (
            vec![
                (tables[0].0.clone(), tables[0].1.clone()),
                (tables[1].0.clone(), tables[1].1.clone()),
            ],
            "is in no group",
        ),
        // One robot in two groups.
        (
            vec![
                (tables[0].0.clone(), tables[0].1.clone()),
                (tables[0].0.clone(), tables[0].1.clone()),
            ],
            "is in groups 0 and 1",
        ),
    ];
    for (groups, says) in cases {
        let set = set_to_bytes("clusters", hash, &n, &groups);
        let e = FleetLayout::parse(&set).expect_err(says);
        assert!(e.to_string().contains(says), "{e} (expected {says:?})");
    }
    let set = set_to_bytes("clusters", hash ^ 1, &n, &tables);
    let e = FleetLayout::parse(&set).expect_err("another scenario");
    assert!(e.to_string().contains("scenario hash"), "{e}");
    let set = set_to_bytes("clusters", hash, &n, &tables);
    let e = FleetLayout::parse(&set[..set.len() - 1]).expect_err("truncated");
    assert!(matches!(e, TableLoadError::Truncated { .. }), "{e}");
}

#[test]
fn a_table_set_where_a_table_is_expected_is_named_as_such() {
    let (set, _) = set_and_tables();
    assert_eq!(
        TableLayout::parse(&set).expect_err("a set"),
        TableLoadError::IsTableSet
    );
}
