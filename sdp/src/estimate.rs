//! What solving a [`Problem`] will cost, estimated before anything is lowered or allocated:
//! the problem Clarabel will really factor (scalar unknowns, PSD cones after its chordal
//! decomposition, the KKT system and its LDL^T factor), its peak memory and a rough time.
//! [`crate::solve()`] and [`crate::strictly_feasible`] use it to refuse a problem whose estimate
//! exceeds [`SolverSettings::max_memory_bytes`] with [`crate::SdpError::TooLarge`], before
//! they allocate anything for it.
//!
//! Where the memory goes (Clarabel 0.11): a PSD cone of side d has `s = d (d + 1) / 2` slack
//! entries, and its scaling block is a *dense* `s x s` matrix, held by the cone (`Hs`), by the
//! KKT matrix (its upper triangle, with an index map) and by the factor. Eliminating that block
//! also fills the factor between the cone's rows and every unknown the cone touches, and the
//! unknowns that share a cone end up coupled densely. The model counts these terms from the
//! problem's structure; its byte and time coefficients were fitted on eq. 66 problems (Tao et
//! al. 2025) with N = 5 to 81 states and on dense LMIs, measured with `benches/memory.rs`
//! (table and fit in `sdp/README.md`). On that table the estimate is never below the measured
//! peak and at most [`OVERESTIMATE_FACTOR`] above it (for peaks above 8 MiB).
//!
//! The chordal decomposition is predicted the way Clarabel computes it, on a compressed
//! pattern. Each term `c L X R` of an LMI block can only fill the rectangle (nonzero rows of L)
//! x (nonzero columns of R), so the LMI's aggregate sparsity is contained in a union of a few
//! rectangles; indices that lie in the same rectangles are interchangeable and form one class.
//! On the class graph the analysis follows Clarabel's: AMD ordering (indices of degree above
//! `max(16, 10 sqrt(d))` are "dense" and ordered last, indistinguishable indices are
//! eliminated together), the maximal cliques of the chordal extension, the clique-graph merge
//! rule (merge two overlapping cliques while `|C1|^3 + |C2|^3 >= |C1 u C2|^3`), a clique tree
//! of maximal overlaps (its overlaps become extra unknowns in Clarabel's compact form), and one
//! artificial two-index clique per extra connected component. The rectangles contain the true
//! pattern, so the predicted cliques are never smaller than the true ones; where the
//! compression does not apply (more than [`MAX_RECTANGLES`] distinct rectangles or
//! [`MAX_CLASSES`] classes in one LMI, or a class whose indices are not adjacent to each other)
//! the LMI is taken as one undecomposed cone. Both only overestimate.
//!
//! Cost: one pass over the coefficient matrices of each term (20-150 microseconds for eq. 66
//! with N = 5 to 119); the allocations are bitsets of the LMI side and per-class and
//! per-clique lists, nothing of the size of the lowered problem.

use crate::expr::{ScalarTerm, Term};
use crate::problem::Problem;
use crate::solve::{KktSolver, SolverSettings, StrictSettings};
use crate::svec::svec_len;
use faer::Mat;

/// Distinct rectangles (term supports) per LMI above which its decomposition is not predicted
/// (the LMI counts as one dense cone; an overestimate).
pub const MAX_RECTANGLES: usize = 64;
/// Index classes per LMI above which its decomposition is not predicted (one dense cone).
pub const MAX_CLASSES: usize = 64;
/// Interior-point iterations assumed by [`Estimate::seconds`]: eq. 66 solves take 10-19
/// (measured, `sdp/README.md`); a retry or a harder problem can take more.
pub const TYPICAL_ITERATIONS: u32 = 20;
/// On the calibration table of `sdp/README.md` the estimate is at least the measured peak
/// memory and at most this many times it (measured: 1.03 to 1.52 for every solve whose peak
/// is above 8 MiB).
pub const OVERESTIMATE_FACTOR: f64 = 1.6;

