//! `copath gen`: seeded graphs and benchmark instance sets.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use copath::framework::formats::{GraphFormat, dimacs_coordinates, json::write_graph, read_graph};
use copath_generate as generate;
use copath_tools::instances::{Plan, Protocol, parse_sizes, plan};

use crate::exit;

/// `copath gen graph|instances`.
#[derive(clap::Args, Debug)]
pub struct GenArgs {
    #[command(subcommand)]
    what: GenCommand,
}

#[derive(Subcommand, Debug)]
enum GenCommand {
    /// Write a seeded random graph in the JSON graph format (usable as `graph_file`).
    Graph(GraphArgs),
    /// Write a benchmark instance set drawn from a graph by the paper's protocol.
    Instances(InstancesArgs),
}

/// Graph generators.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// AUGV-like crisis-scenario graph (the paper's G1–G4 analogues): waypoints spread
    /// over a square, 2–3 nearest neighbours each, off-road costs; O(n²), up to 50 000
    /// nodes.
    Augv,
    /// ⌈√n⌉-wide 4-neighbour grid with smooth random terrain costs; any size.
    Grid,
    /// Random points joined to their 4 nearest neighbours, Euclidean costs; any size.
    Geometric,
    /// Road-like: a jittered grid of junctions, a random spanning tree plus 40 % of the
    /// other grid edges and a few diagonals, costs = length × [1, 1.5); any size.
    Road,
}

/// `augv` draws its waypoints by dart throwing, O(n²): beyond this it takes minutes.
const AUGV_MAX_NODES: usize = 50_000;

#[derive(clap::Args, Debug)]
struct GraphArgs {
    /// Generator.
    #[arg(long, value_enum)]
    kind: Kind,
    /// Number of nodes.
    #[arg(long, value_name = "N")]
    nodes: usize,
    /// Seed: the same kind, size and seed give the same file, byte for byte.
    #[arg(long, value_name = "S", default_value = "1")]
    seed: u64,
    /// Output file (written atomically); stdout when absent.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct InstancesArgs {
    /// The graph: JSON graph, TSPLIB .tsp or DIMACS .gr (with its .co); copied into
    /// DIR, and every instance names the copy as its `graph_file`.
    #[arg(long, value_name = "FILE")]
    graph: PathBuf,
    /// How (start, dest) pairs are chosen: `paper` keeps the 20% of ordered pairs with
    /// the longest shortest paths, `all` every connected ordered pair, `random` draws
    /// --pairs connected pairs uniformly (for graphs too large to rank every pair).
    #[arg(long, default_value = "paper", value_parser = clap::value_parser!(Protocol))]
    protocol: Protocol,
    /// Mandatory-set sizes |M|: an inclusive range `5..12` or one number.
    #[arg(long, value_name = "RANGE", default_value = "5..12", value_parser = parse_size_list)]
    mandatory: Sizes,
    /// Mandatory sets drawn per pair and size.
    #[arg(long, value_name = "K", default_value = "1")]
    per_pair: usize,
    /// Keep only N of the protocol's pairs, drawn at random (seeded); required by
    /// `--protocol random`. Default: every pair.
    #[arg(long, value_name = "N")]
    pairs: Option<usize>,
    /// Seed of every random choice (the same graph, flags and seed give the same set).
    #[arg(long, value_name = "S", default_value = "1")]
    seed: u64,
    /// Output folder, created (it must not exist or be empty); one instance JSON per
    /// (pair, |M|, draw), named `m05-s3-t17-0.json` (|M|, start, dest, draw).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Parsed `--mandatory` sizes (a newtype, so clap takes the whole list as one value).
#[derive(Debug, Clone)]
struct Sizes(Vec<usize>);

fn parse_size_list(s: &str) -> Result<Sizes, String> {
    parse_sizes(s).map(Sizes)
}

/// Runs `copath gen`.
pub fn gen_cmd(args: &GenArgs) -> u8 {
    match &args.what {
        GenCommand::Graph(a) => graph_cmd(a),
        GenCommand::Instances(a) => instances_cmd(a),
    }
}

fn graph_cmd(args: &GraphArgs) -> u8 {
    if args.kind == Kind::Augv && args.nodes > AUGV_MAX_NODES {
        eprintln!(
            "copath: error: --kind augv takes at most {AUGV_MAX_NODES} nodes (its waypoint \
             placement is O(n^2)); use --kind grid or --kind geometric for {} nodes",
            args.nodes
        );
        return exit::BAD_INPUT;
    }
    if u32::try_from(args.nodes).is_err() {
        eprintln!(
            "copath: error: --nodes {} is beyond the 2^32 node ids of a graph",
            args.nodes
        );
        return exit::BAD_INPUT;
    }
    let g = match args.kind {
        Kind::Augv => generate::augv_like(args.nodes, args.seed),
        Kind::Grid => generate::grid(args.nodes, args.seed),
        Kind::Geometric => generate::geometric(args.nodes, 4, args.seed),
        Kind::Road => generate::road_like(args.nodes, args.seed),
    };
    let written = match &args.out {
        Some(path) => super::write_streamed(path, |w| write_graph(&g, w))
            .map_err(|e| format!("cannot write {}: {e}", path.display())),
        None => {
            let mut out = std::io::BufWriter::with_capacity(1 << 20, std::io::stdout().lock());
            match write_graph(&g, &mut out).and_then(|()| out.flush()) {
                // `gen graph | head`: the reader has what it wanted (as in `solve`).
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                    std::process::exit(i32::from(exit::SOLVED))
                }
                r => r.map_err(|e| format!("cannot write to stdout: {e}")),
            }
        }
    };
    match written {
        Ok(()) => exit::SOLVED,
        Err(e) => {
            eprintln!("copath: error: {e}");
            exit::INTERNAL
        }
    }
}

