//! Lyapunov-Krasovskii LMIs written once and read three ways: as an SDP for the solver, in
//! floating point to re-check what the solver returns, and in exact dyadic arithmetic for
//! [`crate::proof`].
//!
//! Every criterion of this crate other than eq. 66 bounds the derivative of a functional by a
//! quadratic form `xi^T Phi xi` in an augmented vector `xi = [w_0; w_1; ...; w_{k-1}]` of
//! blocks of size N (the state, its delayed values, integral averages). `Phi` is a sum of
//! **terms** `c L^T V R` (plus the transpose when the term is symmetrised), where `V` is one of
//! the unknown matrices, `L` and `R` are constant *structure* matrices and `c` is a product of
//! binary64 **factors** (the delay, small integers, a rate bound). A theorem is then a list of
//! unknowns and a list of such matrices that must be definite ([`Theorem`]).
//!
//! **Exactness.** The structure matrices are assembled by [`Layout::row`] from *copies* of
//! binary64 numbers (entries of E and F, the delay h, small integers, 0 and 1) without any
//! arithmetic, so their conversion to dyadic rationals is exact; the factors of a coefficient are
//! multiplied exactly one by one ([`DyadicMatrix::scale`]). No term divides: a theorem whose
//! matrix has a `1 / h` multiplies that whole matrix by h first and records `scale = h` (the
//! proven margin is then `lambda_min / scale`, see [`crate::conditions::Condition`]). So the matrix
//! [`exact_conditions`] hands to [`crate::proof`] is the theorem's matrix, to the last bit, for
//! the binary64 unknowns of the certificate.
//!
//! **Unknowns.** A [`Kind::Symmetric`] unknown is an SDP matrix variable. A [`Kind::General`]
//! unknown (the slack matrix X of the reciprocally convex combination) is not symmetric; the
//! `sdp` crate has symmetric variables only, so X is taken as the off-diagonal block `Z_12` of an
//! auxiliary symmetric variable `Z` of twice its size whose diagonal blocks appear nowhere
//! (`L^T X R = [L; 0]^T Z [0; R]`). The certificate stores X itself.

use faer::{Mat, Side};
use sdp::{BlockMatrix, MatExpr, Problem, ScalarExpr, StrictOutcome, SymVar};

use super::settings::LmiSettings;
use super::{Solution, SolveOutcome};
use crate::conditions::{Condition, ExactSystem, Sense, ShapeError, Unknowns};
use crate::exact::dyadic::Dyadic;
use crate::exact::DyadicMatrix;

/// A coefficient of one block of a structure row: a scalar times the identity, or a matrix.
#[derive(Clone, Copy, Debug)]
pub enum Coef<'a> {
    /// `c I` (c a binary64 copied as is: the delay, a small integer, 1).
    Scalar(f64),
    /// A constant N x N matrix (E or F), copied entry by entry.
    Matrix(&'a Mat<f64>),
}

/// The block layout of an augmented vector: `blocks` blocks of size `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Size of each block (the state dimension N).
    pub n: usize,
    /// Number of blocks of the augmented vector.
    pub blocks: usize,
}

impl Layout {
    /// Side of the augmented vector.
    pub fn dim(&self) -> usize {
        self.n * self.blocks
    }

    /// The `n x (n * blocks)` block row with the given coefficient in each listed block
    /// (blocks not listed are zero). Each block may be listed once; entries are copied, never
    /// computed, so the row is exactly representable (see the module doc).
    pub fn row(&self, parts: &[(usize, Coef)]) -> Mat<f64> {
        let n = self.n;
        let mut out = Mat::zeros(n, self.dim());
        let mut seen = vec![false; self.blocks];
        for (block, coef) in parts {
            assert!(
                *block < self.blocks && !seen[*block],
                "block {block} listed twice or out of range"
            );
            seen[*block] = true;
            let c0 = block * n;
            match coef {
                Coef::Scalar(c) => {
                    for i in 0..n {
                        out[(i, c0 + i)] = *c;
                    }
                }
                Coef::Matrix(m) => {
                    assert_eq!((m.nrows(), m.ncols()), (n, n), "coefficient must be N x N");
                    for i in 0..n {
                        for j in 0..n {
                            out[(i, c0 + j)] = m[(i, j)];
                        }
                    }
                }
            }
        }
        out
    }

