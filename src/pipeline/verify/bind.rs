//! Tying a certificate to the input it claims to be about (docs/math.md section 6): the
//! topology file is read again, its sha256 compared, the system rebuilt with the report's
//! formulation and gain overrides, the summary's sizes and the requirement checked; then every
//! block of the certificate is tied to the rebuilt system.
//!
//! An undecomposed certificate (one `full` block) must carry exactly the rebuilt E and F. A
//! decomposed one is tied block by block to the split rebuilt from the input by exact means
//! only ([`super::split`]): nothing here trusts a floating-point basis.

use super::super::{load, LoadRequest, Loaded};
use super::block_proofs::Names;
use super::read::Read;
use super::split;
use crate::model::{DelaySystem, Plant};
use crate::report::{BlockKind, Certificate, DecompositionInfo};
use crate::structure::components::{self, Component};

/// Why a version 1 report may not be bound beyond its sha256.
pub(super) const V1_UNBOUND: &str = "E and F could not be rebuilt from the report's settings";

/// The input, read again and rebuilt with the report's settings.
pub(super) struct Input {
    /// The topology file.
    pub path: String,
    /// The validated topology (overrides applied) and its whole closed loop.
    pub loaded: Loaded,
    /// The fleet's strongly connected components in topological order (the indices of
    /// `decomposition.components`); None for a general system.
    pub components: Option<Vec<Component>>,
    /// Where the certificate's only block is in the file (`certificate.blocks[0]`, or
    /// `certificate` in a version 1 report), for the messages of a full block.
    pub full_block: String,
    /// How the rebuild departed from the report's settings, in words (appended to the binding).
    pub note: Option<String>,
}

impl Input {
    /// The fleet's `(eta1, eta2)`, for the proofs of mode blocks.
    pub fn gains(&self) -> Option<(f64, f64)> {
        match &self.loaded.topology.plant {
            Plant::Fleet(f) => Some((f.eta1, f.eta2)),
            Plant::General(_) => None,
        }
    }

    /// The ships of each component by name.
    pub fn names(&self) -> Option<Names> {
        let (Plant::Fleet(f), Some(cs)) = (&self.loaded.topology.plant, &self.components) else {
            return None;
        };
        Some(Names {
            components: cs
                .iter()
                .map(|c| {
                    c.ships
                        .iter()
                        .map(|&i| f.names.get(i).cloned().unwrap_or_default())
                        .collect()
                })
                .collect(),
        })
    }
}

