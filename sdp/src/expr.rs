//! Linear matrix expressions: symmetric matrix variables, scalar variables, constant
//! matrices, and the operations LMIs are written with (`A^T X`, `X B`, `A^T X B`, sums,
//! scalar multiples, transposes). An expression is a sum of terms `c L X R` (X a symmetric
//! variable, L and R constant or identity), `s C` (s a scalar variable) and a constant.
//!
//! Dimension mismatches while building an expression are programming errors: the operations
//! panic with a message naming both shapes (as faer's products do). User input never reaches
//! this layer unchecked.

use faer::Mat;
use std::ops::{Add, Mul, Neg, Sub};

/// A symmetric `n x n` matrix variable of a [`crate::Problem`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SymVar {
    pub(crate) id: usize,
    pub(crate) n: usize,
}

impl SymVar {
    /// Side length n of the variable.
    pub fn size(&self) -> usize {
        self.n
    }
}

/// A scalar variable of a [`crate::Problem`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ScalarVar {
    pub(crate) id: usize,
}

/// One term of a [`MatExpr`].
#[derive(Clone, Debug)]
pub(crate) enum Term {
    /// `coef * L X R`; `None` stands for the identity.
    Var {
        coef: f64,
        left: Option<Mat<f64>>,
        var: SymVar,
        right: Option<Mat<f64>>,
    },
    /// `s * C`.
    Scalar { var: ScalarVar, mat: Mat<f64> },
}

/// A linear matrix expression of fixed shape `rows x cols`.
#[derive(Clone, Debug)]
pub struct MatExpr {
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    pub(crate) terms: Vec<Term>,
    pub(crate) constant: Option<Mat<f64>>,
}

fn mul_opt(a: Option<&Mat<f64>>, b: Option<&Mat<f64>>) -> Option<Mat<f64>> {
    match (a, b) {
        (None, None) => None,
        (Some(a), None) => Some(a.clone()),
        (None, Some(b)) => Some(b.clone()),
        (Some(a), Some(b)) => Some(a * b),
    }
}

impl MatExpr {
    /// The variable X itself (`n x n`).
    pub fn var(x: SymVar) -> MatExpr {
        MatExpr {
            rows: x.n,
            cols: x.n,
            terms: vec![Term::Var {
                coef: 1.0,
                left: None,
                var: x,
                right: None,
            }],
            constant: None,
        }
    }

    /// `s * C` for a scalar variable s and a constant matrix C.
    pub fn scalar_times(s: ScalarVar, c: &Mat<f64>) -> MatExpr {
        MatExpr {
            rows: c.nrows(),
            cols: c.ncols(),
            terms: vec![Term::Scalar {
                var: s,
                mat: c.clone(),
            }],
            constant: None,
        }
    }

    /// A constant matrix.
    pub fn constant(c: &Mat<f64>) -> MatExpr {
        MatExpr {
            rows: c.nrows(),
            cols: c.ncols(),
            terms: vec![],
            constant: Some(c.clone()),
        }
    }