    /// The selection row of block `i` (`w_i = e_i xi`).
    pub fn e(&self, i: usize) -> Mat<f64> {
        self.row(&[(i, Coef::Scalar(1.0))])
    }
}

/// Rows stacked on top of each other (all with the same number of columns).
pub fn stack(rows: &[Mat<f64>]) -> Mat<f64> {
    let cols = rows.first().map_or(0, |r| r.ncols());
    let total: usize = rows.iter().map(|r| r.nrows()).sum();
    let mut out = Mat::zeros(total, cols);
    let mut r0 = 0;
    for r in rows {
        assert_eq!(r.ncols(), cols, "stacked rows must have the same width");
        out.as_mut()
            .submatrix_mut(r0, 0, r.nrows(), cols)
            .copy_from(r);
        r0 += r.nrows();
    }
    out
}

/// What kind of matrix an unknown is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Symmetric (P, S, Q, R).
    Symmetric,
    /// Any square matrix (the slack X of the reciprocally convex combination).
    General,
}

/// An unknown matrix of a theorem.
#[derive(Clone, Debug, PartialEq)]
pub struct Unknown {
    /// Its name in the theorem and in the certificate.
    pub name: &'static str,
    /// Its side.
    pub size: usize,
    /// Symmetric or general.
    pub kind: Kind,
}

/// One term `c L^T V R` (and `+ c R^T V^T L` when symmetrised) of a theorem's matrix, with
/// `c` the product of `factors`.
#[derive(Clone, Debug)]
pub struct Term {
    /// Index of the unknown V in [`Theorem::unknowns`].
    pub var: usize,
    /// `L` (size of V x size of the matrix).
    pub left: Mat<f64>,
    /// `R` (size of V x size of the matrix).
    pub right: Mat<f64>,
    /// Binary64 factors whose exact product is the coefficient.
    pub factors: Vec<f64>,
    /// Add the transpose of the term (`He` terms).
    pub symmetrise: bool,
}

impl Term {
    /// `c L^T V L` (symmetric by construction).
    pub fn quad(var: usize, l: &Mat<f64>, factors: &[f64]) -> Term {
        Term {
            var,
            left: l.clone(),
            right: l.clone(),
            factors: factors.to_vec(),
            symmetrise: false,
        }
    }

    /// `c (L^T V R + R^T V^T L)`.
    pub fn he(var: usize, l: &Mat<f64>, r: &Mat<f64>, factors: &[f64]) -> Term {
        Term {
            var,
            left: l.clone(),
            right: r.clone(),
            factors: factors.to_vec(),
            symmetrise: true,
        }
    }

    fn coefficient(&self) -> f64 {
        self.factors.iter().product()
    }
}

/// One matrix inequality of a theorem: `sum of terms = scale * M`, and M must be positive
/// (or negative) definite.
#[derive(Clone, Debug)]
pub struct Lmi {
    /// The theorem's name of the matrix (`Phi(tau = h)`).
    pub name: String,
    /// Whether M must be positive or negative definite.
    pub sense: Sense,
    /// Side of the matrix.
    pub size: usize,
    /// The terms; their sum is `scale * M`.
    pub terms: Vec<Term>,
    /// Positive binary64 by which the terms' sum exceeds the theorem's matrix (h when the
    /// theorem divides by h, else 1).
    pub scale: f64,
    /// Block size for messages.
    pub block: Option<usize>,
}

/// A theorem: its unknowns and the matrices that must be definite.
#[derive(Clone, Debug)]
pub struct Theorem {
    /// The unknowns.
    pub unknowns: Vec<Unknown>,
    /// The matrix inequalities.
    pub lmis: Vec<Lmi>,
}

impl Theorem {
    /// A single-variable condition `V > 0` (for P, S, Q, R).
    pub fn positive(&self, var: usize) -> Lmi {
        let u = &self.unknowns[var];
        let id = Mat::<f64>::identity(u.size, u.size);
        Lmi {
            name: u.name.to_string(),
            sense: Sense::PositiveDefinite,
            size: u.size,
            terms: vec![Term::quad(var, &id, &[1.0])],
            scale: 1.0,
            block: None,
        }
    }
}

/// Which half of the auxiliary variable a structure matrix is moved into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Half {
    /// `[L; 0]`.
    Upper,
    /// `[0; R]`.
    Lower,
}

