//! The exact margin over the blocks of a split ([`crate::structure`]): the characteristic
//! function is the product over blocks, so the delay-free decision is every block's
//! ([`super::stability`]), the crossings are the union of the blocks' crossings (each with its
//! own direction and multiplicity, times the block's multiplicity), the stability intervals
//! follow from the merged list, and the margin is the minimum over blocks.
//!
//! Mode blocks use the closed form of [`super::mode`]; full blocks (a component with unequal
//! pinning, a block of a general system) the Kronecker method of [`super::kronecker`] on their
//! own `(E_k, F_k)`, after scaling time by a power of two so that `|E_k| + |F_k|` is about 1
//! (exact; the delays come back multiplied by the same power of two). The finite margin is then
//! confirmed on the block that sets it by the rightmost roots of a spectral discretisation
//! ([`super::roots`]) just below and just above it, in time units of the margin itself.

use num_complex::Complex64 as C64;

use super::crossing::{merge_frequencies, CrossingFrequency, DelayMargin, Direction};
use super::intervals;
use super::kronecker;
use super::linalg::{eig_real, fro, to_complex};
use super::margin::{Confirmation, ConfirmedBy, MarginSettings};
use super::mode::{pow2_near, ConsensusMode};
use super::roots;
use super::stability::{self, BlockStability, DelayFreeStability};
use super::SpectralError;
use crate::model::DelaySystem;
use crate::structure::{Factor, FactorKind, Structure};

/// What the blocks say together.
#[derive(Clone, Debug)]
pub(crate) struct Combined {
    pub delay_free: DelayFreeStability,
    pub spectral_abscissa: f64,
    pub zero_root: bool,
    pub delay_margin: DelayMargin,
    pub crossing_frequency: Option<f64>,
    pub listing: intervals::Listing,
    pub frequencies: Vec<CrossingFrequency>,
    pub confirmation: Option<Confirmation>,
    /// The block that sets a finite margin.
    pub limiting: Option<usize>,
    /// Each block's own exact margin (its first crossing from a stable `tau = 0`), in the
    /// order of the split's blocks.
    pub block_margins: Vec<DelayMargin>,
    pub notes: Vec<String>,
}

/// One block's roots at `tau = 0` and crossing frequencies (multiplicities include the
/// block's).
fn block_spectrum(
    block: &Factor,
    decision: &BlockStability,
    eta1: f64,
    eta2: f64,
    settings: &MarginSettings,
    describe: &dyn Fn(&Factor) -> String,
) -> Result<(Vec<C64>, Vec<CrossingFrequency>), SpectralError> {
    let m = block.multiplicity;
    let (roots0, mut freqs) = match block.kind {
        FactorKind::Velocity { b } => (vec![C64::new(-eta2 * b, 0.0)], Vec::new()),
        FactorKind::Mode { mu, b, .. } => {
            let mode = ConsensusMode::new(mu, b, eta1, eta2);
            let mut r = mode.roots_at_zero().to_vec();
            let mut f = if block.translation_root || decision.zero_root {
                Vec::new()
            } else {
                mode.crossing_frequencies()?
            };
            if mu.im != 0.0 {
                r.extend(mode.conj().roots_at_zero());
                if !(block.translation_root || decision.zero_root) {
                    f.extend(mode.conj().crossing_frequencies()?);
                }
            }
            (r, f)
        }
        FactorKind::Component { .. } | FactorKind::States { .. } => {
            let n = block.dim();
            let sys = &block.system;
            let no_crossings = block.translation_root || decision.zero_root;
            if no_crossings && n > super::summary::EIGENVALUE_MAX_DIM {
                // A root at every delay: nothing to find, and too large to list its roots.
                (Vec::new(), Vec::new())
            } else if !no_crossings && n > settings.max_kronecker_dim {
                return Err(SpectralError::BlockTooLarge {
                    block: describe(block),
                    states: n,
                    limit: settings.max_kronecker_dim,
                    fleet: !block.ships.is_empty(),
                });
            } else {
                let roots0 = eig_real(&(&sys.e + &sys.f), "E + F of a block")?;
                let freqs = if no_crossings {
                    Vec::new()
                } else {
                    kronecker_scaled(sys)?
                };
                (roots0, freqs)
            }
        }
    };
    for f in &mut freqs {
        f.multiplicity *= m;
    }
    Ok((roots0, freqs))
}

