//! The machine's memory and the memory budget of one job: how much memory the machine (and
//! the process's control group, when it has a limit) can give, the default limit for one job
//! (`--max-memory` when the flag is absent: half of what is available when the job starts),
//! and the parser of human sizes the flag takes (`4G`, `512M`, `2GiB`, `1.5G`, plain bytes).
//! The SDP layer compares its own estimate of a solve ([`sdp::estimate()`]) with this budget and
//! refuses a problem that does not fit before allocating anything for it.
//!
//! Sources, on Linux: `MemTotal` and `MemAvailable` of `/proc/meminfo` (on kernels older than
//! 3.14, which lack `MemAvailable`, `MemFree + Buffers + Cached` instead), and the limit and
//! usage of the memory control group (cgroup v2 `memory.max` / `memory.current`, or v1
//! `memory.limit_in_bytes` / `memory.usage_in_bytes`), because inside a container
//! `/proc/meminfo` describes the host, not the container. Elsewhere, or when none of these
//! can be read, the machine's memory is unknown and the default limit is the fixed
//! [`FALLBACK_LIMIT_BYTES`] (4 GiB).
//!
//! Time is the other budget: [`crate::stop`] carries the deadline and the stop flag to every
//! layer, and runs a computation without an iteration cap of its own so that it can be
//! abandoned.

use std::fmt;

/// Fraction of the usable memory at start that one job may use by default.
pub const DEFAULT_FRACTION_NUM: u64 = 1;
/// Denominator of [`DEFAULT_FRACTION_NUM`]: the default limit is half the usable memory.
pub const DEFAULT_FRACTION_DEN: u64 = 2;
/// The default limit when the machine's memory cannot be read (not Linux, or `/proc` not
/// mounted): 4 GiB, enough for one eq. 66 solve of up to about 31 ships (N = 61 states,
/// estimated 3.6 GiB; `sdp/README.md`) and less than the memory of a machine that runs such
/// jobs.
pub const FALLBACK_LIMIT_BYTES: u64 = 4 << 30;
/// A control-group limit at or above this is "no limit" (cgroup v1 reports
/// `9223372036854771712`, i.e. about 2^63, when none is set).
const UNLIMITED: u64 = 1 << 62;

/// What the machine (and the process's control group) says about memory, in bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MachineMemory {
    /// `MemTotal` of `/proc/meminfo`.
    pub total_bytes: u64,
    /// `MemAvailable` of `/proc/meminfo` (memory that can be given to a new job without
    /// swapping; `MemFree + Buffers + Cached` on kernels without `MemAvailable`).
    pub available_bytes: u64,
    /// The memory limit of the process's control group, when one is set.
    pub cgroup_limit_bytes: Option<u64>,
    /// The memory the control group already uses and cannot reclaim: its usage minus its
    /// inactive file cache (the "working set", as container runtimes count it).
    pub cgroup_usage_bytes: Option<u64>,
}

impl MachineMemory {
    /// Read the machine's memory now. `None` when it cannot be known (not Linux, or
    /// `/proc/meminfo` unreadable or malformed).
    pub fn detect() -> Option<MachineMemory> {
        if !cfg!(target_os = "linux") {
            return None;
        }
        let text = std::fs::read_to_string("/proc/meminfo").ok()?;
        let (total_bytes, available_bytes) = parse_meminfo(&text)?;
        let (cgroup_limit_bytes, cgroup_usage_bytes) = detect_cgroup();
        Some(MachineMemory {
            total_bytes,
            available_bytes,
            cgroup_limit_bytes,
            cgroup_usage_bytes,
        })
    }

    /// The memory a new job can use: `MemAvailable`, or less when the control group's
    /// headroom (limit minus usage) is smaller.
    pub fn usable_bytes(&self) -> u64 {
        match self.cgroup_limit_bytes {
            Some(limit) => {
                let headroom = limit.saturating_sub(self.cgroup_usage_bytes.unwrap_or(0));
                self.available_bytes.min(headroom)
            }
            None => self.available_bytes,
        }
    }

