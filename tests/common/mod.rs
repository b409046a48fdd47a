//! Shared helpers: running the `copath` binary, locating the data, writing temporary
//! instances, and reference shortest-path algorithms written independently of the
//! framework (so a bug there cannot hide in the oracle).

#![allow(dead_code)]

pub mod cases;
pub mod oracle;

/// The time limit of every solve in a test, so that no random draw can hang CI: far
/// above what any test instance needs, and a failure (not a hang) when a solver
/// stalls. `copath solve` and `copath replan` runs through [`copath`] / [`copath_in`]
/// get it unless the test passes `--time-limit` itself.
pub const TIME_LIMIT: Duration = Duration::from_secs(60);

/// [`TIME_LIMIT`] and no node limit: the limits of a library solve in a test.
pub const LIMITS: Limits = Limits {
    time: Some(TIME_LIMIT),
    nodes: None,
    cancel: None,
};

/// [`TIME_LIMIT`] with a node limit.
pub fn node_limit(nodes: u64) -> Limits {
    Limits {
        time: Some(TIME_LIMIT),
        nodes: Some(nodes),
        cancel: None,
    }
}

/// The proptest configuration of a property test with `cases` cases; shrinking a
/// failure stops after five minutes (each step solves again).
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases,
        max_shrink_time: 300_000,
        ..proptest::test_runner::Config::default()
    }
}

/// A strategy of a test lineup: registry name, options, bounder.
pub type StrategyEntry = (
    &'static str,
    &'static [(&'static str, &'static str)],
    &'static str,
);

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use copath::Limits;

use serde_json::Value;

/// Exit codes of `copath` (src/main.rs `mod exit`).
pub mod exit {
    pub const SOLVED: i32 = 0;
    pub const INTERNAL: i32 = 1;
    pub const USAGE: i32 = 2;
    pub const BAD_INPUT: i32 = 3;
    pub const INFEASIBLE: i32 = 4;
    pub const UNKNOWN: i32 = 5;
    pub const DISAGREE: i32 = 6;
}

/// The outcome of one `copath` run.
#[derive(Debug)]
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// Every stdout line parsed as JSON (panics with the output on a bad line).
    pub fn json_lines(&self) -> Vec<Value> {
        self.stdout
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                serde_json::from_str(l)
                    .unwrap_or_else(|e| panic!("stdout line is not JSON ({e}): {l}\n{self:#?}"))
            })
            .collect()
    }

    /// The single JSON report of a one-file run.
    pub fn report(&self) -> Value {
        let mut lines = self.json_lines();
        assert_eq!(
            lines.len(),
            1,
            "expected exactly one report line: {self:#?}"
        );
        lines.remove(0)
    }

    /// Asserts the exit code, with the whole run in the message.
    pub fn assert_code(&self, code: i32) -> &Self {
        assert_eq!(self.code, code, "unexpected exit code: {self:#?}");
        self
    }

    /// Asserts that stdout holds no report: nothing, or only the JSON Lines records
    /// of instances that failed (`"status": "error"`, with the file and the message).
    pub fn assert_no_report(&self) -> &Self {
        for l in self.stdout.lines().filter(|l| !l.trim().is_empty()) {
            let v: Value = serde_json::from_str(l)
                .unwrap_or_else(|e| panic!("stdout line is not JSON ({e}): {l}\n{self:#?}"));
            assert_eq!(v["status"], "error", "a report for bad input: {self:#?}");
            assert!(v["instance"].is_string() && v["message"].is_string(), "{l}");
        }
        self
    }

    /// Asserts that stderr does not show a Rust panic.
    pub fn assert_no_panic(&self) -> &Self {
        assert!(
            !self.stderr.contains("panicked") && !self.stderr.contains("RUST_BACKTRACE"),
            "copath panicked: {self:#?}"
        );
        self
    }

    /// Asserts that stderr contains every needle.
    pub fn assert_stderr_has(&self, needles: &[&str]) -> &Self {
        for n in needles {
            assert!(self.stderr.contains(n), "stderr lacks {n:?}: {self:#?}");
        }
        self
    }
}

/// The path of the binary under test.
pub fn copath_bin() -> &'static str {
    env!("CARGO_BIN_EXE_copath")
}

/// Runs `copath ARGS` in the current directory (`solve` and `replan` with
/// [`TIME_LIMIT`] unless ARGS give `--time-limit`).
pub fn copath<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    run_in(None, args)
}

/// Runs `copath ARGS` with `dir` as working directory (`solve` and `replan` with
/// [`TIME_LIMIT`] unless ARGS give `--time-limit`).
pub fn copath_in<I, S>(dir: &Path, args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    run_in(Some(dir), args)
}