/// `[L; 0]` or `[0; R]`: a structure matrix moved into one half of a matrix twice the size.
fn embed(m: &Mat<f64>, half: Half) -> Mat<f64> {
    let z = Mat::zeros(m.nrows(), m.ncols());
    match half {
        Half::Upper => stack(&[m.clone(), z]),
        Half::Lower => stack(&[z, m.clone()]),
    }
}

/// The SDP variable behind each unknown.
fn sdp_vars(th: &Theorem, prob: &mut Problem) -> Vec<SymVar> {
    th.unknowns
        .iter()
        .map(|u| match u.kind {
            Kind::Symmetric => prob.sym_var(u.size),
            Kind::General => prob.sym_var(2 * u.size),
        })
        .collect()
}

fn term_expr(th: &Theorem, vars: &[SymVar], t: &Term, scale: f64) -> MatExpr {
    let c = t.coefficient() / scale;
    let (l, r) = match th.unknowns[t.var].kind {
        Kind::Symmetric => (t.left.clone(), t.right.clone()),
        Kind::General => (embed(&t.left, Half::Upper), embed(&t.right, Half::Lower)),
    };
    let e = MatExpr::var(vars[t.var])
        .left_mul(&l.transpose().to_owned())
        .right_mul(&r);
    let e = if t.symmetrise {
        e.clone() + e.transpose()
    } else {
        e
    };
    c * e
}

fn lmi_expr(th: &Theorem, vars: &[SymVar], lmi: &Lmi) -> MatExpr {
    lmi.terms
        .iter()
        .map(|t| term_expr(th, vars, t, lmi.scale))
        .fold(MatExpr::zeros(lmi.size, lmi.size), |acc, e| acc + e)
}

/// The normalisation of the homogeneous margin problem: the sum of the traces of every matrix
/// that must be positive definite (`tr(P + diag(0, S_N) / h) + tr S + tr R + ...`). It is
/// positive on the feasible cone, so it bounds the margin t (`M_i >= t I` gives `tr M_i >= t
/// size_i`); a sum of the unknowns' own traces would not when a positivity condition is relaxed
/// (`P_N` itself may then be indefinite and the margin problem unbounded).
fn normalisation(th: &Theorem, vars: &[SymVar]) -> ScalarExpr {
    let mut weights: Vec<Option<Mat<f64>>> = vec![None; th.unknowns.len()];
    for lmi in th
        .lmis
        .iter()
        .filter(|l| l.sense == Sense::PositiveDefinite)
    {
        for t in &lmi.terms {
            let (l, r) = match th.unknowns[t.var].kind {
                Kind::Symmetric => (t.left.clone(), t.right.clone()),
                Kind::General => (embed(&t.left, Half::Upper), embed(&t.right, Half::Lower)),
            };
            // tr(L^T V R) = tr(V R L^T), tr(R^T V^T L) = tr(V L R^T) for a symmetric V.
            let mut w = &r * l.transpose();
            if t.symmetrise {
                w = &w + &l * r.transpose();
            }
            let w = w * faer::Scale(t.coefficient() / lmi.scale);
            weights[t.var] = Some(match weights[t.var].take() {
                None => w,
                Some(acc) => acc + w,
            });
        }
    }
    weights
        .into_iter()
        .zip(vars)
        .filter_map(|(w, v)| {
            w.map(|w| {
                let sym = (&w + w.transpose()) * faer::Scale(0.5);
                ScalarExpr::weighted_trace(&sym, *v)
            })
        })
        .fold(ScalarExpr::zero(), |acc, e| acc + e)
}

