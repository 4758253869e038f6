//! In-place Cholesky factorisation `K = L Lᵀ` of the interior-point method's reduced
//! Newton matrix, and the two triangular solves.
//!
//! Written by hand rather than taken from nalgebra: the matrix is small (the tick
//! program's ≈ 12–25 variables), lives in a buffer allocated once, and its leading block
//! (the L1 epigraph variables) is diagonal with one coupling each, which a factorisation
//! that skips zero entries of `L` eliminates in O(1) per column; nalgebra's dynamic
//! `Cholesky` takes its matrix by value each time and does not skip zeros.

/// Factors the symmetric positive-definite `n × n` matrix whose lower triangle is in
/// `k` (row-major, `k[i·n + j]` for `j ≤ i`) into `L` in place (same layout). A pivot
/// below `pivot_floor` times its column's diagonal entry (definiteness lost to
/// round-off) is raised to that; the floor is per column because the entries of the
/// interior-point matrix span twenty orders of magnitude near the solution.
/// `nonzero` and `diag` are scratch of length `n`. Returns the number of raised pivots.
pub(crate) fn factor(
    k: &mut [f64],
    n: usize,
    pivot_floor: f64,
    nonzero: &mut [usize],
    diag: &mut [f64],
) -> usize {
    for j in 0..n {
        diag[j] = k[j * n + j];
    }
    let mut raised = 0;
    for j in 0..n {
        let mut d = k[j * n + j];
        let floor = (pivot_floor * diag[j]).max(f64::MIN_POSITIVE);
        if !(d > floor) {
            d = floor;
            raised += 1;
        }
        let l_jj = d.sqrt();
        k[j * n + j] = l_jj;
        // Column j below the diagonal, and the rows where it is nonzero.
        let mut count = 0;
        for i in j + 1..n {
            let v = k[i * n + j];
            if v != 0.0 {
                k[i * n + j] = v / l_jj;
                nonzero[count] = i;
                count += 1;
            }
        }
        // Right-looking update of the trailing lower triangle by column j.
        for a in 0..count {
            let i = nonzero[a];
            let l_ij = k[i * n + j];
            for &c in &nonzero[..=a] {
                k[i * n + c] -= l_ij * k[c * n + j];
            }
        }
    }
    raised
}

/// Solves `L Lᵀ x = b` in place (`x` holds `b` on entry), `L` from [`factor`].
pub(crate) fn solve(l: &[f64], n: usize, x: &mut [f64]) {
    // L y = b.
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let mut s = x[i];
        for (lij, xj) in row.iter().zip(&x[..i]) {
            s -= lij * xj;
        }
        x[i] = s / l[i * n + i];
    }
    // Lᵀ x = y, by rows of L (contiguous): once x[i] is known, it leaves the rows above.
    for i in (0..n).rev() {
        let xi = x[i] / l[i * n + i];
        x[i] = xi;
        if xi != 0.0 {
            for (xj, lij) in x[..i].iter_mut().zip(&l[i * n..i * n + i]) {
                *xj -= lij * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn solves_random_spd_systems_with_a_sparse_leading_block() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [1, 2, 5, 13, 24] {
            // K = B Bᵀ + I with a few zero rows in B's leading part: sparse leading columns.
            let mut b = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    if i >= n / 3 || j == i {
                        b[i * n + j] = rng.random_range(-1.0..1.0);
                    }
                }
            }
            let mut k = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    let mut s = if i == j { 1.0 } else { 0.0 };
                    for c in 0..n {
                        s += b[i * n + c] * b[j * n + c];
                    }
                    k[i * n + j] = s;
                }
            }
            let full = |i: usize, j: usize| if j <= i { k[i * n + j] } else { k[j * n + i] };
            let x_true: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut x: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| full(i, j) * x_true[j]).sum())
                .collect();
            let mut l = k.clone();
            let mut scratch = vec![0; n];
            let mut diag = vec![0.0; n];
            assert_eq!(factor(&mut l, n, 1e-300, &mut scratch, &mut diag), 0);
            solve(&l, n, &mut x);
            for (a, b) in x.iter().zip(&x_true) {
                assert!((a - b).abs() < 1e-10, "n = {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_lost_pivot_is_raised_not_propagated_as_nan() {
        // [[1, 1], [1, 1]] is only semi-definite: the second pivot is 0.
        let mut k = vec![1.0, 0.0, 1.0, 1.0];
        let mut scratch = vec![0; 2];
        let mut diag = vec![0.0; 2];
        assert_eq!(factor(&mut k, 2, 1e-12, &mut scratch, &mut diag), 1);
        assert!(k.iter().all(|v| v.is_finite()));
    }
}
