//! The exact delay margin of what a topology file describes, and the one place that decides how
//! it is computed ([`exact_margin`]).
//!
//! A fleet is first split exactly into blocks ([`crate::structure`]: strongly connected
//! components, and within a component pinned alike one mode per eigenvalue of `L_CC`); a
//! general system `{E, F}` into the strongly connected components of its state graph. The
//! characteristic function is the product over blocks, so the margin is the minimum over blocks
//! and the crossings are their union (the private `blockwise` module). Mode blocks have closed-form
//! crossings (the modal method); full blocks use the Kronecker method of Chen, Gu & Nett (1995),
//! which refuses blocks above [`MarginSettings::max_kronecker_dim`] states with a message
//! naming the block. The analysis records the method and a one-line reason.
//!
//! [`delay_margin`] is the general method on a whole system without any split (kept as the
//! independent second method of the tests and for library users).

use serde::Serialize;

use super::blockwise::{self, Combined};
use super::crossing::{Crossing, CrossingFrequency, DelayMargin};
use super::stability::DelayFreeStability;
use super::SpectralError;
use crate::model::{DelaySystem, Fleet, Formulation, Plant};
use crate::structure::{Factor, FactorKind, Structure};

/// Settings of the delay-margin computation.
#[derive(Clone, Debug)]
pub struct MarginSettings {
    /// Horizon (s) up to which crossings and stability intervals are listed. Default 20 s.
    /// The delay margin itself is exact whatever the horizon.
    pub max_delay: f64,
    /// Confirm the margin by the rightmost roots just below and just above it. Default true.
    pub confirm: bool,
    /// Relative offset of the confirmation delays `tau* (1 -+ confirm_offset)`. Default 1e-3.
    pub confirm_offset: f64,
    /// Largest block (states) the general (Kronecker) method accepts; its cost grows like
    /// `N^6` (an eigenproblem of size `2 N^2`). Default 40.
    pub max_kronecker_dim: usize,
}

impl Default for MarginSettings {
    fn default() -> Self {
        MarginSettings {
            max_delay: 20.0,
            confirm: true,
            confirm_offset: 1e-3,
            max_kronecker_dim: 40,
        }
    }
}

/// How the crossing frequencies were found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MarginMethod {
    /// Every block is a mode (or the velocity block): closed-form crossings (docs/math.md
    /// sections 5 and 7).
    Modal,
    /// Every block with crossings is a full block: the Kronecker-sum / unit-circle method of
    /// Chen, Gu & Nett (1995).
    Kronecker,
    /// Mode blocks by the closed form and full components by the Kronecker method.
    Mixed,
}

impl MarginMethod {
    /// `"modal"`, `"kronecker"` or `"mixed"`, as in the JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            MarginMethod::Modal => "modal",
            MarginMethod::Kronecker => "kronecker",
            MarginMethod::Mixed => "mixed",
        }
    }
}

/// How a finite margin was confirmed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConfirmedBy {
    /// The rightmost roots of a spectral discretisation of the block that sets the margin
    /// (Breda, Maset & Vermiglio 2005), Newton-polished: nothing else is unstable below.
    RightmostRoots,
    /// The crossing root itself followed by Newton continuation (stiff blocks, where the
    /// discretisation cannot resolve the roots near the axis): the crossing and its direction.
    CrossingRoot,
}

/// The independent confirmation of a finite margin: the real part of the root(s) just below and
/// just above it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Confirmation {
    /// Largest real part of the roots followed at `tau* (1 - offset)`: negative.
    pub abscissa_below: f64,
    /// The same at `tau* (1 + offset)`: positive.
    pub abscissa_above: f64,
    /// Which roots were followed.
    pub by: ConfirmedBy,
}

