//! Reliability (issue 13), through the binary: hostile headers are refused before they
//! cost memory, lenient JSON is strict, outputs never clobber an input or a special
//! file, interrupted writes leave nothing behind, ignored options are errors, and
//! limits stop the `local-search` kicks. Each case failed before its fix.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::json;

use crate::common::{
    Run, copath, copath_bin, exit, graph_json, tempdir, tsplib, write, write_json,
};

/// `copath solve ARGS` must refuse with exit 3, no report, no panic, and every needle
/// on stderr.
fn refused<S: AsRef<OsStr>>(args: &[S], needles: &[&str]) -> Run {
    let mut all: Vec<&OsStr> = vec![OsStr::new("solve")];
    all.extend(args.iter().map(AsRef::as_ref));
    let run = copath(all);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(needles);
    run.assert_no_report();
    run
}

/// A two-node instance naming `graph_file`.
fn with_graph_file(dir: &Path, name: &str, graph_file: &str) -> PathBuf {
    write_json(
        dir,
        name,
        &json!({"graph_file": graph_file, "start": 0, "dest": 1}),
    )
}

fn small() -> serde_json::Value {
    json!({
        "graph": graph_json(3, false, &[(0, 1, 1.0), (1, 2, 1.0)]),
        "start": 0,
        "dest": 2,
        "constraints": [{"type": "mandatory", "nodes": [1]}],
    })
}

#[test]
fn hostile_dimacs_headers_are_refused_before_allocating() {
    let dir = tempdir();
    for (gr, needle) in [
        // Used to panic with a capacity overflow (exit 101) or abort (134).
        ("p sp 2 18446744073709551615\na 1 2 1\n", "holds at most"),
        ("p sp 18446744073709551615 1\na 1 2 1\n", "can name at most"),
        ("p sp 18446744073709551616 1\na 1 2 1\n", "bad node count"),
        ("p sp 4294967295 1\na 1 2 1\n", "can name at most"),
        ("p sp 999999999999 1\na 1 2 1\n", "can name at most"),
    ] {
        write(dir.path(), "g.gr", gr);
        let inst = with_graph_file(dir.path(), "i.json", "g.gr");
        refused(&[&inst], &["g.gr", "line 1", needle]);
    }
}

#[test]
fn hostile_tsplib_dimensions_are_refused() {
    let dir = tempdir();
    // The 110-byte file whose n*n wrapped to 0 and then grew without bound.
    let f = write(
        dir.path(),
        "wrap.tsp",
        "NAME: wrap\nTYPE: TSP\nDIMENSION: 4294967296\nEDGE_WEIGHT_TYPE: EXPLICIT\n\
         EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\nEOF\n",
    );
    refused(&[&f], &["wrap.tsp", "DIMENSION 4294967296 is above"]);
    for d in ["18446744073709551615", "100000000"] {
        let f = write(
            dir.path(),
            "big.tsp",
            format!(
                "NAME: big\nTYPE: TSP\nDIMENSION: {d}\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\nEOF\n"
            ),
        );
        refused(&[&f], &["big.tsp", "DIMENSION"]);
    }
}

#[cfg(unix)]
#[test]
fn a_device_as_graph_file_is_refused_unread() {
    let dir = tempdir();
    let inst = with_graph_file(dir.path(), "zero.json", "/dev/zero");
    refused(&[&inst], &["/dev/zero", "character device"]);
}

#[test]
fn duplicate_keys_inside_a_constraint_are_refused() {
    let dir = tempdir();
    let f = write(
        dir.path(),
        "dup.json",
        r#"{"graph": {"nodes": [{"id": 0}, {"id": 1}], "edges": [{"from": 0, "to": 1, "cost": 1}]},
            "start": 0, "dest": 1,
            "constraints": [{"type": "budget", "max": 0.5, "type": "mandatory", "nodes": [1]}]}"#,
    );
    refused(&[&f], &["dup.json", "duplicate key `type`", "line 3"]);
}

#[test]
fn a_json_array_is_not_an_instance() {
    let dir = tempdir();
    let f = write(
        dir.path(),
        "array.json",
        r#"[null, {"nodes": [{"id": 0}, {"id": 1}]}, null, 0, 1, []]"#,
    );
    refused(&[&f], &["array.json", "expected an instance object"]);
}

