//! Parsing benchmark: how long reading and validating a large topology file takes, and what
//! `inspect` adds (Laplacian eigenvalues, delay-free eigenvalues via the modal factorisation).
//!
//! Run: `cargo bench --bench parse` (optionally `-- 2000 5000` for the fleet sizes). Generates
//! fleets where ship i hears ships i-1, i-2 and i+1 (cyclically), as a dense `adjacency` and as
//! `edges`, in the target's temp dir, and prints wall times in milliseconds.

use std::fmt::Write as _;
use std::time::Instant;

use delaycert::model::topology::{load, load_detailed, LoadOptions};
use delaycert::model::Formulation;
use delaycert::spectral::summary::system_summary;

fn neighbours(i: usize, n: usize) -> [usize; 3] {
    [(i + n - 1) % n, (i + n - 2) % n, (i + 1) % n]
}

fn adjacency_file(n: usize) -> String {
    let mut s = String::with_capacity(n * n * 2 + 200);
    s.push_str("{\"graph\": {\"adjacency\": [");
    for i in 0..n {
        let nb = neighbours(i, n);
        s.push(if i == 0 { '[' } else { ',' });
        if i > 0 {
            s.push('[');
        }
        for j in 0..n {
            if j > 0 {
                s.push(',');
            }
            s.push(if nb.contains(&j) { '1' } else { '0' });
        }
        s.push(']');
    }
    s.push_str("]}, \"controller\": {\"eta1\": 0.73, \"eta2\": 1.02, \"pinning\": 0.8}}");
    s
}

fn edges_file(n: usize) -> String {
    let mut s = String::from("{\"graph\": {\"edges\": [");
    let mut first = true;
    for i in 0..n {
        for j in neighbours(i, n) {
            if !first {
                s.push(',');
            }
            first = false;
            let _ = write!(s, "{{\"from\": {}, \"to\": {}}}", j + 1, i + 1);
        }
    }
    s.push_str("]}, \"controller\": {\"eta1\": 0.73, \"eta2\": 1.02, \"pinning\": 0.8}}");
    s
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![500, 2000]
    } else {
        sizes
    };
    let dir = std::env::temp_dir().join(format!("delaycert-parse-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for n in sizes {
        for (form, text) in [("adjacency", adjacency_file(n)), ("edges", edges_file(n))] {
            let path = dir.join(format!("{form}-{n}.json"));
            std::fs::write(&path, &text).expect("write");
            let p = path.to_str().unwrap();
            let t = Instant::now();
            let topology = load(p).expect("valid generated fleet");
            let parse = ms(t);
            let t = Instant::now();
            let (_, _) = load_detailed(p, &LoadOptions::default()).expect("valid");
            let parse2 = ms(t);
            let t = Instant::now();
            let sys = topology.system(Formulation::Reduced).expect("system");
            let build = ms(t);
            let t = Instant::now();
            let summary = system_summary(&topology, &sys);
            let summ = ms(t);
            println!(
                "n = {n:>5} {form:<9} file {:>6.1} MB: load {parse:>8.1} ms (again {parse2:>8.1}), E/F build {build:>7.1} ms, system summary {summ:>8.1} ms (abscissa {:.6})",
                text.len() as f64 / 1e6,
                summary.spectral_abscissa
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
