//! The systems a covering is proven for: one system `(E, F)`, or a family around it (a mode
//! block for every Laplacian eigenvalue in a disk), and the frequency bound `Omega` beyond which
//! no characteristic root can lie on the imaginary axis (docs/math.md section 5b).
//!
//! A [`Family`] is the set of real systems
//!
//! ```text
//! E = E0 + sum_i p_i E_i + D_E,   F = F0 + sum_i p_i F_i + D_F,
//! |p|_2 <= radius,  |D_E|_2 <= slack_e,  |D_F|_2 <= slack_f,
//! ```
//!
//! a connected set (a product of balls) that contains `(E0, F0)`. The directions carry the
//! structured dependence on a parameter (the eigenvalue `mu = c + x + j y` of a mode block
//! enters affinely, [`ModeFamily`]); the slacks absorb what is not structured (the rounding of
//! the block's entries at the disk's centre). A single system is the family with no directions
//! and no slack.

use faer::Mat;
use num_complex::Complex64 as C64;

use super::round::{add_up, fro_up, mul_up, sqrt_up, sum_up, TINY, U};

/// One structured direction `(E_i, F_i)` of a [`Family`].
#[derive(Clone, Debug, PartialEq)]
pub struct Direction {
    /// Change of E per unit of the parameter.
    pub e: Mat<f64>,
    /// Change of F per unit of the parameter.
    pub f: Mat<f64>,
}

/// A family of systems `w' = E w + F w(t - tau)` proven by one covering (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    /// The nominal `E0`.
    pub e: Mat<f64>,
    /// The nominal `F0`.
    pub f: Mat<f64>,
    /// Structured directions `(E_i, F_i)`.
    pub directions: Vec<Direction>,
    /// Bound of the parameter's Euclidean norm.
    pub radius: f64,
    /// Bound of the spectral norm of the unstructured part of E.
    pub slack_e: f64,
    /// Bound of the spectral norm of the unstructured part of F.
    pub slack_f: f64,
}

/// A family that cannot be covered: what is wrong with the input.
#[derive(Clone, Debug, PartialEq)]
pub struct InvalidFamily(pub String);

impl std::fmt::Display for InvalidFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Family {
    /// The one system `(E, F)`.
    pub fn single(e: &Mat<f64>, f: &Mat<f64>) -> Family {
        Family {
            e: e.clone(),
            f: f.clone(),
            directions: Vec::new(),
            radius: 0.0,
            slack_e: 0.0,
            slack_f: 0.0,
        }
    }

    /// State dimension N.
    pub fn dim(&self) -> usize {
        self.e.nrows()
    }

