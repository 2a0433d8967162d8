//! Helpers shared by the integration tests: run the real binary ([`Cli`], as ripgrep's
//! `tests/util.rs` does: a failed expectation prints the command, its directory and both
//! outputs), temp dirs, paths.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Path of the built `delaycert` binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_delaycert"))
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A file under `topologies/`.
pub fn topology(name: &str) -> PathBuf {
    root().join("topologies").join(name)
}

/// Result of one run of the binary.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl From<Output> for Run {
    fn from(o: Output) -> Self {
        Run {
            code: o.status.code().unwrap_or(-1),
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        }
    }
}

/// Runs `delaycert ARGS...` from the repository root.
pub fn run<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(bin())
        .current_dir(root())
        .args(args)
        .output()
        .expect("spawn delaycert")
        .into()
}

/// One invocation of the binary, built up and then run with an expectation:
/// `Cli::certify("classic-2x2.json").args(["--no-simulation"]).expect_code(0)`.
pub struct Cli {
    args: Vec<String>,
    dir: PathBuf,
}

impl Cli {
    /// `delaycert ARGS...`, run from the repository root.
    pub fn new<I, S>(args: I) -> Cli
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        Cli {
            args: args.into_iter().map(|a| a.as_ref().to_string()).collect(),
            dir: root(),
        }
    }

    /// `delaycert certify topologies/FILE` (or FILE itself when it contains a `/`).
    pub fn certify(file: &str) -> Cli {
        let path = if file.contains('/') {
            file.to_string()
        } else {
            format!("topologies/{file}")
        };
        Cli::new(["certify", path.as_str()])
    }

    /// More arguments.
    pub fn args<I, S>(mut self, more: I) -> Cli
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        self.args
            .extend(more.into_iter().map(|a| a.as_ref().to_string()));
        self
    }

    /// Runs from `dir` instead of the repository root.
    pub fn current_dir(mut self, dir: impl Into<PathBuf>) -> Cli {
        self.dir = dir.into();
        self
    }

    /// The command line, for failure messages.
    pub fn describe(&self) -> String {
        format!(
            "(cd {} && delaycert {})",
            self.dir.display(),
            self.args.join(" ")
        )
    }

    fn command(&self) -> Command {
        let mut c = Command::new(bin());
        c.current_dir(&self.dir).args(&self.args);
        c
    }

    /// Runs to the end.
    pub fn run(&self) -> Run {
        self.command().output().expect("spawn delaycert").into()
    }

    /// Runs and requires exit code `code`; on failure prints the command and both outputs.
    pub fn expect_code(&self, code: i32) -> Run {
        let r = self.run();
        assert_eq!(
            r.code,
            code,
            "{}\nexit {} (expected {code})\n--- stdout\n{}\n--- stderr\n{}",
            self.describe(),
            r.code,
            r.stdout,
            r.stderr
        );
        r
    }

    /// Starts it with piped outputs, for a test that signals it.
    pub fn spawn(&self) -> Child {
        self.command()
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start delaycert")
    }

    /// Starts it, sends SIGINT after `after`, and returns its outcome with the time it took to
    /// end after the signal.
    pub fn interrupt_after(&self, after: Duration) -> (Run, Duration) {
        let child = self.spawn();
        std::thread::sleep(after);
        let killed = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(killed.success(), "{}: kill -INT failed", self.describe());
        let sent = Instant::now();
        let out = child.wait_with_output().expect("delaycert ends");
        (out.into(), sent.elapsed())
    }
}

/// A fresh temporary directory under the target dir, unique per test name.
pub fn tempdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// Writes `contents` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, contents).expect("write temp file");
    p
}

/// The shipped topology files that `certify` accepts (the two files that reproduce the paper's
/// misprints are rejected on purpose), sorted.
pub fn shipped_topologies() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("topologies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.to_string_lossy().contains("printed"))
        .collect();
    files.sort();
    files
}
