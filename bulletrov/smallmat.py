"""Products and solves of small dense matrices that round the same compiled and interpreted.

``a @ b`` goes to BLAS, whose kernels (and so their rounding) differ between NumPy's and scipy's
bundled OpenBLAS, which is what numba calls: an estimator's last digits would then depend on whether
the kernels run compiled. These sum every element from zero in index order (k = 0, 1, ...) with separate
multiplications and additions: compiled as loops (no temporaries, and no fused multiply-adds
without fast-math), interpreted as one NumPy expression per k; the same operations in the same order
both ways. Compiled, a 14 x 14 product costs about what BLAS does from Python.
"""

from __future__ import annotations

import numpy as np

from bulletrov._jit import kernel, kernel_interpreted_as


def _matmul_numpy(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], b.shape[1]))
    for k in range(a.shape[1]):
        out += np.multiply.outer(a[:, k], b[k, :])
    return out


@kernel_interpreted_as(_matmul_numpy)
def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b (2-D x 2-D), each element 0 + a[i, 0] b[0, j] + a[i, 1] b[1, j] + ... in that order."""
    n, m = a.shape[0], b.shape[1]
    out = np.zeros((n, m))
    for i in range(n):  # k outside j: the j loop vectorises, each element still sums k in order
        for k in range(a.shape[1]):
            for j in range(m):
                out[i, j] += a[i, k] * b[k, j]
    return out


def _matvec_numpy(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.zeros(a.shape[0])
    for k in range(a.shape[1]):
        out += a[:, k] * v[k]
    return out


@kernel_interpreted_as(_matvec_numpy)
def matvec(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """a @ v (2-D x 1-D), each element 0 + a[i, 0] v[0] + a[i, 1] v[1] + ... in that order (faster than
    BLAS at 3 x 3 and 6 x 6, compiled; one NumPy expression per column, interpreted)."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        acc = 0.0
        for k in range(a.shape[1]):
            acc += a[i, k] * v[k]
        out[i] = acc
    return out


@kernel
def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b (a n x n, b n x m): Gaussian elimination with partial pivoting (the first of
    equal pivots), then back substitution, row by row. ``a`` must be regular (an innovation
    covariance is: it holds the measurement noise)."""
    n = a.shape[0]
    m = a.astype(np.float64)  # copies
    x = b.astype(np.float64)
    for i in range(n):
        p = i + int(np.argmax(np.abs(m[i:, i])))
        if p != i:
            row = m[i].copy()
            m[i] = m[p]
            m[p] = row
            row = x[i].copy()
            x[i] = x[p]
            x[p] = row
        for j in range(i + 1, n):
            f = m[j, i] / m[i, i]
            m[j, i:] -= f * m[i, i:]
            x[j] -= f * x[i]
    for i in range(n - 1, -1, -1):
        acc = x[i].copy()
        for j in range(i + 1, n):
            acc -= m[i, j] * x[j]
        x[i] = acc / m[i, i]
    return x
