//! The tick program in the form the dense interior-point method solves, read from the
//! Clarabel program ([`ConicProblem`](super::super::problem::ConicProblem)) it mirrors:
//!
//! ```text
//!   min_y  ½ yᵀ P y + qᵀ y + Σₖ λₖ (−ln(cₖ − aₖᵀ y))   s.t.  G y ≤ h
//! ```
//!
//! `y` is Clarabel's `x` without the barrier epigraph variables `t` (each `t ≥ −ln(arg)`
//! with cost `λ = q_t > 0` is the log term itself at the optimum), ordered with the L1
//! epigraph variables first (their block of the Newton matrix is diagonal, see
//! [`super::cholesky`]), then the velocities, then the rest (`h`, `r̃`). The first
//! [`DenseProgram::m_lin`] rows of `G y ≤ h` are Clarabel's nonnegative rows; after them
//! comes one row `aₖᵀ y ≤ cₖ` per log term (the third row of its exponential cone),
//! whose slack `sₖ = cₖ − aₖᵀy` is the log's argument: the interior-point method holds
//! `sₖ zₖ = λₖ` on these rows, which is the log term's stationarity (`zₖ = λₖ/sₖ`).
//! The pattern is taken once from the CSC matrices; each tick only copies values through
//! the stored indices, so the two solvers always see the same numbers.

use clarabel::algebra::CscMatrix;

use super::super::problem::Layout;

/// One log term `λ (−ln(c − aᵀ y))`: a joint-limit or heading barrier.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LogTerm {
    /// Clarabel variable `t` of the cone (its cost is `λ`).
    pub t: usize,
    /// Row of the cone's first component in Clarabel's `A`, `b`.
    pub cone_row: usize,
}

/// A run of consecutive rows of `G` with the same number of entries this tick: rows
/// `first_row .. first_row + rows`, each `len` entries, from `first_entry` on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Run {
    pub first_row: usize,
    pub rows: usize,
    pub first_entry: usize,
    pub len: usize,
}

/// `for_each_row!(prog, |i, row| body)` runs `body` for every row `i` of `G` in order,
/// `row` its entries `(column, value)`: the arithmetic of a loop over
/// [`DenseProgram::row`]. Most rows hold one or two entries (bounds, log terms, L1 and
/// acceleration rows), consecutive rows mostly the same number: for a run of rows of
/// one or two entries each, `body` is expanded with `row` a slice of that constant
/// length, which the compiler unrolls, instead of a loop set up per row. A macro, not
/// a function taking a closure: the body must be inlined in each of the three loops,
/// which the compiler declined for the larger closures.
macro_rules! for_each_row {
    ($prog:expr, |$i:ident, $row:ident| $body:block) => {{
        let (runs, entries) = $prog.runs();
        for run in runs {
            let e0 = run.first_entry;
            match run.len {
                1 => {
                    for k in 0..run.rows {
                        let $i = run.first_row + k;
                        let $row = &entries[e0 + k..e0 + k + 1];
                        $body
                    }
                }
                2 => {
                    for k in 0..run.rows {
                        let $i = run.first_row + k;
                        let $row = &entries[e0 + 2 * k..e0 + 2 * k + 2];
                        $body
                    }
                }
                len => {
                    for k in 0..run.rows {
                        let $i = run.first_row + k;
                        let e = e0 + len * k;
                        let $row = &entries[e..e + len];
                        $body
                    }
                }
            }
        }
    }};
}
pub(crate) use for_each_row;

