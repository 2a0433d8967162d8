//! Benchmark of the whole `delaycert certify` process on the targets of the "Decompose before
//! solving" issue (`cargo bench --bench certify`), through the real binary so that process
//! start, loading, the exact margin, the search, the exact proofs, the report and (where asked)
//! the simulation cross-checks are all counted:
//!
//! | case | target |
//! |---|---|
//! | Fig. 2, `certify --no-simulation` | <= 30 ms |
//! | Fig. 2, `certify` with its simulation cross-checks | <= 150 ms |
//! | chain of 4 (b = 0.7, eta1 = 0.8, eta2 = 1.1) | certified >= 2.337 s |
//! | 1,000 ships, undirected random geometric graph, uniform pinning | <= 2 s, <= 1 GiB; verify <= 2 s |
//! | 1,000 ships, directed ring with chords, uniform pinning | the same |
//! | 5,000 ships | <= 30 s |
//! | 200-ship leader-follower tree, per-ship pinning | <= 1 s |
//! | 12-ship strongly connected fleet, unequal pinning (full LMI) | <= 20 s |
//!
//! and the growth table: certify time at 10, 100, 1,000 and 5,000 ships on one generator, with
//! the ratio to the 10-ship time.
//!
//! The fleets come from `delaycert::model::generators` (fixed seeds) and are written to
//! `target/bench-topologies/`; another build can be timed on the same files with
//! `DELAYCERT_BIN=/path/to/delaycert cargo bench --bench certify`. Peak memory is the child's
//! maximum resident set size as `/usr/bin/time -f %M` reports it (left out when that tool is
//! missing). Arguments: `quick` (Fig. 2 and the chain only), `large` (the 1,000- and 5,000-ship
//! cases and the growth table), nothing for everything.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use delaycert::model::generators::{
    leader_follower_tree, random_geometric, ring_with_chords, write_topology, Controller, Pinning,
};
use delaycert::model::Fleet;

fn controller(pinning: Pinning) -> Controller {
    Controller {
        eta1: 0.73,
        eta2: 1.02,
        pinning,
    }
}

fn per_ship() -> Pinning {
    Pinning::Random {
        low: 0.5,
        high: 1.0,
    }
}

fn bin() -> PathBuf {
    std::env::var_os("DELAYCERT_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_delaycert")))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One run of the binary: wall seconds, peak RSS in MiB (when measurable), exit code, stdout.
