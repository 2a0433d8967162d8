//! Export in SDPA sparse format (`.dat-s`), so that any problem can be cross-solved with
//! another solver (CSDP and SDPA are packaged by Debian).
//!
//! SDPA's primal problem is `min c^T x  s.t.  sum_i x_i F_i - F_0 >= 0` (block diagonal).
//! The export goes through the same lowering as the solve ([`crate::lower`]): a PSD row block
//! `s = b - A x` with `s = svec(S)` gives `F_0 = -smat(b)` and `F_i = -smat(A e_i)`; scalar
//! inequalities become one diagonal block (negative size in `bLOCKsTRUCT`), and each equality
//! `r(x) = 0` becomes the pair `r(x) >= 0`, `-r(x) >= 0` in that block. Values are written
//! in Rust's shortest round-trip form; off-diagonal entries are unscaled from the `sqrt 2`
//! convention, which may move them by one rounding. The objective's constant term is written
//! as a comment.
//!
//! Cross-check (documented command): `apt-get install coinor-csdp`, then
//! `csdp problem.dat-s problem.sol`; CSDP solves the SDPA dual pair and prints
//! "Dual objective value", which equals this crate's optimum of `q^T x` (add the constant).

use crate::error::SdpError;
use crate::lower::lower;
use crate::problem::Problem;
use clarabel::solver::SupportedConeT;
use std::io::Write;

/// Write `p` in SDPA sparse format to `out`.
pub fn write_sdpa(p: &Problem, out: &mut dyn Write) -> Result<(), SdpError> {
    let low = lower(p);
    let io = |e: std::io::Error| SdpError::Io(format!("writing the SDPA file failed: {e}"));
    let n = low.q.len();
    // Row ranges of each cone.
    let mut psd = Vec::new(); // (first row, side)
    let mut zero_rows = Vec::new();
    let mut nonneg_rows = Vec::new();
    let mut row = 0;
    for c in &low.cones {
        match c {
            SupportedConeT::ZeroConeT(k) => {
                zero_rows.extend(row..row + k);
                row += k;
            }
            SupportedConeT::NonnegativeConeT(k) => {
                nonneg_rows.extend(row..row + k);
                row += k;
            }
            SupportedConeT::PSDTriangleConeT(d) => {
                psd.push((row, *d));
                row += d * (d + 1) / 2;
            }
            other => return Err(SdpError::Solver(format!("cone {other:?} has no SDPA form"))),
        }
    }
    // Diagonal block entries: (row, sign) for each diagonal position.
    let mut diag: Vec<(usize, f64)> = Vec::new();
    for &r in &zero_rows {
        diag.push((r, 1.0));
        diag.push((r, -1.0));
    }
    for &r in &nonneg_rows {
        diag.push((r, 1.0));
    }
    // Map each row to (block number, i, j, unscale factor) or diagonal positions.
    let mut row_map: Vec<Vec<(usize, usize, usize, f64)>> = vec![Vec::new(); low.b.len()];
    for (k, &(r0, d)) in psd.iter().enumerate() {
        for j in 0..d {
            for i in 0..=j {
                let s = crate::svec::svec_scale(i, j);
                row_map[r0 + crate::svec::svec_index(i, j)].push((k + 1, i + 1, j + 1, 1.0 / s));
            }
        }
    }
    let diag_block = psd.len() + 1;
    for (pos, &(r, sign)) in diag.iter().enumerate() {
        row_map[r].push((diag_block, pos + 1, pos + 1, sign));
    }
    writeln!(
        out,
        "\"sdp crate export (delaycert): min c^T x s.t. sum x_i F_i - F_0 >= 0"
    )
    .map_err(io)?;
    writeln!(out, "\"objective constant term {} (not part of c)", low.q0).map_err(io)?;
    writeln!(out, "{n} = mDIM").map_err(io)?;
    let nblocks = psd.len() + usize::from(!diag.is_empty());
    writeln!(out, "{nblocks} = nBLOCK").map_err(io)?;
    let mut structure: Vec<String> = psd.iter().map(|&(_, d)| d.to_string()).collect();
    if !diag.is_empty() {
        structure.push(format!("-{}", diag.len()));
    }
    writeln!(out, "{} = bLOCKsTRUCT", structure.join(" ")).map_err(io)?;
    let c: Vec<String> = low.q.iter().map(|v| format!("{v}")).collect();
    writeln!(out, "{}", c.join(" ")).map_err(io)?;
    // F_0 = -smat(b).
    for (r, &bv) in low.b.iter().enumerate() {
        if bv != 0.0 {
            for &(blk, i, j, f) in &row_map[r] {
                writeln!(out, "0 {blk} {i} {j} {}", -bv * f).map_err(io)?;
            }
        }
    }
    // F_i = -smat(A e_i).
    let a = &low.a;
    for col in 0..n {
        for idx in a.colptr[col]..a.colptr[col + 1] {
            let (r, v) = (a.rowval[idx], a.nzval[idx]);
            for &(blk, i, j, f) in &row_map[r] {
                writeln!(out, "{} {blk} {i} {j} {}", col + 1, -v * f).map_err(io)?;
            }
        }
    }
    Ok(())
}

