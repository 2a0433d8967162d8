//! Reproducers of certify's verdicts and limits (issue "Trust, round 3"), each pinned by a test
//! named after its file in `tests/repro/`.

use std::time::Duration;

use delaycert::report::{Report, Verdict};

use crate::common::Cli;

fn report(stdout: &str) -> Report {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("not a report ({e}):\n{stdout}"))
}

/// eta1 = 1e-12, eta2 = 1e12 on Fig. 2: every probe undecided, none decided infeasible, the
/// probe cap reached far above the 1.2 s requirement. It said `not-certified`, exit 1; nothing
/// settles the miss, so it is `inconclusive`, exit 3 (docs/formats.md).
#[test]
fn repro_certify_all_undecided_verdict_not_certified() {
    let r = Cli::certify("tests/repro/certify-all-undecided-verdict-not-certified.json")
        .args(["--no-simulation", "--format", "json"])
        .expect_code(3);
    let rep = report(&r.stdout);
    assert_eq!(rep.verdict, Verdict::Inconclusive);
    assert_eq!(rep.certified_delay, 0.0);
}

/// `--criterion best --decompose none --budget 300` on a 6-ring with chords, SIGINT after 3 s:
/// it printed "interrupted: finishing the current solve", then ran 21 more solves and another
/// rung, exit 0 after 46 s, `search.stopped` null. The ladder now stops at once (the solve in
/// progress is interrupted inside Clarabel), keeps its strongest proof and records the stop.
#[test]
fn repro_certify_best_ignores_sigint_ring6() {
    let cli = Cli::certify("tests/repro/certify-best-ignores-sigint-ring6.json").args([
        "--criterion",
        "best",
        "--decompose",
        "none",
        "--budget",
        "300",
        "--no-simulation",
        "--format",
        "json",
    ]);
    let (r, after) = cli.interrupt_after(Duration::from_millis(2500));
    // "Within a second" plus one exact proof; generous for a loaded 2-core machine.
    assert!(
        after < Duration::from_secs(5),
        "{}: ended {after:?} after SIGINT",
        cli.describe()
    );
    let rep = report(&r.stdout);
    let stopped = rep.search.stopped.as_deref().unwrap_or("");
    assert!(
        stopped.contains("interrupted"),
        "search.stopped = {stopped:?}"
    );
    let ladder = &rep.settings.criterion["ladder"];
    let started = ladder
        .as_array()
        .expect("the ladder")
        .iter()
        .filter(|r| r["end"] != "not started (stopped)")
        .count();
    assert!(started <= 2, "rungs run after the interrupt: {ladder}");
    if rep.certified_delay > 0.0 && rep.verdict == Verdict::Certified {
        assert_eq!(r.code, 0);
    } else {
        assert_eq!((rep.verdict, r.code), (Verdict::Inconclusive, 3));
    }
}

/// `--budget` is a hard limit: a solve in progress when it runs out is stopped. The 6-ring's
/// whole 11-state ladder takes about 45 s on this machine; with a 2 s budget it ends soon
/// after 2 s, keeping what it proved.
#[test]
fn the_budget_stops_a_solve_in_progress() {
    let cli = Cli::certify("tests/repro/certify-best-ignores-sigint-ring6.json").args([
        "--criterion",
        "best",
        "--decompose",
        "none",
        "--budget",
        "2",
        "--no-simulation",
        "--format",
        "json",
    ]);
    let t = std::time::Instant::now();
    let r = cli.run();
    let took = t.elapsed();
    assert!(
        took < Duration::from_secs(12),
        "{}: {took:?}",
        cli.describe()
    );
    let rep = report(&r.stdout);
    assert!(rep.certified_delay < rep.exact.delay_margin.finite().expect("finite margin"));
}

/// The ladder's counts are the run's: the report's `search.solves` is the sum of the rungs'
/// solves and the other blocks' (it said 6 on Fig. 2 against a ladder of 22), and the text's
/// "in all" line says the same number as the certified line.
#[test]
fn the_ladder_counts_are_the_runs() {
    let r = Cli::certify("tao2025-fig2.json")
        .args(["--criterion", "best", "--no-simulation", "--format", "json"])
        .expect_code(0);
    let rep = report(&r.stdout);
    let c = &rep.settings.criterion;
    let rungs: u64 = c["ladder"]
        .as_array()
        .expect("the ladder")
        .iter()
        .map(|r| r["solves"].as_u64().expect("solves"))
        .sum();
    let others = c["other_blocks"]["solves"].as_u64().expect("other blocks");
    assert_eq!(rep.search.solves as u64, rungs + others, "{c}");
    assert!(
        others >= 4,
        "Fig. 2 has 5 blocks besides the binding one's: {c}"
    );
    let text = Cli::certify("tao2025-fig2.json")
        .args(["--criterion", "best", "--no-simulation"])
        .expect_code(0)
        .stdout;
    let n = rep.search.solves;
    assert!(text.contains(&format!("in all: {n} solves")), "{text}");
    assert!(text.contains(&format!(", {n} solves;")), "{text}");
}

/// The memory refusal's figures agree with each other and with the measurement they cite.
#[test]
fn repro_msg_ring60_memory_estimate_below_its_own_measurement() {
    let r = Cli::certify("tests/repro/msg-ring60-memory-estimate-below-its-own-measurement.json")
        .args([
            "--decompose",
            "none",
            "--no-simulation",
            "--max-memory",
            "4G",
        ])
        .expect_code(2);
    assert!(
        r.stderr.contains("10.3 GiB at 81") && r.stderr.contains("119 states"),
        "{}",
        r.stderr
    );
    // "needs an estimated X": X above the 81-state measurement.
    let about = r
        .stderr
        .split("needs an estimated ")
        .nth(1)
        .expect("a figure");
    let gib: f64 = about
        .split(" GiB")
        .next()
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("a GiB figure in {about}"));
    assert!(gib > 10.3, "{}", r.stderr);
}
