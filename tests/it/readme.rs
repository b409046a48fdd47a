//! The README's getting-started commands do what the README shows.

use crate::common::{copath, exit, tempdir};

/// The README.
fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

/// The first fenced block of `lang` after `marker` in the README.
fn block_after(text: &str, marker: &str, lang: &str) -> String {
    let at = text
        .find(marker)
        .unwrap_or_else(|| panic!("README lost {marker:?}"));
    let fence = format!("```{lang}\n");
    let open = text[at..].find(&fence).unwrap() + at + fence.len();
    let close = text[open..].find("```").unwrap() + open;
    text[open..close].to_string()
}

/// The `field value` lines of a text report, without the timing line.
fn fields(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| !l.starts_with("time") && !l.starts_with("instance") && !l.trim().is_empty())
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect()
}

#[test]
fn the_hand_written_instance_solves_as_shown() {
    let text = readme();
    let dir = tempdir();
    let json = block_after(&text, "Save this as `mine.json`", "json");
    std::fs::write(dir.path().join("mine.json"), json).unwrap();
    let run = crate::common::copath_in(
        dir.path(),
        [
            "solve",
            "mine.json",
            "--format",
            "text",
            "--time-limit",
            "30",
        ],
    );
    run.assert_code(exit::SOLVED).assert_no_panic();
    let shown = block_after(&text, "copath solve mine.json --format text\n", "text");
    assert_eq!(
        fields(&run.stdout),
        fields(&shown),
        "the README shows another answer"
    );
}

#[test]
fn the_shipped_example_solves_as_shown() {
    let text = readme();
    let dir = tempdir();
    let svg = dir.path().join("town.svg");
    let run = copath([
        "solve",
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/instances/town.json"),
        "--format",
        "text",
        "--time-limit",
        "30",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let shown = block_after(&text, "town.json --format text --svg town.svg\n", "text");
    assert_eq!(
        fields(&run.stdout),
        fields(&shown),
        "the README shows another answer"
    );
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains("class=\"step\"")
    );
}

/// The instance on the Helsinki extract in *Your own map*: its numbers are OSM ids,
/// and it solves.
#[test]
fn the_map_instance_names_nodes_by_osm_id_and_solves() {
    let text = readme();
    let dir = tempdir();
    let json = block_after(
        &text,
        "\"metric\": \"time\" | \"distance\"` beside it",
        "json",
    );
    assert!(json.contains("\"start\": 292727220"), "{json}");
    std::fs::copy(
        crate::common::data_dir().join("osm/helsinki.osm.pbf"),
        dir.path().join("helsinki.osm.pbf"),
    )
    .unwrap();
    std::fs::write(dir.path().join("map.json"), json).unwrap();
    let run = crate::common::copath_in(dir.path(), ["solve", "map.json", "--time-limit", "20"]);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["osm_ids"][0], 292727220);
    let osm: Vec<i64> = r["osm_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    assert!(
        osm.contains(&251618173) && osm.contains(&1371700187),
        "{osm:?}"
    );
}
