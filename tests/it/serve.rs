//! `copath serve` as a process: crash safety (SIGKILL, restart on the same database:
//! every acknowledged event is there and the plan is the same) and graceful shutdown
//! on SIGTERM. The routes themselves are tested in serve/tests/service.rs.

use std::io::BufRead as _;
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::common::copath_bin;

/// A `copath serve` process on a free loopback port.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Server {
    fn start(db: &Path) -> Server {
        let g2 = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/g2.json");
        let mut child = Command::new(copath_bin())
            .args([
                "serve",
                "--graph",
                &format!("g2={g2}"),
                "--addr",
                "127.0.0.1:0",
            ])
            .args(["--workers", "2", "--max-time", "5", "--db"])
            .arg(db)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        // Reads the address, then keeps draining the log so the server never blocks.
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Some(a) = line.strip_prefix("copath serve: listening on http://") {
                    let _ = tx.send(a.parse::<SocketAddr>().unwrap());
                }
            }
        });
        let addr = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("copath serve did not start");
        Server { child, addr }
    }

    fn call(&self, method: &str, path: &str, body: Option<&Value>) -> Result<(u16, Value), String> {
        let agent = ureq::AgentBuilder::new()
            .timeout(Duration::from_secs(20))
            .build();
        let req = agent.request(method, &format!("http://{}{path}", self.addr));
        let r = match body {
            Some(b) => req.send_string(&b.to_string()),
            None => req.call(),
        };
        let resp = match r {
            Ok(r) => r,
            Err(ureq::Error::Status(_, r)) => r,
            Err(e) => return Err(e.to_string()),
        };
        let status = resp.status();
        let v = resp.into_json::<Value>().map_err(|e| e.to_string())?;
        Ok((status, v))
    }

    fn ok(&self, method: &str, path: &str, body: Option<&Value>) -> Value {
        let (status, v) = self.call(method, path, body).unwrap();
        assert!(status < 300, "{method} {path}: {status} {v}");
        v
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn mission_request() -> Value {
    json!({"graph": "g2", "start": 0, "dest": 5, "mandatory": [3, 7, 9, 12, 20],
           "solver": {"strategy": "dp", "time_limit": 5}})
}

#[test]
fn a_killed_server_loses_no_acknowledged_event() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("missions.db");
    let s = Server::start(&db);
    let m = s.ok("POST", "/v1/missions", Some(&mission_request()));
    let id = m["id"].as_str().unwrap().to_string();
    let ev = format!("/v1/missions/{id}/events");
    let path = m["plan"]["path"].as_array().unwrap().clone();
    // Phase 1: batches one after the other, then SIGKILL with nothing in flight.
    let a = s.ok(
        "POST",
        &ev,
        Some(&json!({"type": "advance", "to": path[2]})),
    );
    let edge = (a["plan"]["path"][0].clone(), a["plan"]["path"][1].clone());
    s.ok(
        "POST",
        &ev,
        Some(&json!({"type": "block", "edges": [[edge.0, edge.1]]})),
    );
    s.ok(
        "POST",
        &ev,
        Some(&json!([{"type": "remove", "nodes": [20]}, {"type": "add", "nodes": [16]}])),
    );
    let last = s.ok(
        "POST",
        &ev,
        Some(&json!({"type": "unblock", "edges": [[edge.0, edge.1]]})),
    );
    let before = s.ok("GET", &format!("/v1/missions/{id}"), None);
    drop(s); // SIGKILL
    let s = Server::start(&db);
    let after = s.ok("GET", &format!("/v1/missions/{id}"), None);
    assert_eq!(after["log"], before["log"]);
    assert_eq!(after["log"].as_array().unwrap().len(), 4);
    assert_eq!(after["plan"]["cost"], last["plan"]["cost"]);
    assert_eq!(after["plan"]["path"], last["plan"]["path"]);
    assert_eq!(after["plan"]["mission"], last["plan"]["mission"]);

    // Phase 2: SIGKILL while a client keeps sending batches.
    let (a, b) = (
        after["plan"]["path"][0].clone(),
        after["plan"]["path"][1].clone(),
    );
    let sender = {
        let addr = s.addr;
        let ev = ev.clone();
        std::thread::spawn(move || {
            let agent = ureq::AgentBuilder::new()
                .timeout(Duration::from_secs(10))
                .build();
            let mut acked = Vec::new();
            for i in 0..10_000 {
                let body =
                    json!({"type": "cost", "edges": [{"from": a, "to": b, "cost": 100 + i}]});
                match agent
                    .post(&format!("http://{addr}{ev}"))
                    .send_string(&body.to_string())
                {
                    Ok(r) => acked.push(r.into_json::<Value>().unwrap()["batch"].as_u64().unwrap()),
                    Err(_) => break,
                }
            }
            acked
        })
    };
    std::thread::sleep(Duration::from_millis(400));
    let mut s = s;
    s.child.kill().unwrap();
    s.child.wait().unwrap();
    let acked = sender.join().unwrap();
    assert!(
        !acked.is_empty(),
        "no batch was acknowledged before the kill"
    );
    let s = Server::start(&db);
    let after = s.ok("GET", &format!("/v1/missions/{id}"), None);
    let log = after["log"].as_array().unwrap();
    // Every acknowledged batch is there, with its cost; at most one more (written,
    // not yet acknowledged) may follow.
    for (k, &batch) in acked.iter().enumerate() {
        let e = &log[batch as usize][0];
        assert_eq!(e["type"], "cost");
        assert_eq!(e["edges"][0]["cost"].as_f64(), Some(100.0 + k as f64));
    }
    let n = *acked.last().unwrap() as usize + 1;
    assert!(
        log.len() == n || log.len() == n + 1,
        "{} batches for {n} acknowledged",
        log.len()
    );
}

#[test]
fn sigterm_lets_in_flight_requests_finish() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = Server::start(&dir.path().join("m.db"));
    // A solve that runs into its 1.5 s limit: bnb without a lower bound, 30 tasks.
    let n = 31u64;
    let nodes: Vec<Value> = (0..n).map(|i| json!({"id": i})).collect();
    let mut edges = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            edges.push(json!({"from": a, "to": b, "cost": ((a * 7919 + b * 104729) % 97) + 1}));
        }
    }
    let slow = json!({"graph": {"nodes": nodes, "edges": edges}, "start": 0, "dest": 0,
        "mandatory": (1..n).collect::<Vec<_>>(),
        "solver": {"strategy": "bnb", "options": {"lower-bound": "none"}, "time_limit": 1.5}});
    let addr = s.addr;
    let busy = std::thread::spawn(move || {
        let agent = ureq::AgentBuilder::new()
            .timeout(Duration::from_secs(20))
            .build();
        agent
            .post(&format!("http://{addr}/v1/solve"))
            .send_string(&slow.to_string())
            .map(|r| r.status())
            .map_err(|e| e.to_string())
    });
    std::thread::sleep(Duration::from_millis(400));
    let t = Instant::now();
    let pid = s.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    assert_eq!(busy.join().unwrap(), Ok(200), "the in-flight solve was cut");
    let status = loop {
        if let Some(st) = s.child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "copath serve did not stop"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
    assert!(
        s.call("GET", "/health", None).is_err(),
        "a stopped server answered"
    );
}
