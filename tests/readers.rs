//! Hostile files: mutated and random headers and bodies fed to every reader
//! — instance and graph JSON, TSPLIB, DIMACS `.gr` / `.co`, CSV edge lists, OpenStreetMap
//! PBF, GCN model files — must give
//! an answer or an error, never a panic, and never allocate much more than the input.
//!
//! A test binary of its own (not a module of `integration`): allocation is bounded by
//! a capped global allocator ([`cap::Cap`]), which must not constrain the other tests.
//! Each read runs with the cap set to what is allocated plus [`BUDGET`]; a reader that
//! asks for more gets a failed allocation, which aborts this binary: the test fails.
//! Inputs are at most a few KiB, so any read that passes is bounded in time as well.

#![allow(clippy::unwrap_used)] // Tests unwrap what they built themselves.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use copath::framework::formats::json::JsonGraph;
use copath::framework::formats::{dimacs, tsplib};
use copath::{Instance, models::ModelFile};
use proptest::collection::vec;
use proptest::prelude::*;

#[global_allocator]
static ALLOCATOR: cap::Cap<std::alloc::System> = cap::Cap::new(std::alloc::System, usize::MAX);

/// Bytes one read of a few-KiB input may allocate.
const BUDGET: usize = 256 << 20;

/// One read at a time, so the cap measures that read alone.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Runs `read` with allocation capped at [`BUDGET`] above what is allocated now.
fn bounded<T>(read: impl FnOnce() -> T) -> T {
    let _one = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    ALLOCATOR
        .set_limit(ALLOCATOR.allocated().saturating_add(BUDGET))
        .unwrap();
    let out = read();
    ALLOCATOR.set_limit(usize::MAX).unwrap();
    out
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 192,
        max_shrink_iters: 2000,
        ..ProptestConfig::default()
    }
}

/// Counts as hostile headers write them: edge cases of every width, and noise.
fn count() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (0u64..40).prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "0", "1", "5000", "5001", "65536", "4294967295", "4294967296",
            "18446744073709551615", "18446744073709551616", "-1", "1e9", "nan", "", "x",
        ])
        .prop_map(String::from),
        1 => any::<u64>().prop_map(|v| v.to_string()),
    ]
}

/// Numbers as costs, weights and coordinates: edge cases and noise.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (0u32..1000).prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "0", "-0", "1.5", "-3", "nan", "NaN", "inf", "-inf", "infinity", "1e308", "1e309",
            "-1e309", "4.9e-324", "0x10", "",
        ])
        .prop_map(String::from),
        1 => any::<f64>().prop_map(|v| v.to_string()),
    ]
}

/// One byte-level edit of a file.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Truncate(usize),
}

prop_compose! {
    fn edit()(pos in any::<usize>(), byte in any::<u8>(), len in 1usize..16, kind in 0u8..4,
              text in prop::sample::select(vec![
                  &b"4294967296"[..], b"18446744073709551616", b"-1", b"nan", b"\n", b":", b"{",
                  b"}", b"[", b"\"", b",", b"\xef\xbb\xbf", b"\xff", b"\0", b"EOF\n", b"99999999",
              ])) -> Edit {
        match kind {
            0 => Edit::Replace(pos, byte),
            1 => Edit::Insert(pos, text.to_vec()),
            2 => Edit::Delete(pos, len),
            _ => Edit::Truncate(pos),
        }
    }
}

fn apply(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let at = |p: usize, b: &Vec<u8>| if b.is_empty() { 0 } else { p % (b.len() + 1) };
        match e {
            Edit::Replace(p, x) => {
                if !b.is_empty() {
                    let i = p % b.len();
                    b[i] = *x;
                }
            }
            Edit::Insert(p, t) => {
                let i = at(*p, &b);
                b.splice(i..i, t.iter().copied());
            }
            Edit::Delete(p, n) => {
                let i = at(*p, &b);
                let j = (i + n).min(b.len());
                b.drain(i..j);
            }
            Edit::Truncate(p) => {
                let i = at(*p, &b);
                b.truncate(i);
            }
        }
    }
    b
}

/// Text as a reader sees it: invalid UTF-8 is replaced (the UTF-8 check comes first).
fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

// --- TSPLIB ---