struct Run {
    seconds: f64,
    peak_mib: Option<f64>,
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Run {
    let time = Path::new("/usr/bin/time");
    let mut cmd = if time.is_file() {
        let mut c = Command::new(time);
        c.args(["-f", "@@peak %M"]).arg(bin());
        c
    } else {
        Command::new(bin())
    };
    cmd.args(args);
    let t0 = Instant::now();
    let out = cmd.output();
    let seconds = t0.elapsed().as_secs_f64();
    match out {
        Ok(o) => {
            let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
            let peak_mib = stderr
                .lines()
                .find_map(|l| l.strip_prefix("@@peak "))
                .and_then(|k| k.trim().parse::<f64>().ok())
                .map(|kib| kib / 1024.0);
            Run {
                seconds,
                peak_mib,
                code: o.status.code().unwrap_or(-1),
                stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
                stderr,
            }
        }
        Err(e) => Run {
            seconds,
            peak_mib: None,
            code: -1,
            stdout: String::new(),
            stderr: format!("could not run {}: {e}", bin().display()),
        },
    }
}

/// The best of `reps` runs (the least disturbed by the other load on a shared machine).
fn best_of(reps: usize, args: &[&str]) -> Run {
    let mut best: Option<Run> = None;
    for _ in 0..reps {
        let r = run(args);
        if best.as_ref().is_none_or(|b| r.seconds < b.seconds) {
            best = Some(r);
        }
    }
    best.unwrap_or_else(|| run(args))
}

fn verdict(seconds: f64, target: Option<f64>) -> String {
    match target {
        Some(t) if seconds <= t => format!("target {t} s: ok"),
        Some(t) => format!("target {t} s: OVER TARGET"),
        None => "no target".into(),
    }
}

/// The certified delay, exact margin, solves and decomposition summary of a report.
fn describe_report(path: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(path) else {
        return "no report".into();
    };
    let Ok(r) = serde_json::from_str::<serde_json::Value>(&text) else {
        return "unreadable report".into();
    };
    let summary = r["decomposition"]["summary"].as_str().unwrap_or("-");
    format!(
        "certified {} s, exact {}, {} solves, {} bytes; {summary}",
        r["certified_delay"],
        r["exact"]["delay_margin"],
        r["search"]["solves"],
        text.len()
    )
}

fn show(label: &str, r: &Run, target: Option<f64>, what: &str) {
    let peak = r
        .peak_mib
        .map_or("-".to_string(), |m| format!("{m:.0} MiB"));
    println!(
        "{label:<58} {:>8.3} s {peak:>9}  exit {}  {:<26} {what}",
        r.seconds,
        r.code,
        verdict(r.seconds, target)
    );
    if r.code == 2 || r.code < 0 {
        let first = r.stderr.lines().find(|l| !l.starts_with("@@peak"));
        println!("    {}", first.unwrap_or(""));
    }
}

/// `certify FILE --no-simulation --report` (plus `extra`), then `verify` of the report.
fn certify_case(label: &str, file: &Path, extra: &[&str], target: Option<f64>, verify: bool) {
    let report = file.with_extension("report.json");
    let _ = std::fs::remove_file(&report);
    let file_s = file.to_string_lossy().into_owned();
    let report_s = report.to_string_lossy().into_owned();
    let mut args = vec![
        "certify",
        file_s.as_str(),
        "--no-simulation",
        "--report",
        report_s.as_str(),
    ];
    args.extend_from_slice(extra);
    let r = run(&args);
    show(label, &r, target, &describe_report(&report));
    if verify && report.is_file() {
        let v = run(&["verify", report_s.as_str()]);
        let first = v.stdout.lines().next().unwrap_or("").to_string();
        show("  verify of its report", &v, target, &first);
    }
}

fn write(dir: &Path, name: &str, fleet: &Fleet) -> PathBuf {
    let p = dir.join(format!("{name}.json"));
    write_topology(fleet, name, "generated by benches/certify.rs", &p).expect("write topology");
    p
}

fn chain4(dir: &Path) -> PathBuf {
    let p = dir.join("chain-4-b07.json");
    let text = r#"{"name": "chain-4-b07", "description": "directed chain of 4 ships (each hears the one ahead), b = 0.7 on every ship, eta1 = 0.8, eta2 = 1.1 (the issue's example)", "graph": {"edges": [{"from": 1, "to": 2}, {"from": 2, "to": 3}, {"from": 3, "to": 4}]}, "controller": {"eta1": 0.8, "eta2": 1.1, "pinning": 0.7}}"#;
    std::fs::write(&p, text).expect("write chain");
    p
}

fn quick(dir: &Path) {
    let fig2 = root().join("topologies/tao2025-fig2.json");
    let fig2_s = fig2.to_string_lossy().into_owned();
    let a = best_of(7, &["certify", fig2_s.as_str(), "--no-simulation"]);
    show(
        "Fig. 2, certify --no-simulation (best of 7)",
        &a,
        Some(0.030),
        a.stdout
            .lines()
            .find(|l| l.trim_start().starts_with("certified"))
            .unwrap_or("")
            .trim(),
    );
    let b = best_of(7, &["certify", fig2_s.as_str()]);
    show(
        "Fig. 2, certify with the simulation cross-checks (best of 7)",
        &b,
        Some(0.150),
        &b.stdout
            .lines()
            .filter(|l| l.trim_start().starts_with("simulation"))
            .map(|l| l.trim().to_string())
            .collect::<Vec<_>>()
            .join("; "),
    );
    let chain = chain4(dir);
    certify_case(
        "chain of 4, b = 0.7 (target: certified >= 2.337 s)",
        &chain,
        &[],
        None,
        false,
    );
}

fn large(dir: &Path) {
    let rgg1000 = random_geometric(1000, 2, &controller(Pinning::Uniform(0.8))).expect("rgg");
    let ring1000 = ring_with_chords(1000, 2, 3, &controller(Pinning::Uniform(0.8))).expect("ring");
    let tree200 = leader_follower_tree(200, 1, &controller(per_ship())).expect("tree");
    let ring12 = ring_with_chords(12, 2, 4, &controller(per_ship())).expect("ring 12");
    let files = [
        (
            write(dir, "rgg-1000", &rgg1000),
            Some(2.0),
            "1,000 ships, random geometric, uniform",
        ),
        (
            write(dir, "ring-chords-1000", &ring1000),
            Some(2.0),
            "1,000 ships, ring + 2 chords, uniform",
        ),
        (
            write(dir, "tree-200-per-ship", &tree200),
            Some(1.0),
            "200-ship tree, per-ship pinning",
        ),
        (
            write(dir, "ring-chords-12-per-ship", &ring12),
            Some(20.0),
            "12 ships, strongly connected, unequal pinning",
        ),
    ];
    for (p, target, label) in &files {
        certify_case(label, p, &[], *target, true);
    }
    for (name, fleet) in [
        (
            "rgg-5000",
            random_geometric(5000, 8, &controller(Pinning::Uniform(0.8))).expect("rgg"),
        ),
        (
            "ring-chords-5000",
            ring_with_chords(5000, 2, 9, &controller(Pinning::Uniform(0.8))).expect("ring"),
        ),
    ] {
        let p = write(dir, name, &fleet);
        certify_case(&format!("5,000 ships, {name}"), &p, &[], Some(30.0), false);
    }
    println!();
    println!("growth: certify --no-simulation (eq. 66) against the fleet size");
    for (gen, make) in [
        (
            "leader-follower tree, uniform pinning b = 0.8",
            &(|n: usize| leader_follower_tree(n, 11, &controller(Pinning::Uniform(0.8))))
                as &dyn Fn(usize) -> Result<Fleet, delaycert::model::ModelError>,
        ),
        ("leader-follower tree, per-ship pinning", &|n: usize| {
            leader_follower_tree(n, 12, &controller(per_ship()))
        }),
        (
            "random geometric graph, uniform pinning b = 0.8",
            &|n: usize| random_geometric(n, 13, &controller(Pinning::Uniform(0.8))),
        ),
    ] {
        println!("  {gen}");
        println!(
            "  {:>6} {:>10} {:>8} {:>10}  result",
            "ships", "seconds", "ratio", "peak"
        );
        let mut base = None;
        for n in [10, 100, 1000, 5000] {
            let fleet = make(n).expect("fleet");
            let p = write(
                dir,
                &format!(
                    "growth-{}-{n}",
                    gen.split(',').next().unwrap_or("g").replace(' ', "-")
                ),
                &fleet,
            );
            let report = p.with_extension("report.json");
            let (ps, rs) = (
                p.to_string_lossy().into_owned(),
                report.to_string_lossy().into_owned(),
            );
            let r = run(&[
                "certify",
                ps.as_str(),
                "--no-simulation",
                "--report",
                rs.as_str(),
            ]);
            let b = *base.get_or_insert(r.seconds);
            let peak = r
                .peak_mib
                .map_or("-".to_string(), |m| format!("{m:.0} MiB"));
            let what = if r.code == 0 || r.code == 1 {
                describe_report(&report)
            } else {
                format!(
                    "exit {}: {}",
                    r.code,
                    r.stderr
                        .lines()
                        .find(|l| !l.starts_with("@@peak"))
                        .unwrap_or("")
                )
            };
            println!(
                "  {n:>6} {:>10.3} {:>7.1}x {peak:>10}  {what}",
                r.seconds,
                r.seconds / b
            );
        }
    }
}

fn main() {
    let filter = std::env::args().skip(1).find(|a| a != "--bench");
    let dir = root().join("target/bench-topologies");
    let _ = std::fs::create_dir_all(&dir);
    println!("binary {}", bin().display());
    if filter.as_deref().is_none_or(|f| f == "quick") {
        quick(&dir);
    }
    if filter.as_deref().is_none_or(|f| f == "large") {
        large(&dir);
    }
}
