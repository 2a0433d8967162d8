//! A bounded mutation test (issue "Trust under bad input and faults", item 9): mutants of every
//! shipped topology through the loader, E and F and the system summary, and mutants of reports
//! through `verify`. No mutant may panic, and every loader error names the file. (That an
//! edited report never verifies is tested field by field in `verify.rs`.)
//!
//! Deterministic: a fixed seed and count (`DELAYCERT_MUTANTS=N` scales the count for a longer
//! local run; the coverage-guided fuzz targets are in `fuzz/`).

use std::panic::{catch_unwind, AssertUnwindSafe};

use delaycert::criteria::Registry;
use delaycert::model::topology::{parse, LoadOptions};
use delaycert::model::Formulation;
use delaycert::pipeline::verify::{verify_bytes, VerifyRequest};
use delaycert::spectral::summary::system_summary;

use crate::common::root;

/// SplitMix64: small, deterministic across platforms.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values a mutant puts in place of a number.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "5e-324",
    "1e400",
    "1e154",
    "1e-300",
    "0.5",
    "12345678901234567890123456789",
    "3",
    "[]",
    "{}",
    "null",
    "true",
    "\"x\"",
    "[[1]]",
];

/// One mutation of `text`: a byte flipped, deleted or inserted, a number replaced, a span
/// duplicated or cut, or the text truncated.
fn mutate(text: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut t = text.to_vec();
    if t.is_empty() {
        return b"{}".to_vec();
    }
    match rng.below(7) {
        0 => {
            let i = rng.below(t.len());
            t[i] = (rng.next() & 0xff) as u8;
        }
        1 => {
            let i = rng.below(t.len());
            t.remove(i);
        }
        2 => {
            let i = rng.below(t.len());
            t.insert(i, b"{}[],:\"-.e0123456789"[rng.below(20)]);
        }
        3 | 4 => {
            // Replace the k-th number token.
            let starts: Vec<usize> = (0..t.len())
                .filter(|&i| {
                    (t[i].is_ascii_digit() || t[i] == b'-')
                        && (i == 0 || !(t[i - 1].is_ascii_alphanumeric() || t[i - 1] == b'.'))
                })
                .collect();
            if let Some(&s) = starts.get(rng.below(starts.len())) {
                let mut e = s + 1;
                while e < t.len() && (t[e].is_ascii_digit() || b".eE+-".contains(&t[e])) {
                    e += 1;
                }
                let v = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
                t.splice(s..e, v.iter().copied());
            }
        }
        5 => {
            let a = rng.below(t.len());
            let b = (a + rng.below(200)).min(t.len());
            let span = t[a..b].to_vec();
            t.splice(b..b, span);
        }
        _ => {
            let n = rng.below(t.len());
            t.truncate(n);
        }
    }
    t
}

fn count(default: usize) -> usize {
    std::env::var("DELAYCERT_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn mutated_topologies_never_panic_and_errors_name_the_file() {
    let mut rng = Rng(20261212);
    let sources = files("topologies");
    let n = count(600);
    let mut loaded = 0;
    for k in 0..n {
        let src = &sources[k % sources.len()];
        let text = std::fs::read(src).unwrap();
        let mut m = mutate(&text, &mut rng);
        if rng.below(3) == 0 {
            m = mutate(&m, &mut rng);
        }
        let name = "mutant.json";
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            match parse(name, &m, &LoadOptions::default()) {
                Ok((t, _)) => {
                    for f in [Formulation::Reduced, Formulation::Paper] {
                        if let Ok(sys) = t.system(f) {
                            let _ = system_summary(&t, &sys);
                        }
                    }
                    Ok(())
                }
                Err(e) => Err(e.to_string()),
            }
        }));
        match outcome {
            Err(_) => panic!(
                "mutant {k} of {} panicked:\n{}",
                src.display(),
                String::from_utf8_lossy(&m)
            ),
            Ok(Err(msg)) => assert!(
                msg.starts_with(name),
                "mutant {k} of {}: message does not name the file: {msg}",
                src.display()
            ),
            Ok(Ok(())) => loaded += 1,
        }
    }
    // The mutants must reach past the JSON parser now and then.
    assert!(loaded > 0, "no mutant loaded: the mutations are too coarse");
}

#[test]
fn mutated_reports_never_panic() {
    let mut rng = Rng(0xD1A6_2026);
    // The small systems keep this fast; Fig. 2's report is tampered field by field in verify.rs.
    let sources: Vec<_> = files("reports")
        .into_iter()
        .filter(|p| {
            let s = p.file_name().unwrap().to_string_lossy();
            ["classic-2x2", "chain-5", "star-5", "complete-4"]
                .iter()
                .any(|n| s.starts_with(n))
        })
        .collect();
    assert!(
        !sources.is_empty(),
        "reports/ has the small systems' reports"
    );
    let n = count(150);
    for k in 0..n {
        let src = &sources[k % sources.len()];
        let text = std::fs::read(src).unwrap();
        let m = mutate(&text, &mut rng);
        let request = VerifyRequest {
            report: "mutant-report.json".into(),
            at: None,
            topology: None,
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            verify_bytes(&request, &m, &Registry::builtin()).map(|r| format!("{r:?}"))
        }));
        if outcome.is_err() {
            panic!(
                "report mutant {k} of {} panicked:\n{}",
                src.display(),
                String::from_utf8_lossy(&m)
            );
        }
    }
}