    /// True when the control group, not the machine, bounds [`MachineMemory::usable_bytes`].
    pub fn bounded_by_cgroup(&self) -> bool {
        self.usable_bytes() < self.available_bytes
    }
}

/// `(MemTotal, MemAvailable)` in bytes from the text of `/proc/meminfo`. Without a
/// `MemAvailable` line (kernels before 3.14) the available memory is
/// `MemFree + Buffers + Cached`. `None` when `MemTotal` or the free memory is missing or
/// not a number of kB.
pub fn parse_meminfo(text: &str) -> Option<(u64, u64)> {
    let field = |name: &str| -> Option<u64> {
        text.lines().find_map(|line| {
            let rest = line.strip_prefix(name)?.strip_prefix(':')?;
            let kb = rest.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
            kb.checked_mul(1024)
        })
    };
    let total = field("MemTotal")?;
    let available = match field("MemAvailable") {
        Some(a) => a,
        None => {
            let free = field("MemFree")?;
            free.saturating_add(field("Buffers").unwrap_or(0))
                .saturating_add(field("Cached").unwrap_or(0))
        }
    };
    Some((total, available.min(total)))
}

/// A control-group memory file: a number of bytes, or `max` (cgroup v2's "no limit").
/// `None` for "no limit" (`max` or a value at or above 2^62) and for anything unreadable.
pub fn parse_cgroup_value(text: &str) -> Option<u64> {
    let v = text.trim().parse::<u64>().ok()?;
    (v < UNLIMITED).then_some(v)
}

/// The inactive file cache of a control group from the text of its `memory.stat`
/// (`inactive_file` in v2, `total_inactive_file` or `inactive_file` in v1), bytes: page cache
/// the kernel reclaims before it kills anything, so it does not count as used.
pub fn parse_cgroup_inactive_file(text: &str) -> Option<u64> {
    let field = |name: &str| {
        text.lines().find_map(|l| {
            let (k, v) = l.split_once(' ')?;
            (k == name).then(|| v.trim().parse::<u64>().ok()).flatten()
        })
    };
    field("total_inactive_file").or_else(|| field("inactive_file"))
}

/// The memory cgroup of this process from the text of `/proc/self/cgroup`: `(true, path)`
/// for the cgroup v2 line `0::/path`, `(false, path)` for a v1 line `N:...memory...:/path`
/// (v1 preferred when both exist, because then the v2 hierarchy has no memory controller).
pub fn parse_proc_cgroup(text: &str) -> Option<(bool, String)> {
    let mut v2 = None;
    for line in text.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_id), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        if controllers.split(',').any(|c| c == "memory") {
            return Some((false, path.to_string()));
        }
        if controllers.is_empty() {
            v2 = Some((true, path.to_string()));
        }
    }
    v2
}

/// `(limit, usage)` of this process's memory cgroup, looked up first at the cgroup's own path
/// and then at the root of the mount (inside a container the namespace usually makes the
/// cgroup the root). `(None, None)` when there is no limit or nothing can be read.
fn detect_cgroup() -> (Option<u64>, Option<u64>) {
    let Some((v2, path)) = std::fs::read_to_string("/proc/self/cgroup")
        .ok()
        .and_then(|t| parse_proc_cgroup(&t))
    else {
        return (None, None);
    };
    let (mount, limit_file, usage_file) = if v2 {
        ("/sys/fs/cgroup", "memory.max", "memory.current")
    } else {
        (
            "/sys/fs/cgroup/memory",
            "memory.limit_in_bytes",
            "memory.usage_in_bytes",
        )
    };
    let path = path.trim_end_matches('/');
    for dir in [format!("{mount}{path}"), mount.to_string()] {
        let read = |file: &str| std::fs::read_to_string(format!("{dir}/{file}")).ok();
        if let Some(limit_text) = read(limit_file) {
            let limit = parse_cgroup_value(&limit_text);
            let usage = read(usage_file).and_then(|t| t.trim().parse::<u64>().ok());
            let cache = read("memory.stat")
                .and_then(|t| parse_cgroup_inactive_file(&t))
                .unwrap_or(0);
            return (limit, limit.and(usage).map(|u| u.saturating_sub(cache)));
        }
    }
    (None, None)
}

