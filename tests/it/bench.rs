//! `copath bench` on tiny instance sets: every file written (and nothing else), the
//! paper's table parses and matches results.jsonl, limits show as T/O, unknown names
//! are refused before any run, and a wrong optimum is caught by the cross-check.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use copath::{
    Closure, Instance, PluginOptions, Result, SearchContext, SearchOutcome, SearchStrategy,
    Solution,
};
use copath_tools::bench::{
    About, BenchInstance, Solver, Summary, cross_check, lineup, load_instances, run_all,
    summary_markdown,
};
use serde_json::Value;

use crate::common::{Run, copath, exit, registry, tempdir, write};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A paper-protocol set on scenario graph `graph`: `pairs` pairs, sizes `sizes`.
fn instance_set(dir: &Path, graph: &str, sizes: &str, pairs: usize) -> PathBuf {
    let out = dir.join(format!("inst-{graph}-{sizes}"));
    let mut args: Vec<OsString> = vec!["gen".into(), "instances".into(), "--graph".into()];
    args.push(
        root()
            .join("scenarios")
            .join(format!("{graph}.json"))
            .into(),
    );
    for a in [
        "--mandatory",
        sizes,
        "--pairs",
        &pairs.to_string(),
        "--seed",
        "2",
        "--out",
    ] {
        args.push(a.into());
    }
    args.push(out.clone().into());
    copath(args).assert_code(exit::SOLVED);
    out
}

fn bench(instances: &Path, out: &Path, extra: &[&str]) -> Run {
    let mut args: Vec<OsString> = vec![
        "bench".into(),
        "--instances".into(),
        instances.into(),
        "--out".into(),
        out.into(),
    ];
    args.extend(extra.iter().map(Into::into));
    copath(args)
}

/// The paper's table of a summary.md: header cells and rows of cells.
fn parse_table(md: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let lines: Vec<&str> = md
        .lines()
        .skip_while(|l| !l.starts_with("| \\|M\\| | instances |"))
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert!(lines.len() >= 3, "no table in summary.md:\n{md}");
    let cells = |l: &str| -> Vec<String> {
        l.trim()
            .trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect()
    };
    let header = cells(lines[0]);
    assert!(lines[1].starts_with("|---:|---:|"), "{}", lines[1]);
    let rows: Vec<Vec<String>> = lines[2..].iter().map(|l| cells(l)).collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "ragged row {r:?}");
    }
    (header, rows)
}

fn results(out: &Path) -> Vec<Value> {
    std::fs::read_to_string(out.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn bench_writes_every_file_and_the_table_matches_the_runs() {
    let dir = tempdir();
    let inst = instance_set(dir.path(), "g1", "5..6", 3);
    let out = dir.path().join("out");
    let run = bench(
        &inst,
        &out,
        &[
            "--strategies",
            "dp,bnb,bnb:pi,astar-mst",
            "--bounders",
            "none,local-search",
            "--timeout",
            "60",
        ],
    );
    run.assert_code(exit::SOLVED).assert_no_panic();
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "nodes.png",
            "nodes.svg",
            "results.jsonl",
            "summary.md",
            "time.png",
            "time.svg"
        ],
        "exactly the outputs, no temporary or partial file"
    );
    for png in ["nodes.png", "time.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
    for svg in ["nodes.svg", "time.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        assert!(
            text.contains("bnb:pi+local-search") && text.contains("astar-mst"),
            "{svg}: legend"
        );
    }

    // results.jsonl: one line per instance and solver, every field of the contract.
    let labels = [
        "dp",
        "bnb+none",
        "bnb+local-search",
        "bnb:pi+none",
        "bnb:pi+local-search",
        "astar-mst",
    ];
    let rs = results(&out);
    assert_eq!(rs.len(), 6 * labels.len());
    for r in &rs {
        for key in [
            "instance",
            "m",
            "solver",
            "strategy",
            "bounder",
            "status",
            "cost",
            "lower_bound",
            "nodes",
            "time_ms",
            "timed_out",
        ] {
            assert!(r.get(key).is_some(), "{key} missing in {r}");
        }
        assert_eq!(r["status"], "optimal", "{r}");
        assert_eq!(r["timed_out"], false);
        assert!(r["time_ms"].as_f64().unwrap() >= 0.0);
        let name = Path::new(r["instance"].as_str().unwrap())
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(
            name.starts_with(&format!("m{:02}-", r["m"].as_u64().unwrap())),
            "{name}"
        );
    }
    let pi = rs.iter().find(|r| r["solver"] == "bnb:pi+none").unwrap();
    assert_eq!(pi["strategy"], "bnb");
    assert_eq!(pi["lower_bound_kind"], "pi");
    assert_eq!(pi["bounder"], "none");
    // Every exact solver found the same optimum on each instance.
    let mut optimum: BTreeMap<&str, f64> = BTreeMap::new();
    for r in &rs {
        let c = r["cost"].as_f64().unwrap();
        let o = *optimum.entry(r["instance"].as_str().unwrap()).or_insert(c);
        assert!(crate::common::close(o, c), "{r}");
    }

    // summary.md: the paper's layout, and each mean is the mean of results.jsonl.
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let (header, rows) = parse_table(&md);
    let mut want = vec!["\\|M\\|".to_string(), "instances".to_string()];
    for l in labels {
        want.push(format!("{l} nodes"));
        want.push(format!("{l} ms"));
    }
    assert_eq!(header, want);
    assert_eq!(rows.len(), 2);
    for row in &rows {
        let m: u64 = row[0].parse().unwrap();
        assert_eq!(row[1], "3", "three instances per |M|");
        for (j, l) in labels.iter().enumerate() {
            let mine: Vec<&Value> = rs
                .iter()
                .filter(|r| r["m"] == m && r["solver"] == *l)
                .collect();
            let mean_nodes = mine
                .iter()
                .map(|r| r["nodes"].as_f64().unwrap())
                .sum::<f64>()
                / 3.0;
            let nodes: f64 = row[2 + 2 * j].parse().unwrap();
            assert!(
                (nodes - mean_nodes).abs() < 0.051,
                "{l} at {m}: {nodes} vs {mean_nodes}"
            );
            let ms: f64 = row[3 + 2 * j].parse().unwrap();
            assert!(ms >= 0.0);
        }
    }
    assert!(md.contains("every proven optimum agrees"));
    assert!(md.contains("(time.svg)") && md.contains("(nodes.svg)"));
    assert!(!md.contains("## Timed-out runs") && !md.contains("## Disagreements"));
    // stdout has the table too.
    assert!(
        run.stdout.contains("| \\|M\\| | instances | dp nodes |"),
        "{}",
        run.stdout
    );
}