/// Solves the theorem's margin problem: every LMI strict with margin t, the traces of the
/// positive-definite conditions summing to 1 ([`normalisation`]), t maximised; the returned
/// unknowns are re-checked in floating point. `delay` is recorded in the solution; `what` names
/// the criterion in messages (not the delay: the caller reports it with the outcome).
pub fn solve(th: &Theorem, settings: &LmiSettings, delay: f64, what: &str) -> SolveOutcome {
    let mut prob = Problem::new();
    let vars = sdp_vars(th, &mut prob);
    let built = (|| -> Result<(), sdp::SdpError> {
        for lmi in &th.lmis {
            let sense = match lmi.sense {
                Sense::PositiveDefinite => sdp::Sense::PositiveDefinite,
                Sense::NegativeDefinite => sdp::Sense::NegativeDefinite,
            };
            prob.add_lmi(
                &lmi.name,
                BlockMatrix::single(lmi_expr(th, &vars, lmi))?,
                sense,
            )?;
        }
        prob.add_equality(normalisation(th, &vars) - ScalarExpr::constant(1.0))
    })();
    if let Err(e) = built {
        return SolveOutcome::Inconclusive {
            detail: format!("building the SDP of {what} failed: {e}"),
        };
    }
    match sdp::strictly_feasible(&prob, &settings.strict()) {
        Err(e @ sdp::SdpError::TooLarge { .. }) => SolveOutcome::Refused {
            detail: format!("{what}: {e}"),
        },
        Err(e) => SolveOutcome::Inconclusive {
            detail: format!("{what}: {e}"),
        },
        Ok(StrictOutcome::NotStrictlyFeasible { margin, detail }) => SolveOutcome::Infeasible {
            margin: margin.map(|m| m - settings.threshold),
            detail: format!("{what}: {detail}"),
        },
        Ok(StrictOutcome::Inconclusive { detail, .. }) => SolveOutcome::Inconclusive {
            detail: format!("{what}: {detail}"),
        },
        Ok(StrictOutcome::Feasible { margin, solution }) => {
            let mut unknowns = Unknowns::new();
            for (u, v) in th.unknowns.iter().zip(&vars) {
                let value = solution.value(*v);
                let m = match u.kind {
                    Kind::Symmetric => value,
                    Kind::General => value
                        .as_ref()
                        .submatrix(0, u.size, u.size, u.size)
                        .to_owned(),
                };
                unknowns.insert(u.name.to_string(), m);
            }
            match float_check(th, &unknowns) {
                Ok(()) => SolveOutcome::Feasible(Solution {
                    delay,
                    unknowns,
                    margin,
                }),
                Err(why) => SolveOutcome::Inconclusive {
                    detail: format!("{what}: solver claimed margin {margin:.3e} but {why}"),
                },
            }
        }
    }
}

/// The theorem's matrices (`sum of terms / scale`) in floating point for given unknowns.
pub fn float_matrices(th: &Theorem, unknowns: &Unknowns) -> Result<Vec<Mat<f64>>, ShapeError> {
    let values = lookup(th, unknowns, |m| Ok(m.clone()))?;
    Ok(th
        .lmis
        .iter()
        .map(|lmi| {
            let mut sum = Mat::<f64>::zeros(lmi.size, lmi.size);
            for t in &lmi.terms {
                let v = &values[t.var];
                let x = t.left.transpose() * v * &t.right;
                let x = if t.symmetrise { &x + x.transpose() } else { x };
                sum += x * faer::Scale(t.coefficient() / lmi.scale);
            }
            sum
        })
        .collect())
}

/// Floating-point re-check (not a proof): every LMI definite with the right sign.
fn float_check(th: &Theorem, unknowns: &Unknowns) -> Result<(), String> {
    let mats = float_matrices(th, unknowns).map_err(|e| e.to_string())?;
    for (lmi, m) in th.lmis.iter().zip(&mats) {
        let sym = (m + m.transpose()) * faer::Scale(0.5);
        let ev = sym
            .self_adjoint_eigenvalues(Side::Lower)
            .map_err(|e| format!("eigenvalues of {}: {e:?}", lmi.name))?;
        let (lo, hi) = (ev[0], ev[ev.len() - 1]);
        match lmi.sense {
            Sense::PositiveDefinite if lo.is_nan() || lo <= 0.0 => {
                return Err(format!("min eig {} = {lo:.3e} is not > 0", lmi.name))
            }
            Sense::NegativeDefinite if hi.is_nan() || hi >= 0.0 => {
                return Err(format!("max eig {} = {hi:.3e} is not < 0", lmi.name))
            }
            _ => {}
        }
    }
    Ok(())
}