    /// Checks shapes and values: square N x N matrices (N >= 1) with finite entries, finite
    /// nonnegative radius and slacks.
    pub fn validate(&self) -> Result<(), InvalidFamily> {
        let n = self.e.nrows();
        if n == 0 {
            return Err(InvalidFamily(
                "the system has no state (E is 0 x 0): there is nothing to cover".into(),
            ));
        }
        let square = |m: &Mat<f64>, name: &str| -> Result<(), InvalidFamily> {
            if m.nrows() != n || m.ncols() != n {
                return Err(InvalidFamily(format!(
                    "{name} is {} x {}, expected {n} x {n} (the size of E)",
                    m.nrows(),
                    m.ncols()
                )));
            }
            for i in 0..n {
                for j in 0..n {
                    if !m[(i, j)].is_finite() {
                        return Err(InvalidFamily(format!(
                            "{name}[{i}][{j}] = {} is not a finite number",
                            m[(i, j)]
                        )));
                    }
                }
            }
            Ok(())
        };
        square(&self.e, "E")?;
        square(&self.f, "F")?;
        for (k, d) in self.directions.iter().enumerate() {
            square(&d.e, &format!("direction {k} of E"))?;
            square(&d.f, &format!("direction {k} of F"))?;
        }
        for (name, v) in [
            ("radius", self.radius),
            ("slack of E", self.slack_e),
            ("slack of F", self.slack_f),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InvalidFamily(format!(
                    "the {name} of the family is {v}; it must be a finite number >= 0"
                )));
            }
        }
        Ok(())
    }

    /// A rigorous upper bound of `|E + z F|_2` over every member and every `|z| <= 1`, hence of
    /// `|omega|` for every root `j omega` at any delay: `j omega v = (E + z F) v` with
    /// `z = e^{-j omega tau}`, and a spectral radius is at most any consistent norm. It is the
    /// smallest of three such bounds (the 1-norm, the infinity norm, and for the spectral norm
    /// `min(|A|_F, sqrt(|A|_1 |A|_inf))`), each of `|E0| + |F0| + radius sqrt(sum_i (|E_i| +
    /// |F_i|)^2) + c (slack_e + slack_f)`, with `c = 1` for the spectral norm and `sqrt(N)` for
    /// the others (`|A|_1, |A|_inf <= sqrt(N) |A|_2`). Every operation is rounded up.
    pub fn omega_bound(&self) -> f64 {
        let n = self.dim();
        let sq = sqrt_up(n as f64);
        let slack = add_up(self.slack_e, self.slack_f);
        let mut best = f64::INFINITY;
        for norm in [Norm::One, Norm::Inf, Norm::Two] {
            let mut dirs = 0.0f64;
            for d in &self.directions {
                let s = add_up(norm.of(&d.e), norm.of(&d.f));
                dirs = add_up(dirs, mul_up(s, s));
            }
            let dirs = mul_up(
                self.radius,
                sqrt_up(sum_up(dirs, self.directions.len() + 1)),
            );
            let c = if norm == Norm::Two { 1.0 } else { sq };
            let b = add_up(
                add_up(norm.of(&self.e), norm.of(&self.f)),
                add_up(dirs, mul_up(c, slack)),
            );
            best = best.min(b);
        }
        add_up(best, TINY)
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Norm {
    One,
    Inf,
    Two,
}

impl Norm {
    /// An upper bound of the norm of `a`.
    fn of(self, a: &Mat<f64>) -> f64 {
        let (r, c) = (a.nrows(), a.ncols());
        let col = |j: usize| sum_up((0..r).map(|i| a[(i, j)].abs()).sum::<f64>(), r);
        let row = |i: usize| sum_up((0..c).map(|j| a[(i, j)].abs()).sum::<f64>(), c);
        let one = || (0..c).map(col).fold(0.0, f64::max);
        let inf = || (0..r).map(row).fold(0.0, f64::max);
        match self {
            Norm::One => one(),
            Norm::Inf => inf(),
            Norm::Two => {
                let fro = fro_up((0..r).flat_map(|i| (0..c).map(move |j| a[(i, j)])));
                fro.min(sqrt_up(mul_up(one(), inf())))
            }
        }
    }
}

/// A mode block of a component pinned alike, for every Laplacian eigenvalue `mu` in the disk
/// `|mu - center| <= radius` (docs/math.md section 4a): `E(mu) = [[0, 1], [0, -eta2 (mu + b)]]`,
/// `F(mu) = [[0, 0], [-eta1 mu, 0]]` for a real disk (`mu` real), else the 4-state real block of
/// a complex pair with `mu` replaced by `[[alpha, -beta], [beta, alpha]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeFamily {
    /// Position gain `eta1`.
    pub eta1: f64,
    /// Velocity gain `eta2`.
    pub eta2: f64,
    /// The component's common pinning gain `b`.
    pub b: f64,
    /// Centre of the disk.
    pub center: C64,
    /// Radius of the disk, a rigorous bound.
    pub radius: f64,
    /// A real block (2 states, `mu` real); otherwise the 4-state block of a complex pair.
    pub real: bool,
}

