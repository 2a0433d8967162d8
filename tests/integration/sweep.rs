//! `delaycert sweep` and `delaycert merge` through the real binary: cells equal certify runs,
//! shards merge to the unsharded bytes, the gate, the files, and every bad input (exit 2, the
//! message naming the argument or file, nothing written).

use std::path::{Path, PathBuf};

use delaycert::report::sweep::SweepReport;

use crate::common::{run, tempdir, topology, write, Run};

/// A 3-ship directed ring (N = 5 states): an eq. 66 certificate takes milliseconds.
const TRI: &str = r#"{"name":"tri","ships":["a","b","c"],
  "graph":{"adjacency":[[0,1,0],[0,0,1],[1,0,0]]},
  "controller":{"eta1":0.73,"eta2":1.02,"pinning":0.8},"delay":{"required":1.2}}"#;

fn tri(dir: &Path) -> PathBuf {
    write(dir, "tri.json", TRI)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn sweep(args: &[&str]) -> Run {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    run(all)
}

fn read_report(p: &Path) -> SweepReport {
    let text = std::fs::read_to_string(p).expect("sweep output written");
    serde_json::from_str(&text).expect("sweep output matches the schema")
}

fn assert_usage(r: &Run, needle: &str) {
    assert_eq!(r.code, 2, "exit code; stderr: {}", r.stderr);
    assert!(
        r.stderr.contains(needle),
        "expected `{needle}` in: {}",
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
}

#[test]
fn every_cell_equals_a_certify_run_with_the_same_gains() {
    let dir = tempdir("sweep-equals-certify");
    let file = tri(&dir);
    let out = dir.join("map.json");
    let r = sweep(&[
        s(&file),
        "--eta1",
        "0.5:1:2",
        "--eta2",
        "0.8:1.6:2",
        "-o",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let map = read_report(&out);
    assert_eq!(map.cells.len(), 4);
    let c = &map.cells[3];
    assert_eq!((c.eta1, c.eta2), (1.0, 1.6));
    let report = dir.join("cell.json");
    let r = run([
        "certify",
        s(&file),
        "--eta1",
        "1",
        "--eta2",
        "1.6",
        "--parallel",
        "1",
        "--no-simulation",
        "--report",
        s(&report),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(
        c.certified_delay,
        v["certified_delay"].as_f64(),
        "bit for bit"
    );
    assert_eq!(c.exact_margin.finite(), v["exact"]["delay_margin"].as_f64());
    assert_eq!(c.ratio, v["conservatism"].as_f64());
    assert_eq!(c.meets_requirement, v["requirement"]["met"].as_bool());
    // The same binding block as the certify run names.
    assert_eq!(
        c.binding.as_deref(),
        v["decomposition"]["binding_description"].as_str()
    );
    assert!(c.binding.is_some(), "a 3-ship ring splits into its modes");
    assert_eq!(map.summary.cells, 4);
    assert!(map.best.is_some());
}

#[test]
fn margin_only_cells_equal_the_certify_margin() {
    let dir = tempdir("sweep-margin-only");
    let file = tri(&dir);
    let a = dir.join("none.json");
    let b = dir.join("eq66.json");
    let grid = ["--eta1", "0.4:1.2:3", "--eta2", "1.02"];
    let r = sweep(
        &[
            &[s(&file), "--criterion", "none", "-o", s(&a)][..],
            &grid[..],
        ]
        .concat(),
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = sweep(&[&[s(&file), "-o", s(&b)][..], &grid[..]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (a, b) = (read_report(&a), read_report(&b));
    for (x, y) in a.cells.iter().zip(&b.cells) {
        assert_eq!(x.exact_margin, y.exact_margin, "cell {}", x.index);
        assert_eq!(x.certified_delay, None);
        assert!(y.certified_delay.is_some_and(|h| h > 0.0));
    }
    assert!(!a.settings.margin_confirmed && b.settings.margin_confirmed);
}

/// The target: 4 shards merged give the unsharded file byte for byte (with --best, which merge
/// refines as the unsharded run does).
#[test]
fn four_shards_merged_are_byte_identical_to_the_unsharded_run() {
    let dir = tempdir("sweep-shards");
    let file = tri(&dir);
    let grid = ["--eta1", "0.4:1.2:3", "--eta2", "0.6:1.4:3", "--best"];
    let whole = dir.join("whole.json");
    let r = sweep(&[&[s(&file), "-o", s(&whole)][..], &grid[..]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut parts = Vec::new();
    for k in 0..4 {
        let p = dir.join(format!("part-{k}.json"));
        let shard = format!("{k}/4");
        let r = sweep(&[&[s(&file), "--shard", &shard, "-o", s(&p)][..], &grid[..]].concat());
        assert_eq!(r.code, 0, "{}", r.stderr);
        parts.push(p);
    }
    let merged = dir.join("merged.json");
    // Any order of the parts.
    let r = run([
        "merge",
        s(&parts[2]),
        s(&parts[0]),
        s(&parts[3]),
        s(&parts[1]),
        "-o",
        s(&merged),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (a, b) = (
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap(),
    );
    assert!(a == b, "merged bytes differ from the unsharded run");
    let m = read_report(&merged);
    assert!(m.best.as_ref().is_some_and(|b| b.refined.is_some()));
    let part: SweepReport = read_report(&parts[1]);
    assert_eq!(
        part.cells.iter().map(|c| c.index).collect::<Vec<_>>(),
        vec![1, 5]
    );
    assert!(part.best.is_none());
}

#[test]
fn merge_refuses_parts_that_do_not_belong_together_and_writes_nothing() {
    let dir = tempdir("sweep-merge-bad");
    let file = tri(&dir);
    let other = write(&dir, "other.json", &TRI.replace("0.73", "0.74"));
    let grid = [
        "--eta1",
        "0.4:1.2:2",
        "--eta2",
        "1.02",
        "--criterion",
        "none",
    ];
    let part = |name: &str, input: &Path, shard: &str, extra: &[&str]| {
        let p = dir.join(name);
        let r = sweep(
            &[
                &[s(input), "--shard", shard, "-o", s(&p)][..],
                &grid[..],
                extra,
            ]
            .concat(),
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        p
    };
    let p0 = part("p0.json", &file, "0/2", &[]);
    let p1 = part("p1.json", &file, "1/2", &[]);
    let q1 = part("q1.json", &other, "1/2", &[]);
    let r1 = part("r1.json", &file, "1/2", &["--require-delay", "0.5"]);
    let t1 = part("t1.json", &file, "1/3", &[]);
    let out = dir.join("merged.json");
    let merge = |parts: &[&Path]| {
        let mut a = vec!["merge".to_string()];
        a.extend(parts.iter().map(|p| s(p).to_string()));
        a.extend(["-o".to_string(), s(&out).to_string()]);
        run(a)
    };
    let cases: Vec<(Vec<&Path>, &str)> = vec![
        (vec![&p0, &q1], "comes from a different input file"),
        (vec![&p0, &r1], "has different settings"),
        (vec![&p0], "shard 1/2 missing"),
        (vec![&p0, &p1, &p1], "as is"),
        (vec![&p0, &t1], "is of 2 shards"),
    ];
    for (parts, needle) in cases {
        let r = merge(&parts);
        assert_usage(&r, needle);
        assert!(
            !out.exists(),
            "merge wrote {} after `{needle}`",
            out.display()
        );
    }
    // The message names the file.
    let r = merge(&[&p0, &q1]);
    assert!(r.stderr.contains("q1.json"), "{}", r.stderr);
    // A whole sweep is not a part; a report of another kind neither.
    let whole = dir.join("whole.json");
    assert_eq!(
        sweep(&[&[s(&file), "-o", s(&whole)][..], &grid[..]].concat()).code,
        0
    );
    assert_usage(&merge(&[&p0, &whole]), "is a whole sweep");
    let junk = write(&dir, "junk.json", r#"{"schema": "delaycert.report/2"}"#);
    assert_usage(&merge(&[&p0, &junk]), "is not a sweep part");
    let broken = write(&dir, "broken.json", "{");
    assert_usage(&merge(&[&broken]), "broken.json");
    // A tampered part (a cell dropped) is refused.
    let text = std::fs::read_to_string(&p1).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["cells"].as_array_mut().unwrap().clear();
    let cut = write(&dir, "cut.json", &v.to_string());
    assert_usage(&merge(&[&p0, &cut]), "is missing cell 1");
    assert!(!out.exists());
    // The good pair merges.
    assert_eq!(merge(&[&p1, &p0]).code, 0);
    assert!(out.exists());
}

#[test]
fn bad_grids_and_shards_are_usage_errors_naming_the_flag() {
    let dir = tempdir("sweep-bad-input");
    let file = tri(&dir);
    let f = s(&file);
    let out = dir.join("never.json");
    let o = s(&out);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![f, "--eta1", "1:0.5:4", "-o", o],
            "--eta1 1:0.5:4: the range is reversed",
        ),
        (
            vec![f, "--eta2", "1:1:4", "-o", o],
            "--eta2 1:1:4: the range 1:1 is empty",
        ),
        (
            vec![f, "--eta1", "0.1:1:0", "-o", o],
            "--eta1 0.1:1:0: N = 0",
        ),
        (vec![f, "--eta1", "0:1:3", "-o", o], "must be > 0"),
        (
            vec![f, "--pinning", "log:0:1:3", "-o", o],
            "--pinning log:0:1:3",
        ),
        (
            vec![f, "--eta1", "0.1:1:1001", "--eta2", "0.1:1:1000", "-o", o],
            "--force",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--shard", "4/4", "-o", o],
            "--shard 4/4: shard index 4 is out of range",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--shard", "1/0", "-o", o],
            "--shard 1/0",
        ),
        (vec![f, "-o", o], "sweep needs a grid"),
        (
            vec![f, "--eta1", "0.1:1:3", "--criterion", "nope", "-o", o],
            "--criterion: unknown criterion `nope`",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--format", "junit"],
            "--must-pass",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--must-pass", "eta1=0.3"],
            "--must-pass eta1=0.3: eta1 = 0.3 is not a value of the grid (nearest: 0.1, 0.55)",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--must-pass", "eta1=2:3"],
            "selects no cell",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--must-pass", "eta3=1"],
            "unknown gain `eta3`",
        ),
        (
            vec![
                f,
                "--eta1",
                "0.1:1:3",
                "--criterion",
                "none",
                "--must-pass",
                "all",
            ],
            "--criterion none",
        ),
        (
            vec![f, "--eta1", "0.1:1:3", "--shard", "0/2", "--svg", o],
            "Merge the parts",
        ),
        (vec![f, "--eta1", "0.1:1:3", "-o", f], "is the input file"),
        (
            vec![f, "--eta1", "0.1:1:3", "--csv", o, "--svg", o],
            "is also given to --csv",
        ),
    ];
    for (args, needle) in cases {
        let r = sweep(&args);
        assert_usage(&r, needle);
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    let general = topology("classic-2x2.json");
    assert_usage(
        &sweep(&[s(&general), "--eta1", "0.1:1:3"]),
        "gives a general `system: {E, F}`",
    );
    // JUnit on bad input is still a JUnit document on stdout.
    let r = sweep(&[
        f,
        "--eta1",
        "1:0.5:4",
        "--format",
        "junit",
        "--must-pass",
        "all",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stdout.contains("<error type=\"bad-input\""),
        "{}",
        r.stdout
    );
}

#[test]
fn the_gate_gives_one_junit_case_per_cell_that_must_pass() {
    let dir = tempdir("sweep-gate");
    let file = tri(&dir);
    let grid = ["--eta1", "0.4:1.2:3", "--eta2", "0.6:1.4:3"];
    // A region that holds (low eta1, high eta2 keep a large delay margin) passes.
    let r = sweep(
        &[
            &[
                s(&file),
                "--format",
                "junit",
                "--must-pass",
                "eta1=0.4,eta2=1:1.4",
            ][..],
            &grid[..],
        ]
        .concat(),
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert_eq!(r.stdout.matches("<testcase ").count(), 2, "{}", r.stdout);
    assert!(
        r.stdout.contains("tests=\"2\" failures=\"0\""),
        "{}",
        r.stdout
    );
    // The whole grid under a 2 s requirement does not: exit 1, failures listed.
    let r = sweep(
        &[
            &[
                s(&file),
                "--format",
                "junit",
                "--must-pass",
                "all",
                "--require-delay",
                "2",
            ][..],
            &grid[..],
        ]
        .concat(),
    );
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert_eq!(r.stdout.matches("<testcase ").count(), 9);
    assert!(
        r.stdout.contains("type=\"requirement-not-met\""),
        "{}",
        r.stdout
    );
    // Text: the gate line.
    let r = sweep(
        &[
            &[s(&file), "--must-pass", "all", "--require-delay", "2"][..],
            &grid[..],
        ]
        .concat(),
    );
    assert_eq!(r.code, 1);
    assert!(r.stdout.contains("gate         FAIL:"), "{}", r.stdout);
}

#[test]
fn csv_svg_and_png_are_written_and_the_png_shows_the_map() {
    let dir = tempdir("sweep-files");
    let file = tri(&dir);
    let (csv, svg, png) = (dir.join("m.csv"), dir.join("m.svg"), dir.join("m.png"));
    let r = sweep(&[
        s(&file),
        "--eta1",
        "0.4:1.2:3",
        "--eta2",
        "log:0.6:1.4:3",
        "--csv",
        s(&csv),
        "--svg",
        s(&svg),
        "--png",
        s(&png),
        "--format",
        "json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let stdout: SweepReport = serde_json::from_str(&r.stdout).expect("stdout is the map");
    let csv = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 10);
    assert!(lines[0].starts_with("index,eta1,eta2,pinning,exact_margin,certified_delay,ratio"));
    assert_eq!(
        lines[1]
            .split(',')
            .nth(5)
            .and_then(|v| v.parse::<f64>().ok()),
        stdout.cells[0].certified_delay
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // The SVG, rendered by resvg, is mostly colour (the heatmaps), not white.
    let svg = std::fs::read_to_string(&svg).unwrap();
    let pixmap = delaycert::plot::rasterize(&svg, 1.0).unwrap();
    let coloured = pixmap
        .pixels()
        .iter()
        .filter(|p| !(p.red() > 240 && p.green() > 240 && p.blue() > 240))
        .count();
    assert!(
        coloured * 4 > pixmap.pixels().len(),
        "only {coloured} of {} pixels are not white",
        pixmap.pixels().len()
    );
}

#[test]
fn margin_draws_the_stability_chart() {
    let dir = tempdir("margin-chart");
    let (svg, png) = (dir.join("s.svg"), dir.join("s.png"));
    let r = run([
        "margin",
        s(&topology("classic-2x2.json")),
        "--max-delay",
        "10",
        "--chart-points",
        "21",
        "--svg",
        s(&svg),
        "--png",
        s(&png),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("exact delay margin: 6.1725813712"),
        "{}",
        r.stdout
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("delay margin 6.1726 s"), "margin label drawn");
    let r = run([
        "margin",
        s(&topology("classic-2x2.json")),
        "--chart-points",
        "1",
        "--svg",
        s(&dir.join("x.svg")),
    ]);
    assert_usage(&r, "--chart-points 1");
}

/// `--decompose` reaches every cell: undecomposed cells have no binding block and certify what
/// the decomposed ones do (to the search tolerance: the 3-ship ring's modes are exact), and the
/// setting is recorded, so parts computed with different splits cannot be merged.
#[test]
fn decompose_is_a_setting_of_every_cell() {
    let dir = tempdir("sweep-decompose");
    let file = tri(&dir);
    let maps: Vec<SweepReport> = ["auto", "none"]
        .iter()
        .map(|how| {
            let out = dir.join(format!("{how}.json"));
            let r = sweep(&[
                s(&file),
                "--eta1",
                "0.6:1:2",
                "--eta2",
                "1.2",
                "--decompose",
                how,
                "--output",
                s(&out),
                "--progress",
                "never",
            ]);
            assert_eq!(r.code, 0, "{how}: {}", r.stderr);
            read_report(&out)
        })
        .collect();
    assert_eq!(maps[0].settings.decompose.as_str(), "auto");
    assert_eq!(maps[1].settings.decompose.as_str(), "none");
    for (a, n) in maps[0].cells.iter().zip(&maps[1].cells) {
        assert!(a.binding.is_some() && n.binding.is_none());
        let (x, y) = (a.certified_delay.unwrap(), n.certified_delay.unwrap());
        assert!((x - y).abs() <= 3e-4 * x.max(1.0), "auto {x} vs none {y}");
    }
    let bad = sweep(&[
        s(&file),
        "--eta1",
        "1",
        "--eta2",
        "1",
        "--decompose",
        "most",
    ]);
    assert_usage(&bad, "--decompose");
}

/// `--criterion best` in a sweep: every cell climbs the ladder, as `certify --criterion best`
/// does with the same gains (it was refused: "unknown criterion `best`", although the
/// documentation offered it).
#[test]
fn best_cells_equal_certify_best_with_the_same_gains() {
    let dir = tempdir("sweep-best");
    let t = tri(&dir);
    let out = dir.join("map.json");
    let r = sweep(&[
        s(&t),
        "--eta1",
        "0.6:0.9:2",
        "--eta2",
        "1.02",
        "--criterion",
        "best",
        "--output",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let map = read_report(&out);
    assert_eq!(map.settings.criterion, "best");
    for cell in &map.cells {
        let c = crate::common::Cli::new(["certify", s(&t)])
            .args([
                "--criterion",
                "best",
                "--no-simulation",
                "--parallel",
                "1",
                "--format",
                "json",
                "--eta1",
                &cell.eta1.to_string(),
                "--eta2",
                &cell.eta2.to_string(),
            ])
            .expect_code(0);
        let rep: delaycert::report::Report = serde_json::from_str(&c.stdout).expect("a report");
        assert_eq!(cell.certified_delay, Some(rep.certified_delay), "{cell:?}");
        assert!(rep.certified_delay >= 0.999 * rep.exact.delay_margin.finite().unwrap());
    }
}