fn tsplib_line() -> impl Strategy<Value = String> {
    let keyword = prop::sample::select(vec![
        "NAME",
        "TYPE",
        "COMMENT",
        "DIMENSION",
        "EDGE_WEIGHT_TYPE",
        "EDGE_WEIGHT_FORMAT",
        "NODE_COORD_TYPE",
        "DISPLAY_DATA_TYPE",
        "CAPACITY",
    ]);
    let value = prop_oneof![
        count(),
        prop::sample::select(vec![
            "TSP",
            "ATSP",
            "HCP",
            "EUC_2D",
            "CEIL_2D",
            "GEO",
            "ATT",
            "EXPLICIT",
            "XRAY1",
            "FULL_MATRIX",
            "UPPER_ROW",
            "LOWER_ROW",
            "UPPER_DIAG_ROW",
            "LOWER_DIAG_ROW",
            "FUNCTION",
        ])
        .prop_map(String::from),
    ];
    prop_oneof![
        3 => (keyword, value).prop_map(|(k, v)| format!("{k}: {v}")),
        1 => prop::sample::select(vec![
            "NODE_COORD_SECTION", "EDGE_WEIGHT_SECTION", "DISPLAY_DATA_SECTION", "EOF", "",
        ])
        .prop_map(String::from),
        4 => vec(number(), 0..5).prop_map(|v| v.join(" ")),
        1 => (count(), number(), number()).prop_map(|(i, x, y)| format!("{i} {x} {y}")),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn tsplib_random_headers_and_bodies(lines in vec(tsplib_line(), 0..40)) {
        let t = lines.join("\n");
        let _ = bounded(|| tsplib::parse(&t, Path::new("h.tsp")));
    }

    /// Well-formed headers with hostile values: each field is one draw, so the
    /// dangerous combinations (a huge DIMENSION with an explicit full matrix, or with a
    /// coordinate section) come up often.
    #[test]
    fn tsplib_hostile_values_in_a_well_formed_header(
        kind in prop::sample::select(vec!["TSP", "ATSP"]),
        dimension in count(),
        weights in prop::sample::select(vec!["EXPLICIT", "EXPLICIT", "EUC_2D", "GEO", "ATT"]),
        format in prop::sample::select(vec![
            "FULL_MATRIX", "FULL_MATRIX", "UPPER_ROW", "LOWER_DIAG_ROW", "UPPER_DIAG_ROW",
        ]),
        section in prop::sample::select(vec![
            "EDGE_WEIGHT_SECTION", "NODE_COORD_SECTION", "DISPLAY_DATA_SECTION",
        ]),
        body in vec(vec(number(), 0..4).prop_map(|v| v.join(" ")), 0..12),
    ) {
        let t = format!(
            "NAME: h\nTYPE: {kind}\nDIMENSION: {dimension}\nEDGE_WEIGHT_TYPE: {weights}\n\
             EDGE_WEIGHT_FORMAT: {format}\n{section}\n{}\nEOF\n",
            body.join("\n")
        );
        let _ = bounded(|| tsplib::parse(&t, Path::new("h.tsp")));
    }

    #[test]
    fn tsplib_mutated_files(which in 0usize..3, edits in vec(edit(), 1..6)) {
        let name = ["burma14", "gr17", "bays29"][which];
        let base = std::fs::read(repo(&format!("data/tsplib/{name}.tsp"))).unwrap();
        let t = text(&apply(&base, &edits));
        let _ = bounded(|| tsplib::parse(&t, Path::new("m.tsp")));
    }
}

// --- DIMACS ---

fn gr_line() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => (count(), count()).prop_map(|(n, m)| format!("p sp {n} {m}")),
        6 => (count(), count(), number()).prop_map(|(u, v, w)| format!("a {u} {v} {w}")),
        1 => Just("c comment".to_string()),
        1 => vec(number(), 0..4).prop_map(|v| v.join(" ")),
    ]
}

