//! Benchmark (not a test): the terminal closure on a large generated graph, by
//! Dijkstra and by a contraction hierarchy, with preprocessing time, cache size,
//! load times and peak memory.
//!
//! ```text
//! cargo run --release --example closure_scale -- [grid|road] NODES M [CACHE_DIR]
//! cargo run --release --example closure_scale -- load GRAPH.json
//! cargo run --release --example closure_scale -- snap NODES
//! ```
//! Runs once and prints one line per measurement; checks that both closures agree.
//! `load` times reading a JSON graph file directly and through its binary cache;
//! `snap` times resolving 100 `@X,Y` references on a road-like graph (through the
//! spatial index, and by a linear scan for comparison).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use copath::{Closure, ContractionHierarchy, LimitClock, NodeId};
use copath_generate as generate;

fn peak_mib() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l.split_whitespace().nth(1).unwrap_or("?").to_string())
        })
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or_else(|| "?".into(), |kb| format!("{:.0} MiB", kb / 1024.0))
}

/// CPU seconds of this process so far, all threads (user + system, from
/// /proc/self/stat in clock ticks of 10 ms): on a shared machine the wall clock
/// measures the other users' load as much as the code.
fn cpu_secs() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the parenthesised command name; utime and stime are 14, 15.
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = args.first().map_or("grid", String::as_str);
    if kind == "load" {
        use copath::framework::formats::{binary, read_graph, read_graph_cached};
        let path = PathBuf::from(args.get(1).context("load GRAPH.json")?);
        let _ = std::fs::remove_file(binary::cache_path(&path));
        let t = Instant::now();
        let g = read_graph(&path)?;
        println!(
            "json load: {:.3} s ({} nodes)",
            t.elapsed().as_secs_f64(),
            g.node_count()
        );
        let t = Instant::now();
        let _ = read_graph_cached(&path)?;
        println!(
            "json load + binary cache write: {:.3} s",
            t.elapsed().as_secs_f64()
        );
        let t = Instant::now();
        let h = read_graph_cached(&path)?;
        println!(
            "binary cache load: {:.3} s ({:.1} MB), same graph: {}",
            t.elapsed().as_secs_f64(),
            std::fs::metadata(binary::cache_path(&path))?.len() as f64 / 1e6,
            h.fingerprint() == g.fingerprint()
        );
        println!("peak memory: {}", peak_mib());
        return Ok(());
    }
    if kind == "snap" {
        // Snapping @X,Y references through the graph's spatial index: 100 random
        // points, against the linear scan the index replaced.
        let n: usize = args.get(1).map_or(Ok(1_000_000), |s| s.parse())?;
        let g = generate::road_like(n, 1);
        let xy = g.coords().context("road-like graphs have coordinates")?;
        let mut rng = generate::Rng::new(3);
        let points: Vec<[f64; 2]> = (0..100)
            .map(|_| {
                let p = xy[rng.below(n)];
                [p[0] + 1.0, p[1] - 1.0]
            })
            .collect();
        let refs: Vec<String> = points
            .iter()
            .map(|p| format!("@{},{}", p[0], p[1]))
            .collect();
        let t = Instant::now();
        let first = copath::framework::noderef::resolve(&g, &refs[0], "--mandatory")?;
        let build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut got = vec![first];
        for r in &refs[1..] {
            got.push(copath::framework::noderef::resolve(&g, r, "--mandatory")?);
        }
        let rest = t.elapsed().as_secs_f64();
        println!(
            "snap 100 coordinates on {n} nodes: {:.3} s (first, with the index build: {build:.3} s; the other 99: {:.3} ms each)",
            build + rest,
            1e3 * rest / 99.0
        );
        // The linear scan of every node, as before the index: same answers?
        let t = Instant::now();
        let scanned: Vec<NodeId> = points
            .iter()
            .map(|p| {
                let mut best = (0, f64::INFINITY);
                for (u, q) in xy.iter().enumerate() {
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    if d < best.1 {
                        best = (u as NodeId, d);
                    }
                }
                best.0
            })
            .collect();
        println!(
            "linear scan of the same 100: {:.3} s; same nodes: {}",
            t.elapsed().as_secs_f64(),
            scanned == got
        );
        return Ok(());
    }
    let n: usize = args.get(1).map_or(Ok(1_000_000), |s| s.parse())?;
    let m: usize = args.get(2).map_or(Ok(100), |s| s.parse())?;
    let dir = PathBuf::from(args.get(3).map_or("/tmp", String::as_str));
    let t = Instant::now();
    let g = match kind {
        "road" => generate::road_like(n, 1),
        _ => generate::grid(n, 1),
    };
    // ONE_WAY=SHARE: a directed copy with that share of the streets one-way (either
    // way, seed 5), for the directed hierarchy's closure.
    let one_way: Option<f64> = std::env::var("ONE_WAY").ok().and_then(|s| s.parse().ok());
    let g = match one_way {
        Some(share) => generate::one_way(&g, share, 5),
        None => g,
    };
    let kind = match one_way {
        Some(share) => format!("{kind}_oneway{share}"),
        None => kind.to_string(),
    };
    println!(
        "graph {kind}: {} nodes, {} arcs, generated in {:.2} s",
        g.node_count(),
        g.arc_count(),
        t.elapsed().as_secs_f64()
    );
    let mut rng = generate::Rng::new(7);
    let terminals: Vec<NodeId> = (0..m + 2).map(|_| rng.below(n) as NodeId).collect();
    let clock = LimitClock::unlimited();

    // SKIP_DIJKSTRA=1 times the hierarchy alone (no Dijkstra closure to compare).
    let d = if std::env::var_os("SKIP_DIJKSTRA").is_some() {
        None
    } else {
        let t = Instant::now();
        let d = Closure::with_dijkstra(&g, &terminals, &clock).context("no limit")?;
        println!(
            "closure dijkstra |M|={m}: {:.3} s",
            t.elapsed().as_secs_f64()
        );
        Some(d)
    };

    let cache = dir.join(format!("closure_scale_{kind}_{n}.ch"));
    // KEEP_CACHE=1 keeps the hierarchy between runs (to time queries alone).
    let keep = std::env::var_os("KEEP_CACHE").is_some();
    if !keep {
        let _ = std::fs::remove_file(&cache);
    }
    // CORE_DEGREE=D sets the core threshold (default: the library's).
    let core_degree = match std::env::var("CORE_DEGREE") {
        Ok(d) => d.parse().context("CORE_DEGREE is a number")?,
        Err(_) => copath::framework::hierarchy::CORE_DEGREE,
    };
    let t = Instant::now();
    let ch = if cache.exists() {
        ContractionHierarchy::load_or_build(&g, &cache)?.0
    } else {
        let ch = ContractionHierarchy::build_with_core_degree(&g, core_degree);
        copath::framework::formats::write_atomic(&cache, &ch.to_bytes())?;
        ch
    };
    println!(
        "ch preprocessing (core degree {core_degree}): {:.2} s, {} arcs with shortcuts, core {} nodes, cache {:.1} MB",
        t.elapsed().as_secs_f64(),
        ch.arc_count(),
        ch.core_size(),
        std::fs::metadata(&cache).map(|m| m.len()).unwrap_or(0) as f64 / 1e6
    );
    let t = Instant::now();
    let (ch, outcome) = ContractionHierarchy::load_or_build(&g, &cache)?;
    println!(
        "ch cache load: {:.3} s ({outcome:?})",
        t.elapsed().as_secs_f64()
    );
    let ch = Arc::new(ch);
    // Repeated: the machine is shared, so the median of five runs is reported.
    let mut times = Vec::new();
    let mut h = None;
    let cpu = cpu_secs();
    for _ in 0..5 {
        let t = Instant::now();
        h = Some(Closure::with_hierarchy(&ch, &terminals, &clock).context("no limit")?);
        times.push(t.elapsed().as_secs_f64());
    }
    let h = h.context("five runs")?;
    times.sort_by(f64::total_cmp);
    println!(
        "closure ch |M|={m}: {:.3} s (median of 5; min {:.3} s, max {:.3} s; {:.3} s of CPU each)",
        times[2],
        times[0],
        times[4],
        (cpu_secs() - cpu) / 5.0
    );
    // CHECK_FILE=PATH: the closure's costs, bit for bit, against the ones an earlier
    // run wrote there (written when the file does not exist yet), and the expanded
    // walk's cost likewise: a faster query must give the very same answers.
    if let Some(path) = std::env::var_os("CHECK_FILE") {
        let t_ = terminals.len();
        let mine: Vec<u64> = (0..t_ * t_)
            .map(|k| h.cost(k / t_, k % t_).to_bits())
            .collect();
        match std::fs::read_to_string(&path) {
            Ok(s) => {
                let theirs: Vec<u64> = s
                    .split_whitespace()
                    .filter_map(|w| w.parse().ok())
                    .collect();
                let differ = mine.iter().zip(&theirs).filter(|(a, b)| a != b).count();
                // The largest difference relative to the cost (floating-point
                // association differs between query methods).
                let worst = mine
                    .iter()
                    .zip(&theirs)
                    .map(|(&a, &b)| {
                        let (a, b) = (f64::from_bits(a), f64::from_bits(b));
                        if a == b {
                            0.0
                        } else {
                            (a - b).abs() / a.abs().max(b.abs())
                        }
                    })
                    .fold(0.0f64, f64::max);
                println!(
                    "check against {}: {} entries, {differ} differ (by at most {worst:.1e} of the cost){}",
                    PathBuf::from(&path).display(),
                    mine.len(),
                    if theirs.len() == mine.len() {
                        ""
                    } else {
                        " (sizes differ!)"
                    }
                );
            }
            Err(_) => {
                let s: Vec<String> = mine.iter().map(u64::to_string).collect();
                std::fs::write(&path, s.join("\n"))?;
                println!("check file written: {}", PathBuf::from(&path).display());
            }
        }
    }
    let t = Instant::now();
    let order: Vec<usize> = (1..=m).collect();
    let walk = h.expand(&order).context("reachable")?;
    println!(
        "expand {} legs: {:.3} s ({} nodes, order cost {})",
        m + 1,
        t.elapsed().as_secs_f64(),
        walk.len(),
        h.order_cost(&order)
    );
    if let Some(d) = d {
        let worst = (0..terminals.len())
            .flat_map(|i| (0..terminals.len()).map(move |j| (i, j)))
            .map(|(i, j)| (d.cost(i, j) - h.cost(i, j)).abs() / d.cost(i, j).max(1.0))
            .fold(0.0, f64::max);
        println!("max relative difference ch vs dijkstra: {worst:e}");
    }
    println!("peak memory: {}", peak_mib());
    if !keep {
        let _ = std::fs::remove_file(&cache);
    }
    Ok(())
}