/// Reads the topology file again and rebuilds the system with the report's settings: sha256,
/// then E and F in the report's coordinates, then the summary's sizes and the requirement.
pub(super) fn rebuild(topology: &str, read: &Read) -> Result<Input, String> {
    let bytes = std::fs::read(topology).map_err(|e| format!("{topology}: {e}"))?;
    let sha = sha256_hex(&bytes);
    if sha != read.input.sha256 {
        return Err(format!(
            "input.sha256 is {} but {topology} has sha256 {sha}: the file changed since the report was written, \
             or the report was edited",
            short(&read.input.sha256)
        ));
    }
    let spec = read
        .spec
        .as_ref()
        .map_err(|why| format!("{V1_UNBOUND} ({why})"))?;
    let request = LoadRequest {
        path: topology.to_string(),
        allow_inconsistent_spacing: spec.allow_inconsistent_spacing,
        formulation: spec.formulation,
        overrides: spec.overrides.clone(),
    };
    let (loaded, note) = match load(&request) {
        Ok(loaded) => (loaded, None),
        Err(e) => match retry_with_inconsistent_spacing(read, &request) {
            Some(loaded) => (
                loaded,
                Some(format!(
                    "rebuilt with --allow-inconsistent-spacing: {topology} has inconsistent formation \
                     spacings, a delaycert.report/1 report does not record that flag, and spacings do not \
                     enter E and F"
                )),
            ),
            None => return Err(format!("rebuilding the system from the input failed: {e}")),
        },
    };
    let sys = &loaded.system;
    if spec.state_dim != sys.dim() {
        return Err(format!(
            "system.state_dim = {} but {topology} in {} coordinates gives {} states",
            spec.state_dim,
            sys.formulation.as_str(),
            sys.dim()
        ));
    }
    let ships = match &loaded.topology.plant {
        Plant::Fleet(f) => f.len(),
        Plant::General(_) => 0,
    };
    if spec.ships != ships {
        return Err(format!(
            "system.ships = {} but {topology} has {ships}",
            spec.ships
        ));
    }
    if let Some(report) = &read.report {
        if report.system.formulation != sys.formulation {
            return Err(format!(
                "system.formulation = {} but settings.formulation builds {}",
                report.system.formulation.as_str(),
                sys.formulation.as_str()
            ));
        }
    }
    if let Some((stated, flag)) = spec.requirement {
        let required = flag.or(loaded.topology.required_delay);
        if stated != required {
            let show = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v} s"));
            return Err(format!(
                "requirement.delay is {} but the input's delay.required and settings.require_delay give {}",
                show(stated),
                show(required)
            ));
        }
    }
    // The components are needed for a decomposed certificate and for the report's
    // `decomposition.components` (written for every fleet, split or not).
    let decomposed = read
        .certificate
        .as_ref()
        .is_some_and(|c| c.blocks.iter().any(|b| b.part != BlockKind::Full));
    let listed = read
        .report
        .as_ref()
        .and_then(|r| r.decomposition.as_ref())
        .is_some_and(|d| !d.components.is_empty());
    let components = match &loaded.topology.plant {
        Plant::Fleet(fleet) if decomposed || listed => Some(
            components::components(fleet)
                .map_err(|e| format!("splitting {topology} into components failed: {e}"))?,
        ),
        _ => None,
    };
    Ok(Input {
        path: topology.to_string(),
        loaded,
        components,
        full_block: read.block_field(0),
        note,
    })
}

/// A version 1 report did not record `--allow-inconsistent-spacing`. When its input fails to
/// load without the flag but loads with it, the only failure was the spacing check (the flag
/// relaxes nothing else), and spacings do not enter E and F (the certificate is about the
/// closed loop's error dynamics, docs/math.md section 1): the system is rebuilt with the flag.
fn retry_with_inconsistent_spacing(read: &Read, request: &LoadRequest) -> Option<Loaded> {
    if !read.v1 || request.allow_inconsistent_spacing {
        return None;
    }
    load(&LoadRequest {
        allow_inconsistent_spacing: true,
        ..request.clone()
    })
    .ok()
}

/// Ties every block of `cert` (stored systems `systems`) to the rebuilt input, then the
/// report's `decomposition.components` to the rebuilt components. On success, what was tied,
/// in words.
pub(super) fn bind(
    input: &Input,
    cert: &Certificate,
    systems: &[DelaySystem],
    section: Option<&DecompositionInfo>,
    formulation: crate::model::Formulation,
    names: &Names,
) -> Result<String, String> {
    let topology = input.path.as_str();
    let detail = if let Some(k) = cert.blocks.iter().position(|b| b.part == BlockKind::Full) {
        if cert.blocks.len() != 1 {
            return Err(format!(
                "certificate.blocks[{k}] is the whole system, but the certificate has {} blocks: a full block \
                 must be the only one",
                cert.blocks.len()
            ));
        }
        let at = &input.full_block;
        let Some(stored) = systems.first() else {
            return Err(format!("{at} could not be read"));
        };
        let rebuilt = &input.loaded.system;
        let whole = format!("the system rebuilt from {topology}");
        for (name, a, b) in [("E", &stored.e, &rebuilt.e), ("F", &stored.f, &rebuilt.f)] {
            equal(&format!("{at}.{name}"), a, b, &whole)?;
        }
        "E and F rebuilt from it equal the certificate's".to_string()
    } else {
        match (&input.loaded.topology.plant, &input.components) {
            (Plant::Fleet(fleet), Some(comps)) => {
                split::bind_fleet(fleet, comps, cert, systems, formulation, names, topology)?
            }
            (Plant::General(_), _) => {
                split::bind_states(&input.loaded.system, cert, systems, names, topology)?
            }
            (Plant::Fleet(_), None) => {
                return Err(format!(
                    "{topology}: the fleet's components were not rebuilt"
                ))
            }
        }
    };
    if let Some(d) = section {
        components_listed(input, d)?;
    }
    Ok(match &input.note {
        Some(note) => format!("{detail} ({note})"),
        None => detail,
    })
}