/// Runs `copath ARGS` with `input` on standard input.
pub fn copath_stdin<I, S>(args: I, input: &str) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    use std::io::Write as _;
    let mut child = Command::new(copath_bin())
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("cannot spawn the copath binary");
    let mut stdin = child.stdin.take().expect("piped stdin");
    // A run that does not read its input closes the pipe: not the test's failure.
    let _ = stdin.write_all(input.as_bytes());
    drop(stdin);
    let out = child.wait_with_output().expect("copath runs");
    Run {
        code: out
            .status
            .code()
            .unwrap_or_else(|| panic!("copath was killed by a signal: {:?}", out.status)),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn run_in<I, S>(dir: Option<&Path>, args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let mut args: Vec<std::ffi::OsString> =
        args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    let limited = args.iter().any(|a| {
        a.to_str()
            .is_some_and(|a| a == "--time-limit" || a.starts_with("--time-limit="))
    });
    if args.first().is_some_and(|a| a == "solve" || a == "replan") && !limited {
        args.push("--time-limit".into());
        args.push(TIME_LIMIT.as_secs().to_string().into());
    }
    let mut cmd = Command::new(copath_bin());
    cmd.args(args)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LOG");
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let out = cmd.output().expect("cannot spawn the copath binary");
    Run {
        code: out
            .status
            .code()
            .unwrap_or_else(|| panic!("copath was killed by a signal: {:?}", out.status)),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// The data folder shipped with the repository (`data/`: TSPLIB with its optima, the
/// OpenStreetMap extracts), or `$COPATH_DATA_DIR` when set.
pub fn data_dir() -> PathBuf {
    let dir = std::env::var_os("COPATH_DATA_DIR")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("data"));
    assert!(
        dir.join("tsplib").is_dir(),
        "data folder {} has no tsplib/; set COPATH_DATA_DIR to the folder holding tsplib/",
        dir.display()
    );
    dir
}

/// A TSPLIB file of the data folder, e.g. `tsplib("burma14")`.
pub fn tsplib(name: &str) -> PathBuf {
    let p = data_dir().join("tsplib").join(format!("{name}.tsp"));
    assert!(p.is_file(), "missing TSPLIB file {}", p.display());
    p
}

/// Writes `contents` to `dir/name` (creating parent folders) and returns the path.
pub fn write(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).expect("create temp folder");
    }
    std::fs::write(&p, contents).expect("write temp file");
    p
}

/// Writes a JSON value to `dir/name`.
pub fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    write(
        dir,
        name,
        serde_json::to_string_pretty(v).expect("serialise"),
    )
}

/// A fresh temporary folder.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("create a temp dir")
}

/// The JSON graph object (the README's "Instance JSON") for `n` nodes and `edges`.
pub fn graph_json(n: usize, directed: bool, edges: &[(usize, usize, f64)]) -> Value {
    serde_json::json!({
        "directed": directed,
        "nodes": (0..n).map(|i| serde_json::json!({"id": i})).collect::<Vec<_>>(),
        "edges": edges
            .iter()
            .map(|&(u, v, c)| serde_json::json!({"from": u, "to": v, "cost": c}))
            .collect::<Vec<_>>(),
    })
}

/// An instance JSON with the graph inline.
pub fn instance_json(
    n: usize,
    directed: bool,
    edges: &[(usize, usize, f64)],
    start: usize,
    dest: usize,
    mandatory: Option<&[usize]>,
) -> Value {
    let mut v = serde_json::json!({
        "graph": graph_json(n, directed, edges),
        "start": start,
        "dest": dest,
    });
    if let Some(m) = mandatory {
        v["constraints"] = serde_json::json!([{"type": "mandatory", "nodes": m}]);
    }
    v
}

/// The cheapest arc `u -> v` among `edges` (both ways when undirected), if any.
/// Self-loops never count: they cannot shorten a walk and graphs drop them.
pub fn arc_cost(directed: bool, edges: &[(usize, usize, f64)], u: usize, v: usize) -> Option<f64> {
    edges
        .iter()
        .filter(|&&(a, b, _)| a != b && ((a, b) == (u, v) || (!directed && (b, a) == (u, v))))
        .map(|&(_, _, c)| c)
        .min_by(f64::total_cmp)
}

/// Checks that `path` is a walk of the graph and returns its cost.
pub fn walk_cost(
    directed: bool,
    edges: &[(usize, usize, f64)],
    path: &[usize],
) -> Result<f64, String> {
    let mut cost = 0.0;
    for w in path.windows(2) {
        match arc_cost(directed, edges, w[0], w[1]) {
            Some(c) => cost += c,
            None => return Err(format!("step {} -> {} is not an edge", w[0], w[1])),
        }
    }
    Ok(cost)
}

