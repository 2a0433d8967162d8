//! Lowering a [`Problem`] to Clarabel's standard form
//! `min q^T x  s.t.  A x + s = b,  s in K` (no quadratic term).
//!
//! Unknowns: for each symmetric variable X (in creation order) its upper-triangle entries
//! `X[k, l]`, `k <= l`, at position `offset + svec_index(k, l)` (unscaled values), then the
//! scalar variables. A constraint `S(x) = S0 + sum_j x_j S_j  in K` becomes rows with
//! `b = svec(S0)` and column j of A equal to `-svec(S_j)` (so `s = b - A x = svec(S(x))`).
//! Cone order: equalities (zero cone), scalar inequalities (nonnegative cone), then one
//! `PSDTriangleConeT` per LMI.
//!
//! Assembly is column by column straight into compressed-column storage (no triplet sort):
//! for the unknown `X[k, l]` each term `c L X R` contributes the rank-two matrix
//! `c (L e_k e_l^T R + L e_l e_k^T R)`, visiting only the nonzeros of column k (and l) of L
//! and of row l (and k) of R. Only the upper triangle of each LMI is assembled (the block
//! matrix was checked symmetric when built).

use crate::expr::{ScalarTerm, Term};
use crate::problem::Problem;
use crate::svec::{svec_index, svec_len, svec_scale};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use faer::Mat;

/// The problem in Clarabel's form.
pub struct Lowered {
    /// Constraint matrix (`m x n`).
    pub a: CscMatrix<f64>,
    /// Right-hand side (length m).
    pub b: Vec<f64>,
    /// Linear cost (length n).
    pub q: Vec<f64>,
    /// Constant term of the objective.
    pub q0: f64,
    /// Cones, in row order.
    pub cones: Vec<SupportedConeT<f64>>,
    /// Offset of each matrix variable's unknowns.
    pub sym_offsets: Vec<usize>,
    /// Offset of the scalar variables.
    pub scalar_offset: usize,
    /// First row of each LMI (and its side).
    pub lmi_rows: Vec<(usize, usize)>,
}

type Pattern = Vec<Vec<(usize, f64)>>;

/// Nonzeros of each column of L (identity when `None`).
fn col_pattern(l: Option<&Mat<f64>>, n: usize) -> Pattern {
    match l {
        None => (0..n).map(|k| vec![(k, 1.0)]).collect(),
        Some(l) => (0..l.ncols())
            .map(|k| {
                (0..l.nrows())
                    .filter(|&a| l[(a, k)] != 0.0)
                    .map(|a| (a, l[(a, k)]))
                    .collect()
            })
            .collect(),
    }
}

/// Nonzeros of each row of R (identity when `None`).
fn row_pattern(r: Option<&Mat<f64>>, n: usize) -> Pattern {
    match r {
        None => (0..n).map(|l| vec![(l, 1.0)]).collect(),
        Some(r) => (0..r.nrows())
            .map(|l| {
                (0..r.ncols())
                    .filter(|&b| r[(l, b)] != 0.0)
                    .map(|b| (b, r[(l, b)]))
                    .collect()
            })
            .collect(),
    }
}

/// Where one term of a matrix constraint lands.
struct BlockUse {
    row_off: usize,
    r0: usize,
    c0: usize,
    coef: f64,
    lcols: Pattern,
    rrows: Pattern,
}

struct ScalarBlockUse {
    row_off: usize,
    r0: usize,
    c0: usize,
    mat: Mat<f64>,
}

/// The uses of one unknown family, gathered before the column sweep.
#[derive(Default)]
struct SymUses {
    blocks: Vec<BlockUse>,
    /// `(row, coef, weight)` of trace terms in scalar rows.
    traces: Vec<(usize, f64, Option<Mat<f64>>)>,
    /// Objective trace terms.
    obj: Vec<(f64, Option<Mat<f64>>)>,
}

#[derive(Default)]
struct ScalarUses {
    blocks: Vec<ScalarBlockUse>,
    /// `(row_off, dim)`: the margin shift `- t I` of an LMI.
    shifts: Vec<(usize, usize)>,
    rows: Vec<(usize, f64)>,
    obj: f64,
}

/// Dense accumulator for one column.
struct Column {
    acc: Vec<f64>,
    mark: Vec<bool>,
    touched: Vec<usize>,
}

impl Column {
    fn add(&mut self, row: usize, v: f64) {
        if !self.mark[row] {
            self.mark[row] = true;
            self.touched.push(row);
        }
        self.acc[row] += v;
    }
    fn flush(&mut self, rowval: &mut Vec<usize>, nzval: &mut Vec<f64>) {
        self.touched.sort_unstable();
        for &r in &self.touched {
            let v = self.acc[r];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
            self.acc[r] = 0.0;
            self.mark[r] = false;
        }
        self.touched.clear();
    }
}