/// The program's pattern and its values this tick (allocated once per layout).
#[derive(Debug, Clone)]
pub(crate) struct DenseProgram {
    /// Clarabel variables.
    pub nx: usize,
    /// Reduced variables `y`.
    pub ny: usize,
    /// Velocities (they are `y[nl1 .. nl1 + nv]`).
    pub nv: usize,
    /// L1 epigraph variables (`y[..nl1]`).
    pub nl1: usize,
    /// Clarabel index of each `y`.
    pub y_to_x: Vec<usize>,
    /// Clarabel's nonnegative rows (the first rows of `G`).
    pub m_lin: usize,
    /// Rows of `G`: the nonnegative rows, then one per log term.
    pub m: usize,
    /// Clarabel rows in all (for the dual and slack vectors).
    pub m_total: usize,
    /// CSR of `G` this tick, its zero entries left out (unused damper rows are
    /// `0ᵀv ≤ 1`, a velocity a row does not involve has an explicit zero): row `i` has
    /// entries `row_ptr[i]..row_ptr[i+1]` of `entries`.
    row_ptr: Vec<usize>,
    /// Column (`y` index) and value of each entry of `G` this tick, side by side: the
    /// interior-point method's loops over rows read both at once, through one slice.
    entries: Vec<(usize, f64)>,
    /// The rows this tick as runs of equal length (see [`for_each_row!`]).
    runs: Vec<Run>,
    /// The pattern's CSR (every entry of Clarabel's `A` in these rows).
    pattern_ptr: Vec<usize>,
    /// Column of each pattern entry.
    pattern_col: Vec<usize>,
    /// Its index in Clarabel's `A.nzval`.
    g_nz: Vec<usize>,
    /// Right-hand side `h` this tick.
    pub h: Vec<f64>,
    /// Entries of `P` as `(i, j)` in `y`, `i ≥ j` (lower triangle).
    pub p_at: Vec<(usize, usize)>,
    /// Index of each in Clarabel's `P.nzval` (upper triangle).
    p_nz: Vec<usize>,
    /// Values of `P` this tick.
    pub p: Vec<f64>,
    /// Linear cost `q` (in `y`) this tick.
    pub q: Vec<f64>,
    /// The log terms (row `m_lin + k` of `G` is term `k`'s).
    pub logs: Vec<LogTerm>,
    /// `λₖ` this tick.
    pub lambda: Vec<f64>,
}