#[test]
fn dimacs_coordinates_must_be_finite() {
    let dir = tempdir();
    write(dir.path(), "g.gr", "p sp 2 1\na 1 2 1\n");
    for co in ["v 1 nan 0\nv 2 0 0\n", "v 1 0 0\nv 2 inf 0\n"] {
        write(dir.path(), "g.co", co);
        let inst = with_graph_file(dir.path(), "i.json", "g.gr");
        refused(&[&inst], &["g.co", "finite"]);
    }
}

#[test]
fn a_byte_order_mark_is_skipped_and_upper_case_tsp_is_tsplib() {
    let dir = tempdir();
    let mut bytes = b"\xef\xbb\xbf".to_vec();
    bytes.extend(serde_json::to_vec(&small()).unwrap());
    let f = write(dir.path(), "bom.json", bytes);
    let run = copath([OsStr::new("solve"), f.as_os_str()]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert_eq!(run.report()["cost"].as_f64(), Some(2.0));

    let upper = dir.path().join("BURMA14.TSP");
    std::fs::copy(tsplib("burma14"), &upper).unwrap();
    let run = copath([
        OsStr::new("solve"),
        upper.as_os_str(),
        OsStr::new("--time-limit"),
        OsStr::new("60"),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert_eq!(run.report()["cost"].as_f64(), Some(3323.0));
}

#[test]
fn messages_say_what_is_wrong() {
    let dir = tempdir();
    let f = write_json(dir.path(), "ok.json", &small());
    let run = copath([
        OsStr::new("solve"),
        f.as_os_str(),
        OsStr::new("--time-limit"),
        OsStr::new("1e30"),
    ]);
    run.assert_code(exit::USAGE)
        .assert_stderr_has(&["too long", "leave the limit out"]);
    assert!(!run.stderr.contains("must be finite"), "{run:#?}");

    let empty = write_json(
        dir.path(),
        "empty.json",
        &json!({"graph": {"nodes": []}, "start": 0, "dest": 0}),
    );
    let run = refused(&[&empty], &["empty.json", "no nodes"]);
    assert!(!run.stderr.contains("0..0"), "{run:#?}");

    let g = write_json(
        dir.path(),
        "g.json",
        &graph_json(4, false, &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0)]),
    );
    let out = dir.path().join("set");
    let run = copath([
        OsStr::new("gen"),
        OsStr::new("instances"),
        OsStr::new("--graph"),
        g.as_os_str(),
        OsStr::new("--mandatory"),
        OsStr::new("1"),
        OsStr::new("--pairs"),
        OsStr::new("0"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["--pairs 0", "at least 1"]);
    assert!(!out.exists());
}

#[test]
fn options_no_plugin_reads_are_errors() {
    let dir = tempdir();
    let f = write_json(dir.path(), "ok.json", &small());
    let file = f.to_str().unwrap();
    refused(
        &[file, "--option", "foo=bar"],
        &["--option foo=", "not used by strategy auto"],
    );
    for strategy in ["dp", "astar-mst"] {
        refused(
            &[file, "--strategy", strategy, "--lower-bound", "pi"],
            &[
                "--lower-bound",
                &format!("strategy {strategy}"),
                "strategy bnb",
            ],
        );
    }
    refused(
        &[
            file,
            "--bounder",
            "local-search",
            "--model",
            "m.safetensors",
        ],
        &["--model", "bounder local-search", "bounder gcn"],
    );
    // What the plugins do read still passes.
    let run = copath([
        "solve",
        file,
        "--strategy",
        "bnb",
        "--lower-bound",
        "pi",
        "--bounder",
        "local-search",
        "--option",
        "kicks=3",
        "--time-limit",
        "60",
    ]);
    run.assert_code(exit::SOLVED);
}

#[test]
fn svg_never_overwrites_an_input() {
    let dir = tempdir();
    let f = write_json(dir.path(), "x.json", &small());
    let before = std::fs::read(&f).unwrap();
    refused(
        &[f.as_path(), Path::new("--svg"), f.as_path()],
        &["refusing to write", "input"],
    );
    assert_eq!(
        std::fs::read(&f).unwrap(),
        before,
        "the instance was overwritten"
    );
    // The same file by another name, and the graph file it names.
    let other = dir.path().join("sub/../x.json");
    std::fs::create_dir_all(dir.path().join("sub")).unwrap();
    refused(
        &[f.as_path(), Path::new("--svg"), other.as_path()],
        &["refusing to write"],
    );
    write_json(dir.path(), "g.json", &graph_json(2, false, &[(0, 1, 1.0)]));
    let inst = with_graph_file(dir.path(), "i.json", "g.json");
    let g = dir.path().join("g.json");
    let graph_before = std::fs::read(&g).unwrap();
    refused(
        &[inst.as_path(), Path::new("--svg"), g.as_path()],
        &["refusing to write", "g.json"],
    );
    assert_eq!(std::fs::read(&g).unwrap(), graph_before);
}

#[cfg(unix)]
#[test]
fn svg_refuses_special_files_and_writes_through_links() {
    let dir = tempdir();
    let f = write_json(dir.path(), "x.json", &small());
    let fifo = dir.path().join("pipe.svg");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    refused(
        &[f.as_path(), Path::new("--svg"), fifo.as_path()],
        &["pipe.svg", "FIFO"],
    );
    let meta = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(
        std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()),
        "the FIFO was replaced"
    );

    let real = write(dir.path(), "real.svg", "old");
    let link = dir.path().join("link.svg");
    std::os::unix::fs::symlink("real.svg", &link).unwrap();
    let run = copath([
        OsStr::new("solve"),
        f.as_os_str(),
        OsStr::new("--svg"),
        link.as_os_str(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(std::fs::read_to_string(&real).unwrap().contains("<svg"));
}

#[test]
fn bench_refuses_a_folder_with_earlier_results() {
    let dir = tempdir();
    let inst = write_json(dir.path(), "i.json", &small());
    let out = write(dir.path(), "out/results.jsonl", "{\"stale\": true}\n")
        .parent()
        .unwrap()
        .to_path_buf();
    let run = copath([
        OsStr::new("bench"),
        OsStr::new("--instances"),
        inst.as_os_str(),
        OsStr::new("--strategies"),
        OsStr::new("dp"),
        OsStr::new("--timeout"),
        OsStr::new("10"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["earlier run", "results.jsonl"]);
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(names.len(), 1, "bench wrote beside stale results");
    assert_eq!(
        std::fs::read_to_string(out.join("results.jsonl")).unwrap(),
        "{\"stale\": true}\n"
    );
}

/// Entries of `dir` whose name starts with `prefix`.
fn entries(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix))
        })
        .collect()
}

/// Starts `copath ARGS`, waits (at most two minutes) for a temporary entry `prefix*`
/// in `dir`, sends SIGINT, and returns the exit code. Whatever the timing, nothing
/// named `prefix*` may be left behind.
#[cfg(unix)]
fn interrupt_when_temp_appears(dir: &Path, prefix: &str, args: &[&OsStr]) -> Option<i32> {
    let mut child = Command::new(copath_bin())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut signalled = false;
    while Instant::now() < deadline {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if !signalled && !entries(dir, prefix).is_empty() {
            let ok = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(ok.success());
            signalled = true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    if child.try_wait().unwrap().is_none() {
        let _ = child.kill();
        panic!("copath did not stop within two minutes");
    }
    let status = child.wait().unwrap();
    assert!(
        signalled,
        "the run ended before its temporary file appeared"
    );
    let left = entries(dir, prefix);
    assert!(left.is_empty(), "left behind: {left:?}");
    status.code()
}

#[cfg(unix)]
#[test]
fn interrupted_gen_graph_leaves_no_temporary_file() {
    let dir = tempdir();
    // Big enough that the write takes a while after the temporary file appears.
    let code = interrupt_when_temp_appears(
        dir.path(),
        ".big.json.",
        &[
            OsStr::new("gen"),
            OsStr::new("graph"),
            OsStr::new("--kind"),
            OsStr::new("grid"),
            OsStr::new("--nodes"),
            OsStr::new("3000000"),
            OsStr::new("--out"),
            OsStr::new("big.json"),
        ],
    );
    assert_eq!(code, Some(130), "interrupted runs exit 130");
    assert!(!dir.path().join("big.json").exists());
}

#[cfg(unix)]
#[test]
fn interrupted_gen_instances_leaves_no_temporary_folder() {
    let dir = tempdir();
    let g = dir.path().join("g.json");
    copath([
        OsStr::new("gen"),
        OsStr::new("graph"),
        OsStr::new("--kind"),
        OsStr::new("geometric"),
        OsStr::new("--nodes"),
        OsStr::new("60"),
        OsStr::new("--out"),
        g.as_os_str(),
    ])
    .assert_code(exit::SOLVED);
    // 60 * 59 pairs * 8 sizes * 8 draws: far more files than are written before the
    // interrupt lands.
    let code = interrupt_when_temp_appears(
        dir.path(),
        ".set.tmp",
        &[
            OsStr::new("gen"),
            OsStr::new("instances"),
            OsStr::new("--graph"),
            OsStr::new("g.json"),
            OsStr::new("--protocol"),
            OsStr::new("all"),
            OsStr::new("--mandatory"),
            OsStr::new("5..12"),
            OsStr::new("--per-pair"),
            OsStr::new("8"),
            OsStr::new("--out"),
            OsStr::new("set"),
        ],
    );
    assert_eq!(code, Some(130), "interrupted runs exit 130");
    assert!(!dir.path().join("set").exists());
}

/// The local-search kicks read the clock: with a huge kick count and a short limit
/// the run ends (a status, not a hang). Not a timing assertion: the watchdog only
/// turns a hang into a failure.
#[test]
fn local_search_kicks_stop_at_the_time_limit() {
    let dir = tempdir();
    let g = dir.path().join("g.json");
    copath([
        OsStr::new("gen"),
        OsStr::new("graph"),
        OsStr::new("--kind"),
        OsStr::new("geometric"),
        OsStr::new("--nodes"),
        OsStr::new("400"),
        OsStr::new("--out"),
        g.as_os_str(),
    ])
    .assert_code(exit::SOLVED);
    let m: Vec<usize> = (1..61).map(|i| i * 6).collect();
    let inst = write_json(
        dir.path(),
        "i.json",
        &json!({"graph_file": "g.json", "start": 0, "dest": 399,
                "constraints": [{"type": "mandatory", "nodes": m}]}),
    );
    let mut child = Command::new(copath_bin())
        .args([
            OsStr::new("solve"),
            inst.as_os_str(),
            OsStr::new("--strategy"),
            OsStr::new("bnb"),
            OsStr::new("--bounder"),
            OsStr::new("local-search"),
            OsStr::new("--option"),
            OsStr::new("kicks=1000000000"),
            OsStr::new("--time-limit"),
            OsStr::new("0.5"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("local-search ignored the time limit");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["status"], "feasible", "{report}");
    assert_eq!(report["order"].as_array().unwrap().len(), 60);
}

#[test]
fn a_limit_of_zero_stops_every_strategy_before_any_proof() {
    // Small enough that any strategy would prove it at once without the limit.
    let file = crate::common::tsplib("burma14");
    for strategy in ["dp", "bnb", "astar-mst", "milp", "auto"] {
        let run = copath([
            "solve".as_ref(),
            file.as_os_str(),
            "--strategy".as_ref(),
            strategy.as_ref(),
            "--time-limit".as_ref(),
            "0".as_ref(),
        ]);
        run.assert_no_panic();
        let r = run.report();
        assert_ne!(
            r["status"], "optimal",
            "{strategy} proved under a limit of 0: {r}"
        );
        assert_eq!(r["stats"]["stop_reason"], "time-limit", "{strategy}: {r}");
    }
}

#[test]
fn astar_mst_stops_at_its_memory_budget_with_a_bound() {
    // gr48's tour (|M| = 47) takes far more than 1 MiB of planning states.
    let file = crate::common::tsplib("gr48");
    let run = copath([
        "solve".as_ref(),
        file.as_os_str(),
        "--strategy".as_ref(),
        "astar-mst".as_ref(),
        "--option".as_ref(),
        "memory=1".as_ref(),
        "--time-limit".as_ref(),
        "60".as_ref(),
    ]);
    run.assert_no_panic();
    let r = run.report();
    assert_eq!(r["status"], "unknown", "{r}");
    assert_eq!(r["stats"]["stop_reason"], "memory-limit", "{r}");
    assert!(r["lower_bound"].as_f64().is_some(), "{r}");
}

#[test]
fn dp_refuses_a_table_the_system_cannot_give() {
    // gr48's tour has |M| = 47: its table needs 2^47 * 47 * 8 bytes (about 48 PiB).
    // With the budget raised past it the allocation itself must fail cleanly.
    let file = crate::common::tsplib("gr48");
    let run = copath([
        "solve".as_ref(),
        file.as_os_str(),
        "--strategy".as_ref(),
        "dp".as_ref(),
        "--option".as_ref(),
        "memory=18446744073709551615".as_ref(),
        "--time-limit".as_ref(),
        "60".as_ref(),
    ]);
    run.assert_no_panic();
    assert_ne!(run.code, 134, "aborted: {}", run.stderr);
    assert!(run.stderr.contains("dp"), "{}", run.stderr);
}
