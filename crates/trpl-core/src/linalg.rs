//! Small dense linear algebra on row-major `d × d` slices.
//!
//! The projections work on one small matrix per state (d ≤ a few dozen), so these helpers
//! are written for that size: no allocation, no dependencies, deterministic loop order (the
//! same input gives bit-identical output whatever thread runs it). Entry `(i, j)` of a
//! matrix `a` lives at `a[i * d + j]`.

/// `out = a · b`.
pub fn matmul(a: &[f64], b: &[f64], out: &mut [f64], d: usize) {
    out[..d * d].fill(0.0);
    for i in 0..d {
        let out_row = &mut out[i * d..(i + 1) * d];
        for k in 0..d {
            let aik = a[i * d + k];
            if aik == 0.0 {
                continue;
            }
            let b_row = &b[k * d..(k + 1) * d];
            for (o, &bkj) in out_row.iter_mut().zip(b_row) {
                *o += aik * bkj;
            }
        }
    }
}

/// `out = aᵀ · b`.
pub fn matmul_tn(a: &[f64], b: &[f64], out: &mut [f64], d: usize) {
    out[..d * d].fill(0.0);
    for k in 0..d {
        let a_row = &a[k * d..(k + 1) * d];
        let b_row = &b[k * d..(k + 1) * d];
        for (i, &aki) in a_row.iter().enumerate() {
            if aki == 0.0 {
                continue;
            }
            let out_row = &mut out[i * d..(i + 1) * d];
            for (o, &bkj) in out_row.iter_mut().zip(b_row) {
                *o += aki * bkj;
            }
        }
    }
}

/// `out = a · bᵀ`.
pub fn matmul_nt(a: &[f64], b: &[f64], out: &mut [f64], d: usize) {
    for i in 0..d {
        let a_row = &a[i * d..(i + 1) * d];
        for j in 0..d {
            let b_row = &b[j * d..(j + 1) * d];
            out[i * d + j] = dot(a_row, b_row);
        }
    }
}

/// Dot product of two equally long slices.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Frobenius inner product `⟨a, b⟩ = Σ a_ij b_ij`.
#[inline]
pub fn frob_dot(a: &[f64], b: &[f64]) -> f64 {
    dot(a, b)
}

/// Replaces `a` by `(a + aᵀ) / 2`.
pub fn symmetrize(a: &mut [f64], d: usize) {
    for i in 0..d {
        for j in 0..i {
            let m = 0.5 * (a[i * d + j] + a[j * d + i]);
            a[i * d + j] = m;
            a[j * d + i] = m;
        }
    }
}

/// Sets the strict upper triangle of `a` to zero.
pub fn zero_upper(a: &mut [f64], d: usize) {
    for i in 0..d {
        a[i * d + i + 1..(i + 1) * d].fill(0.0);
    }
}

/// In-place Cholesky factorisation `a = L Lᵀ` of a symmetric matrix (only the lower
/// triangle of `a` is read). On success `a` holds `L` with a zero upper triangle.
///
/// # Errors
/// Returns the pivot index at which the matrix stopped being positive definite.
pub fn cholesky_in_place(a: &mut [f64], d: usize) -> Result<(), usize> {
    for j in 0..d {
        let mut diag = a[j * d + j];
        for k in 0..j {
            diag -= a[j * d + k] * a[j * d + k];
        }
        if diag.is_nan() || diag <= 0.0 || !diag.is_finite() {
            return Err(j);
        }
        let ljj = diag.sqrt();
        a[j * d + j] = ljj;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for k in 0..j {
                s -= a[i * d + k] * a[j * d + k];
            }
            a[i * d + j] = s / ljj;
        }
    }
    zero_upper(a, d);
    Ok(())
}

/// Solves `L x = b` in place for a lower-triangular `L` and a vector `b`.
pub fn solve_lower_vec(l: &[f64], x: &mut [f64], d: usize) {
    for i in 0..d {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * d + k] * x[k];
        }
        x[i] = s / l[i * d + i];
    }
}