/// The uses of every unknown and the right-hand side, gathered row by row (the first pass).
struct Uses {
    sym: Vec<SymUses>,
    scalar: Vec<ScalarUses>,
    b: Vec<f64>,
}

impl Uses {
    /// One scalar row `e` (an equality or an inequality) at `row`.
    fn scalar_row(&mut self, e: &crate::expr::ScalarExpr, row: usize) {
        self.b.push(e.constant);
        for t in &e.terms {
            match t {
                ScalarTerm::Trace { coef, weight, var } => {
                    self.sym[var.id].traces.push((row, *coef, weight.clone()))
                }
                ScalarTerm::Scalar { coef, var } => self.scalar[var.id].rows.push((row, *coef)),
            }
        }
    }

    /// The rows of a matrix constraint `sign * m` (an LMI or a matrix equality) from `row_off`:
    /// its constant upper triangle into `b`, each term's pattern into its unknown's uses.
    fn block_rows(&mut self, m: &crate::problem::BlockMatrix, sign: f64, row_off: usize) {
        self.b.resize(row_off + svec_len(m.dim()), 0.0);
        let offs: Vec<usize> = m
            .sizes
            .iter()
            .scan(0, |acc, &s| {
                let o = *acc;
                *acc += s;
                Some(o)
            })
            .collect();
        for (i, row) in m.blocks.iter().enumerate() {
            for (j, e) in row.iter().enumerate().skip(i) {
                let (r0, c0) = (offs[i], offs[j]);
                if let Some(c) = &e.constant {
                    self.constant_block(c, sign, row_off, (r0, c0));
                }
                for t in &e.terms {
                    self.term(t, sign, row_off, (r0, c0));
                }
            }
        }
    }

    /// The upper-triangle entries of a constant block at `(r0, c0)` into `b`.
    fn constant_block(
        &mut self,
        c: &Mat<f64>,
        sign: f64,
        row_off: usize,
        (r0, c0): (usize, usize),
    ) {
        for bb in 0..c.ncols() {
            for a in 0..c.nrows() {
                let (ga, gb) = (r0 + a, c0 + bb);
                if ga <= gb && c[(a, bb)] != 0.0 {
                    self.b[row_off + svec_index(ga, gb)] += sign * c[(a, bb)] * svec_scale(ga, gb);
                }
            }
        }
    }

    /// Where one term of a block at `(r0, c0)` lands, recorded on its unknown.
    fn term(&mut self, t: &Term, sign: f64, row_off: usize, (r0, c0): (usize, usize)) {
        match t {
            Term::Var {
                coef,
                left,
                var,
                right,
            } => self.sym[var.id].blocks.push(BlockUse {
                row_off,
                r0,
                c0,
                coef: sign * coef,
                lcols: col_pattern(left.as_ref(), var.n),
                rrows: row_pattern(right.as_ref(), var.n),
            }),
            Term::Scalar { var, mat } => self.scalar[var.id].blocks.push(ScalarBlockUse {
                row_off,
                r0,
                c0,
                mat: mat * faer::Scale(sign),
            }),
        }
    }
}

/// The cones and rows of every constraint, in cone order: equalities (zero cone), scalar
/// inequalities (nonnegative cone), one PSD cone per LMI. Returns the cones, each LMI's first
/// row and side, and the number of rows.
fn rows(p: &Problem, uses: &mut Uses) -> (Vec<SupportedConeT<f64>>, Vec<(usize, usize)>, usize) {
    let mut cones = Vec::new();
    let mut row = 0;
    for e in &p.equalities {
        uses.scalar_row(e, row);
        row += 1;
    }
    for m in &p.mat_equalities {
        uses.block_rows(m, 1.0, row);
        row += svec_len(m.dim());
    }
    if row > 0 {
        cones.push(SupportedConeT::ZeroConeT(row));
    }
    let nn0 = row;
    for e in &p.nonneg {
        uses.scalar_row(e, row);
        row += 1;
    }
    if row > nn0 {
        cones.push(SupportedConeT::NonnegativeConeT(row - nn0));
    }
    let mut lmi_rows = Vec::new();
    for l in &p.lmis {
        let dim = l.matrix.dim();
        uses.block_rows(&l.matrix, l.sense.sign(), row);
        if let Some(t) = l.shift {
            uses.scalar[t.id].shifts.push((row, dim));
        }
        lmi_rows.push((row, dim));
        cones.push(SupportedConeT::PSDTriangleConeT(dim));
        row += svec_len(dim);
    }
    uses.b.resize(row, 0.0);
    for t in &p.objective.terms {
        match t {
            ScalarTerm::Trace { coef, weight, var } => {
                uses.sym[var.id].obj.push((*coef, weight.clone()))
            }
            ScalarTerm::Scalar { coef, var } => uses.scalar[var.id].obj += coef,
        }
    }
    (cones, lmi_rows, row)
}