// Memory model (bytes, fitted on the table of `sdp/README.md`, faer's KKT solver):
//   BASE + DENSE * dense_entries + FACTOR * factor_nnz,
// the dense cone blocks (Clarabel's `Hs`, the KKT matrix's copy of their upper triangle with
// its index map, and their share of the factor and of faer's supernodal workspace) and the
// fill of the factor outside them. QDLDL's simplicial factor was measured at 0.85 x faer's
// memory; its estimate is the faer estimate times QDLDL_SCALE, which keeps it above every
// QDLDL measurement.
const BASE_BYTES: f64 = 8.0 * 1024.0 * 1024.0;
const BYTES_PER_DENSE_ENTRY: f64 = 78.0;
const BYTES_PER_FACTOR_NONZERO: f64 = 6.75;
const QDLDL_SCALE: f64 = 0.7;
// Time model: seconds per floating-point operation of one factorisation, fitted on the 2-core
// development machine (one thread; faer ~3e-11, QDLDL about 8 x slower), and the setup
// (chordal decomposition, KKT assembly, symbolic factorisation) in units of one iteration.
const SECONDS_PER_FLOP_FAER: f64 = 3.0e-11;
const SECONDS_PER_FLOP_QDLDL: f64 = 2.5e-10;
const SETUP_ITERATIONS: f64 = 2.0;

/// The estimated size and cost of solving one problem with given settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Scalar unknowns Clarabel solves for: the problem's unknowns, the margin variable of
    /// [`crate::strictly_feasible`], and the overlap unknowns of the chordal decomposition.
    pub unknowns: usize,
    /// Constraint rows after the decomposition (every cone's slack entries).
    pub constraint_rows: usize,
    /// Side of every PSD cone Clarabel is predicted to work with, in problem order (an LMI
    /// that the chordal decomposition splits contributes one cone per clique).
    pub psd_cones: Vec<usize>,
    /// Side of each LMI as written (before the decomposition).
    pub lmi_sides: Vec<usize>,
    /// True when at least one LMI is predicted to be split by the chordal decomposition.
    pub decomposed: bool,
    /// Side of the KKT system (`unknowns + constraint_rows`).
    pub kkt_dim: usize,
    /// Nonzeros of the KKT matrix's upper triangle (an upper bound: structural).
    pub kkt_nnz: u64,
    /// Entries of the dense cone blocks held as full matrices (`sum s^2`, s = d (d + 1) / 2).
    pub dense_entries: u64,
    /// Predicted nonzeros of the LDL^T factor of the KKT matrix.
    pub factor_nnz: u64,
    /// Predicted floating-point operations of one factorisation.
    pub flops_per_iteration: f64,
    /// Estimated peak memory of the solve, bytes.
    pub peak_bytes: u64,
    /// Estimated time of one interior-point iteration, seconds (rough: the development
    /// machine, one thread).
    pub seconds_per_iteration: f64,
    /// Estimated time of a solve: setup plus [`TYPICAL_ITERATIONS`] iterations, seconds.
    pub seconds: f64,
}

/// Estimate solving `p` with [`crate::solve()`].
pub fn estimate(p: &Problem, settings: &SolverSettings) -> Estimate {
    estimate_with(p, settings, Form::AsGiven)
}

/// Estimate solving `p` with [`crate::strictly_feasible`] (its margin variable and the bound
/// `t <= margin_cap` included).
pub fn estimate_strict(p: &Problem, settings: &StrictSettings) -> Estimate {
    estimate_with(p, &settings.solver, Form::Strict)
}

/// `bytes` for a person: `812 B`, `43.5 MiB`, `18.3 GiB` (powers of 1024, one decimal).
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut v = bytes as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// A key of an unknown family: a matrix variable (by id) or a scalar variable (by id).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum VarKey {
    Sym(usize),
    Scalar(usize),
}

/// A small bitset over the indices of one block.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Bits(Vec<u64>);

impl Bits {
    fn empty(n: usize) -> Bits {
        Bits(vec![0; n.div_ceil(64)])
    }
    fn full(n: usize) -> Bits {
        let mut b = Bits::empty(n);
        for i in 0..n {
            b.set(i);
        }
        b
    }
    fn set(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }
    fn get(&self, i: usize) -> bool {
        self.0[i / 64] >> (i % 64) & 1 == 1
    }
    fn is_empty(&self) -> bool {
        self.0.iter().all(|&w| w == 0)
    }
}

/// Nonzero rows of `m` and its number of nonzeros.
fn row_support(m: &Mat<f64>) -> (Bits, u64) {
    let mut b = Bits::empty(m.nrows());
    let mut nnz = 0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)] != 0.0 {
                b.set(i);
                nnz += 1;
            }
        }
    }
    (b, nnz)
}