fn co_line() -> impl Strategy<Value = String> {
    prop_oneof![
        1 => count().prop_map(|n| format!("p aux sp co {n}")),
        6 => (count(), number(), number()).prop_map(|(i, x, y)| format!("v {i} {x} {y}")),
        1 => vec(number(), 0..4).prop_map(|v| v.join(" ")),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn dimacs_random_headers_and_bodies(
        gr in vec(gr_line(), 0..40),
        co in prop::option::of(vec(co_line(), 0..20)),
    ) {
        let gr = gr.join("\n");
        let co = co.map(|c| c.join("\n"));
        let _ = bounded(|| {
            dimacs::parse(&gr, Path::new("h.gr"), co.as_deref().map(|c| (c, Path::new("h.co"))))
        });
    }

    #[test]
    fn dimacs_mutated_files(gr_edits in vec(edit(), 0..5), co_edits in vec(edit(), 0..5)) {
        let gr = "c tiny\np sp 4 5\na 1 2 5\na 2 3 7\na 3 4 1\na 4 1 2\na 1 3 9\n";
        let co = "p aux sp co 4\nv 1 0 0\nv 2 1 0\nv 3 2 0\nv 4 2 2\n";
        let gr = text(&apply(gr.as_bytes(), &gr_edits));
        let co = text(&apply(co.as_bytes(), &co_edits));
        let _ = bounded(|| {
            dimacs::parse(&gr, Path::new("m.gr"), Some((&co, Path::new("m.co"))))
        });
    }
}

// --- JSON ---

fn json_instance() -> impl Strategy<Value = String> {
    let node = (count(), prop::option::of((number(), number()))).prop_map(|(id, xy)| match xy {
        Some((x, y)) => format!(r#"{{"id": {id}, "x": {x}, "y": {y}}}"#),
        None => format!(r#"{{"id": {id}}}"#),
    });
    let edge = (count(), count(), number())
        .prop_map(|(u, v, c)| format!(r#"{{"from": {u}, "to": {v}, "cost": {c}}}"#));
    let constraint = (
        prop::sample::select(vec![
            "mandatory",
            "forbidden-nodes",
            "forbidden-edges",
            "budget",
            "precedence",
            "ordered",
            "nope",
        ]),
        vec(count(), 0..6),
        number(),
    )
        .prop_map(|(t, nodes, max)| {
            format!(
                r#"{{"type": "{t}", "nodes": [{}], "max": {max}}}"#,
                nodes.join(", ")
            )
        });
    (
        vec(node, 0..12),
        vec(edge, 0..20),
        count(),
        count(),
        vec(constraint, 0..3),
        any::<bool>(),
    )
        .prop_map(|(nodes, edges, s, d, cs, directed)| {
            format!(
                r#"{{"graph": {{"directed": {directed}, "nodes": [{}], "edges": [{}]}}, "start": {s}, "dest": {d}, "constraints": [{}]}}"#,
                nodes.join(", "),
                edges.join(", "),
                cs.join(", ")
            )
        })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn json_random_instances(t in json_instance()) {
        let _ = bounded(|| Instance::from_json_str(&t, Path::new("h.json")));
    }

    #[test]
    fn json_mutated_instances(edits in vec(edit(), 1..6)) {
        let base = br#"{"name": "x", "graph": {"directed": false,
            "nodes": [{"id": 0, "x": 0, "y": 0}, {"id": 1, "x": 1, "y": 0}, {"id": 2, "x": 2, "y": 1}],
            "edges": [{"from": 0, "to": 1, "cost": 1.5}, {"from": 1, "to": 2, "cost": 2}]},
            "start": 0, "dest": 2,
            "constraints": [{"type": "mandatory", "nodes": [1]}, {"type": "budget", "max": 10}]}"#;
        let t = text(&apply(base, &edits));
        let _ = bounded(|| Instance::from_json_str(&t, Path::new("m.json")));
        let _ = bounded(|| {
            serde_json::from_str::<JsonGraph>(&t).map(|g| g.build())
        });
    }
}

// --- GCN model files ---

fn model_bytes() -> Vec<u8> {
    use copath::models::{GcnModel, Hyper};
    let g = copath_generate::augv_like(6, 1);
    let hyper = Hyper {
        hidden: 4,
        layers: 2,
        ..Hyper::default()
    };
    GcnModel::random(&g, hyper, &GcnModel::base_channels(), 3)
        .unwrap()
        .to_bytes()
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..config() })]

    #[test]
    fn model_files_mutated(
        edits in vec(edit(), 0..4),
        header_len in prop::option::of(prop_oneof![
            Just(0u64), Just(7), Just(u64::MAX), Just(1 << 40), Just(100_000_001), 0u64..4096,
        ]),
    ) {
        let mut bytes = apply(&model_bytes(), &edits);
        // The first 8 bytes are the little-endian length of the JSON header.
        if let Some(n) = header_len.filter(|_| bytes.len() >= 8) {
            bytes[..8].copy_from_slice(&n.to_le_bytes());
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        std::fs::write(&path, &bytes).unwrap();
        let _ = bounded(|| ModelFile::read(&path));
    }
}

#[test]
fn an_untouched_model_file_reads_back() {
    // Guards the mutation test: the base file is a valid model.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.safetensors");
    std::fs::write(&path, model_bytes()).unwrap();
    bounded(|| ModelFile::read(&path)).unwrap();
}

// CSV edge lists (and their node files): random rows and mutated files.

fn csv_field() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (0u32..12).prop_map(|v| v.to_string()),
        1 => number(),
        1 => prop::sample::select(vec!["a", "\"q\"", "\"", "", " ", "x,y", "-1", "name"])
            .prop_map(String::from),
    ]
}