/// The graph file's copy in the instance folder: `graph.<ext>`.
fn graph_copy_name(graph: &Path) -> String {
    match GraphFormat::of(graph) {
        GraphFormat::Tsplib => "graph.tsp".into(),
        GraphFormat::Dimacs => "graph.gr".into(),
        GraphFormat::Json => "graph.json".into(),
        GraphFormat::Csv => "graph.csv".into(),
        GraphFormat::Osm => "graph.osm.pbf".into(),
    }
}

fn instances_cmd(args: &InstancesArgs) -> u8 {
    let g = match read_graph(&args.graph) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("copath: error: {e}");
            return exit::BAD_INPUT;
        }
    };
    if args.per_pair == 0 {
        eprintln!("copath: error: --per-pair must be at least 1");
        return exit::BAD_INPUT;
    }
    let p = Plan {
        protocol: args.protocol,
        sizes: args.mandatory.0.clone(),
        per_pair: args.per_pair,
        pairs: args.pairs,
        seed: args.seed,
    };
    let set = match plan(&g, &p) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("copath: error: {}: {e}", args.graph.display());
            return exit::BAD_INPUT;
        }
    };
    // The folder must be new (or empty): a set is written whole or not at all.
    if let Ok(mut entries) = std::fs::read_dir(&args.out) {
        if entries.next().is_some() {
            eprintln!(
                "copath: error: --out {} is not empty; choose a new folder",
                args.out.display()
            );
            return exit::BAD_INPUT;
        }
    } else if args.out.exists() {
        eprintln!(
            "copath: error: --out {} exists and is not a folder",
            args.out.display()
        );
        return exit::BAD_INPUT;
    }
    match write_set(args, &g, &set) {
        Ok(()) => {
            eprintln!(
                "copath: wrote {} instances ({} protocol, |M| {}) to {}",
                set.len(),
                args.protocol.as_str(),
                sizes_text(&args.mandatory.0),
                args.out.display()
            );
            exit::SOLVED
        }
        Err(e) => {
            eprintln!("copath: error: {e}");
            exit::INTERNAL
        }
    }
}

fn sizes_text(sizes: &[usize]) -> String {
    match (sizes.first(), sizes.last()) {
        (Some(a), Some(b)) if a != b => format!("{a}..{b}"),
        (Some(a), _) => a.to_string(),
        _ => String::new(),
    }
}

/// Writes the set into a temporary sibling folder, then renames it to `--out`, so the
/// folder appears complete or not at all.
fn write_set(
    args: &InstancesArgs,
    g: &copath::Graph,
    set: &[copath_tools::instances::PlannedInstance],
) -> Result<(), String> {
    let out = &args.out;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| format!("--out {} has no folder name", out.display()))?;
    std::fs::create_dir_all(parent)
        .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    let tmp_path = parent.join(format!(".{name}.tmp{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp_path);
    // Registered before it exists: an interrupt removes the folder however far it got.
    let pending = super::cleanup::Pending::new(tmp_path.clone());
    let tmp = &tmp_path;
    let result = (|| {
        let io = |p: &Path, e: std::io::Error| format!("cannot write {}: {e}", p.display());
        std::fs::create_dir(tmp).map_err(|e| io(tmp, e))?;
        let graph_name = graph_copy_name(&args.graph);
        let copy = tmp.join(&graph_name);
        std::fs::copy(&args.graph, &copy).map_err(|e| io(&copy, e))?;
        if GraphFormat::of(&args.graph) == GraphFormat::Dimacs
            && let Some(co) = dimacs_coordinates(&args.graph)
        {
            let to = copy.with_extension("co");
            std::fs::copy(&co, &to).map_err(|e| io(&to, e))?;
        }
        if GraphFormat::of(&args.graph) == GraphFormat::Csv {
            let nodes = copath::framework::formats::csv::nodes_path(&args.graph);
            if nodes.exists() {
                let to = copath::framework::formats::csv::nodes_path(&copy);
                std::fs::copy(&nodes, &to).map_err(|e| io(&to, e))?;
            }
        }
        for inst in set {
            let path = tmp.join(format!("{}.json", inst.name));
            let mut text = serde_json::to_string_pretty(&inst.to_json(g, &graph_name))
                .map_err(|e| e.to_string())?;
            text.push('\n');
            std::fs::write(&path, text).map_err(|e| io(&path, e))?;
        }
        Ok(())
    })();
    let result = result.and_then(|()| {
        pending.finish(|tmp| {
            if out.exists() {
                // Checked empty above.
                std::fs::remove_dir(out)
                    .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            }
            std::fs::rename(tmp, out).map_err(|e| format!("cannot write {}: {e}", out.display()))
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_dir_all(tmp);
    }
    result
}