/// Everything the exact analysis says about `w' = E w + F w(t - tau)`; serialized as the
/// docs/formats.md `margin` object (`delay_margin`: a number, `"inf"` or null).
#[derive(Clone, Debug, Serialize)]
pub struct MarginAnalysis {
    /// First destabilising crossing from a stable `tau = 0`.
    pub delay_margin: DelayMargin,
    /// Frequency of the crossing that ends stability.
    pub crossing_frequency: Option<f64>,
    /// `E + F` Hurwitz (decided; see `delay_free_stability`).
    pub delay_free_stable: bool,
    /// The decision at `tau = 0` with how it was made.
    pub delay_free_stability: DelayFreeStability,
    /// Largest real part of the eigenvalues of `E + F` (floating point, for information).
    pub spectral_abscissa: f64,
    /// `s = 0` is a characteristic root at every delay (`E + F` singular), e.g. the paper's
    /// literal formulation (docs/math.md section 2).
    pub zero_root: bool,
    /// Every crossing up to `max_delay`, sorted by delay.
    pub crossings: Vec<Crossing>,
    /// Maximal intervals of the delay (within `[0, max_delay]`) on which the system is stable;
    /// open at crossings, the last one cut at the horizon.
    pub stability_intervals: Vec<(f64, f64)>,
    /// The horizon used (shorter than requested when it held more than 100,000 crossings).
    pub max_delay: f64,
    /// How the crossings were found.
    pub method: MarginMethod,
    /// One line saying why that method was chosen.
    pub method_reason: String,
    /// The block that sets a finite margin (`mode mu = 1 of component 2 (ship usv3)`).
    pub limiting_block: Option<String>,
    /// Number of blocks the system was split into.
    pub blocks: usize,
    /// Position of the block that sets a finite margin in the split's blocks
    /// ([`crate::structure::Structure::blocks`]).
    #[serde(skip)]
    pub limiting_index: Option<usize>,
    /// Every block's own exact margin, in the order of the split's blocks: the margin is their
    /// minimum. A decomposed certificate takes each block's bracket from here.
    #[serde(skip)]
    pub block_margins: Vec<DelayMargin>,
    /// State dimension of the system analysed (the sum of the blocks').
    #[serde(skip)]
    pub states: usize,
    /// The rightmost roots just below and just above a finite margin, if confirmed.
    pub confirmation: Option<Confirmation>,
    /// The distinct crossing frequencies found.
    #[serde(skip)]
    pub frequencies: Vec<CrossingFrequency>,
    /// Plain-language remarks for the user (why it is unstable, what was assumed).
    pub notes: Vec<String>,
}

fn validate(sys: &DelaySystem, settings: &MarginSettings) -> Result<(), SpectralError> {
    let n = sys.e.nrows();
    if sys.e.ncols() != n || sys.f.nrows() != n || sys.f.ncols() != n {
        return Err(SpectralError::InvalidArgument(format!(
            "E is {}x{} and F is {}x{}; both must be square and of the same size",
            sys.e.nrows(),
            sys.e.ncols(),
            sys.f.nrows(),
            sys.f.ncols()
        )));
    }
    if n == 0 {
        return Err(SpectralError::InvalidArgument(
            "the system has no state (E and F are 0x0)".into(),
        ));
    }
    check_max_delay(settings)?;
    Ok(())
}

fn finish(
    st: &Structure,
    c: Combined,
    names: &[String],
    (method, method_reason): (MarginMethod, String),
) -> MarginAnalysis {
    let limiting_block = c
        .limiting
        .map(|k| super::stability::describe_block(st, &st.factors[k], names));
    MarginAnalysis {
        delay_margin: c.delay_margin,
        crossing_frequency: c.crossing_frequency,
        delay_free_stable: c.delay_free.is_stable(),
        delay_free_stability: c.delay_free,
        spectral_abscissa: c.spectral_abscissa,
        zero_root: c.zero_root,
        crossings: c.listing.crossings,
        stability_intervals: c.listing.intervals,
        max_delay: c.listing.horizon,
        method,
        method_reason,
        limiting_block,
        blocks: st.factors.len(),
        limiting_index: c.limiting,
        block_margins: c.block_margins,
        states: st.states(),
        confirmation: c.confirmation,
        frequencies: c.frequencies,
        notes: c.notes,
    }
}

/// `ship` / `ships`.
fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

/// Which method the split calls for, and why (one line).
fn method_for_fleet(st: &Structure) -> (MarginMethod, String) {
    let comps = st.components.len();
    let unequal: Vec<&Factor> = st
        .factors
        .iter()
        .filter(|b| matches!(b.kind, FactorKind::Component { .. }))
        .collect();
    let modes = st.mode_count();
    let mode_blocks = st
        .factors
        .iter()
        .filter(|b| matches!(b.kind, FactorKind::Mode { .. }))
        .count();
    if unequal.is_empty() {
        let reason = if comps == 1 {
            let b = st.components[0].pinned_alike.unwrap_or(0.0);
            format!(
                "uniform pinning (b = {b}): modal factorisation over the Laplacian's eigenvalues ({})",
                plural(modes, "mode")
            )
        } else {
            format!(
                "{}, each pinned alike: {} by the modal closed form",
                plural(comps, "component"),
                plural(mode_blocks, "mode block")
            )
        };
        return (MarginMethod::Modal, reason);
    }
    let states: Vec<String> = unequal.iter().map(|b| b.dim().to_string()).collect();
    let full = format!(
        "{} with unequal pinning by the Kronecker method on its own states ({})",
        plural(unequal.len(), "component"),
        states.join(", ")
    );
    if mode_blocks == 0 {
        (
            MarginMethod::Kronecker,
            format!("{}: {full}", plural(comps, "component")),
        )
    } else {
        (
            MarginMethod::Mixed,
            format!(
                "{}, {} with unequal pinning: {} by the modal closed form, {full}",
                plural(comps, "component"),
                unequal.len(),
                plural(mode_blocks, "mode block")
            ),
        )
    }
}