/// Nonzero columns of `m` and its number of nonzeros.
fn col_support(m: &Mat<f64>) -> (Bits, u64) {
    let mut b = Bits::empty(m.ncols());
    let mut nnz = 0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)] != 0.0 {
                b.set(j);
                nnz += 1;
            }
        }
    }
    (b, nnz)
}

/// The rectangle `rows x cols` of block `(bi, bj)` that some terms can fill, and their
/// unknowns.
struct Rect {
    bi: usize,
    bj: usize,
    rows: Bits,
    cols: Bits,
    vars: Vec<VarKey>,
}

/// A PSD cone after the predicted decomposition: its side and the unknowns it touches.
struct Cone {
    side: usize,
    vars: Vec<VarKey>,
}

/// One LMI after the predicted decomposition.
struct LmiShape {
    cones: Vec<Cone>,
    /// Sides of the overlaps (clique-tree separators) that become extra unknowns.
    overlaps: Vec<usize>,
    /// Structural nonzeros of the LMI's rows of A (an upper bound).
    nnz: u64,
}

fn add_var(vars: &mut Vec<VarKey>, v: VarKey) {
    if let Err(pos) = vars.binary_search(&v) {
        vars.insert(pos, v);
    }
}

/// The rectangles of an LMI (upper block triangle), merged when equal, and the structural
/// nonzeros of its rows of A.
fn rectangles(m: &crate::problem::BlockMatrix) -> (Vec<Rect>, u64) {
    let mut rects: Vec<Rect> = Vec::new();
    let mut nnz = 0u64;
    let push = |rects: &mut Vec<Rect>, r: Rect| {
        if r.rows.is_empty() || r.cols.is_empty() {
            return;
        }
        if let Some(q) = rects
            .iter_mut()
            .find(|q| q.bi == r.bi && q.bj == r.bj && q.rows == r.rows && q.cols == r.cols)
        {
            for v in r.vars {
                add_var(&mut q.vars, v);
            }
        } else {
            rects.push(r);
        }
    };
    for (i, row) in m.blocks.iter().enumerate() {
        for (j, e) in row.iter().enumerate().skip(i) {
            let (ni, nj) = (m.sizes[i], m.sizes[j]);
            for t in &e.terms {
                let r = match t {
                    Term::Var {
                        left, var, right, ..
                    } => {
                        let (rows, nl) = match left {
                            Some(l) => row_support(l),
                            None => (Bits::full(ni), var.n as u64),
                        };
                        let (cols, nr) = match right {
                            Some(r) => col_support(r),
                            None => (Bits::full(nj), var.n as u64),
                        };
                        // Unknown X[k, l] reaches the entries (L e_k)(e_l^T R) and
                        // (L e_l)(e_k^T R): summed over k <= l, at most nnz(L) nnz(R).
                        nnz = nnz.saturating_add(nl.saturating_mul(nr));
                        Rect {
                            bi: i,
                            bj: j,
                            rows,
                            cols,
                            vars: vec![VarKey::Sym(var.id)],
                        }
                    }
                    Term::Scalar { var, mat } => {
                        let (rows, n) = row_support(mat);
                        nnz = nnz.saturating_add(n);
                        Rect {
                            bi: i,
                            bj: j,
                            rows,
                            cols: col_support(mat).0,
                            vars: vec![VarKey::Scalar(var.id)],
                        }
                    }
                };
                push(&mut rects, r);
            }
            if let Some(c) = &e.constant {
                push(
                    &mut rects,
                    Rect {
                        bi: i,
                        bj: j,
                        rows: row_support(c).0,
                        cols: col_support(c).0,
                        vars: vec![],
                    },
                );
            }
        }
    }
    (rects, nnz)
}

/// Sum of the class sizes in `mask`.
fn weight(mask: u64, sizes: &[usize]) -> usize {
    let mut w = 0;
    let mut m = mask;
    while m != 0 {
        w += sizes[m.trailing_zeros() as usize];
        m &= m - 1;
    }
    w
}

/// The LMI as one dense cone (no decomposition predicted).
fn undecomposed(side: usize, rects: &[Rect], nnz: u64) -> LmiShape {
    let mut vars = Vec::new();
    for r in rects {
        for &v in &r.vars {
            add_var(&mut vars, v);
        }
    }
    LmiShape {
        cones: vec![Cone { side, vars }],
        overlaps: vec![],
        nnz,
    }
}