/// Diagonal powers of two `d` balancing `|E| + |F|` (Parlett & Reinsch, Numer. Math. 13, 1969,
/// radix 2): the similarity `D^-1 (E, F) D` makes each state's row and column norms comparable
/// and is exact in floating point. A realization whose states have very different scales (a
/// fleet block `[[0, I], [0, -eta2 (L + B)]]` with large gains) is otherwise badly conditioned
/// for the Kronecker eigenproblem, which then misses crossings.
fn balancing(e: &faer::Mat<f64>, f: &faer::Mat<f64>) -> Vec<f64> {
    let n = e.nrows();
    let m = faer::Mat::from_fn(n, n, |i, j| e[(i, j)].abs() + f[(i, j)].abs());
    let mut d = vec![1.0f64; n];
    for _ in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += m[(j, i)] * d[i] / d[j];
                    r += m[(i, j)] * d[j] / d[i];
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            // EISPACK balanc with radix 2: the power of two f minimising c f + r / f.
            let s = c + r;
            let (mut cc, mut fct) = (c, 1.0f64);
            while cc < r / 2.0 && fct < 1e150 {
                fct *= 2.0;
                cc *= 4.0;
            }
            while cc >= r * 2.0 && fct > 1e-150 {
                fct /= 2.0;
                cc /= 4.0;
            }
            if (cc + r) / fct < 0.95 * s {
                d[i] *= fct;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// The Kronecker method on `(D^-1 E D / a, D^-1 F D / a)`, `D` the balancing of [`balancing`]
/// and `a` a power of two near `|E| + |F|` (both exact), with the frequencies mapped back
/// (`omega = a omega'`; phases are unchanged).
fn kronecker_scaled(sys: &DelaySystem) -> Result<Vec<CrossingFrequency>, SpectralError> {
    let d = balancing(&sys.e, &sys.f);
    let n = sys.dim();
    let e = faer::Mat::from_fn(n, n, |i, j| sys.e[(i, j)] * d[j] / d[i]);
    let f = faer::Mat::from_fn(n, n, |i, j| sys.f[(i, j)] * d[j] / d[i]);
    let a = pow2_near(fro(&e) + fro(&f));
    let e = &e * (1.0 / a);
    let f = &f * (1.0 / a);
    let mut freqs = kronecker::crossing_frequencies(&e, &f)?;
    for x in &mut freqs {
        x.omega *= a;
    }
    Ok(freqs)
}

/// Confirms a finite margin `tau` at frequency `omega` on the block `sys`: the rightmost root
/// must be stable at `tau (1 - offset)` and unstable at `tau (1 + offset)`. Time is scaled by
/// the power of two `s` nearest to `tau` (exact), so the discretisation works at delay about 1.
///
/// A block that is stiff at that delay (`|tau E| + |tau F|` above 1e8, e.g. a slow mode
/// `s^2 + 3e6 s + 2` or a gain of 1e-300) defeats the discretisation, whose eigenvalues are only
/// accurate to `eps |tau E|`. If the discretisation then disagrees, the crossing root itself is
/// followed instead: Newton's method on `det(s I - E - F e^{-s tau})` from `j omega` at `tau`,
/// continued in ten steps to each end. That confirms the crossing and its direction, not that no
/// other root is in the right half-plane (the note says which confirmation was made).
fn confirm_block(
    sys: &DelaySystem,
    tau: f64,
    omega: f64,
    offset: f64,
    notes: &mut Vec<String>,
) -> Result<Option<Confirmation>, SpectralError> {
    let s = pow2_near(tau);
    let e = to_complex(&(&sys.e * s));
    let f = to_complex(&(&sys.f * s));
    let finite = |m: &faer::Mat<C64>| {
        (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].re.is_finite()))
    };
    if !(finite(&e) && finite(&f)) {
        return Ok(None);
    }
    let t = tau / s;
    let w = Some(omega * s);
    let rb = roots::rightmost_roots_resolving(&e, &f, t * (1.0 - offset), 1, w)?;
    let ra = roots::rightmost_roots_resolving(&e, &f, t * (1.0 + offset), 1, w)?;
    let disagree = match (rb.first(), ra.first()) {
        (Some(b), Some(a)) => {
            let (below, above) = (b.re / s, a.re / s);
            if below < 0.0 && above > 0.0 {
                return Ok(Some(Confirmation {
                    abscissa_below: below,
                    abscissa_above: above,
                    by: ConfirmedBy::RightmostRoots,
                }));
            }
            format!(
                "the rightmost characteristic root has real part {below:.3e} just below the margin {tau:.10e} s and {above:.3e} just above it (expected negative, then positive)"
            )
        }
        _ => format!("no rightmost root could be computed near the margin {tau:.10e} s"),
    };
    let stiffness = (crate::structure::eigen::norm_bound(&(&sys.e * s))
        + crate::structure::eigen::norm_bound(&(&sys.f * s)))
        * t;
    if stiffness <= 1e8 {
        return Err(SpectralError::Inconsistent(disagree));
    }
    let follow = |end: f64| -> Result<Option<C64>, SpectralError> {
        let Some(mut r) = roots::newton(&e, &f, t, C64::new(0.0, omega * s))? else {
            return Ok(None);
        };
        for k in 1..=10 {
            let tk = t * (1.0 + end * offset * k as f64 / 10.0);
            match roots::newton(&e, &f, tk, r)? {
                Some(x) => r = x,
                None => return Ok(None),
            }
        }
        Ok(Some(r))
    };
    match (follow(-1.0)?, follow(1.0)?) {
        (Some(b), Some(a)) if b.re < 0.0 && a.re > 0.0 => {
            notes.push(format!(
                "the block that sets the margin is stiff at that delay (|tau E| + |tau F| = {stiffness:.1e}), beyond the spectral discretisation; the margin is confirmed by following the crossing root itself (Newton continuation), which checks the crossing and its direction"
            ));
            Ok(Some(Confirmation {
                abscissa_below: b.re / s,
                abscissa_above: a.re / s,
                by: ConfirmedBy::CrossingRoot,
            }))
        }
        _ => Err(SpectralError::Inconsistent(disagree)),
    }
}