/// Where the default job limit came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LimitSource {
    /// Half of `MemAvailable` at start.
    Available {
        /// `MemAvailable` when the job started.
        available_bytes: u64,
    },
    /// Half of the control group's headroom (limit minus usage) at start, which was smaller
    /// than `MemAvailable`.
    Cgroup {
        /// The control group's limit minus its usage when the job started.
        headroom_bytes: u64,
    },
    /// The machine's memory is unknown; the fixed [`FALLBACK_LIMIT_BYTES`].
    Fallback,
}

/// The default memory limit of one job and its provenance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JobLimit {
    /// The limit, bytes.
    pub bytes: u64,
    /// Where it came from (for messages and the report's settings).
    pub source: LimitSource,
}

impl fmt::Display for JobLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let b = sdp::format_bytes(self.bytes);
        match &self.source {
            LimitSource::Available { available_bytes } => write!(
                f,
                "{b} (half of the {} available at start; change it with --max-memory)",
                sdp::format_bytes(*available_bytes)
            ),
            LimitSource::Cgroup { headroom_bytes } => write!(
                f,
                "{b} (half of the {} the control group can still give; change it with --max-memory)",
                sdp::format_bytes(*headroom_bytes)
            ),
            LimitSource::Fallback => write!(
                f,
                "{b} (the machine's memory is unknown; change it with --max-memory)"
            ),
        }
    }
}

/// The default memory limit of one job: half of the usable memory at start
/// ([`MachineMemory::usable_bytes`]: `MemAvailable`, capped by the control group's
/// headroom), or [`FALLBACK_LIMIT_BYTES`] when the machine's memory is unknown. The limit is
/// for the whole job: a caller that runs K solves at once gives each `bytes / K`.
pub fn default_job_limit(memory: Option<&MachineMemory>) -> JobLimit {
    match memory {
        None => JobLimit {
            bytes: FALLBACK_LIMIT_BYTES,
            source: LimitSource::Fallback,
        },
        Some(m) => {
            let usable = m.usable_bytes();
            let bytes = usable / DEFAULT_FRACTION_DEN * DEFAULT_FRACTION_NUM;
            let source = if m.bounded_by_cgroup() {
                LimitSource::Cgroup {
                    headroom_bytes: usable,
                }
            } else {
                LimitSource::Available {
                    available_bytes: usable,
                }
            };
            JobLimit { bytes, source }
        }
    }
}

/// What is wrong with a size given on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SizeError {
    /// The value is empty.
    Empty {
        /// The flag, e.g. `--max-memory`.
        flag: String,
    },
    /// The value does not start with a number (or has more than one decimal point).
    NotANumber { flag: String, value: String },
    /// The number is followed by something that is not a unit.
    UnknownUnit {
        flag: String,
        value: String,
        unit: String,
    },
    /// A plain byte count with a fractional part.
    FractionalBytes { flag: String, value: String },
    /// The size is zero.
    Zero { flag: String, value: String },
    /// The size does not fit in 64 bits.
    Overflow { flag: String, value: String },
}

const SIZE_HELP: &str = "write a whole number of bytes, or a number with a unit: K, M, G, T \
    (also KiB, MiB, GiB, TiB; powers of 1024) or kB, MB, GB, TB (powers of 1000), e.g. 4G, \
    512M, 2GiB, 1.5G";

impl fmt::Display for SizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SizeError::Empty { flag } => write!(f, "{flag}: the size is empty; {SIZE_HELP}"),
            SizeError::NotANumber { flag, value } => {
                write!(f, "{flag} {value:?}: not a size; {SIZE_HELP}")
            }
            SizeError::UnknownUnit { flag, value, unit } => {
                write!(f, "{flag} {value:?}: unknown unit {unit:?}; {SIZE_HELP}")
            }
            SizeError::FractionalBytes { flag, value } => write!(
                f,
                "{flag} {value:?}: a number of bytes must be whole; give a unit for fractions (e.g. 1.5G)"
            ),
            SizeError::Zero { flag, value } => write!(
                f,
                "{flag} {value:?}: the size must be positive; give at least one byte, e.g. 4G"
            ),
            SizeError::Overflow { flag, value } => write!(
                f,
                "{flag} {value:?}: larger than 2^64 bytes; give a size below 16 EiB"
            ),
        }
    }
}

