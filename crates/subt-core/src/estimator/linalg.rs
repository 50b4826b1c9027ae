//! Fixed-size dense matrix helpers for the EKF (row-major `[[f64; C]; R]`, no allocation).
//!
//! Only what the filter needs: products, transposes, a Cholesky factorization with solves for
//! the small innovation covariance `S` (1x1 or 2x2), symmetrization. Index loops read as the
//! formulas do, hence the module-wide `needless_range_loop` allowance.
#![allow(clippy::needless_range_loop)]

/// A row-major `R x C` matrix.
pub type Mat<const R: usize, const C: usize> = [[f64; C]; R];

/// The `N x N` identity.
pub fn identity<const N: usize>() -> Mat<N, N> {
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

/// `A B`.
pub fn mul<const R: usize, const K: usize, const C: usize>(a: &Mat<R, K>, b: &Mat<K, C>) -> Mat<R, C> {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..C {
                out[i][j] += aik * b[k][j];
            }
        }
    }
    out
}

/// `A B^T`.
pub fn mul_bt<const R: usize, const K: usize, const C: usize>(a: &Mat<R, K>, b: &Mat<C, K>) -> Mat<R, C> {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for j in 0..C {
            let mut s = 0.0;
            for k in 0..K {
                s += a[i][k] * b[j][k];
            }
            out[i][j] = s;
        }
    }
    out
}

/// `(A + A^T) / 2`, in place.
pub fn symmetrize<const N: usize>(a: &mut Mat<N, N>) {
    for i in 0..N {
        for j in (i + 1)..N {
            let m = 0.5 * (a[i][j] + a[j][i]);
            a[i][j] = m;
            a[j][i] = m;
        }
    }
}

/// Lower-triangular Cholesky factor `L` of a symmetric positive-definite `A = L L^T`.
/// `None` if `A` is not (numerically) positive definite or not finite.
pub fn cholesky<const N: usize>(a: &Mat<N, N>) -> Option<Mat<N, N>> {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d.is_finite() && d > 0.0) {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in (j + 1)..N {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / ljj;
        }
    }
    Some(l)
}

/// Solves `L L^T x = b` given the Cholesky factor `L`.
pub fn cholesky_solve<const N: usize>(l: &Mat<N, N>, b: &[f64; N]) -> [f64; N] {
    let mut y = [0.0; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in (i + 1)..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// True if every entry is finite.
pub fn all_finite<const R: usize, const C: usize>(a: &Mat<R, C>) -> bool {
    a.iter().all(|row| row.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_refuses_indefinite() {
        let a = [[4.0, 1.0], [1.0, 3.0]];
        let l = cholesky(&a).unwrap();
        let x = cholesky_solve(&l, &[1.0, 2.0]);
        let back = [a[0][0] * x[0] + a[0][1] * x[1], a[1][0] * x[0] + a[1][1] * x[1]];
        assert!((back[0] - 1.0).abs() < 1e-14 && (back[1] - 2.0).abs() < 1e-14);
        assert!(cholesky(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
        assert!(cholesky(&[[f64::NAN]]).is_none());
    }

    #[test]
    fn products_agree() {
        let a = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let b = [[1.0, 0.0, -1.0], [2.0, 1.0, 0.0]];
        let abt = mul_bt(&a, &b);
        let bt = [[1.0, 2.0], [0.0, 1.0], [-1.0, 0.0]];
        assert_eq!(abt, mul(&a, &bt));
        assert_eq!(mul(&identity::<2>(), &a), a);
    }
}