/// All-pairs shortest-path costs by Floyd–Warshall (∞ when unreachable).
pub fn floyd_warshall(n: usize, directed: bool, edges: &[(usize, usize, f64)]) -> Vec<Vec<f64>> {
    let mut d = vec![vec![f64::INFINITY; n]; n];
    for (i, row) in d.iter_mut().enumerate() {
        row[i] = 0.0;
    }
    for &(u, v, c) in edges {
        if u == v {
            continue;
        }
        if c < d[u][v] {
            d[u][v] = c;
        }
        if !directed && c < d[v][u] {
            d[v][u] = c;
        }
    }
    for k in 0..n {
        for i in 0..n {
            if d[i][k].is_infinite() {
                continue;
            }
            for j in 0..n {
                let via = d[i][k] + d[k][j];
                if via < d[i][j] {
                    d[i][j] = via;
                }
            }
        }
    }
    d
}

/// Single-source shortest-path costs by a textbook Dijkstra on an adjacency list.
pub fn dijkstra(
    n: usize,
    directed: bool,
    edges: &[(usize, usize, f64)],
    source: usize,
) -> Vec<f64> {
    let mut adj = vec![Vec::new(); n];
    for &(u, v, c) in edges {
        adj[u].push((v, c));
        if !directed {
            adj[v].push((u, c));
        }
    }
    // Costs are >= 0, so `total_cmp` orders keys as the numbers.
    struct Key(f64);
    impl PartialEq for Key {
        fn eq(&self, o: &Self) -> bool {
            self.0.total_cmp(&o.0).is_eq()
        }
    }
    impl Eq for Key {}
    impl PartialOrd for Key {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Key {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0)
        }
    }
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    dist[source] = 0.0;
    heap.push(Reverse((Key(0.0), source)));
    while let Some(Reverse((Key(du), u))) = heap.pop() {
        if std::mem::replace(&mut done[u], true) {
            continue;
        }
        for &(v, c) in &adj[u] {
            let nd = du + c;
            if nd < dist[v] {
                dist[v] = nd;
                heap.push(Reverse((Key(nd), v)));
            }
        }
    }
    dist
}

/// True when `a` and `b` agree within a relative 1e-6 (absolute near zero); ∞ agrees
/// only with ∞ (a relative test alone would accept ∞ against any number).
pub fn close(a: f64, b: f64) -> bool {
    a == b
        || (a.is_finite() && b.is_finite() && (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0))
}

/// A small deterministic generator for fixture graphs (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A node list from a JSON report field (`path` or `order`).
pub fn nodes(v: &Value) -> Vec<usize> {
    v.as_array()
        .unwrap_or_else(|| panic!("expected an array of node ids, got {v}"))
        .iter()
        .map(|x| x.as_u64().expect("node id") as usize)
        .collect()
}

/// The registry, with the plugin crates linked.
pub fn registry() -> &'static copath::Registry {
    copath::link_plugins();
    copath::Registry::global().expect("the plugin registry builds")
}

/// The optimum of `s → m → d` on `graph` by `dp` (within [`LIMITS`]), or infinity when
/// no walk serves `m` (a directed graph).
pub fn dp_optimum_or_infinity(
    graph: &std::sync::Arc<copath::Graph>,
    s: u32,
    d: u32,
    m: Vec<u32>,
) -> f64 {
    let inst = copath::mandatory_instance("sample", std::sync::Arc::clone(graph), s, d, m).unwrap();
    let dp = registry()
        .build_strategy("dp", &copath::PluginOptions::new())
        .unwrap();
    let r = copath::solve(&inst, dp.as_ref(), None, LIMITS).unwrap();
    match r.status {
        copath::Status::Optimal => r.cost.unwrap(),
        copath::Status::Infeasible => f64::INFINITY,
        other => panic!("dp: {other}"),
    }
}

/// [`dp_optimum_or_infinity`] of an instance that must be feasible.
pub fn dp_optimum(graph: &std::sync::Arc<copath::Graph>, s: u32, d: u32, m: Vec<u32>) -> f64 {
    let c = dp_optimum_or_infinity(graph, s, d, m);
    assert!(c.is_finite(), "dp: infeasible");
    c
}

/// The shortest-path cost `s → t` on `graph` (infinity when unreachable).
pub fn shortest(graph: &copath::Graph, s: u32, t: u32) -> f64 {
    let mut dij = copath::Dijkstra::new(graph.node_count());
    dij.run(graph, s, &[]);
    dij.dist(t)
}