/// Eliminate `unit` (a set of classes) from the graph `adj` restricted to `alive`: its alive
/// neighbours become pairwise adjacent and `unit` with them is a clique of the chordal
/// extension. Returns the classes still alive.
fn eliminate(unit: u64, alive: u64, adj: &mut [u64], cliques: &mut Vec<u64>) -> u64 {
    let mut nb = 0u64;
    let mut rest = unit;
    while rest != 0 {
        let c = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        nb |= adj[c];
    }
    let nb = nb & alive & !unit;
    cliques.push(nb | unit);
    let mut rest = nb;
    while rest != 0 {
        let x = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        adj[x] |= nb & !(1 << x);
    }
    alive & !unit
}

/// The index classes of an LMI's pattern (indices that every rectangle treats alike) and the
/// graph between them: two classes are adjacent when some rectangle holds one in its rows and
/// the other in its columns.
struct ClassGraph {
    /// Indices in each class.
    sizes: Vec<usize>,
    /// Rectangles whose rows hold the class (bit r).
    rm: Vec<u64>,
    /// Rectangles whose columns hold the class (bit r).
    cm: Vec<u64>,
    /// Adjacency (bit b: adjacent to class b).
    adj: Vec<u64>,
}

impl ClassGraph {
    /// The classes of `m`'s indices and their graph; None when the pattern has too many classes
    /// or a class that would not be a clique (the caller then takes the LMI undecomposed, an
    /// overestimate).
    fn of(m: &crate::problem::BlockMatrix, rects: &[Rect]) -> Option<ClassGraph> {
        // Signature bit 2r: in the rows of rectangle r; bit 2r + 1: in its columns.
        let mut sigs: Vec<u128> = Vec::new();
        let mut sizes: Vec<usize> = Vec::new();
        for (b, &nb) in m.sizes.iter().enumerate() {
            for a in 0..nb {
                let mut sig = 0u128;
                for (r, rect) in rects.iter().enumerate() {
                    if rect.bi == b && rect.rows.get(a) {
                        sig |= 1 << (2 * r);
                    }
                    if rect.bj == b && rect.cols.get(a) {
                        sig |= 1 << (2 * r + 1);
                    }
                }
                match sigs.iter().position(|&s| s == sig) {
                    Some(c) => sizes[c] += 1,
                    None if sigs.len() == MAX_CLASSES => return None,
                    None => {
                        sigs.push(sig);
                        sizes.push(1);
                    }
                }
            }
        }
        let bits = |s: u128, side: u32| -> u64 {
            (0..64).fold(0u64, |acc, r| {
                acc | (((s >> (2 * r + side)) & 1) as u64) << r
            })
        };
        let (rm, cm): (Vec<u64>, Vec<u64>) = sigs.iter().map(|&s| (bits(s, 0), bits(s, 1))).unzip();
        let k = sigs.len();
        let mut adj = vec![0u64; k];
        for a in 0..k {
            // A class whose indices are not adjacent to each other (they are only ever on one
            // side of the rectangles that hold them) would give one clique per index; it is
            // taken as a clique instead (an overestimate), except a single index.
            if sizes[a] > 1 && rm[a] & cm[a] == 0 {
                return None;
            }
            for b in 0..k {
                if a != b && (rm[a] & cm[b] != 0 || cm[a] & rm[b] != 0) {
                    adj[a] |= 1 << b;
                }
            }
        }
        Some(ClassGraph { sizes, rm, cm, adj })
    }

    /// Every class.
    fn all(&self) -> u64 {
        let k = self.sizes.len();
        if k == 64 {
            u64::MAX
        } else {
            (1u64 << k) - 1
        }
    }

    /// Every class is adjacent to every other: Clarabel leaves a dense LMI alone.
    fn complete(&self) -> bool {
        let all = self.all();
        (0..self.sizes.len()).all(|a| self.adj[a] | (1 << a) == all)
    }