    /// The `rows x cols` zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> MatExpr {
        MatExpr {
            rows,
            cols,
            terms: vec![],
            constant: None,
        }
    }

    /// `A^T X A` for a symmetric variable X (a congruence; symmetric by construction).
    pub fn congruence(x: SymVar, a: &Mat<f64>) -> MatExpr {
        MatExpr::var(x)
            .left_mul(&a.transpose().to_owned())
            .right_mul(a)
    }

    /// Shape `(rows, cols)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.rows, self.cols)
    }

    /// `A * self`.
    ///
    /// # Panics
    /// If `A.ncols() != self.rows` (a programming error).
    pub fn left_mul(mut self, a: &Mat<f64>) -> MatExpr {
        assert_eq!(
            a.ncols(),
            self.rows,
            "left_mul: A is {}x{}, expression is {}x{}",
            a.nrows(),
            a.ncols(),
            self.rows,
            self.cols
        );
        for t in &mut self.terms {
            match t {
                Term::Var { left, .. } => *left = mul_opt(Some(a), left.as_ref()),
                Term::Scalar { mat, .. } => *mat = a * &*mat,
            }
        }
        self.constant = self.constant.map(|c| a * c);
        self.rows = a.nrows();
        self
    }

    /// `self * B`.
    ///
    /// # Panics
    /// If `B.nrows() != self.cols` (a programming error).
    pub fn right_mul(mut self, b: &Mat<f64>) -> MatExpr {
        assert_eq!(
            b.nrows(),
            self.cols,
            "right_mul: expression is {}x{}, B is {}x{}",
            self.rows,
            self.cols,
            b.nrows(),
            b.ncols()
        );
        for t in &mut self.terms {
            match t {
                Term::Var { right, .. } => *right = mul_opt(right.as_ref(), Some(b)),
                Term::Scalar { mat, .. } => *mat = &*mat * b,
            }
        }
        self.constant = self.constant.map(|c| c * b);
        self.cols = b.ncols();
        self
    }

    /// `c * self`.
    pub fn scale(mut self, c: f64) -> MatExpr {
        for t in &mut self.terms {
            match t {
                Term::Var { coef, .. } => *coef *= c,
                Term::Scalar { mat, .. } => *mat = &*mat * faer::Scale(c),
            }
        }
        self.constant = self.constant.map(|m| m * faer::Scale(c));
        self
    }

    /// The transpose (`(L X R)^T = R^T X L^T` since X is symmetric).
    pub fn transpose(self) -> MatExpr {
        let terms = self
            .terms
            .into_iter()
            .map(|t| match t {
                Term::Var {
                    coef,
                    left,
                    var,
                    right,
                } => Term::Var {
                    coef,
                    left: right.map(|r| r.transpose().to_owned()),
                    var,
                    right: left.map(|l| l.transpose().to_owned()),
                },
                Term::Scalar { var, mat } => Term::Scalar {
                    var,
                    mat: mat.transpose().to_owned(),
                },
            })
            .collect();
        MatExpr {
            rows: self.cols,
            cols: self.rows,
            terms,
            constant: self.constant.map(|c| c.transpose().to_owned()),
        }
    }

    /// The value of the expression for given variable values (`sym(X)` must return an
    /// `n x n` symmetric matrix for every variable X of the expression).
    pub fn eval(
        &self,
        sym: &dyn Fn(SymVar) -> Mat<f64>,
        scalar: &dyn Fn(ScalarVar) -> f64,
    ) -> Mat<f64> {
        let mut out = self
            .constant
            .clone()
            .unwrap_or_else(|| Mat::zeros(self.rows, self.cols));
        for t in &self.terms {
            match t {
                Term::Var {
                    coef,
                    left,
                    var,
                    right,
                } => {
                    let x = sym(*var);
                    let lx = match left {
                        Some(l) => l * &x,
                        None => x,
                    };
                    let lxr = match right {
                        Some(r) => &lx * r,
                        None => lx,
                    };
                    out += lxr * faer::Scale(*coef);
                }
                Term::Scalar { var, mat } => out += mat * faer::Scale(scalar(*var)),
            }
        }
        out
    }
}

impl Add for MatExpr {
    type Output = MatExpr;
    /// # Panics
    /// If the shapes differ (a programming error).
    fn add(mut self, rhs: MatExpr) -> MatExpr {
        assert_eq!(
            self.shape(),
            rhs.shape(),
            "adding a {:?} expression to a {:?} one",
            rhs.shape(),
            self.shape()
        );
        self.terms.extend(rhs.terms);
        self.constant = match (self.constant, rhs.constant) {
            (None, c) | (c, None) => c,
            (Some(a), Some(b)) => Some(a + b),
        };
        self
    }
}

impl Neg for MatExpr {
    type Output = MatExpr;
    fn neg(self) -> MatExpr {
        self.scale(-1.0)
    }
}

impl Sub for MatExpr {
    type Output = MatExpr;
    fn sub(self, rhs: MatExpr) -> MatExpr {
        self + (-rhs)
    }
}