/// Solves `Lᵀ x = b` in place for a lower-triangular `L` and a vector `b`.
pub fn solve_lower_transpose_vec(l: &[f64], x: &mut [f64], d: usize) {
    for i in (0..d).rev() {
        let mut s = x[i];
        for k in i + 1..d {
            s -= l[k * d + i] * x[k];
        }
        x[i] = s / l[i * d + i];
    }
}

/// Solves `L X = B` in place (`B` is `d × d`, overwritten by `X`).
pub fn solve_lower_mat(l: &[f64], b: &mut [f64], d: usize) {
    for i in 0..d {
        for k in 0..i {
            let lik = l[i * d + k];
            if lik == 0.0 {
                continue;
            }
            let (head, tail) = b.split_at_mut(i * d);
            let row_k = &head[k * d..(k + 1) * d];
            let row_i = &mut tail[..d];
            for (x, &y) in row_i.iter_mut().zip(row_k) {
                *x -= lik * y;
            }
        }
        let inv = 1.0 / l[i * d + i];
        for x in &mut b[i * d..(i + 1) * d] {
            *x *= inv;
        }
    }
}

/// Inverse of a lower-triangular matrix (`out` is lower triangular).
pub fn invert_lower(l: &[f64], out: &mut [f64], d: usize) {
    out[..d * d].fill(0.0);
    for i in 0..d {
        out[i * d + i] = 1.0;
    }
    solve_lower_mat(l, out, d);
    zero_upper(out, d);
}

/// `out = L Lᵀ` for a lower-triangular `L`.
pub fn gram_lower(l: &[f64], out: &mut [f64], d: usize) {
    for i in 0..d {
        for j in 0..=i {
            let m = j.min(i) + 1;
            let s = dot(&l[i * d..i * d + m], &l[j * d..j * d + m]);
            out[i * d + j] = s;
            out[j * d + i] = s;
        }
    }
}

/// Maximum number of Jacobi sweeps in [`gram_eigen`]; ten sweeps are enough for every
/// matrix we met, the cap only guards against pathological input.
pub const MAX_JACOBI_SWEEPS: usize = 60;

/// Eigen-decomposition of the Gram matrix `F Fᵀ` by one-sided (Hestenes) Jacobi on the
/// rows of `F`, which keeps high relative accuracy for the small eigenvalues of
/// ill-conditioned covariances (it never forms `F Fᵀ`).
///
/// On return `F Fᵀ = Vᵀ diag(w) V`, i.e. the rows of `vt` are orthonormal eigenvectors and
/// `w[i] ≥ 0` their eigenvalues. `f` is overwritten (its rows become `√w_i v_i`).
/// Returns the number of sweeps used.
pub fn gram_eigen(f: &mut [f64], d: usize, vt: &mut [f64], w: &mut [f64]) -> usize {
    vt[..d * d].fill(0.0);
    for i in 0..d {
        vt[i * d + i] = 1.0;
    }
    let mut sweeps = 0;
    while sweeps < MAX_JACOBI_SWEEPS {
        sweeps += 1;
        // Exact squared row norms once per sweep; within the sweep they are updated in
        // closed form (‖x_p‖² ← ‖x_p‖² − t γ, ‖x_q‖² ← ‖x_q‖² + t γ), which saves two of the
        // three dot products per rotation.
        for i in 0..d {
            w[i] = dot(&f[i * d..(i + 1) * d], &f[i * d..(i + 1) * d]);
        }
        let mut rotated = false;
        for p in 0..d {
            for q in p + 1..d {
                let alpha = w[p];
                let beta = w[q];
                let (head, tail) = f.split_at_mut(q * d);
                let row_p = &mut head[p * d..(p + 1) * d];
                let row_q = &mut tail[..d];
                let gamma = dot(row_p, row_q);
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for (x, y) in row_p.iter_mut().zip(row_q.iter_mut()) {
                    let (xp, xq) = (*x, *y);
                    *x = c * xp - s * xq;
                    *y = s * xp + c * xq;
                }
                let (vhead, vtail) = vt.split_at_mut(q * d);
                let vp = &mut vhead[p * d..(p + 1) * d];
                let vq = &mut vtail[..d];
                for (x, y) in vp.iter_mut().zip(vq.iter_mut()) {
                    let (xp, xq) = (*x, *y);
                    *x = c * xp - s * xq;
                    *y = s * xp + c * xq;
                }
                w[p] = alpha - t * gamma;
                w[q] = beta + t * gamma;
            }
        }
        if !rotated {
            break;
        }
    }
    for i in 0..d {
        w[i] = dot(&f[i * d..(i + 1) * d], &f[i * d..(i + 1) * d]);
    }
    sweeps
}