impl ModeFamily {
    /// The [`Family`] of the block: the nominal block at the centre in binary64 (entries
    /// `-eta2 (alpha + b)`, `-eta2 (-beta)`, `-eta1 alpha`, ... formed exactly as
    /// `structure::factors::disk_system` forms them, so the nominal is bit for bit the block of a
    /// certificate), the directions `dE/dalpha, dF/dalpha` (and `d/dbeta` for a pair), which are
    /// exact (`-eta2`, `-eta1` and zeros), and slacks bounding the rounding of the nominal's
    /// entries: `fl(eta2 fl(alpha + b))` is within `eta2 u |fl(alpha + b)| + u |entry|` of
    /// `eta2 (alpha + b)`, and `fl(eta1 alpha)` within `u |entry|` of `eta1 alpha` (plus
    /// [`TINY`] for underflow); the slack is the Frobenius norm of those entry bounds.
    pub fn family(&self) -> Result<Family, InvalidFamily> {
        let vals = [
            ("eta1", self.eta1),
            ("eta2", self.eta2),
            ("b", self.b),
            ("the centre's real part", self.center.re),
            ("the centre's imaginary part", self.center.im),
            ("the radius", self.radius),
        ];
        for (name, v) in vals {
            if !v.is_finite() {
                return Err(InvalidFamily(format!(
                    "{name} of the mode block is {v}, not a finite number"
                )));
            }
        }
        let k = if self.real { 1 } else { 2 };
        let (alpha, beta) = (self.center.re, if self.real { 0.0 } else { self.center.im });
        // M = [[alpha, -beta], [beta, alpha]] (k = 2) or [alpha] (k = 1); J = dM/dbeta.
        let m = |i: usize, j: usize| match (i == j, i < j) {
            (true, _) => alpha,
            (false, true) => -beta,
            (false, false) => beta,
        };
        let jm = |i: usize, j: usize| match (i == j, i < j) {
            (true, _) => 0.0,
            (false, true) => -1.0,
            (false, false) => 1.0,
        };
        let n = 2 * k;
        let mut e = Mat::<f64>::zeros(n, n);
        let mut f = Mat::<f64>::zeros(n, n);
        let (mut err_e, mut err_f) = (Vec::new(), Vec::new());
        for i in 0..k {
            e[(i, k + i)] = 1.0;
            for j in 0..k {
                let inner = m(i, j) + if i == j { self.b } else { 0.0 };
                let ee = -self.eta2 * inner;
                let ff = -self.eta1 * m(i, j);
                e[(k + i, k + j)] = ee;
                f[(k + i, j)] = ff;
                err_e.push(add_up(
                    mul_up(mul_up(self.eta2.abs(), U), inner.abs()),
                    mul_up(U, ee.abs()),
                ));
                err_f.push(mul_up(U, ff.abs()));
            }
        }
        let dir = |scale_e: f64, scale_f: f64, g: &dyn Fn(usize, usize) -> f64| {
            let mut de = Mat::<f64>::zeros(n, n);
            let mut df = Mat::<f64>::zeros(n, n);
            for i in 0..k {
                for j in 0..k {
                    de[(k + i, k + j)] = scale_e * g(i, j);
                    df[(k + i, j)] = scale_f * g(i, j);
                }
            }
            Direction { e: de, f: df }
        };
        let ident = |i: usize, j: usize| f64::from(i == j);
        let mut directions = vec![dir(-self.eta2, -self.eta1, &ident)];
        if !self.real {
            directions.push(dir(-self.eta2, -self.eta1, &jm));
        }
        let fam = Family {
            e,
            f,
            directions,
            radius: self.radius,
            slack_e: add_up(fro_up(err_e.into_iter()), TINY),
            slack_f: add_up(fro_up(err_f.into_iter()), TINY),
        };
        fam.validate()?;
        Ok(fam)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::factors::disk_system;

    #[test]
    fn the_mode_family_is_the_certificate_block_bit_for_bit() {
        for (center, real) in [
            (C64::new(3.0, 0.0), true),
            (C64::new(0.1 + 0.2, 0.0), true),
            (C64::new(1.3, 0.7), false),
        ] {
            let m = ModeFamily {
                eta1: 0.73,
                eta2: 1.02,
                b: 0.8,
                center,
                radius: 1e-9,
                real,
            };
            let fam = m.family().unwrap();
            let sys = disk_system(center, 0.8, real, 0.73, 1.02);
            assert_eq!(fam.e, sys.e);
            assert_eq!(fam.f, sys.f);
            assert_eq!(fam.directions.len(), if real { 1 } else { 2 });
            assert!(fam.slack_e > 0.0 && fam.slack_e < 1e-14, "{}", fam.slack_e);
        }
    }

    /// A family member at a parameter value is the block of that eigenvalue (the directions are
    /// the exact derivatives), up to the slack.
    #[test]
    fn directions_are_the_derivatives_in_mu() {
        let m = ModeFamily {
            eta1: 0.73,
            eta2: 1.02,
            b: 0.8,
            center: C64::new(1.5, 0.5),
            radius: 0.25,
            real: false,
        };
        let fam = m.family().unwrap();
        let (x, y) = (0.125, -0.0625);
        let moved = disk_system(C64::new(1.5 + x, 0.5 + y), 0.8, false, 0.73, 1.02);
        let e = &fam.e
            + &(&fam.directions[0].e * faer::Scale(x))
            + &fam.directions[1].e * faer::Scale(y);
        let f = &fam.f
            + &(&fam.directions[0].f * faer::Scale(x))
            + &fam.directions[1].f * faer::Scale(y);
        for i in 0..4 {
            for j in 0..4 {
                assert!((e[(i, j)] - moved.e[(i, j)]).abs() < 1e-15);
                assert!((f[(i, j)] - moved.f[(i, j)]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn omega_bounds_every_root_on_the_axis() {
        // x' = -a x(t - tau): the crossing frequency is a; the bound must be >= a.
        let fam = Family::single(&Mat::zeros(1, 1), &Mat::from_fn(1, 1, |_, _| -2.0));
        let w = fam.omega_bound();
        assert!((2.0..2.000_001).contains(&w), "{w}");
        let bad = Family::single(&Mat::zeros(0, 0), &Mat::zeros(0, 0));
        assert!(bad.validate().unwrap_err().0.contains("no state"));
        let nan = Family::single(&Mat::from_fn(1, 1, |_, _| f64::NAN), &Mat::zeros(1, 1));
        assert!(nan.validate().unwrap_err().0.contains("E[0][0]"));
    }
}