impl Mul<MatExpr> for f64 {
    type Output = MatExpr;
    fn mul(self, rhs: MatExpr) -> MatExpr {
        rhs.scale(self)
    }
}

/// One term of a [`ScalarExpr`].
#[derive(Clone, Debug)]
pub(crate) enum ScalarTerm {
    /// `coef * tr(W X)`, `None` = identity weight.
    Trace {
        coef: f64,
        weight: Option<Mat<f64>>,
        var: SymVar,
    },
    /// `coef * s`.
    Scalar { coef: f64, var: ScalarVar },
}

/// A linear scalar expression: `sum c_i tr(W_i X_i) + sum d_j s_j + constant`; used for
/// objectives, equalities (e.g. the normalisation `tr P + tr Q + tr R = 1`) and scalar
/// inequalities.
#[derive(Clone, Debug, Default)]
pub struct ScalarExpr {
    pub(crate) terms: Vec<ScalarTerm>,
    pub(crate) constant: f64,
}

impl ScalarExpr {
    /// The zero expression.
    pub fn zero() -> ScalarExpr {
        ScalarExpr::default()
    }
    /// `tr X`.
    pub fn trace(x: SymVar) -> ScalarExpr {
        ScalarExpr {
            terms: vec![ScalarTerm::Trace {
                coef: 1.0,
                weight: None,
                var: x,
            }],
            constant: 0.0,
        }
    }
    /// `tr(W X)`.
    ///
    /// # Panics
    /// If W is not `n x n` (a programming error).
    pub fn weighted_trace(w: &Mat<f64>, x: SymVar) -> ScalarExpr {
        assert!(
            w.nrows() == x.n && w.ncols() == x.n,
            "weighted_trace: W is {}x{}, X is {}x{}",
            w.nrows(),
            w.ncols(),
            x.n,
            x.n
        );
        ScalarExpr {
            terms: vec![ScalarTerm::Trace {
                coef: 1.0,
                weight: Some(w.clone()),
                var: x,
            }],
            constant: 0.0,
        }
    }
    /// The scalar variable s.
    pub fn scalar(s: ScalarVar) -> ScalarExpr {
        ScalarExpr {
            terms: vec![ScalarTerm::Scalar { coef: 1.0, var: s }],
            constant: 0.0,
        }
    }
    /// The constant c.
    pub fn constant(c: f64) -> ScalarExpr {
        ScalarExpr {
            terms: vec![],
            constant: c,
        }
    }
    /// `c * self`.
    pub fn scale(mut self, c: f64) -> ScalarExpr {
        for t in &mut self.terms {
            match t {
                ScalarTerm::Trace { coef, .. } | ScalarTerm::Scalar { coef, .. } => *coef *= c,
            }
        }
        self.constant *= c;
        self
    }
    /// The value for given variable values.
    pub fn eval(&self, sym: &dyn Fn(SymVar) -> Mat<f64>, scalar: &dyn Fn(ScalarVar) -> f64) -> f64 {
        let mut v = self.constant;
        for t in &self.terms {
            match t {
                ScalarTerm::Trace { coef, weight, var } => {
                    let x = sym(*var);
                    let tr: f64 = match weight {
                        None => (0..x.nrows()).map(|i| x[(i, i)]).sum(),
                        Some(w) => {
                            let wx = w * &x;
                            (0..x.nrows()).map(|i| wx[(i, i)]).sum()
                        }
                    };
                    v += coef * tr;
                }
                ScalarTerm::Scalar { coef, var } => v += coef * scalar(*var),
            }
        }
        v
    }
}

impl Add for ScalarExpr {
    type Output = ScalarExpr;
    fn add(mut self, rhs: ScalarExpr) -> ScalarExpr {
        self.terms.extend(rhs.terms);
        self.constant += rhs.constant;
        self
    }
}

impl Sub for ScalarExpr {
    type Output = ScalarExpr;
    fn sub(self, rhs: ScalarExpr) -> ScalarExpr {
        self + rhs.scale(-1.0)
    }
}