fn csv_text(header: &str, rows: &[Vec<String>]) -> String {
    let mut t = String::from(header);
    t.push('\n');
    for r in rows {
        t.push_str(&r.join(","));
        t.push('\n');
    }
    t
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn csv_random_rows(
        header in prop::sample::select(vec!["from,to,cost", "from,to,cost,reverse_cost", "to,from", "cost", "", "from,to,cost,cost"]),
        rows in vec(vec(csv_field(), 0..6), 0..30),
        nodes in proptest::option::of(vec(vec(csv_field(), 0..5), 0..10)),
    ) {
        let edges = csv_text(header, &rows);
        let nodes = nodes.map(|n| csv_text("id,x,y,name", &n));
        let _ = bounded(|| copath::framework::formats::csv::parse(
            &edges,
            Path::new("edges.csv"),
            nodes.as_deref().map(|n| (n, Path::new("edges.nodes.csv"))),
        ));
    }

    #[test]
    fn csv_mutated_files(edits in vec(edit(), 1..6)) {
        let base = b"from,to,cost,reverse_cost\na,b,1.5,2\nb,c,2,-1\nc,a,0.5,\n";
        let t = text(&apply(base, &edits));
        let _ = bounded(|| copath::framework::formats::csv::parse(&t, Path::new("e.csv"), None));
    }
}

// OpenStreetMap PBF: the small real extract with its bytes mutated (blob headers and
// sizes included), read through the file reader as a graph file is.

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..config() })]

    #[test]
    fn osm_mutated_extracts(edits in vec(edit(), 1..4), profile in 0u8..3, simplify: bool) {
        use copath::framework::formats::osm::{Metric, OsmOptions, Profile, read_with};
        let base = std::fs::read(repo("data/osm/test.osm.pbf")).unwrap();
        let bytes = apply(&base, &edits);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.osm.pbf");
        std::fs::write(&path, &bytes).unwrap();
        let profile = [Profile::Car, Profile::Bike, Profile::Foot][profile as usize];
        let options = OsmOptions { profile, metric: Metric::Time, simplify };
        let _ = bounded(|| read_with(&path, options));
    }
}

/// A PBF whose first blob header claims a huge length is refused without allocating it.
#[test]
fn osm_hostile_blob_header_lengths() {
    use copath::framework::formats::osm::{Metric, Profile, read};
    let base = std::fs::read(repo("data/osm/test.osm.pbf")).unwrap();
    for head in [
        [0xff, 0xff, 0xff, 0xff],
        [0x7f, 0xff, 0xff, 0xff],
        [0, 0, 0, 0],
        [0, 1, 0, 0],
    ] {
        let mut bytes = base.clone();
        bytes[..4].copy_from_slice(&head);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("h.osm.pbf");
        std::fs::write(&path, &bytes).unwrap();
        let r = bounded(|| read(&path, Profile::Car, Metric::Time));
        assert!(r.is_err(), "{head:?} was read as a graph");
    }
}