    /// The cliques of the elimination Clarabel performs. It orders the pattern with AMD
    /// (SuiteSparse defaults): an index whose degree exceeds max(16, 10 sqrt(side)) is "dense"
    /// and ordered last, and the other indices are ordered on the graph without the dense ones,
    /// where indices that become indistinguishable are eliminated together (mass elimination).
    /// Both are reproduced on the classes: dense classes go last, and non-dense classes with
    /// the same closed neighbourhood among the non-dense ones form one unit, whose clique is the
    /// unit with all its neighbours (dense ones included). Units are taken by minimum fill,
    /// then minimum degree (both without the dense classes), then index.
    fn elimination_cliques(&self, side: usize) -> Vec<u64> {
        let sizes = &self.sizes;
        let mut adj = self.adj.clone();
        let threshold = ((10.0 * (side as f64).sqrt()) as usize).max(16).min(side);
        let mut dense = 0u64;
        for a in 0..sizes.len() {
            if weight(adj[a], sizes) + sizes[a] - 1 > threshold {
                dense |= 1 << a;
            }
        }
        let sparse = self.all() & !dense;
        let mut alive = self.all();
        let mut cliques: Vec<u64> = Vec::new();
        while alive & sparse != 0 {
            let Some(unit) = next_unit(&adj, sizes, alive & sparse) else {
                break;
            };
            alive = eliminate(unit, alive, &mut adj, &mut cliques);
        }
        while alive != 0 {
            let c = alive.trailing_zeros() as usize;
            alive = eliminate(1 << c, alive, &mut adj, &mut cliques);
        }
        cliques
    }

    /// The unknowns of the rectangles class `c` lies in.
    fn class_vars(&self, c: usize, rects: &[Rect]) -> Vec<VarKey> {
        let mut vars = Vec::new();
        for (r, rect) in rects.iter().enumerate() {
            if (self.rm[c] | self.cm[c]) >> r & 1 == 1 {
                for &v in &rect.vars {
                    add_var(&mut vars, v);
                }
            }
        }
        vars
    }
}

/// The classes adjacent to some class of `unit`, outside it.
fn neighbours(unit: u64, adj: &[u64]) -> u64 {
    let mut nb = 0u64;
    let mut rest = unit;
    while rest != 0 {
        let c = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        nb |= adj[c];
    }
    nb & !unit
}

/// The unit AMD eliminates next among the classes `live` (alive and not dense): classes grouped
/// by their closed neighbourhood in `live`, the one of least fill, then least degree, then
/// lowest index.
fn next_unit(adj: &[u64], sizes: &[usize], live: u64) -> Option<u64> {
    let mut units: Vec<(u64, u64)> = Vec::new(); // (closed neighbourhood, unit)
    let mut rest = live;
    while rest != 0 {
        let c = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let closed = (adj[c] | (1 << c)) & live;
        match units.iter_mut().find(|u| u.0 == closed) {
            Some(u) => u.1 |= 1 << c,
            None => units.push((closed, 1 << c)),
        }
    }
    let mut best: Option<(usize, usize, u64)> = None; // (fill, degree, unit)
    for &(_, unit) in &units {
        let nb = neighbours(unit, adj) & live;
        let mut fill = 0usize;
        let mut rest = nb;
        while rest != 0 {
            let x = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            // Pairs (x, y), y after x in nb, that are not adjacent yet.
            let missing = rest & !adj[x];
            fill = fill.saturating_add(sizes[x].saturating_mul(weight(missing, sizes)));
        }
        let key = (fill, weight(nb, sizes), unit);
        if best.is_none_or(|b| {
            (key.0, key.1, key.2.trailing_zeros()) < (b.0, b.1, b.2.trailing_zeros())
        }) {
            best = Some(key);
        }
    }
    best.map(|(_, _, unit)| unit)
}

/// The maximal cliques among `cliques`, then Clarabel's clique-graph merge: the overlapping
/// pair with the largest `|C1|^3 + |C2|^3 - |C1 u C2|^3`, while that is >= 0.
fn merged_cliques(cliques: &[u64], sizes: &[usize]) -> Vec<u64> {
    let mut maximal: Vec<u64> = Vec::new();
    for &c in cliques {
        if !cliques.iter().any(|&d| d != c && c & d == c) && !maximal.contains(&c) {
            maximal.push(c);
        }
    }
    loop {
        let mut best: Option<(i128, usize, usize)> = None;
        for i in 0..maximal.len() {
            for j in i + 1..maximal.len() {
                if maximal[i] & maximal[j] == 0 {
                    continue;
                }
                let cube = |m: u64| (weight(m, sizes) as i128).pow(3);
                let w = cube(maximal[i]) + cube(maximal[j]) - cube(maximal[i] | maximal[j]);
                if best.is_none_or(|b| w > b.0) {
                    best = Some((w, i, j));
                }
            }
        }
        match best {
            Some((w, i, j)) if w >= 0 => {
                let u = maximal[i] | maximal[j];
                maximal.retain(|&c| c & u != c);
                maximal.push(u);
            }
            _ => return maximal,
        }
    }
}