impl DenseProgram {
    /// Reads the pattern of the program laid out as `layout` with constraint matrix `a`
    /// and cost matrix `p` (upper triangle). `None` when the pattern is not the tick
    /// program's (an exponential cone whose first two rows are not `(−t, 1)`, a velocity
    /// in a cone's first rows, a cost on `t` in `P`): the caller then keeps Clarabel.
    pub fn new(layout: &Layout, p: &CscMatrix<f64>, a: &CscMatrix<f64>) -> Option<Self> {
        let nx = layout.nx;
        let mut t_vars: Vec<usize> = (0..layout.barriers.len()).map(|k| layout.t0 + k).collect();
        if layout.heading {
            t_vars.push(layout.tb);
        }
        // y order: L1 epigraphs, velocities, the rest.
        let nl1 = layout.l1.len();
        let mut y_to_x: Vec<usize> = (layout.a0..layout.a0 + nl1).collect();
        y_to_x.extend(0..layout.nv);
        y_to_x.extend((0..nx).filter(|c| {
            !(c < &layout.nv || (layout.a0..layout.a0 + nl1).contains(c) || t_vars.contains(c))
        }));
        let ny = y_to_x.len();
        let mut x_to_y = vec![None; nx];
        for (yi, &xi) in y_to_x.iter().enumerate() {
            x_to_y[xi] = Some(yi);
        }
        let m_lin = layout.n_lin;
        let n_cones = t_vars.len();
        let m = m_lin + n_cones;
        let m_total = m_lin + 3 * n_cones;
        if a.m != m_total || a.n != nx || p.n != nx {
            return None;
        }
        // Cone k occupies Clarabel rows m_lin + 3k .. m_lin + 3k + 3.
        let cone_of_row = |r: usize| (r >= m_lin).then(|| ((r - m_lin) / 3, (r - m_lin) % 3));

        let mut rows: Vec<Vec<(usize, usize)>> = vec![Vec::new(); m];
        for c in 0..nx {
            for k in a.colptr[c]..a.colptr[c + 1] {
                let r = a.rowval[k];
                match (x_to_y[c], cone_of_row(r)) {
                    (Some(yc), None) => rows[r].push((yc, k)),
                    (Some(yc), Some((cone, 2))) => rows[m_lin + cone].push((yc, k)),
                    (None, Some((cone, 0))) if t_vars.get(cone) == Some(&c) => {}
                    _ => return None,
                }
            }
        }
        let mut row_ptr = vec![0];
        let (mut col, mut g_nz) = (Vec::new(), Vec::new());
        for row in &mut rows {
            // Columns ascending within a row: a row's outer product then fills the
            // Newton matrix's lower triangle without a test per entry.
            row.sort_unstable_by_key(|&(yc, _)| yc);
            for &(yc, k) in row.iter() {
                col.push(yc);
                g_nz.push(k);
            }
            row_ptr.push(col.len());
        }
        let logs: Vec<LogTerm> = (0..n_cones)
            .map(|cone| LogTerm {
                t: t_vars[cone],
                cone_row: m_lin + 3 * cone,
            })
            .collect();
        let (mut p_at, mut p_nz) = (Vec::new(), Vec::new());
        for c in 0..nx {
            for k in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[k];
                let (Some(yr), Some(yc)) = (x_to_y[r], x_to_y[c]) else {
                    return None;
                };
                p_at.push((yr.max(yc), yr.min(yc)));
                p_nz.push(k);
            }
        }
        Some(Self {
            nx,
            ny,
            nv: layout.nv,
            nl1,
            y_to_x,
            m_lin,
            m,
            m_total,
            entries: vec![(0, 0.0); col.len()],
            runs: Vec::with_capacity(m),
            row_ptr: row_ptr.clone(),
            pattern_ptr: row_ptr,
            pattern_col: col,
            g_nz,
            h: vec![0.0; m],
            p: vec![0.0; p_at.len()],
            p_at,
            p_nz,
            q: vec![0.0; ny],
            lambda: vec![0.0; logs.len()],
            logs,
        })
    }

    /// Copies this tick's values from Clarabel's `P, q, A, b`. `false` when they do not
    /// fit the pattern (a cone's constant rows are not `(0, 1)`, a log term without cost).
    pub fn load(&mut self, p: &CscMatrix<f64>, q: &[f64], a: &CscMatrix<f64>, b: &[f64]) -> bool {
        let mut n = 0;
        // Within the capacity of `m` runs: no allocation.
        self.runs.clear();
        for i in 0..self.m {
            let first_entry = n;
            for e in self.pattern_ptr[i]..self.pattern_ptr[i + 1] {
                let v = a.nzval[self.g_nz[e]];
                if v != 0.0 {
                    self.entries[n] = (self.pattern_col[e], v);
                    n += 1;
                }
            }
            self.row_ptr[i + 1] = n;
            let len = n - first_entry;
            match self.runs.last_mut() {
                Some(run) if run.len == len => run.rows += 1,
                _ => self.runs.push(Run {
                    first_row: i,
                    rows: 1,
                    first_entry,
                    len,
                }),
            }
        }
        self.h[..self.m_lin].copy_from_slice(&b[..self.m_lin]);
        for (v, &k) in self.p.iter_mut().zip(&self.p_nz) {
            *v = p.nzval[k];
        }
        for (v, &xi) in self.q.iter_mut().zip(&self.y_to_x) {
            *v = q[xi];
        }
        let mut ok = true;
        for (k, term) in self.logs.iter().enumerate() {
            self.lambda[k] = q[term.t];
            self.h[self.m_lin + k] = b[term.cone_row + 2];
            ok &= b[term.cone_row] == 0.0 && b[term.cone_row + 1] == 1.0 && q[term.t] > 0.0;
        }
        ok
    }

    /// Whether `y[j]` is a velocity.
    pub fn is_velocity(&self, j: usize) -> bool {
        (self.nl1..self.nl1 + self.nv).contains(&j)
    }

    /// The `k`-th variable that is not a velocity (`k < ny − nv`), as a `y` index.
    pub fn non_velocity(&self, k: usize) -> usize {
        if k < self.nl1 { k } else { k + self.nv }
    }

    /// Row `i` of `G` this tick: its entries `(column, value)`, columns ascending.
    #[inline]
    pub fn row(&self, i: usize) -> &[(usize, f64)] {
        &self.entries[self.row_ptr[i]..self.row_ptr[i + 1]]
    }

    /// The rows this tick as runs of rows of equal length, and the entries they index
    /// (for [`for_each_row!`]).
    #[inline]
    pub fn runs(&self) -> (&[Run], &[(usize, f64)]) {
        (&self.runs, &self.entries)
    }

    /// `(G y)_i`.
    #[inline]
    pub fn row_dot(&self, i: usize, y: &[f64]) -> f64 {
        dot(self.row(i), y)
    }
}

/// `rowᵀ y` for a row's entries `(column, value)` (see [`DenseProgram::row`]).
#[inline]
pub(crate) fn dot(row: &[(usize, f64)], y: &[f64]) -> f64 {
    row.iter().map(|&(c, g)| g * y[c]).sum()
}