/// The unknowns in theorem order, converted by `convert`; a missing, extra or misshapen
/// unknown is a [`ShapeError`] naming the unknowns the theorem has.
fn lookup<T>(
    th: &Theorem,
    unknowns: &Unknowns,
    convert: impl Fn(&Mat<f64>) -> Result<T, ShapeError>,
) -> Result<Vec<T>, ShapeError> {
    let names: Vec<&str> = th.unknowns.iter().map(|u| u.name).collect();
    let list = names.join(", ");
    if let Some(extra) = unknowns.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(ShapeError {
            field: extra.clone(),
            message: format!("is not an unknown of this criterion ({list}); remove it"),
        });
    }
    th.unknowns
        .iter()
        .map(|u| {
            let m = unknowns.get(u.name).ok_or_else(|| ShapeError {
                field: u.name.into(),
                message: format!("missing; this criterion's certificate has the unknowns {list}"),
            })?;
            if m.nrows() != u.size || m.ncols() != u.size {
                return Err(ShapeError {
                    field: u.name.into(),
                    message: format!(
                        "is {} x {}, expected {} x {}",
                        m.nrows(),
                        m.ncols(),
                        u.size,
                        u.size
                    ),
                });
            }
            convert(m)
        })
        .collect()
}

/// E and F back as binary64 matrices, for building the structure matrices of a theorem from
/// the exact system [`crate::proof`] hands to a criterion. The conversion is checked exactly
/// (converted back, the values must equal the exact ones), so a structure matrix built from the
/// result holds the very numbers the certificate is about.
pub fn binary64_system(sys: &ExactSystem) -> Result<(Mat<f64>, Mat<f64>), ShapeError> {
    let n = sys.n;
    let back = |m: &DyadicMatrix, name: &str| -> Result<Mat<f64>, ShapeError> {
        let f = Mat::from_fn(n, n, |i, j| m.get(i, j).to_f64_approx());
        if dyadic(&f) != *m {
            return Err(ShapeError {
                field: name.into(),
                message: "has an entry that is not a binary64 number".into(),
            });
        }
        Ok(f)
    };
    Ok((back(&sys.e, "E")?, back(&sys.f, "F")?))
}

/// The exact value of a binary64 matrix.
pub fn dyadic(m: &Mat<f64>) -> DyadicMatrix {
    let (r, c) = (m.nrows(), m.ncols());
    let flat: Vec<f64> = (0..r * c).map(|k| m[(k / c, k % c)]).collect();
    DyadicMatrix::from_f64(r, c, &flat)
}

/// The theorem's conditions in exact arithmetic for the binary64 unknowns of a certificate:
/// every unknown's own positivity is part of [`Theorem::lmis`] already, so this is one
/// [`Condition`] per LMI, in order. Unknowns must be finite (the caller has checked).
pub fn exact_conditions(th: &Theorem, unknowns: &Unknowns) -> Result<Vec<Condition>, ShapeError> {
    exact_conditions_mapped(th, unknowns, &|m| dyadic(m))
}