impl std::error::Error for SizeError {}

/// Parse a human size given to the command-line flag `flag` (named in every error):
/// a whole number of bytes (`1048576`), or a number (fractions allowed: `1.5G`) with a unit,
/// case-insensitive, optionally separated by spaces: `B`; `K`, `M`, `G`, `T` and `KiB`,
/// `MiB`, `GiB`, `TiB` (powers of 1024); `kB`, `MB`, `GB`, `TB` (powers of 1000).
/// A fractional result is rounded down to whole bytes. Zero is refused.
pub fn parse_size(flag: &str, text: &str) -> Result<u64, SizeError> {
    let value = text.trim();
    let err_value = || value.to_string();
    if value.is_empty() {
        return Err(SizeError::Empty {
            flag: flag.to_string(),
        });
    }
    let split = value
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(value.len());
    let (number, unit) = (&value[..split], value[split..].trim());
    let (whole, frac) = match number.split_once('.') {
        Some((w, f)) => (w, f),
        None => (number, ""),
    };
    let not_a_number = || SizeError::NotANumber {
        flag: flag.to_string(),
        value: err_value(),
    };
    if (whole.is_empty() && frac.is_empty()) || frac.contains('.') {
        return Err(not_a_number());
    }
    let multiplier: u128 = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kib" => 1 << 10,
        "m" | "mib" => 1 << 20,
        "g" | "gib" => 1 << 30,
        "t" | "tib" => 1 << 40,
        "kb" => 1_000,
        "mb" => 1_000_000,
        "gb" => 1_000_000_000,
        "tb" => 1_000_000_000_000,
        _ => {
            return Err(SizeError::UnknownUnit {
                flag: flag.to_string(),
                value: err_value(),
                unit: unit.to_string(),
            })
        }
    };
    let overflow = || SizeError::Overflow {
        flag: flag.to_string(),
        value: err_value(),
    };
    // Leading zeros do not overflow anything; more than 25 significant digits always does.
    let whole_digits = whole.trim_start_matches('0');
    if whole_digits.len() > 25 {
        return Err(overflow());
    }
    let whole_value: u128 = if whole_digits.is_empty() {
        0
    } else {
        whole_digits.parse().map_err(|_| not_a_number())?
    };
    // Fractional digits beyond 18 cannot change the byte count of a size below 2^64 by a
    // whole byte at these multipliers; they are dropped (rounding down).
    let frac = frac.trim_end_matches('0');
    if !frac.is_empty() && multiplier == 1 {
        return Err(SizeError::FractionalBytes {
            flag: flag.to_string(),
            value: err_value(),
        });
    }
    let frac = &frac[..frac.len().min(18)];
    let frac_value: u128 = if frac.is_empty() {
        0
    } else {
        frac.parse().map_err(|_| not_a_number())?
    };
    let scale = 10u128.pow(frac.len() as u32);
    let bytes = whole_value
        .checked_mul(multiplier)
        .and_then(|w| w.checked_add(frac_value * multiplier / scale))
        .ok_or_else(overflow)?;
    let bytes = u64::try_from(bytes).map_err(|_| overflow())?;
    if bytes == 0 {
        return Err(SizeError::Zero {
            flag: flag.to_string(),
            value: err_value(),
        });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GIB: u64 = 1 << 30;

    fn size(text: &str) -> Result<u64, SizeError> {
        parse_size("--max-memory", text)
    }

    #[test]
    fn sizes_with_binary_and_decimal_units() {
        assert_eq!(size("4G"), Ok(4 * GIB));
        assert_eq!(size("4g"), Ok(4 * GIB));
        assert_eq!(size("512M"), Ok(512 << 20));
        assert_eq!(size("2GiB"), Ok(2 * GIB));
        assert_eq!(size("2 gib"), Ok(2 * GIB));
        assert_eq!(size(" 8K "), Ok(8192));
        assert_eq!(size("1T"), Ok(1 << 40));
        assert_eq!(size("1TiB"), Ok(1 << 40));
        assert_eq!(size("3kB"), Ok(3_000));
        assert_eq!(size("5MB"), Ok(5_000_000));
        assert_eq!(size("2GB"), Ok(2_000_000_000));
        assert_eq!(size("1TB"), Ok(1_000_000_000_000));
        assert_eq!(size("1048576"), Ok(1_048_576));
        assert_eq!(size("100B"), Ok(100));
        assert_eq!(size("007M"), Ok(7 << 20));
    }

    #[test]
    fn fractions_round_down_to_whole_bytes() {
        assert_eq!(size("1.5G"), Ok(3 * GIB / 2));
        assert_eq!(size("0.5K"), Ok(512));
        assert_eq!(size(".25M"), Ok(1 << 18));
        assert_eq!(size("1.G"), Ok(GIB));
        // 1/3 GiB is not whole: rounded down.
        assert_eq!(size("0.333333333333333333333G"), Ok(357_913_941));
        assert_eq!(size("12.0"), Ok(12));
        assert_eq!(size("1.0001K"), Ok(1024));
    }

    #[test]
    fn bad_sizes_name_the_flag_and_the_fix() {
        for (text, expect) in [
            ("", "empty"),
            ("   ", "empty"),
            ("G", "not a size"),
            ("-4G", "not a size"),
            ("1.2.3G", "not a size"),
            (".", "not a size"),
            ("4X", "unknown unit \"X\""),
            ("4 gigs", "unknown unit \"gigs\""),
            ("4G5", "unknown unit \"G5\""),
            ("12.5", "must be whole"),
            ("0", "must be positive"),
            ("0.0000000001K", "must be positive"),
            ("0G", "must be positive"),
            ("16777216T", "larger than 2^64"),
            ("99999999999999999999999999999", "larger than 2^64"),
        ] {
            let e = size(text).expect_err(text);
            let msg = e.to_string();
            assert!(msg.starts_with("--max-memory"), "{text}: {msg}");
            assert!(msg.contains(expect), "{text}: {msg}");
        }
        let e = parse_size("--other", "x").unwrap_err();
        assert!(e.to_string().starts_with("--other"), "{e}");
        assert!(size("4X").unwrap_err().to_string().contains("e.g. 4G"));
    }

    #[test]
    fn largest_size_fits_and_one_more_byte_overflows() {
        assert_eq!(size("18446744073709551615"), Ok(u64::MAX));
        assert!(matches!(
            size("18446744073709551616"),
            Err(SizeError::Overflow { .. })
        ));
        // 2^64 - 2^40 + floor(0.999999999999999999 * 2^40) = 2^64 - 1.
        assert_eq!(size("16777215.999999999999999999T"), Ok(u64::MAX));
    }

    const MEMINFO: &str = "MemTotal:       24683612 kB\nMemFree:        21290796 kB\n\
        MemAvailable:   23042972 kB\nBuffers:            6008 kB\nCached:          1935632 kB\n";

    #[test]
    fn meminfo_total_and_available() {
        assert_eq!(
            parse_meminfo(MEMINFO),
            Some((24_683_612 * 1024, 23_042_972 * 1024))
        );
    }

    #[test]
    fn meminfo_without_memavailable_falls_back_to_free_buffers_cached() {
        let old = "MemTotal: 1000 kB\nMemFree: 100 kB\nBuffers: 20 kB\nCached: 300 kB\n";
        assert_eq!(parse_meminfo(old), Some((1000 * 1024, 420 * 1024)));
    }

    #[test]
    fn malformed_meminfo_is_unknown() {
        assert_eq!(parse_meminfo(""), None);
        assert_eq!(parse_meminfo("MemAvailable: 5 kB\n"), None);
        assert_eq!(parse_meminfo("MemTotal: lots\nMemAvailable: 5 kB\n"), None);
        assert_eq!(parse_meminfo("MemTotal: 5 MB\nMemAvailable: 5 kB\n"), None);
    }

    #[test]
    fn cgroup_files() {
        assert_eq!(parse_cgroup_value("max\n"), None);
        assert_eq!(parse_cgroup_value("9223372036854771712\n"), None);
        assert_eq!(parse_cgroup_value("4294967296\n"), Some(4 * GIB));
        assert_eq!(parse_cgroup_value("garbage"), None);
        assert_eq!(
            parse_proc_cgroup("0::/user.slice/job\n"),
            Some((true, "/user.slice/job".to_string()))
        );
        let v1 = "9:name=systemd:/\n4:memory:/jobs/7\n0::/\n";
        assert_eq!(parse_proc_cgroup(v1), Some((false, "/jobs/7".to_string())));
        assert_eq!(
            parse_proc_cgroup("5:cpu,memory:/a\n"),
            Some((false, "/a".to_string()))
        );
        assert_eq!(parse_proc_cgroup("nonsense"), None);
        let v2_stat = "anon 100\nfile 900\nactive_file 300\ninactive_file 600\n";
        assert_eq!(parse_cgroup_inactive_file(v2_stat), Some(600));
        let v1_stat = "cache 900\ninactive_file 5\ntotal_inactive_file 700\n";
        assert_eq!(parse_cgroup_inactive_file(v1_stat), Some(700));
        assert_eq!(parse_cgroup_inactive_file("anon 1\n"), None);
    }

    #[test]
    fn default_limit_is_half_the_usable_memory() {
        let m = MachineMemory {
            total_bytes: 32 * GIB,
            available_bytes: 20 * GIB,
            cgroup_limit_bytes: None,
            cgroup_usage_bytes: None,
        };
        let l = default_job_limit(Some(&m));
        assert_eq!(l.bytes, 10 * GIB);
        assert_eq!(
            l.source,
            LimitSource::Available {
                available_bytes: 20 * GIB
            }
        );
        assert!(
            l.to_string().contains("half of the 20.0 GiB available"),
            "{l}"
        );
    }

    #[test]
    fn default_limit_is_capped_by_the_cgroup_headroom() {
        let m = MachineMemory {
            total_bytes: 64 * GIB,
            available_bytes: 60 * GIB,
            cgroup_limit_bytes: Some(8 * GIB),
            cgroup_usage_bytes: Some(2 * GIB),
        };
        assert_eq!(m.usable_bytes(), 6 * GIB);
        let l = default_job_limit(Some(&m));
        assert_eq!(l.bytes, 3 * GIB);
        assert!(matches!(l.source, LimitSource::Cgroup { .. }));
        // A cgroup limit above MemAvailable does not raise the limit.
        let loose = MachineMemory {
            cgroup_limit_bytes: Some(100 * GIB),
            ..m.clone()
        };
        assert_eq!(default_job_limit(Some(&loose)).bytes, 30 * GIB);
        // A cgroup already over its limit leaves nothing.
        let full = MachineMemory {
            cgroup_usage_bytes: Some(9 * GIB),
            ..m
        };
        assert_eq!(default_job_limit(Some(&full)).bytes, 0);
    }

    #[test]
    fn unknown_machine_gets_the_fallback() {
        let l = default_job_limit(None);
        assert_eq!(l.bytes, FALLBACK_LIMIT_BYTES);
        assert_eq!(l.source, LimitSource::Fallback);
        assert!(l.to_string().contains("unknown"), "{l}");
    }

    #[test]
    fn this_machine_is_read_on_linux() {
        let m = MachineMemory::detect();
        if cfg!(target_os = "linux") {
            let m = m.expect("/proc/meminfo is readable on Linux");
            assert!(
                m.total_bytes > 0 && m.available_bytes <= m.total_bytes,
                "{m:?}"
            );
            assert!(m.usable_bytes() <= m.available_bytes);
        } else {
            assert_eq!(m, None);
        }
    }
}
