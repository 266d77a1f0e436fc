//! Small dense linear algebra for the hot path: a 6x6 LU factorisation with partial pivoting.
//!
//! nalgebra's generic `Matrix6::lu()` is correct but costs about as much as the rest of a
//! sample's inverse dynamics; this fixed-size version keeps everything in registers and on the
//! stack, and is factored once per sample and reused for every right-hand side (the total
//! forces, the friction fixed point and the force contributions all solve with the same T1).

#![allow(clippy::needless_range_loop)] // index arithmetic is the clearest form here

/// Relative size under which a pivot is treated as zero: the matrix is then reported singular
/// instead of producing infinities. Relative to the largest entry of the matrix.
pub const PIVOT_EPS: f64 = 1e-12;

/// LU factors of a 6x6 matrix, `P A = L U`, stored in place (unit lower triangle implied),
/// with the row interchanges in LAPACK's `ipiv` form.
#[derive(Debug, Clone, Copy)]
pub struct Lu6 {
    lu: [[f64; 6]; 6],
    /// 1 / U_kk: the back substitution multiplies instead of dividing.
    inv_diag: [f64; 6],
    piv: [u8; 6],
}

/// The matrix handed to [`Lu6::factor`] is singular to working precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singular {
    /// Smallest pivot met, relative to the largest entry of the matrix (0 for a matrix with a
    /// non-finite entry).
    pub relative_pivot: f64,
}

impl Lu6 {
    /// Factors `a` (row-major, `a[row][col]`) by Gaussian elimination with partial pivoting.
    pub fn factor(a: [[f64; 6]; 6]) -> Result<Self, Singular> {
        let mut lu = Self { lu: a, inv_diag: [0.0; 6], piv: [0; 6] };
        lu.factor_in_place()?;
        Ok(lu)
    }

    /// An all-zero matrix to fill through [`Lu6::matrix_mut`] and factor with
    /// [`Lu6::factor_in_place`]: the hot path builds its matrix where the factors will live.
    pub fn zeroed() -> Self {
        Self { lu: [[0.0; 6]; 6], inv_diag: [0.0; 6], piv: [0; 6] }
    }

    /// The matrix to be factored (row-major). Meaningless after [`Lu6::factor_in_place`].
    pub fn matrix_mut(&mut self) -> &mut [[f64; 6]; 6] {
        &mut self.lu
    }

    /// [`Lu6::factor`] of the matrix held, in place.
    pub fn factor_in_place(&mut self) -> Result<(), Singular> {
        let a = &mut self.lu;
        // Largest |entry|, and the sum of the magnitudes, which is finite when every entry is
        // (a matrix whose magnitudes overflow when added, entries beyond about 1e306, is
        // refused as well): row by row, then across the rows, so that no chain of 36
        // dependent operations holds everything up.
        let mut row_max = [0.0_f64; 6];
        let mut row_sum = [0.0_f64; 6];
        for (r, row) in a.iter().enumerate() {
            let m = row.map(f64::abs);
            row_max[r] = max(max(max(m[0], m[1]), max(m[2], m[3])), max(m[4], m[5]));
            row_sum[r] = ((m[0] + m[1]) + (m[2] + m[3])) + (m[4] + m[5]);
        }
        let scale =
            max(max(max(row_max[0], row_max[1]), max(row_max[2], row_max[3])), max(row_max[4], row_max[5]));
        let sum = ((row_sum[0] + row_sum[1]) + (row_sum[2] + row_sum[3])) + (row_sum[4] + row_sum[5]);
        if !(scale > 0.0 && sum.is_finite()) {
            return Err(Singular { relative_pivot: 0.0 });
        }
        let tiny = PIVOT_EPS * scale;
        let piv = &mut self.piv;
        let inv_diag = &mut self.inv_diag;
        // One call per column with the column a constant, so that every loop below has
        // constant bounds and unrolls: this halves the cost against a runtime column index.
        eliminate::<0>(a, piv, inv_diag, tiny)?;
        eliminate::<1>(a, piv, inv_diag, tiny)?;
        eliminate::<2>(a, piv, inv_diag, tiny)?;
        eliminate::<3>(a, piv, inv_diag, tiny)?;
        eliminate::<4>(a, piv, inv_diag, tiny)?;
        eliminate::<5>(a, piv, inv_diag, tiny)?;
        Ok(())
    }

    /// ||A⁻¹||₁, the largest column sum of the inverse. The six columns of A⁻¹ are solved
    /// for together, a row operation at a time on all six at once: six independent chains
    /// instead of six solves one after the other.
    pub fn inverse_norm1(&self) -> f64 {
        let mut x = [[0.0; 6]; 6];
        for (i, row) in x.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        for k in 0..6 {
            x.swap(k, self.piv[k] as usize);
        }
        for i in 1..6 {
            for j in 0..i {
                let f = self.lu[i][j];
                let xj = x[j];
                for (v, w) in x[i].iter_mut().zip(xj) {
                    *v -= f * w;
                }
            }
        }
        for i in (0..6).rev() {
            for j in (i + 1..6).rev() {
                let f = self.lu[i][j];
                let xj = x[j];
                for (v, w) in x[i].iter_mut().zip(xj) {
                    *v -= f * w;
                }
            }
            let d = self.inv_diag[i];
            for v in x[i].iter_mut() {
                *v *= d;
            }
        }
        let mut sums = [0.0_f64; 6];
        for row in &x {
            for (s, v) in sums.iter_mut().zip(row) {
                *s += v.abs();
            }
        }
        sums.iter().fold(0.0, |m, &s| max(m, s))
    }