/// The clique tree: a maximum spanning forest of the overlap sizes (Prim). Returns the overlap
/// of each tree edge and the number of trees.
fn clique_forest(maximal: &[u64], sizes: &[usize]) -> (Vec<usize>, usize) {
    let q = maximal.len();
    let mut in_tree = vec![false; q];
    let mut overlaps = Vec::new();
    let mut components = 0usize;
    for start in 0..q {
        if in_tree[start] {
            continue;
        }
        in_tree[start] = true;
        components += 1;
        loop {
            let mut best: Option<(usize, usize)> = None; // (overlap, clique)
            for (a, &ta) in in_tree.iter().enumerate() {
                if !ta {
                    continue;
                }
                for (b, &tb) in in_tree.iter().enumerate() {
                    if tb {
                        continue;
                    }
                    let w = weight(maximal[a] & maximal[b], sizes);
                    if w > 0 && best.is_none_or(|x| w > x.0) {
                        best = Some((w, b));
                    }
                }
            }
            let Some((w, b)) = best else { break };
            in_tree[b] = true;
            overlaps.push(w);
        }
    }
    (overlaps, components)
}

/// Predict how Clarabel's chordal decomposition splits an LMI (see the module text): the index
/// classes and their graph, the elimination's cliques, the merged maximal cliques, the clique
/// forest, one cone per clique.
fn analyse_lmi(m: &crate::problem::BlockMatrix, chordal: bool) -> LmiShape {
    let side = m.dim();
    let (rects, nnz) = rectangles(m);
    if !chordal || side <= 1 || rects.len() > MAX_RECTANGLES {
        return undecomposed(side, &rects, nnz);
    }
    let Some(g) = ClassGraph::of(m, &rects) else {
        return undecomposed(side, &rects, nnz);
    };
    if g.complete() {
        return undecomposed(side, &rects, nnz);
    }
    let maximal = merged_cliques(&g.elimination_cliques(side), &g.sizes);
    if maximal.len() <= 1 {
        return undecomposed(side, &rects, nnz);
    }
    let (mut overlaps, components) = clique_forest(&maximal, &g.sizes);
    // Clarabel connects the components of a disconnected pattern by one artificial link each
    // (an entry between the last index of one component and the next), which makes a clique
    // of two indices overlapping each neighbour in one index.
    let bridges = components.saturating_sub(1);
    overlaps.extend(std::iter::repeat_n(1, 2 * bridges));
    let mut cones: Vec<Cone> = maximal
        .iter()
        .map(|&cl| {
            let mut vars = Vec::new();
            let mut rest = cl;
            while rest != 0 {
                let c = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                for v in g.class_vars(c, &rects) {
                    add_var(&mut vars, v);
                }
            }
            Cone {
                side: weight(cl, &g.sizes),
                vars,
            }
        })
        .collect();
    let all_vars = undecomposed(side, &rects, 0).cones.swap_remove(0).vars;
    cones.extend((0..bridges).map(|_| Cone {
        side: 2,
        vars: all_vars.clone(),
    }));
    LmiShape {
        cones,
        overlaps,
        nnz,
    }
}

/// Union-find root.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Which problem is estimated: `p` as given, or the strict-feasibility problem
/// [`crate::strictly_feasible`] builds from it (one margin unknown `t`, `t <= margin_cap`, every
/// strict LMI shifted by `t I`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Form {
    AsGiven,
    Strict,
}

