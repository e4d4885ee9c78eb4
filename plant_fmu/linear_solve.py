"""A small matrix inverse in plain Python floats: the same bits on every machine.

Why not numpy.linalg.inv: it calls LAPACK through OpenBLAS, which picks its kernels by CPU, and the plant's
A^-1 came out with other last bits under other kernels (OPENBLAS_CORETYPE=Prescott, Sandybridge, Atom versus
Haswell), so the same vehicle flew other trajectories on other machines, in the Python plant and in the
native one (whose generated C carries these numbers). Here every step is one correctly rounded IEEE-754
operation in a fixed order (Python never fuses a multiply-add), so the result depends on the input only.
"""

from __future__ import annotations


def inverse(matrix) -> list[list[float]]:
    """The inverse of a square matrix (rows of numbers) by Gauss-Jordan elimination with partial pivoting;
    ValueError if a pivot is zero. Rows whose entry in the pivot column is exactly zero are not touched, so
    structural zeros (the decoupled surge row of a mass matrix) stay exact zeros."""
    n = len(matrix)
    a = [[float(x) for x in row] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(matrix)]
    if any(len(row) != 2 * n for row in a):
        raise ValueError(f"not a square matrix: {n} rows of lengths {[len(row) - n for row in a]}")
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(a[r][col]))    # the first of equal sizes: deterministic
        if a[pivot][col] == 0.0:
            raise ValueError(f"singular matrix: no pivot in column {col}")
        a[col], a[pivot] = a[pivot], a[col]
        p = a[col][col]
        a[col] = [x / p for x in a[col]]
        for r in range(n):
            f = a[r][col]
            if r != col and f != 0.0:
                a[r] = [x - f * y for x, y in zip(a[r], a[col])]
    return [row[n:] for row in a]
