//! Benchmark of `pipeline::sweep` (`cargo bench --bench sweep [-- quick]`): the targets of the
//! design-map issue, each one sweep through the library on every core, printing wall time,
//! cells per second and the target.
//!
//! - Fig. 2, 200 x 200, exact margin only (`--criterion none`): target <= 5 s;
//! - Fig. 2, 40 x 40, eq. 66: target <= 10 s (decomposed, each cell 2- and 4-state LMIs;
//!   `quick` runs 4 x 4 and extrapolates);
//! - 100-ship fleet (ring with chords, B = 0.8 I), 20 x 20, eq. 66: target <= 60 s (decomposed
//!   into its Laplacian modes);
//! - the 100-ship fleet, 20 x 20, exact margin only.

use std::time::Instant;

use delaycert::criteria::Registry;
use delaycert::pipeline::sweep::{sweep, Gain, Grid, SweepRequest};
use delaycert::report::sweep::Axis;

fn axis(gain: Gain, text: &str) -> Axis {
    Axis::parse(gain, text).expect("valid axis")
}

fn run(label: &str, path: &str, grid: Grid, criterion: &str, target_s: f64, scale: f64) {
    let mut request = SweepRequest::new(path, grid);
    request.base.criterion = criterion.into();
    let t = Instant::now();
    let r = sweep(&request, &Registry::builtin(), &|_| {}, None).expect("sweep runs");
    let s = t.elapsed().as_secs_f64();
    let cells = r.report.cells.len();
    let full = s * scale;
    let verdict = if full <= target_s {
        "ok"
    } else {
        "OVER TARGET"
    };
    let extrapolated = if scale != 1.0 {
        format!(" (extrapolated x{scale:.0} to the full grid: {full:.1} s)")
    } else {
        String::new()
    };
    println!(
        "{label:<58} {cells:>6} cells {s:>8.2} s {:>9.1} cells/s  target {target_s:>4.0} s  {verdict}{extrapolated}",
        cells as f64 / s
    );
}

/// A ring of n ships with chords i -> i + 3, both ways, pinning 0.8 on every ship.
fn fleet_file(n: usize) -> String {
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<&str> = (0..n)
                .map(|j| {
                    let near = (i + 1) % n == j
                        || (j + 1) % n == i
                        || (i + 3) % n == j
                        || (j + 3) % n == i;
                    if near && i != j {
                        "1"
                    } else {
                        "0"
                    }
                })
                .collect();
            format!("[{}]", row.join(","))
        })
        .collect();
    let json = format!(
        r#"{{"name":"ring-chords-{n}","graph":{{"adjacency":[{}]}},"controller":{{"eta1":0.73,"eta2":1.02,"pinning":0.8}},"delay":{{"required":1.2}}}}"#,
        rows.join(",")
    );
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join(format!("bench-ring-chords-{n}.json"));
    std::fs::write(&path, json).expect("write the bench fleet");
    path.to_string_lossy().into_owned()
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let fig2 = concat!(env!("CARGO_MANIFEST_DIR"), "/topologies/tao2025-fig2.json");
    println!(
        "delaycert sweep benchmark, {} threads{}",
        rayon::current_num_threads(),
        if quick { " (quick)" } else { "" }
    );
    run(
        "Fig. 2, 200 x 200, exact margin only",
        fig2,
        Grid {
            eta1: axis(Gain::Eta1, "0.2:2:200"),
            eta2: axis(Gain::Eta2, "0.2:2:200"),
            pinning: None,
        },
        "none",
        5.0,
        1.0,
    );
    let n = if quick { 4 } else { 40 };
    run(
        &format!("Fig. 2, {n} x {n}, eq. 66 (decomposed)"),
        fig2,
        Grid {
            eta1: axis(Gain::Eta1, &format!("0.2:2:{n}")),
            eta2: axis(Gain::Eta2, &format!("0.2:2:{n}")),
            pinning: None,
        },
        "eq66",
        10.0,
        (40.0 * 40.0) / (n * n) as f64,
    );
    let ships = fleet_file(100);
    run(
        "100 ships, 20 x 20, exact margin only",
        &ships,
        Grid {
            eta1: axis(Gain::Eta1, "0.2:2:20"),
            eta2: axis(Gain::Eta2, "0.2:2:20"),
            pinning: None,
        },
        "none",
        60.0,
        1.0,
    );
    run(
        "100 ships, 20 x 20, eq. 66 (decomposed)",
        &ships,
        Grid {
            eta1: axis(Gain::Eta1, "0.2:2:20"),
            eta2: axis(Gain::Eta2, "0.2:2:20"),
            pinning: None,
        },
        "eq66",
        60.0,
        1.0,
    );
}