/// `out = Vᵀ diag(w) V` for the row-eigenvector matrix `vt` of [`gram_eigen`].
pub fn from_eigen(vt: &[f64], w: &[f64], out: &mut [f64], d: usize) {
    out[..d * d].fill(0.0);
    for k in 0..d {
        let wk = w[k];
        let vk = &vt[k * d..(k + 1) * d];
        for i in 0..d {
            let f = wk * vk[i];
            if f == 0.0 {
                continue;
            }
            let out_row = &mut out[i * d..(i + 1) * d];
            for (o, &vkj) in out_row.iter_mut().zip(vk) {
                *o += f * vkj;
            }
        }
    }
}

/// `out = V a Vᵀ` (rotate `a` into the eigenbasis whose eigenvectors are the rows of `vt`).
pub fn to_basis(vt: &[f64], a: &[f64], tmp: &mut [f64], out: &mut [f64], d: usize) {
    matmul(vt, a, tmp, d);
    matmul_nt(tmp, vt, out, d);
}

/// `out = Vᵀ a V` (rotate back from the eigenbasis).
pub fn from_basis(vt: &[f64], a: &[f64], tmp: &mut [f64], out: &mut [f64], d: usize) {
    matmul_tn(vt, a, tmp, d);
    matmul(tmp, vt, out, d);
}

