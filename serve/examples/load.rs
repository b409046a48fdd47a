//! A bounded local load generator for `copath serve`: starts the service on a free
//! loopback port with `scenarios/g2.json` loaded as `g2`, sends a fixed number of
//! small solves (|M| = 5, seeded random tasks, 1 s limit each) from a few client
//! threads, and prints throughput and latency percentiles.
//!
//! ```text
//! cargo run --release -p copath-serve --example load -- --workers 2 --requests 4000 --clients 4
//! ```
//! It stops after `--requests` requests or `--max-seconds` (default 60), whichever
//! comes first, and talks to loopback only. With `--addr 127.0.0.1:PORT` it loads a
//! running `copath serve --graph g2=scenarios/g2.json` instead (`--workers` is then
//! the server's flag).

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};

fn arg(args: &[String], name: &str, default: u64) -> anyhow::Result<u64> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .context(format!("{name} takes a value"))?
            .parse()
            .context(format!("{name} takes a whole number")),
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let workers = arg(&args, "--workers", 2)? as usize;
    let requests = arg(&args, "--requests", 2000)?.min(1_000_000) as usize;
    let clients = arg(&args, "--clients", 4)?.clamp(1, 64) as usize;
    let max_seconds = arg(&args, "--max-seconds", 60)?.min(600);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/g2.json");
    let g = Arc::new(copath::framework::formats::read_graph(path.as_ref())?);
    let n = g.node_count() as u64;
    // `--addr`: a running `copath serve --graph g2=scenarios/g2.json` on loopback.
    let external = match args.iter().position(|a| a == "--addr") {
        None => None,
        Some(i) => {
            let a: SocketAddr = args.get(i + 1).context("--addr takes HOST:PORT")?.parse()?;
            if !a.ip().is_loopback() {
                bail!("--addr must be a loopback address: this generator stays local");
            }
            Some(a)
        }
    };
    let server = match external {
        Some(_) => None,
        None => {
            let mut graphs = BTreeMap::new();
            graphs.insert("g2".to_string(), g);
            Some(
                copath_serve::start(
                    copath_serve::Config {
                        graphs,
                        workers,
                        queue: 1024,
                        db: ":memory:".into(),
                        ..copath_serve::Config::default()
                    },
                    SocketAddr::from(([127, 0, 0, 1], 0)),
                )
                .map_err(anyhow::Error::msg)?,
            )
        }
    };
    let addr = external
        .or(server.as_ref().map(|s| s.addr))
        .context("no server")?;
    let url = format!("http://{addr}/v1/solve");
    let next = Arc::new(AtomicUsize::new(0));
    let deadline = Instant::now() + Duration::from_secs(max_seconds);
    let t0 = Instant::now();
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let (url, next) = (url.clone(), Arc::clone(&next));
            std::thread::spawn(move || -> Result<Vec<f64>, String> {
                let agent = ureq::AgentBuilder::new()
                    .timeout(Duration::from_secs(10))
                    .build();
                let mut lat = Vec::new();
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= requests || Instant::now() > deadline {
                        return Ok(lat);
                    }
                    // Seeded tasks: request k always asks the same.
                    let mut x = k as u64 * 2654435761 + 1;
                    let mut pick = || {
                        x = x
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (x >> 33) % n
                    };
                    let (start, dest) = (pick(), pick());
                    let mandatory: Vec<u64> = (0..5).map(|_| pick()).collect();
                    let body = serde_json::json!({"graph": "g2", "start": start, "dest": dest,
                        "mandatory": mandatory, "solver": {"time_limit": 1}});
                    let t = Instant::now();
                    let r = agent.post(&url).send_string(&body.to_string());
                    match r {
                        Ok(_) => lat.push(t.elapsed().as_secs_f64() * 1e3),
                        Err(e) => return Err(e.to_string()),
                    }
                }
            })
        })
        .collect();
    let mut lat = Vec::new();
    for t in threads {
        match t.join() {
            Ok(Ok(l)) => lat.extend(l),
            Ok(Err(e)) => bail!("a request failed: {e}"),
            Err(_) => bail!("a client thread panicked"),
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if let Some(server) = server {
        server.stop().map_err(anyhow::Error::msg)?;
    }
    if lat.is_empty() {
        bail!("no request was answered");
    }
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!(
        "{}, clients {clients}: {} solves in {wall:.2} s = {:.0} req/s; latency p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        match external {
            Some(a) => format!("copath serve at {a}"),
            None => format!("in-process, workers {workers}"),
        },
        lat.len(),
        lat.len() as f64 / wall,
        q(0.5),
        q(0.99),
        lat[lat.len() - 1]
    );
    Ok(())
}