/// The conditions of the theorem `build(E, F)` for an exact system whose entries need not be
/// binary64 numbers: a mode block at a point of its eigenvalue disk (`-eta2 (mu + b)` is a
/// product of binary64 numbers, exact as a dyadic rational but not as a binary64,
/// [`crate::proof::mode_disk`]). A binary64 system goes the direct way ([`exact_conditions`]).
///
/// Otherwise the theorem is built once with every entry of E and F replaced by a distinct
/// **marker** (a binary64 value near 2^900 that no delay, rate or small integer equals), and
/// while the structure matrices are converted to dyadic rationals each marker is replaced by the
/// exact entry it stands for. This is exact because structure rows only *copy* entries of E and
/// F ([`Layout::row`], module doc): a marker that arrived in a structure matrix through
/// arithmetic would no longer equal a marker, and is refused, as is a marker value among the
/// theorem's scalars. The unknowns, factors and scales do not depend on E and F.
pub fn exact_conditions_of(
    sys: &ExactSystem,
    build: &dyn Fn(&Mat<f64>, &Mat<f64>) -> Theorem,
    unknowns: &Unknowns,
) -> Result<Vec<Condition>, ShapeError> {
    if let Ok((e, f)) = binary64_system(sys) {
        return exact_conditions(&build(&e, &f), unknowns);
    }
    let n = sys.n;
    // Marker k (E entries first, then F's): 2^900 (1 + (k + 1) 2^-40), exact and distinct.
    let marker = |k: usize| (2f64).powi(900) * (1.0 + (k as f64 + 1.0) * (2f64).powi(-40));
    let em = Mat::from_fn(n, n, |i, j| marker(i * n + j));
    let fm = Mat::from_fn(n, n, |i, j| marker(n * n + i * n + j));
    let first = marker(0);
    let last = marker(2 * n * n - 1);
    let exact_of = |v: f64| -> Option<Dyadic> {
        if !(first..=last).contains(&v) {
            return None;
        }
        let k = ((v / (2f64).powi(900) - 1.0) * (2f64).powi(40)).round() as usize;
        if k == 0 || marker(k - 1) != v {
            return None;
        }
        let k = k - 1;
        Some(if k < n * n {
            sys.e.get(k / n, k % n)
        } else {
            sys.f.get((k - n * n) / n, k % n)
        })
    };
    let th = build(&em, &fm);
    let bad = std::cell::Cell::new(false);
    let convert = |m: &Mat<f64>| -> DyadicMatrix {
        let (r, c) = (m.nrows(), m.ncols());
        let values: Vec<Dyadic> = (0..r * c)
            .map(|k| {
                let v = m[(k / c, k % c)];
                match exact_of(v) {
                    Some(x) => x,
                    None => {
                        if v.abs() >= (2f64).powi(899) {
                            // Near the markers but not one: arithmetic on a marker.
                            bad.set(true);
                        }
                        Dyadic::from_f64(v)
                    }
                }
            })
            .collect();
        DyadicMatrix::from_dyadics(r, c, &values)
    };
    let out = exact_conditions_mapped(&th, unknowns, &convert)?;
    let scalar_marker = th
        .lmis
        .iter()
        .flat_map(|l| l.terms.iter().flat_map(|t| t.factors.iter()))
        .any(|f| f.abs() >= (2f64).powi(899));
    if bad.get() || scalar_marker {
        return Err(ShapeError {
            field: "E".into(),
            message: "the theorem computes with the entries of E or F instead of copying them; \
                      it cannot be proven for a system whose entries are not binary64 numbers"
                .into(),
        });
    }
    Ok(out)
}