/// What the rows and cones of a problem add up to, before the factor model.
#[derive(Default)]
struct Tally {
    /// Scalar rows (equalities, inequalities, matrix equalities' zero-cone rows).
    scalar_rows: u64,
    /// Constraint rows in all.
    rows: u64,
    /// Nonzeros of A.
    nnz_a: u64,
    /// Entries of the dense PSD blocks of the KKT system.
    dense: u64,
    /// Their upper triangles.
    hs_triangle: u64,
    /// Fill between the cones and the unknowns they touch.
    cross: u64,
    /// Flops of one factorisation.
    flops: f64,
    /// The side of every PSD cone after the chordal decomposition.
    psd_cones: Vec<usize>,
}

/// Union-find over the matrix variables: the variables of one cone are joined.
fn join(parent: &mut [usize], vars: &[VarKey]) {
    let mut first = None;
    for &v in vars {
        if let VarKey::Sym(id) = v {
            match first {
                None => first = Some(id),
                Some(f) => {
                    let (a, b) = (find(parent, f), find(parent, id));
                    parent[a] = b;
                }
            }
        }
    }
}

/// The scalar rows and the matrix equalities: their rows and nonzeros, and the variables the
/// equalities couple.
fn scalar_part(p: &Problem, form: Form, parent: &mut [usize], t: &mut Tally) {
    let sv = |n: usize| svec_len(n) as u64;
    // Scalar rows: equalities, inequalities (and t <= margin_cap).
    t.scalar_rows = (p.equalities.len() + p.nonneg.len()) as u64 + u64::from(form == Form::Strict);
    for e in p.equalities.iter().chain(&p.nonneg) {
        for term in &e.terms {
            t.nnz_a = t.nnz_a.saturating_add(match term {
                ScalarTerm::Trace { var, .. } => sv(var.n),
                ScalarTerm::Scalar { .. } => 1,
            });
        }
    }
    for m in &p.mat_equalities {
        let shape = analyse_lmi(m, false);
        t.scalar_rows = t.scalar_rows.saturating_add(sv(m.dim()));
        t.nnz_a = t.nnz_a.saturating_add(shape.nnz);
        for c in &shape.cones {
            join(parent, &c.vars);
        }
    }
    t.rows = t.scalar_rows;
}

/// The cones of every LMI (`shapes`, with whether each is shifted by the margin): rows,
/// nonzeros, dense blocks, fill and flops; each LMI's overlap unknowns join the component of
/// its variables (`comp`, unknowns per component), or `loose` when it has none. Returns the
/// loose overlap unknowns.
fn cone_part(
    p: &Problem,
    shapes: &[(LmiShape, bool)],
    parent: &mut [usize],
    comp: &mut [u64],
    t: &mut Tally,
) -> u64 {
    let sv = |n: usize| svec_len(n) as u64;
    let var_len = |v: VarKey| -> u64 {
        match v {
            VarKey::Sym(id) => sv(p.sym_sizes[id]),
            VarKey::Scalar(_) => 1,
        }
    };
    let mut loose_overlaps = 0u64;
    for (shape, shifted) in shapes {
        let own_overlaps: u64 = shape.overlaps.iter().map(|&o| sv(o)).sum();
        let root = shape
            .cones
            .iter()
            .flat_map(|c| c.vars.iter())
            .find_map(|&v| match v {
                VarKey::Sym(id) => Some(id),
                VarKey::Scalar(_) => None,
            })
            .map(|id| find(parent, id));
        match root {
            Some(r) => comp[r] = comp[r].saturating_add(own_overlaps),
            None => loose_overlaps = loose_overlaps.saturating_add(own_overlaps),
        }
        t.nnz_a = t
            .nnz_a
            .saturating_add(shape.nnz)
            .saturating_add(2 * own_overlaps);
        for c in &shape.cones {
            let s = sv(c.side);
            t.psd_cones.push(c.side);
            t.rows = t.rows.saturating_add(s);
            t.dense = t.dense.saturating_add(s.saturating_mul(s));
            t.hs_triangle = t.hs_triangle.saturating_add(s.saturating_mul(s + 1) / 2);
            let touched: u64 = c.vars.iter().map(|&v| var_len(v)).sum::<u64>()
                + u64::from(*shifted)
                + own_overlaps;
            t.cross = t.cross.saturating_add(s.saturating_mul(touched));
            if *shifted {
                t.nnz_a = t.nnz_a.saturating_add(c.side as u64);
            }
            let (sf, tf) = (s as f64, touched as f64);
            t.flops += sf * sf * sf / 3.0 + sf * sf * tf;
        }
    }
    loose_overlaps
}