    /// Solves `A x = b`.
    #[inline]
    pub fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut x = *b;
        for k in 0..6 {
            x.swap(k, self.piv[k] as usize);
        }
        for i in 1..6 {
            let mut s = x[i];
            for j in 0..i {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s;
        }
        // Each row subtracts its terms in the order their unknowns became known, the one just
        // found last: the chain from one unknown to the next is then one product and one
        // subtraction long.
        for i in (0..6).rev() {
            let mut s = x[i];
            for j in (i + 1..6).rev() {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }
}

/// The larger of two numbers known not to be NaN, as a compare and a select.
#[inline(always)]
fn max(x: f64, y: f64) -> f64 {
    if y > x { y } else { x }
}

/// Step K of the elimination: pick the pivot of column K, swap it up, eliminate below it.
#[inline(always)]
fn eliminate<const K: usize>(
    a: &mut [[f64; 6]; 6],
    piv: &mut [u8; 6],
    inv_diag: &mut [f64; 6],
    tiny: f64,
) -> Result<(), Singular> {
    // The reciprocals of every candidate are computed beside the search, so that the division
    // does not wait for the choice.
    let recip: [f64; 6] = std::array::from_fn(|r| if r >= K { 1.0 / a[r][K] } else { 0.0 });
    let mut p = K;
    let mut best = a[K][K].abs();
    let mut inv = recip[K];
    for (r, row) in a.iter().enumerate().skip(K + 1) {
        let v = row[K].abs();
        if v > best {
            best = v;
            p = r;
            inv = recip[r];
        }
    }
    if !(best > tiny) {
        return Err(Singular { relative_pivot: best / (tiny / PIVOT_EPS) });
    }
    piv[K] = p as u8;
    a.swap(p, K);
    let (top, bottom) = a.split_at_mut(K + 1);
    let pivot = &top[K];
    inv_diag[K] = inv;
    for row in bottom.iter_mut() {
        let f = row[K] * inv;
        row[K] = f;
        for c in K + 1..6 {
            row[c] -= f * pivot[c];
        }
    }
    Ok(())
}

/// Golden-section search for the minimum of `f` on `(lo, hi)` in `steps` steps (the bracket
/// shrinks to 0.618^steps of its width): the best of the last two probes and its value. For a
/// unimodal `f`; any `f` gives a point of the bracket.
pub(crate) fn golden_section_min(f: impl Fn(f64) -> f64, lo: f64, hi: f64, steps: usize) -> (f64, f64) {
    let phi = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (lo, hi);
    let mut x1 = hi - phi * (hi - lo);
    let mut x2 = lo + phi * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..steps {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - phi * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + phi * (hi - lo);
            f2 = f(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matmul(a: &[[f64; 6]; 6], x: &[f64; 6]) -> [f64; 6] {
        let mut y = [0.0; 6];
        for i in 0..6 {
            y[i] = (0..6).map(|j| a[i][j] * x[j]).sum();
        }
        y
    }

    #[test]
    fn solves_against_multiplication() {
        // A fixed, non-symmetric, well-conditioned matrix that needs pivoting (zero a[0][0]).
        let mut a = [[0.0; 6]; 6];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 9.0 } else { 0.0 };
            }
        }
        a[0][0] = 0.0;
        let x = [1.0, -2.0, 0.5, 3.0, -1.5, 2.25];
        let lu = Lu6::factor(a).unwrap();
        let b = matmul(&a, &x);
        let got = lu.solve(&b);
        for i in 0..6 {
            assert!((got[i] - x[i]).abs() < 1e-12, "{got:?}");
        }
    }

    #[test]
    fn inverse_norm1_is_the_largest_column_sum_of_the_inverse() {
        // Columns of the inverse from A x = e_j, checked by multiplication; the norm from them.
        let mut a = [[0.0; 6]; 6];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = ((i * 5 + j * 7) % 13) as f64 - 6.0 + if i == j { 4.0 } else { 0.0 };
            }
        }
        let lu = Lu6::factor(a).unwrap();
        let mut expected = 0.0_f64;
        for j in 0..6 {
            let mut e = [0.0; 6];
            e[j] = 1.0;
            let x = lu.solve(&e);
            let back = matmul(&a, &x);
            for i in 0..6 {
                assert!((back[i] - e[i]).abs() < 1e-12, "column {j}: A x = {back:?}");
            }
            expected = expected.max(x.iter().map(|v| v.abs()).sum());
        }
        let got = lu.inverse_norm1();
        assert!((got - expected).abs() <= 1e-12 * expected, "{got} vs {expected}");
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let mut a = [[1.0; 6]; 6];
        a[0][1] = 2.0;
        assert!(Lu6::factor(a).is_err());
        assert!(Lu6::factor([[f64::NAN; 6]; 6]).is_err());
    }
}
