//! The dp memory guard: an instance whose table exceeds the budget is refused before
//! any allocation, with a message that names the option, instead of running out of
//! memory.

use std::ffi::OsStr;

use copath::{Error, PluginOptions};

use crate::common::{copath, exit, registry, tsplib};

fn solve_with_memory(strategy: &str, mib: &str, name: &str) -> crate::common::Run {
    let file = tsplib(name);
    copath([
        OsStr::new("solve"),
        "--strategy".as_ref(),
        strategy.as_ref(),
        "--option".as_ref(),
        format!("memory={mib}").as_ref(),
        file.as_os_str(),
    ])
}

#[test]
fn tiny_budget_refuses_large_mandatory_sets() {
    // ulysses22: |M| = 21, a table of 2^21 * 21 * 8 bytes = 336 MiB.
    let run = solve_with_memory("dp", "1", "ulysses22");
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_stderr_has(&["ulysses22.tsp", "memory", "|M| = 21", "1 MiB"]);
    run.assert_no_report();
    // ulysses16: |M| = 15 needs 3.75 MiB.
    solve_with_memory("dp", "1", "ulysses16")
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["memory", "|M| = 15"]);
}

#[test]
fn auto_does_not_pick_a_dp_that_does_not_fit() {
    // With dp's table over budget, auto must delegate elsewhere and still prove.
    let run = solve_with_memory("auto", "1", "ulysses22");
    run.assert_code(exit::SOLVED).assert_no_panic();
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["cost"].as_f64(), Some(7013.0));
    assert_ne!(r["stats"]["delegate"], "dp");
}

#[test]
fn budget_is_a_bound_not_a_ban() {
    // burma14: |M| = 13 needs 2^13 * 13 * 8 bytes = 0.8 MiB, within 1 MiB.
    let run = solve_with_memory("dp", "1", "burma14");
    run.assert_code(exit::SOLVED).assert_no_panic();
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["cost"].as_f64(), Some(3323.0));
}

#[test]
fn bad_memory_option_is_bad_input() {
    let run = solve_with_memory("dp", "lots", "burma14");
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_stderr_has(&["option `memory`", "lots"]);
}

#[test]
fn library_reports_too_large() {
    copath::link_plugins();
    let inst = copath::Instance::load(&tsplib("ulysses22")).expect("loads");
    let dp = registry()
        .build_strategy("dp", &PluginOptions::new().with("memory", "1"))
        .expect("dp builds");
    match copath::solve(&inst, dp.as_ref(), None, crate::common::LIMITS) {
        Err(e @ Error::TooLarge { .. }) => {
            assert!(e.to_string().contains("memory"), "{e}");
            assert!(!e.is_input_error());
        }
        other => panic!("expected a TooLarge error, got {other:?}"),
    }
}