/// The estimate of `p` (or of its strict-feasibility form) solved with `settings`: the rows and
/// cones, the unknowns coupled through the cones, then the factor, memory and time models.
fn estimate_with(p: &Problem, settings: &SolverSettings, form: Form) -> Estimate {
    let sv = |n: usize| svec_len(n) as u64;
    let n_sym = p.sym_sizes.len();
    let margin_vars = u64::from(form == Form::Strict);
    let mut tally = Tally::default();
    let mut parent: Vec<usize> = (0..n_sym).collect();
    scalar_part(p, form, &mut parent, &mut tally);
    let mut shapes = Vec::with_capacity(p.lmis.len());
    for l in &p.lmis {
        let shape = analyse_lmi(&l.matrix, settings.chordal_decomposition);
        for c in &shape.cones {
            join(&mut parent, &c.vars);
        }
        shapes.push((shape, form == Form::Strict && l.sense.strict()));
    }
    let overlap_vars: u64 = shapes
        .iter()
        .flat_map(|(s, _)| s.overlaps.iter())
        .map(|&o| sv(o))
        .sum();
    let unknowns = p.n_unknowns() as u64 + margin_vars + overlap_vars;
    // Unknowns per component of the matrix variables coupled through cones; overlap unknowns
    // join the component of their LMI.
    let mut comp = vec![0u64; n_sym];
    for id in 0..n_sym {
        let r = find(&mut parent, id);
        comp[r] = comp[r].saturating_add(sv(p.sym_sizes[id]));
    }
    let loose_overlaps = cone_part(p, &shapes, &mut parent, &mut comp, &mut tally);
    // Dense coupling of the unknowns that share cones, and the scalar unknowns and scalar
    // rows, which are dense rows of the factor.
    let mut coupled = 0u64;
    for (id, &c) in comp.iter().enumerate() {
        if find(&mut parent, id) == id {
            coupled = coupled.saturating_add(c.saturating_mul(c + 1) / 2);
            tally.flops += (c as f64).powi(3) / 3.0;
        }
    }
    coupled = coupled.saturating_add(loose_overlaps.saturating_mul(loose_overlaps + 1) / 2);
    let Tally {
        scalar_rows,
        rows,
        nnz_a,
        dense,
        hs_triangle,
        cross,
        flops,
        psd_cones,
    } = tally;
    let dense_rows = (p.n_scalars as u64 + margin_vars)
        .saturating_add(scalar_rows)
        .saturating_mul(unknowns.saturating_add(scalar_rows));
    let kkt_dim = unknowns.saturating_add(rows);
    let kkt_nnz = unknowns
        .saturating_add(nnz_a)
        .saturating_add(hs_triangle)
        .saturating_add(scalar_rows);
    let factor_nnz = hs_triangle
        .saturating_add(cross)
        .saturating_add(coupled)
        .saturating_add(dense_rows);
    let (scale, per_flop) = match settings.kkt {
        KktSolver::FaerSupernodal => (1.0, SECONDS_PER_FLOP_FAER),
        KktSolver::Qdldl => (QDLDL_SCALE, SECONDS_PER_FLOP_QDLDL),
    };
    let peak = BASE_BYTES
        + scale
            * (BYTES_PER_DENSE_ENTRY * dense as f64 + BYTES_PER_FACTOR_NONZERO * factor_nnz as f64);
    let seconds_per_iteration = per_flop * flops;
    let iterations = f64::from(settings.max_iter.min(TYPICAL_ITERATIONS));
    Estimate {
        unknowns: usize::try_from(unknowns).unwrap_or(usize::MAX),
        constraint_rows: usize::try_from(rows).unwrap_or(usize::MAX),
        lmi_sides: p.lmis.iter().map(|l| l.matrix.dim()).collect(),
        decomposed: shapes.iter().any(|(s, _)| s.cones.len() > 1),
        psd_cones,
        kkt_dim: usize::try_from(kkt_dim).unwrap_or(usize::MAX),
        kkt_nnz,
        dense_entries: dense,
        factor_nnz,
        flops_per_iteration: flops,
        peak_bytes: if peak >= u64::MAX as f64 {
            u64::MAX
        } else {
            peak as u64
        },
        seconds_per_iteration,
        seconds: seconds_per_iteration * (iterations + SETUP_ITERATIONS),
    }
}