/// Write `p` in SDPA sparse format to the file at `path`.
pub fn write_sdpa_file(p: &Problem, path: &std::path::Path) -> Result<(), SdpError> {
    let f = std::fs::File::create(path)
        .map_err(|e| SdpError::Io(format!("cannot create {}: {e}", path.display())))?;
    let mut w = std::io::BufWriter::new(f);
    write_sdpa(p, &mut w)?;
    w.flush()
        .map_err(|e| SdpError::Io(format!("cannot write {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BlockMatrix, MatExpr, ScalarExpr, Sense};
    use faer::mat;

    #[test]
    fn small_problem_matches_hand_written_file() {
        // min x + y  s.t.  [[x, 1], [1, y]] >= 0,  x >= 0.5 (as x - 0.5 >= 0),  x - y = 0.
        let mut p = Problem::new();
        let x = p.scalar_var();
        let y = p.scalar_var();
        let s = MatExpr::scalar_times(x, &mat![[1.0, 0.0], [0.0, 0.0]])
            + MatExpr::scalar_times(y, &mat![[0.0, 0.0], [0.0, 1.0]])
            + MatExpr::constant(&mat![[0.0, 1.0], [1.0, 0.0]]);
        p.add_lmi(
            "S",
            BlockMatrix::single(s).unwrap(),
            Sense::PositiveSemidefinite,
        )
        .unwrap();
        p.add_nonnegative(ScalarExpr::scalar(x) - ScalarExpr::constant(0.5))
            .unwrap();
        p.add_equality(ScalarExpr::scalar(x) - ScalarExpr::scalar(y))
            .unwrap();
        p.minimize(ScalarExpr::scalar(x) + ScalarExpr::scalar(y))
            .unwrap();
        let mut buf = Vec::new();
        write_sdpa(&p, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        // Hand-written: block 1 is S = x F1 + y F2 - F0 with F0 = [[0,-1],[-1,0]]; block 2 is
        // diagonal: (x - y), -(x - y), (x - 0.5).
        let want = "\"sdp crate export (delaycert): min c^T x s.t. sum x_i F_i - F_0 >= 0\n\
\"objective constant term 0 (not part of c)\n\
2 = mDIM\n\
2 = nBLOCK\n\
2 -3 = bLOCKsTRUCT\n\
1 1\n\
0 2 3 3 0.5\n\
0 1 1 2 -1\n\
1 2 1 1 1\n\
1 2 2 2 -1\n\
1 2 3 3 1\n\
1 1 1 1 1\n\
2 2 1 1 -1\n\
2 2 2 2 1\n\
2 1 2 2 1\n";
        assert_eq!(text, want);
    }
}