/// Cholesky factor of a Gram matrix without forming it: for `X` (`m × d`, row-major,
/// `m ≥ d`, overwritten) returns the lower-triangular `L` with positive diagonal such that
/// `L Lᵀ = Xᵀ X`, via Householder QR (`X = Q R`, `L = Rᵀ` up to column signs). Never fails
/// for a full-rank `X` and loses no accuracy to squaring the condition number.
pub fn gram_chol(x: &mut [f64], m: usize, d: usize, out: &mut [f64]) {
    debug_assert!(m >= d);
    for j in 0..d {
        // Householder vector for column j, rows j..m.
        let mut norm2 = 0.0;
        for i in j..m {
            norm2 += x[i * d + j] * x[i * d + j];
        }
        let norm = norm2.sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = x[j * d + j];
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        // v = x_j − α e_j, stored in place; vᵀv = 2 norm² − 2 α x0.
        x[j * d + j] = x0 - alpha;
        let vtv = 2.0 * (norm2 - alpha * x0);
        for k in j + 1..d {
            let mut s = 0.0;
            for i in j..m {
                s += x[i * d + j] * x[i * d + k];
            }
            let f = 2.0 * s / vtv;
            for i in j..m {
                x[i * d + k] -= f * x[i * d + j];
            }
        }
        x[j * d + j] = alpha;
    }
    // R is the upper triangle of x; L = Rᵀ with each column's sign fixed so diag > 0.
    out[..d * d].fill(0.0);
    for j in 0..d {
        let sign = if x[j * d + j] < 0.0 { -1.0 } else { 1.0 };
        for k in j..d {
            out[k * d + j] = sign * x[j * d + k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn random_lower(d: usize, seed: &mut u64) -> Vec<f64> {
        let mut l = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..i {
                l[i * d + j] = 0.3 * lcg(seed);
            }
            l[i * d + i] = 0.5 + lcg(seed).abs();
        }
        l
    }

    #[test]
    fn cholesky_reproduces_the_gram_matrix() {
        let mut seed = 7;
        for d in [1, 2, 5, 17, 35] {
            let l = random_lower(d, &mut seed);
            let mut a = vec![0.0; d * d];
            gram_lower(&l, &mut a, d);
            let mut c = a.clone();
            cholesky_in_place(&mut c, d).expect("SPD");
            let err = l
                .iter()
                .zip(&c)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(err < TOL * d as f64, "d={d}: max error {err:e}");
        }
    }

    #[test]
    fn cholesky_rejects_an_indefinite_matrix() {
        let a = [1.0, 2.0, 2.0, 1.0];
        let mut c = a;
        assert_eq!(cholesky_in_place(&mut c, 2), Err(1));
    }

    #[test]
    fn inverse_of_lower_is_an_inverse() {
        let mut seed = 11;
        for d in [1, 3, 12, 35] {
            let l = random_lower(d, &mut seed);
            let mut inv = vec![0.0; d * d];
            invert_lower(&l, &mut inv, d);
            let mut p = vec![0.0; d * d];
            matmul(&l, &inv, &mut p, d);
            let mut err: f64 = 0.0;
            for i in 0..d {
                for j in 0..d {
                    let e = if i == j { 1.0 } else { 0.0 };
                    err = err.max((p[i * d + j] - e).abs());
                }
            }
            assert!(err < TOL * d as f64, "d={d}: max error {err:e}");
        }
    }

    #[test]
    fn gram_eigen_reconstructs_and_is_orthonormal() {
        let mut seed = 3;
        for d in [1, 2, 4, 15, 35] {
            let l = random_lower(d, &mut seed);
            let mut a = vec![0.0; d * d];
            gram_lower(&l, &mut a, d);
            let mut f = l.clone();
            let mut vt = vec![0.0; d * d];
            let mut w = vec![0.0; d];
            gram_eigen(&mut f, d, &mut vt, &mut w);
            let mut r = vec![0.0; d * d];
            from_eigen(&vt, &w, &mut r, d);
            let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = a
                .iter()
                .zip(&r)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(
                err < TOL * d as f64 * scale,
                "d={d}: reconstruction error {err:e}"
            );
            let mut g = vec![0.0; d * d];
            matmul_nt(&vt, &vt, &mut g, d);
            let mut orth: f64 = 0.0;
            for i in 0..d {
                for j in 0..d {
                    let e = if i == j { 1.0 } else { 0.0 };
                    orth = orth.max((g[i * d + j] - e).abs());
                }
            }
            assert!(orth < TOL * d as f64, "d={d}: orthogonality error {orth:e}");
        }
    }

    #[test]
    fn gram_chol_matches_cholesky_of_the_gram_matrix() {
        let mut seed = 5;
        for (m, d) in [(1, 1), (3, 3), (8, 4), (35, 35), (70, 35)] {
            let x: Vec<f64> = (0..m * d).map(|_| lcg(&mut seed)).collect();
            let mut g = vec![0.0; d * d];
            matmul_tn_rect(&x, m, d, &mut g);
            let mut c = g.clone();
            cholesky_in_place(&mut c, d).expect("full rank");
            let mut xx = x.clone();
            let mut l = vec![0.0; d * d];
            gram_chol(&mut xx, m, d, &mut l);
            let err = l
                .iter()
                .zip(&c)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-10, "m={m} d={d}: max error {err:e}");
        }
    }

    fn matmul_tn_rect(x: &[f64], m: usize, d: usize, out: &mut [f64]) {
        for i in 0..d {
            for j in 0..d {
                out[i * d + j] = (0..m).map(|k| x[k * d + i] * x[k * d + j]).sum();
            }
        }
    }
}