/// The coefficient of the unknown `X[k, l]` in a trace term `coef tr(W X)` (`tr X` when `w` is
/// None).
fn trace_coef(coef: f64, w: &Option<Mat<f64>>, (k, l): (usize, usize)) -> f64 {
    match w {
        None if k == l => coef,
        None => 0.0,
        Some(w) if k == l => coef * w[(k, k)],
        Some(w) => coef * (w[(l, k)] + w[(k, l)]),
    }
}

/// The matrix A and the cost q, built column by column (the second pass).
struct Columns {
    q: Vec<f64>,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<f64>,
    col: Column,
}

impl Columns {
    fn new(n: usize, m: usize) -> Columns {
        let mut colptr = Vec::with_capacity(n + 1);
        colptr.push(0);
        Columns {
            q: vec![0.0; n],
            colptr,
            rowval: Vec::new(),
            nzval: Vec::new(),
            col: Column {
                acc: vec![0.0; m],
                mark: vec![false; m],
                touched: Vec::new(),
            },
        }
    }

    fn close(&mut self) {
        self.col.flush(&mut self.rowval, &mut self.nzval);
        self.colptr.push(self.rowval.len());
    }

    /// The column of `X[k, l]` (`k <= l`) of a symmetric unknown with the uses `uses`, at
    /// position `j`: each term `c L X R` contributes `c (L e_k e_l^T R + L e_l e_k^T R)`.
    fn sym_column(&mut self, uses: &SymUses, (k, l): (usize, usize), j: usize) {
        let pairs: &[(usize, usize)] = if k == l { &[(k, k)] } else { &[(k, l), (l, k)] };
        for u in &uses.blocks {
            for &(kk, ll) in pairs {
                for &(a, la) in &u.lcols[kk] {
                    let ga = u.r0 + a;
                    for &(bb, rb) in &u.rrows[ll] {
                        let gb = u.c0 + bb;
                        if ga <= gb {
                            self.col.add(
                                u.row_off + svec_index(ga, gb),
                                -u.coef * la * rb * svec_scale(ga, gb),
                            );
                        }
                    }
                }
            }
        }
        for (r, coef, w) in &uses.traces {
            let c = trace_coef(*coef, w, (k, l));
            if c != 0.0 {
                self.col.add(*r, -c);
            }
        }
        self.q[j] = uses
            .obj
            .iter()
            .map(|(c, w)| trace_coef(*c, w, (k, l)))
            .sum();
        self.close();
    }

    /// The column of a scalar unknown at position `j`.
    fn scalar_column(&mut self, uses: &ScalarUses, j: usize) {
        for u in &uses.blocks {
            for bb in 0..u.mat.ncols() {
                for a in 0..u.mat.nrows() {
                    let (ga, gb) = (u.r0 + a, u.c0 + bb);
                    if ga <= gb && u.mat[(a, bb)] != 0.0 {
                        self.col.add(
                            u.row_off + svec_index(ga, gb),
                            -u.mat[(a, bb)] * svec_scale(ga, gb),
                        );
                    }
                }
            }
        }
        for &(row_off, dim) in &uses.shifts {
            for i in 0..dim {
                self.col.add(row_off + svec_index(i, i), 1.0);
            }
        }
        for &(r, c) in &uses.rows {
            self.col.add(r, -c);
        }
        self.q[j] = uses.obj;
        self.close();
    }
}

/// Lower `p` to Clarabel's form: the offsets of the unknowns, the rows of every constraint
/// (first pass), then the columns of A (second pass).
pub fn lower(p: &Problem) -> Lowered {
    let mut sym_offsets = Vec::with_capacity(p.sym_sizes.len());
    let mut n = 0;
    for &s in &p.sym_sizes {
        sym_offsets.push(n);
        n += svec_len(s);
    }
    let scalar_offset = n;
    n += p.n_scalars;
    let mut uses = Uses {
        sym: p.sym_sizes.iter().map(|_| SymUses::default()).collect(),
        scalar: (0..p.n_scalars).map(|_| ScalarUses::default()).collect(),
        b: Vec::new(),
    };
    let (cones, lmi_rows, m) = rows(p, &mut uses);
    let mut columns = Columns::new(n, m);
    for (v, su) in uses.sym.iter().enumerate() {
        for l in 0..p.sym_sizes[v] {
            for k in 0..=l {
                columns.sym_column(su, (k, l), sym_offsets[v] + svec_index(k, l));
            }
        }
    }
    for (s, su) in uses.scalar.iter().enumerate() {
        columns.scalar_column(su, scalar_offset + s);
    }
    Lowered {
        a: CscMatrix::new(m, n, columns.colptr, columns.rowval, columns.nzval),
        b: uses.b,
        q: columns.q,
        q0: p.objective.constant,
        cones,
        sym_offsets,
        scalar_offset,
        lmi_rows,
    }
}
