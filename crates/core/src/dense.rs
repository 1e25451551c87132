//! A dense linear solve, for the components small enough to solve
//! exactly: policy iteration's and a policy chain's.

/// Gaussian elimination with partial pivoting on a row-major `n × n`
/// regular matrix (here diagonally dominant, or `I − P` of a transient
/// part of a chain).
pub(crate) fn solve_dense(matrix: &mut [f64], rhs: &mut [f64], n: usize) -> Vec<f64> {
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&a, &b| {
                matrix[a * n + col]
                    .abs()
                    .total_cmp(&matrix[b * n + col].abs())
            })
            .expect("a non-empty column");
        if pivot != col {
            for k in 0..n {
                matrix.swap(col * n + k, pivot * n + k);
            }
            rhs.swap(col, pivot);
        }
        let diagonal = matrix[col * n + col];
        for row in col + 1..n {
            let factor = matrix[row * n + col] / diagonal;
            if factor == 0.0 {
                continue;
            }
            for k in col..n {
                matrix[row * n + k] -= factor * matrix[col * n + k];
            }
            rhs[row] -= factor * rhs[col];
        }
    }
    let mut x = vec![0.0f64; n];
    for row in (0..n).rev() {
        let mut sum = rhs[row];
        for k in row + 1..n {
            sum -= matrix[row * n + k] * x[k];
        }
        x[row] = sum / matrix[row * n + row];
    }
    x
}

/// A band matrix: row `i` holds columns `i - lower ..= i + upper`, the
/// entries outside it are zero.
pub(crate) struct Band {
    /// Rows and columns.
    pub n: usize,
    /// Below the diagonal.
    pub lower: usize,
    /// Above the diagonal.
    pub upper: usize,
    /// Row-major, `lower + upper + 1` entries a row.
    pub entries: Vec<f64>,
}

impl Band {
    /// A zero `n × n` band of the given widths.
    pub fn zeros(n: usize, lower: usize, upper: usize) -> Band {
        Band {
            n,
            lower,
            upper,
            entries: vec![0.0; n * (lower + upper + 1)],
        }
    }

    /// The entry at row `i`, column `j` (inside the band).
    #[inline]
    pub fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        let width = self.lower + self.upper + 1;
        &mut self.entries[i * width + self.lower + j - i]
    }
}

/// Gaussian elimination without pivoting on a band matrix that is row
/// diagonally dominant (each diagonal entry at least the sum of the
/// magnitudes of its row's others, strictly in some row of every
/// irreducible part): `I − P` of a transient part of a chain is. Every
/// Schur complement of such a matrix is again diagonally dominant, so the
/// pivots stay positive, nothing fills in outside the band, and no growth
/// needs pivoting against. O(n · lower · upper).
pub(crate) fn solve_banded(band: &mut Band, rhs: &mut [f64]) -> Vec<f64> {
    let (n, lower, upper) = (band.n, band.lower, band.upper);
    let width = lower + upper + 1;
    let e = &mut band.entries;
    for col in 0..n {
        let diagonal = e[col * width + lower];
        let last_col = (col + upper).min(n - 1);
        for row in col + 1..=(col + lower).min(n - 1) {
            let factor = e[row * width + lower + col - row] / diagonal;
            if factor == 0.0 {
                continue;
            }
            // Row `row` at column `k` is `row * width + lower + k - row`;
            // the pivot row at `k` is `col * width + lower + k - col`.
            for k in col..=last_col {
                let pivot = e[col * width + lower + k - col];
                e[row * width + lower + k - row] -= factor * pivot;
            }
            rhs[row] -= factor * rhs[col];
        }
    }
    let mut x = vec![0.0f64; n];
    for row in (0..n).rev() {
        let mut sum = rhs[row];
        for k in row + 1..=(row + upper).min(n - 1) {
            sum -= e[row * width + lower + k - row] * x[k];
        }
        x[row] = sum / e[row * width + lower];
    }
    x
}