fn exact_conditions_mapped(
    th: &Theorem,
    unknowns: &Unknowns,
    structure: &dyn Fn(&Mat<f64>) -> DyadicMatrix,
) -> Result<Vec<Condition>, ShapeError> {
    let values = lookup(th, unknowns, |m| Ok(dyadic(m)))?;
    let mut out = Vec::with_capacity(th.lmis.len());
    for lmi in &th.lmis {
        let mut sum = DyadicMatrix::zeros(lmi.size, lmi.size);
        for t in &lmi.terms {
            let l = structure(&t.left);
            let r = structure(&t.right);
            let mut x = l.transpose().mul(&values[t.var]).mul(&r);
            if t.symmetrise {
                x = x.add(&x.transpose());
            }
            for &f in &t.factors {
                x = x.scale(f);
            }
            sum = sum.add(&x);
        }
        let matrix = match lmi.sense {
            Sense::PositiveDefinite => sum,
            Sense::NegativeDefinite => sum.neg(),
        };
        out.push(Condition {
            name: lmi.name.clone(),
            sense: lmi.sense,
            matrix,
            scale: lmi.scale,
            block: lmi.block,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// A two-block layout and a Lyapunov-like theorem: `[[A^T P + P A, P B], [B^T P, -Q]] < 0`.
    fn toy() -> (Theorem, Mat<f64>, Mat<f64>) {
        let a = mat![[-1.0, 0.5], [0.0, -2.0]];
        let b = mat![[0.1, 0.0], [0.3, 0.2]];
        let lay = Layout { n: 2, blocks: 2 };
        let f0 = lay.row(&[(0, Coef::Matrix(&a)), (1, Coef::Matrix(&b))]);
        let mut th = Theorem {
            unknowns: vec![
                Unknown {
                    name: "P",
                    size: 2,
                    kind: Kind::Symmetric,
                },
                Unknown {
                    name: "Q",
                    size: 2,
                    kind: Kind::Symmetric,
                },
            ],
            lmis: Vec::new(),
        };
        let phi = Lmi {
            name: "Phi".into(),
            sense: Sense::NegativeDefinite,
            size: 4,
            terms: vec![
                Term::he(0, &lay.e(0), &f0, &[1.0]),
                Term::quad(1, &lay.e(0), &[1.0]),
                Term::quad(1, &lay.e(1), &[-1.0]),
            ],
            scale: 1.0,
            block: Some(2),
        };
        th.lmis = vec![th.positive(0), th.positive(1), phi];
        (th, a, b)
    }

    /// The toy theorem for any `A`, `B` (the builder `exact_conditions_of` is handed).
    fn toy_of(a: &Mat<f64>, b: &Mat<f64>) -> Theorem {
        let (mut th, _, _) = toy();
        let lay = Layout { n: 2, blocks: 2 };
        let f0 = lay.row(&[(0, Coef::Matrix(a)), (1, Coef::Matrix(b))]);
        th.lmis[2].terms[0] = Term::he(0, &lay.e(0), &f0, &[1.0]);
        th
    }

    #[test]
    fn conditions_of_a_system_that_is_not_binary64_are_its_exact_matrices() {
        // A with the entry 0.1 x 0.3 (exact as a dyadic rational, not a binary64 number): the
        // markers must carry it into Phi = -[[A^T P + P A, P B], [B^T P, -Q]] unchanged, as the
        // product computed here independently in exact arithmetic.
        let d = Dyadic::from_f64;
        let a01 = d(0.1).mul(&d(0.3));
        let a_exact = DyadicMatrix::from_dyadics(2, 2, &[d(-1.0), a01, d(0.0), d(-2.0)]);
        let b_exact = dyadic(&mat![[0.1, 0.0], [0.3, 0.2]]);
        let sys = ExactSystem {
            n: 2,
            e: a_exact.clone(),
            f: b_exact.clone(),
        };
        assert!(
            binary64_system(&sys).is_err(),
            "the test needs a non-binary64 entry"
        );
        let p = mat![[2.0, 0.25], [0.25, 1.5]];
        let q = mat![[1.0, -0.125], [-0.125, 0.75]];
        let unknowns: Unknowns = [("P".to_string(), p.clone()), ("Q".to_string(), q.clone())]
            .into_iter()
            .collect();
        let got = exact_conditions_of(&sys, &|e, f| toy_of(e, f), &unknowns).unwrap();
        let (pd, qd) = (dyadic(&p), dyadic(&q));
        let tl = a_exact.transpose().mul(&pd).add(&pd.mul(&a_exact));
        let tr = pd.mul(&b_exact);
        let br = qd.neg();
        let mut want = Vec::with_capacity(16);
        for i in 0..4 {
            for j in 0..4 {
                let v = match (i < 2, j < 2) {
                    (true, true) => tl.get(i, j).add(&qd.get(i, j)),
                    (true, false) => tr.get(i, j - 2),
                    (false, true) => tr.get(j, i - 2),
                    (false, false) => br.get(i - 2, j - 2),
                };
                want.push(Dyadic::zero().sub(&v));
            }
        }
        assert_eq!(got[2].matrix, DyadicMatrix::from_dyadics(4, 4, &want));
        // A theorem that computes with E (here 2 E) instead of copying it is refused.
        let doubled = exact_conditions_of(&sys, &|e, f| toy_of(&(e * 2.0), f), &unknowns);
        assert!(doubled.is_err());
    }

    #[test]
    fn rows_copy_their_coefficients() {
        let lay = Layout { n: 2, blocks: 3 };
        let m = mat![[1.5, -2.0], [0.25, 3.0]];
        let r = lay.row(&[(0, Coef::Scalar(0.7)), (2, Coef::Matrix(&m))]);
        assert_eq!((r.nrows(), r.ncols()), (2, 6));
        assert_eq!(r[(0, 0)], 0.7);
        assert_eq!(r[(1, 1)], 0.7);
        assert_eq!(r[(0, 1)], 0.0);
        assert_eq!(r[(1, 4)], 0.25);
        assert_eq!(r[(0, 5)], -2.0);
        assert_eq!(r[(0, 2)], 0.0);
    }

    #[test]
    fn the_three_readings_of_a_theorem_agree() {
        let (th, a, b) = toy();
        let p = mat![[1.3, 0.2], [0.2, 0.7]];
        let q = mat![[0.4, -0.1], [-0.1, 0.9]];
        let unknowns = Unknowns::from([("P".to_string(), p.clone()), ("Q".to_string(), q.clone())]);
        // Written by hand.
        let top = a.transpose() * &p + &p * &a + &q;
        let pb = &p * &b;
        let mut want = Mat::<f64>::zeros(4, 4);
        for i in 0..2 {
            for j in 0..2 {
                want[(i, j)] = top[(i, j)];
                want[(i, 2 + j)] = pb[(i, j)];
                want[(2 + i, j)] = pb[(j, i)];
                want[(2 + i, 2 + j)] = -q[(i, j)];
            }
        }
        let float = float_matrices(&th, &unknowns).unwrap();
        assert!((&float[2] - &want).norm_max() < 1e-15);
        let exact = exact_conditions(&th, &unknowns).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                // The negative-definite condition is stored negated.
                let e = -exact[2].matrix.get(i, j).to_f64_approx();
                assert!((e - want[(i, j)]).abs() < 1e-15, "({i},{j})");
            }
        }
        // The SDP reading: the expression evaluated at the same values.
        let mut prob = Problem::new();
        let vars = sdp_vars(&th, &mut prob);
        let expr = lmi_expr(&th, &vars, &th.lmis[2]);
        let got = expr.eval(
            &|v| if v == vars[0] { p.clone() } else { q.clone() },
            &|_| 0.0,
        );
        assert!((&got - &want).norm_max() < 1e-14);
    }

    #[test]
    fn a_general_unknown_enters_the_sdp_as_an_off_diagonal_block() {
        // Theorem with X general: [[I, X], [X^T, I]] > 0 (||X|| < 1).
        let lay = Layout { n: 2, blocks: 2 };
        let th = Theorem {
            unknowns: vec![Unknown {
                name: "X",
                size: 2,
                kind: Kind::General,
            }],
            lmis: vec![Lmi {
                name: "W".into(),
                sense: Sense::PositiveDefinite,
                size: 4,
                terms: vec![Term::he(0, &lay.e(0), &lay.e(1), &[1.0])],
                scale: 1.0,
                block: None,
            }],
        };
        let x = mat![[0.1, 0.9], [-0.3, 0.2]];
        let unknowns = Unknowns::from([("X".to_string(), x.clone())]);
        let f = float_matrices(&th, &unknowns).unwrap();
        assert_eq!(f[0][(0, 3)], 0.9);
        assert_eq!(f[0][(3, 0)], 0.9);
        assert_eq!(f[0][(2, 1)], 0.9 * 0.0 + (-0.3));
        let mut prob = Problem::new();
        let vars = sdp_vars(&th, &mut prob);
        let expr = lmi_expr(&th, &vars, &th.lmis[0]);
        let z = Mat::from_fn(4, 4, |i, j| {
            if i < 2 && j >= 2 {
                x[(i, j - 2)]
            } else if i >= 2 && j < 2 {
                x[(j, i - 2)]
            } else {
                7.0 // the unused diagonal blocks do not enter
            }
        });
        let got = expr.eval(&|_| z.clone(), &|_| 0.0);
        assert!((&got - &f[0]).norm_max() < 1e-15);
    }

    #[test]
    fn shape_errors_name_the_unknowns() {
        let (th, _, _) = toy();
        let bad = Unknowns::from([("P".to_string(), Mat::identity(3, 3))]);
        let e = exact_conditions(&th, &bad).unwrap_err();
        assert_eq!(e.field, "P");
        assert!(e.message.contains("expected 2 x 2"), "{e}");
        let missing = Unknowns::from([("P".to_string(), Mat::identity(2, 2))]);
        let e = exact_conditions(&th, &missing).unwrap_err();
        assert_eq!(e.field, "Q");
        assert!(e.message.contains("P, Q"), "{e}");
        let extra = Unknowns::from([
            ("P".to_string(), Mat::identity(2, 2)),
            ("Q".to_string(), Mat::identity(2, 2)),
            ("R".to_string(), Mat::identity(2, 2)),
        ]);
        assert_eq!(exact_conditions(&th, &extra).unwrap_err().field, "R");
    }

    #[test]
    fn the_toy_theorem_solves_and_its_certificate_is_proven() {
        let (th, _, _) = toy();
        match solve(&th, &LmiSettings::lkf(), 1.0, "toy") {
            SolveOutcome::Feasible(sol) => {
                let conds = exact_conditions(&th, &sol.unknowns).unwrap();
                for c in &conds {
                    assert!(
                        matches!(
                            crate::exact::prove_positive_definite(&c.matrix),
                            crate::exact::Definiteness::Proven { .. }
                        ),
                        "{}",
                        c.name
                    );
                }
            }
            other => panic!("expected feasible, got {other:?}"),
        }
    }
}