#[test]
fn runs_stopped_by_a_limit_are_t_o() {
    let dir = tempdir();
    let inst = instance_set(dir.path(), "g2", "8", 2);
    // A node limit: exact for bnb, deterministic. bnb with π and no incumbent needs
    // hundreds of nodes at |M| = 8; dp checks its budget only every 256 DP rows, so at
    // |M| = 8 (255 rows) it finishes.
    let out = dir.path().join("nodes");
    let run = bench(
        &inst,
        &out,
        &[
            "--strategies",
            "dp,bnb:pi",
            "--bounders",
            "none",
            "--node-limit",
            "10",
        ],
    );
    run.assert_code(exit::SOLVED).assert_no_panic();
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let (header, rows) = parse_table(&md);
    assert_eq!(
        header[2..],
        ["dp nodes", "dp ms", "bnb:pi+none nodes", "bnb:pi+none ms"]
    );
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0][2], "1024.0", "dp finished: 2^8 · 8 / 2 states");
    assert!(rows[0][3].parse::<f64>().is_ok());
    assert_eq!(rows[0][4..], ["T/O", "T/O"]);
    assert!(md.contains("## Timed-out runs"), "{md}");
    assert!(md.contains("| bnb:pi+none | 8 | 2/2 | - | - |"), "{md}");
    for r in results(&out)
        .iter()
        .filter(|r| r["solver"] == "bnb:pi+none")
    {
        assert_eq!(r["timed_out"], true);
        assert_eq!(r["stop_reason"], "node-limit");
        assert_eq!(r["nodes"], 10);
        assert!(r["status"] == "feasible" || r["status"] == "unknown", "{r}");
    }
    // A time limit of 0: bnb reads the clock at its first node (and every 64th) and
    // stops there.
    let out = dir.path().join("time");
    bench(&inst, &out, &["--strategies", "bnb:pi", "--timeout", "0"]).assert_code(exit::SOLVED);
    let (_, rows) = parse_table(&std::fs::read_to_string(out.join("summary.md")).unwrap());
    assert_eq!(rows[0][2..], ["T/O", "T/O"]);
    assert!(
        results(&out)
            .iter()
            .all(|r| r["stop_reason"] == "time-limit")
    );
}

#[test]
fn jobs_change_nothing_but_the_clock() {
    let dir = tempdir();
    let inst = instance_set(dir.path(), "g3", "5..6", 2);
    let strip = |out: &Path| -> Vec<(String, String, String, String, u64)> {
        results(out)
            .iter()
            .map(|r| {
                (
                    r["instance"].to_string(),
                    r["solver"].to_string(),
                    r["status"].to_string(),
                    r["cost"].to_string(),
                    r["nodes"].as_u64().unwrap(),
                )
            })
            .collect()
    };
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let args = ["--strategies", "dp,bnb,astar-mst", "--bounders", "nearest"];
    bench(&inst, &one, &args).assert_code(exit::SOLVED);
    let mut more = args.to_vec();
    more.extend(["--jobs", "2", "--repeat", "3"]);
    bench(&inst, &two, &more).assert_code(exit::SOLVED);
    assert_eq!(strip(&one), strip(&two));
}