/// `decomposition.components` against the rebuilt components: ships (by name), root, upstream
/// components and common pinning gain, in the same order.
fn components_listed(input: &Input, d: &DecompositionInfo) -> Result<(), String> {
    let topology = input.path.as_str();
    let (fleet, comps) = match (&input.loaded.topology.plant, &input.components) {
        (Plant::Fleet(f), Some(cs)) => (f, cs),
        (Plant::Fleet(_), None) => return Ok(()), // nothing listed (see `rebuild`)
        (Plant::General(_), _) => {
            return if d.components.is_empty() {
                Ok(())
            } else {
                Err(format!(
                    "decomposition.components lists {} components of ships, but {topology} gives a general system",
                    d.components.len()
                ))
            }
        }
    };
    if d.components.len() != comps.len() {
        return Err(format!(
            "decomposition.components has {} entries, but {topology} splits into {} strongly connected components",
            d.components.len(),
            comps.len()
        ));
    }
    for (k, (info, c)) in d.components.iter().zip(comps).enumerate() {
        let at = format!("decomposition.components[{k}]");
        let ships: Vec<&str> = c
            .ships
            .iter()
            .map(|&i| fleet.names.get(i).map_or("", String::as_str))
            .collect();
        let mismatch = |field: &str, stated: String, rebuilt: String| {
            Err(format!(
                "{at}.{field} is {stated}, but component {k} rebuilt from {topology} has {rebuilt}"
            ))
        };
        if info.index != c.index {
            return mismatch("index", info.index.to_string(), c.index.to_string());
        }
        if info.ships.len() != ships.len() || info.ships.iter().zip(&ships).any(|(a, b)| a != b) {
            let list = |v: &[&str]| {
                let shown: Vec<&str> = v.iter().take(6).copied().collect();
                let more = if v.len() > 6 { ", ..." } else { "" };
                format!("[{}{more}] ({} ships)", shown.join(", "), v.len())
            };
            let stated: Vec<&str> = info.ships.iter().map(String::as_str).collect();
            return mismatch("ships", list(&stated), list(&ships));
        }
        if info.root != c.root {
            return mismatch("root", info.root.to_string(), c.root.to_string());
        }
        if info.upstream != c.upstream {
            let show = |v: &[usize]| {
                let s: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                format!("[{}]", s.join(", "))
            };
            return mismatch("upstream", show(&info.upstream), show(&c.upstream));
        }
        if info.pinning != c.pinned_alike {
            let show =
                |p: Option<f64>| p.map_or("null (unequal gains)".to_string(), |b| b.to_string());
            return mismatch("pinning", show(info.pinning), show(c.pinned_alike));
        }
    }
    Ok(())
}

/// Entry-by-entry equality of a stored matrix `field` with the rebuilt one (`rebuilt` says
/// what it is, for the message).
pub(super) fn equal(
    field: &str,
    a: &faer::Mat<f64>,
    b: &faer::Mat<f64>,
    rebuilt: &str,
) -> Result<(), String> {
    if a.nrows() != b.nrows() || a.ncols() != b.ncols() {
        return Err(format!(
            "{field} is {} x {}, but {rebuilt} is {} x {}",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        ));
    }
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            if a[(i, j)] != b[(i, j)] {
                return Err(format!(
                    "{field}[{i}][{j}] = {} but {rebuilt} has {}: the certificate is not about this fleet",
                    a[(i, j)],
                    b[(i, j)]
                ));
            }
        }
    }
    Ok(())
}

fn short(sha: &str) -> String {
    match sha.get(..16) {
        Some(head) if sha.len() > 16 => format!("{head}..."),
        _ => format!("\"{sha}\""),
    }
}

/// sha256 of bytes, lowercase hex (as `input.sha256`).
fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