/// The exact analysis of the split `st` of a system with gains `eta1`, `eta2` (a fleet's;
/// ignored for a general system), ship `names` for messages.
pub(crate) fn analyse(
    st: &Structure,
    eta1: f64,
    eta2: f64,
    names: &[String],
    settings: &MarginSettings,
) -> Result<Combined, SpectralError> {
    let decisions: Vec<BlockStability> = st
        .factors
        .iter()
        .map(|b| stability::block_stability(b, eta1, eta2))
        .collect();
    let delay_free = stability::delay_free_stability(st, &decisions, names);
    if let DelayFreeStability::Inconclusive { reason } = &delay_free {
        return Err(SpectralError::DelayFreeInconclusive(reason.clone()));
    }
    let describe = |b: &Factor| stability::describe_block(st, b, names);
    let mut notes = Vec::new();
    let mut abscissa = f64::NEG_INFINITY;
    let mut rhp0: usize = 0;
    let mut tagged: Vec<(CrossingFrequency, usize)> = Vec::new();
    for (b, d) in st.factors.iter().zip(&decisions) {
        let (roots0, freqs) = block_spectrum(b, d, eta1, eta2, settings, &describe)?;
        abscissa = roots0.iter().map(|z| z.re).fold(abscissa, f64::max);
        let count = match d.rhp {
            Some(c) => c,
            None => roots0.iter().filter(|z| z.re > 0.0).count(),
        };
        rhp0 += count * b.multiplicity;
        tagged.extend(freqs.into_iter().map(|f| (f, b.index)));
    }
    let zero_root = decisions.iter().any(|d| d.zero_root);
    let stable = delay_free.is_stable();
    let rhp0 = if zero_root {
        notes.push(
            "s = 0 is a characteristic root at every delay (E + F is singular): the state can drift along a null direction of E + F, so no delay is asymptotically stable. For a fleet in the paper's literal coordinates (eq. 54) this is the common translation of all ships (L 1 = 0); use the reduced formulation.".to_string(),
        );
        None
    } else if !stable && rhp0 == 0 {
        notes.push(
            "a characteristic root lies on the imaginary axis at tau = 0, so the stability intervals of the delay are not determined".to_string(),
        );
        None
    } else {
        Some(if stable { 0 } else { rhp0 })
    };
    let frequencies = merge_frequencies(tagged.iter().map(|(f, _)| *f).collect());
    let listing = intervals::list(&frequencies, rhp0, settings.max_delay)?;
    if listing.horizon < settings.max_delay {
        notes.push(format!(
            "more than {} crossings below {} s: crossings and stability intervals are listed up to {:.6e} s only; lower --max-delay to see the end of the list",
            intervals::MAX_CROSSINGS,
            settings.max_delay,
            listing.horizon
        ));
    }
    let mut delay_margin = DelayMargin::Unstable;
    let mut crossing_frequency = None;
    let mut limiting = None;
    let mut confirmation = None;
    if stable {
        match tagged
            .iter()
            .min_by(|a, b| a.0.first_delay().total_cmp(&b.0.first_delay()))
        {
            None => delay_margin = DelayMargin::Infinite,
            Some((f, k)) => {
                if f.direction != Direction::Destabilising {
                    return Err(SpectralError::Inconsistent(format!(
                        "the first crossing (tau = {:.10e} s, omega = {:.10e} rad/s) of a system stable at tau = 0 is classified as stabilising",
                        f.first_delay(),
                        f.omega
                    )));
                }
                let tau = f.first_delay();
                delay_margin = DelayMargin::Finite(tau);
                crossing_frequency = Some(f.omega);
                limiting = Some(*k);
                if settings.confirm {
                    confirmation = confirm_block(
                        &st.factors[*k].system,
                        tau,
                        f.omega,
                        settings.confirm_offset,
                        &mut notes,
                    )?;
                    if confirmation.is_none() {
                        notes.push(format!(
                            "the margin {tau:.6e} s was not confirmed by the rightmost roots: the block scaled to it exceeds double precision"
                        ));
                    }
                }
            }
        }
    } else if !zero_root {
        notes.push(format!(
            "E + F is not Hurwitz ({}): the loop is unstable without delay, so there is no delay margin",
            delay_free.detail()
        ));
    }
    let mut frequencies = frequencies;
    frequencies.sort_by(|a, b| a.first_delay().total_cmp(&b.first_delay()));
    // Each block's own margin: its characteristic function is a factor of the system's, so its
    // first crossing from a stable tau = 0 is its margin (not stable at tau = 0: none).
    let mut block_margins: Vec<DelayMargin> = decisions
        .iter()
        .map(|d| {
            if d.verdict == stability::Verdict::Stable && !d.zero_root {
                DelayMargin::Infinite
            } else {
                DelayMargin::Unstable
            }
        })
        .collect();
    for (f, k) in &tagged {
        let t = f.first_delay();
        if let Some(m) = block_margins.get_mut(*k) {
            *m = match *m {
                DelayMargin::Infinite => DelayMargin::Finite(t),
                DelayMargin::Finite(u) => DelayMargin::Finite(u.min(t)),
                DelayMargin::Unstable => DelayMargin::Unstable,
            };
        }
    }
    Ok(Combined {
        delay_free,
        // + 0.0 turns the -0 of an exact zero root into 0.
        spectral_abscissa: abscissa + 0.0,
        zero_root,
        delay_margin,
        crossing_frequency,
        listing,
        frequencies,
        confirmation,
        limiting,
        block_margins,
        notes,
    })
}