#[test]
fn unknown_names_and_bad_input_are_refused_before_any_run() {
    let dir = tempdir();
    let inst = instance_set(dir.path(), "g1", "5", 1);
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 6] = [
        (&["--strategies", "dp,nope"], "unknown strategy `nope`"),
        (&["--bounders", "none,nope"], "unknown bounder `nope`"),
        (&["--strategies", "dp:pi"], "dp takes no lower bound"),
        (&["--strategies", "bnb:nope"], "lower-bound"),
        (&["--strategies", ""], "empty"),
        (&["--option", "lower-bound=nope"], "lower-bound"),
    ];
    for (extra, needle) in cases {
        bench(&inst, &out, extra)
            .assert_code(exit::BAD_INPUT)
            .assert_no_panic()
            .assert_stderr_has(&[needle]);
        assert!(!out.exists(), "{extra:?} wrote {}", out.display());
    }
    bench(&inst, &out, &["--jobs", "0"]).assert_code(exit::USAGE);
    bench(&inst, &out, &["--timeout", "-1"]).assert_code(exit::USAGE);
    // Missing or empty folders, a broken instance.
    bench(&dir.path().join("nowhere"), &out, &[]).assert_code(exit::BAD_INPUT);
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    bench(&empty, &out, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["holds no instance"]);
    let broken = dir.path().join("broken");
    write(
        &broken,
        "a.json",
        "{\"start\": 0, \"dest\": 1, \"graph_file\": \"g.json\"}",
    );
    bench(&broken, &out, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["g.json"]);
    assert!(!out.exists());
}

#[test]
fn a_single_instance_file_and_the_model_shorthand() {
    let dir = tempdir();
    let inst = instance_set(dir.path(), "g1", "5", 1);
    let file = std::fs::read_dir(&inst)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap() != "graph.json")
        .unwrap();
    let out = dir.path().join("out");
    // --model is passed as option `model`: without a bounder that reads it, it is an
    // error (it used to be ignored silently), and nothing is written.
    bench(
        &file,
        &out,
        &["--strategies", "bnb", "--model", "no-such-model.pt"],
    )
    .assert_code(exit::BAD_INPUT)
    .assert_no_panic()
    .assert_stderr_has(&[
        "--model is not used by strategy bnb or bounder none",
        "bounder gcn",
    ]);
    assert!(!out.exists());
    bench(&file, &out, &["--strategies", "bnb"]).assert_code(exit::SOLVED);
    assert_eq!(results(&out).len(), 1);
}

/// Claims the index order of the mandatory nodes is optimal: consistent path and cost,
/// so only a cross-check can catch it.
#[derive(Debug, Clone)]
struct ClaimsIndexOrderIsOptimal;

impl SearchStrategy for ClaimsIndexOrderIsOptimal {
    fn name(&self) -> &str {
        "test-wrong"
    }

    fn solve(&self, ctx: &SearchContext<'_>) -> Result<SearchOutcome> {
        let c: &Closure = ctx.closure()?;
        let order: Vec<usize> = (1..=c.mandatory_count()).collect();
        let cost = c.order_cost(&order);
        Ok(SearchOutcome::optimal(
            Solution::Order(copath::framework::Terminal::from_indices(&order)),
            cost,
            1,
        ))
    }
}

#[test]
fn a_wrong_optimum_is_named_in_the_summary() {
    let dir = tempdir();
    let inst_dir = instance_set(dir.path(), "g2", "8", 3);
    let instances = load_instances(&inst_dir).unwrap();
    assert_eq!(instances.len(), 3);
    assert!(instances.iter().all(|i| i.mandatory == 8));
    let mut solvers = lineup(
        registry(),
        &["dp".into()],
        &["none".into()],
        &PluginOptions::new(),
    )
    .unwrap();
    let mut wrong: Solver = solvers[0].clone();
    wrong.label = "test-wrong".into();
    wrong.strategy_name = "test-wrong".into();
    wrong.strategy = Box::new(ClaimsIndexOrderIsOptimal);
    solvers.push(wrong);
    let runs = run_all(
        &instances,
        &solvers,
        copath_tools::bench::RunOptions::new(crate::common::LIMITS),
        |_| {},
    );
    let d = cross_check(&runs);
    assert!(!d.is_empty(), "index order is optimal on every instance?");
    let summary = Summary::new(&runs, &solvers);
    let about = About {
        instances: inst_dir.display().to_string(),
        timeout: std::time::Duration::from_secs(1),
        node_limit: None,
        jobs: 1,
        repeat: 1,
        wall: std::time::Duration::ZERO,
    };
    let md = summary_markdown(&about, &summary, &runs, &d);
    assert!(md.contains("**DISAGREEMENT on"), "{md}");
    assert!(md.contains("## Disagreements"));
    for x in &d {
        assert!(md.contains(&format!("`{}`", x.instance)), "{md}");
        assert!(
            x.problems.iter().any(|p| p.contains("test-wrong")),
            "{:?}",
            x.problems
        );
    }
    // An instance built in memory benches the same way.
    let one = Instance::load(Path::new(&instances[0].file)).unwrap();
    let b = BenchInstance::new("mem", &one);
    assert_eq!(b.mandatory, 8);
}
