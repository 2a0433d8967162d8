//! The claims a report makes about its certificate, checked without the input: the certified
//! delay is the smallest block delay (Lemma 2 of docs/math.md section 4a: the whole system is
//! certified only up to its weakest block), the certificate covers the delay class claimed, the
//! requirement outcome and the verdict follow, and the `decomposition` section agrees with the
//! certificate it describes (its block count, its binding block, its mode, the blocks' components
//! and pinning gains). What is a measurement or a description, not a claim, is listed in
//! [`super::INFORMATIONAL`].

use super::read::Read;
use crate::report::{BlockKind, Certificate, DecompositionInfo, Verdict};
use crate::structure::DecomposeMode;

/// The claims a report makes about its certificate; the first that does not follow, in words.
pub(super) fn claims(
    read: &Read,
    cert: &Certificate,
    smallest: f64,
    coverage: crate::criteria::Coverage,
    citation: &str,
    at: Option<f64>,
) -> Option<String> {
    if cert.delay != smallest {
        return Some(format!(
            "certificate.delay = {} but the smallest block delay is {smallest}: the certificate covers only up \
             to its weakest block",
            cert.delay
        ));
    }
    if cert.coverage != coverage {
        return Some(format!(
            "certificate.coverage does not match criterion `{}`: the report claims more (or other) delays than \
             the theorem proves",
            cert.criterion
        ));
    }
    if at.is_none() && read.certified_delay > cert.delay {
        return Some(format!(
            "the report claims certified_delay = {} but its certificate is for delay {}: a certificate only \
             covers delays up to its own",
            read.certified_delay, cert.delay
        ));
    }
    if let Some(k) = cert
        .blocks
        .iter()
        .enumerate()
        .position(|(k, b)| b.block != k)
    {
        return Some(format!(
            "certificate.blocks[{k}].block = {} but it is block {k}: blocks are listed in order",
            cert.blocks[k].block
        ));
    }
    let report = read.report.as_ref()?;
    if read.certified_delay != cert.delay {
        return Some(format!(
            "certified_delay = {} but the certificate is for delay {}: a report states the delay its \
             certificate proves",
            read.certified_delay, cert.delay
        ));
    }
    if report.citation != citation {
        return Some(format!(
            "citation does not match criterion `{}` (expected \"{citation}\")",
            cert.criterion
        ));
    }
    if report.criterion != cert.criterion {
        return Some(format!(
            "criterion = `{}` but the certificate is of `{}`",
            report.criterion, cert.criterion
        ));
    }
    if !coverage.covers(report.delay_class) {
        return Some(format!(
            "delay_class = `{}` but a `{}` certificate proves {}",
            report.delay_class,
            cert.criterion,
            coverage.describe(cert.delay)
        ));
    }
    if !report.system.delay_free_stable {
        return Some(
            "system.delay_free_stable = false, but a valid certificate proves E + F Hurwitz (stable at tau = 0)"
                .into(),
        );
    }
    let certified = report.certified_delay;
    if let Some(req) = &report.requirement {
        let met = certified >= req.delay;
        if req.met != met {
            return Some(format!(
                "requirement.met = {} but the certified delay {certified} s is {} the required {} s",
                req.met,
                if met { "at least" } else { "below" },
                req.delay
            ));
        }
    }
    let met = report.requirement.as_ref().is_none_or(|r| r.met);
    let allowed: &[Verdict] = match (certified > 0.0, met) {
        (true, true) => &[Verdict::Certified],
        (true, false) => &[Verdict::RequirementNotMet, Verdict::Inconclusive],
        (false, _) => &[Verdict::NotCertified, Verdict::Inconclusive],
    };
    if !allowed.contains(&report.verdict) {
        return Some(format!(
            "verdict = `{}` does not follow from the certified delay {certified} s{}; expected {}",
            report.verdict,
            report
                .requirement
                .as_ref()
                .map_or(String::new(), |r| format!(
                    " and the required {} s",
                    r.delay
                )),
            allowed
                .iter()
                .map(|v| v.as_str())
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    split_claims(
        cert,
        report.settings.decompose,
        report.decomposition.as_ref(),
    )
}

/// What `settings.decompose` and the `decomposition` section claim about the blocks: the mode
/// allows the blocks' kinds (`none`: one full block; `components`: no mode or velocity block),
/// the section counts the blocks, names a binding block with the smallest delay, and lists
/// each block's component with the pinning gain its mode and velocity blocks use.
fn split_claims(
    cert: &Certificate,
    mode: DecomposeMode,
    section: Option<&DecompositionInfo>,
) -> Option<String> {
    let n = cert.blocks.len();
    let kind = |k: usize| match cert.blocks[k].part {
        BlockKind::Full => "full",
        BlockKind::Component { .. } => "component",
        BlockKind::Velocity { .. } => "velocity",
        BlockKind::Mode { .. } => "mode",
        BlockKind::States { .. } => "states",
    };
    match mode {
        DecomposeMode::None => {
            if let Some(k) = (0..n).find(|&k| cert.blocks[k].part != BlockKind::Full) {
                return Some(format!(
                    "settings.decompose = none, but certificate.blocks[{k}] is a `{}` block: an undecomposed \
                     certificate is one full block",
                    kind(k)
                ));
            }
        }
        DecomposeMode::Components => {
            if let Some(k) = (0..n).find(|&k| {
                matches!(
                    cert.blocks[k].part,
                    BlockKind::Mode { .. } | BlockKind::Velocity { .. }
                )
            }) {
                return Some(format!(
                    "settings.decompose = components, but certificate.blocks[{k}] is a `{}` block: components \
                     are certified whole",
                    kind(k)
                ));
            }
        }
        DecomposeMode::Auto => {}
    }
    let d = section?;
    if d.mode != mode {
        return Some(format!(
            "decomposition.mode = {} but settings.decompose = {mode}",
            d.mode
        ));
    }
    if d.blocks != n {
        return Some(format!(
            "decomposition.blocks = {} but the certificate has {n} blocks",
            d.blocks
        ));
    }
    if let Some(b) = d.binding {
        match cert.blocks.get(b) {
            None => {
                return Some(format!(
                    "decomposition.binding = {b} but the certificate has {n} blocks (0 to {})",
                    n.saturating_sub(1)
                ))
            }
            Some(block) if block.delay != cert.delay => {
                return Some(format!(
                    "decomposition.binding = {b}, but certificate.blocks[{b}].delay = {} is not the smallest \
                     block delay {}: the binding block sets the certified delay",
                    block.delay, cert.delay
                ))
            }
            Some(_) => {}
        }
    }
    if let Some(k) = d
        .components
        .iter()
        .enumerate()
        .position(|(k, c)| c.index != k)
    {
        return Some(format!(
            "decomposition.components[{k}].index = {} but it is component {k}: components are listed in order",
            d.components[k].index
        ));
    }
    if d.components.is_empty() {
        return None;
    }
    for (k, b) in cert.blocks.iter().enumerate() {
        let (c, pin) = match &b.part {
            BlockKind::Component { component } => (*component, None),
            BlockKind::Velocity { component, b } | BlockKind::Mode { component, b, .. } => {
                (*component, Some(*b))
            }
            BlockKind::Full | BlockKind::States { .. } => continue,
        };
        let Some(info) = d.components.get(c) else {
            return Some(format!(
                "certificate.blocks[{k}].part.component = {c}, but decomposition.components lists {} components",
                d.components.len()
            ));
        };
        if let Some(pin) = pin {
            if info.pinning != Some(pin) {
                return Some(format!(
                    "certificate.blocks[{k}].part.b = {pin}, but decomposition.components[{c}].pinning is {}: a \
                     `{}` block needs the component's ships pinned alike with that gain",
                    info.pinning.map_or("null".to_string(), |p| p.to_string()),
                    kind(k)
                ));
            }
        }
        if matches!(b.part, BlockKind::Velocity { .. }) && !info.root {
            return Some(format!(
                "certificate.blocks[{k}] is a consensus velocity block, but decomposition.components[{c}] is not \
                 the root"
            ));
        }
    }
    None
}