fn method_for_system(st: &Structure) -> (MarginMethod, String) {
    let sizes: Vec<String> = st.factors.iter().map(|b| b.dim().to_string()).collect();
    let reason = if st.factors.len() == 1 {
        format!(
            "a general system {{E, F}} of {} states, strongly connected: the Kronecker method",
            st.factors[0].dim()
        )
    } else {
        format!(
            "a general system {{E, F}}: an exact permutation splits it into {} strongly connected blocks ({} states), each by the Kronecker method",
            st.factors.len(),
            sizes.join(", ")
        )
    };
    (MarginMethod::Kronecker, reason)
}

/// The exact delay margin of a topology's plant, `sys` being its closed loop in the chosen
/// formulation (for a fleet: `closed_loop(fleet, formulation)`; for a general file: its own E
/// and F). This is the one function that chooses the method; see the module documentation.
pub fn exact_margin(
    plant: &Plant,
    sys: &DelaySystem,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    match plant {
        Plant::Fleet(fleet) => fleet_delay_margin(fleet, sys, settings),
        Plant::General(_) => {
            validate(sys, settings)?;
            let st = Structure::of_system(sys);
            exact_margin_of_split(plant, &st, settings)
        }
    }
}

/// [`exact_margin`] on a split already built for `plant` (`Structure::of_fleet` of the fleet in
/// the closed loop's formulation, or `Structure::of_system` of a general system): the same
/// method choice without computing the components' eigenvalues again. `certify` builds the
/// split once and uses it for the summary, the margin and the decomposition of its certificate.
pub fn exact_margin_of_split(
    plant: &Plant,
    st: &Structure,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    check_max_delay(settings)?;
    if st.states() == 0 {
        return Err(SpectralError::InvalidArgument(
            "the system has no state (E and F are 0x0)".into(),
        ));
    }
    match plant {
        Plant::Fleet(fleet) => {
            let c = blockwise::analyse(st, fleet.eta1, fleet.eta2, &fleet.names, settings)?;
            let why = method_for_fleet(st);
            Ok(finish(st, c, &fleet.names, why))
        }
        Plant::General(_) => {
            let c = blockwise::analyse(st, 1.0, 1.0, &[], settings)?;
            let why = method_for_system(st);
            Ok(finish(st, c, &[], why))
        }
    }
}

/// Exact delay margin of a fleet's closed loop `sys` (`closed_loop(fleet, formulation)` with
/// formulation reduced or paper), by the split of [`crate::structure`].
pub fn fleet_delay_margin(
    fleet: &Fleet,
    sys: &DelaySystem,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    validate(sys, settings)?;
    let a = fleet_margin(fleet, sys.formulation, settings)?;
    if a.states != sys.dim() {
        return Err(SpectralError::InvalidArgument(format!(
            "the system has {} states but the closed loop of this {}-ship fleet in {} coordinates has {}; pass the fleet's own closed loop",
            sys.dim(),
            fleet.len(),
            sys.formulation.as_str(),
            a.states
        )));
    }
    Ok(a)
}

/// The settings' largest delay must be a positive number of seconds.
fn check_max_delay(settings: &MarginSettings) -> Result<(), SpectralError> {
    if settings.max_delay.is_finite() && settings.max_delay > 0.0 {
        Ok(())
    } else {
        Err(SpectralError::InvalidArgument(format!(
            "max delay {} must be a positive number of seconds",
            settings.max_delay
        )))
    }
}

/// Exact delay margin of a fleet's closed loop in `formulation` (`Paper`, or else `Reduced`),
/// without forming its dense `E` and `F`: the blocks are all that is needed.
pub fn fleet_margin(
    fleet: &Fleet,
    formulation: Formulation,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    check_max_delay(settings)?;
    let formulation = match formulation {
        Formulation::Paper => Formulation::Paper,
        _ => Formulation::Reduced,
    };
    let st = Structure::of_fleet(fleet, formulation)?;
    let c = blockwise::analyse(&st, fleet.eta1, fleet.eta2, &fleet.names, settings)?;
    let why = method_for_fleet(&st);
    Ok(finish(&st, c, &fleet.names, why))
}

/// Exact delay margin of `w' = E w + F w(t - tau)` by the general Kronecker method on the whole
/// system, without any split.
pub fn delay_margin(
    sys: &DelaySystem,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    validate(sys, settings)?;
    let n = sys.dim();
    let st = Structure {
        formulation: Formulation::General,
        ships: 0,
        components: Vec::new(),
        factors: vec![Factor {
            index: 0,
            component: 0,
            ships: std::sync::Arc::from(Vec::new()),
            kind: FactorKind::States {
                states: (0..n).collect(),
            },
            multiplicity: 1,
            system: sys.clone(),
            sink: true,
            translation_root: false,
        }],
    };
    let c = blockwise::analyse(&st, 1.0, 1.0, &[], settings)?;
    let why = (
        MarginMethod::Kronecker,
        format!("the general Kronecker method on the whole system ({n} states)"),
    );
    Ok(finish(&st, c, &[], why))
}
