"""Small dense factorisations on CasADi SX, factored once and reused by every solve.

``ca.solve`` refactors its matrix at every call (a modified Gram–Schmidt QR, with a division per
entry of Q and per back-substituted unknown); the spatial kernels solve with the same J_b and
the same E several times per kernel (T₁, its rate term, the grasp wrenches, ∂q̈/∂τ), so they
factor once here and keep the reciprocals of the pivots (one division per pivot, the rest
multiplications; ``_reciprocal_root``):

- ``QR``: modified Gram–Schmidt (the algorithm of ``ca.solve``; no pivoting, which a symbolic
  expression cannot branch on; stable for a square nonsingular matrix) with solves by A and Aᵀ
  and |det A| = Π r_kk;
- ``Cholesky``: L Lᵀ of a symmetric positive definite matrix (its lower triangle read), with
  solves and the inverse (the projected mass matrix E, no pivoting needed).
"""
import casadi as ca

__all__ = ["QR", "Cholesky", "spd_solve", "solve3"]


def _reciprocal_root(square):
    """(1/√x, √x) with one division and one square root: CasADi rewrites y·(1/z) as y/z, so a
    kept 1/z would come back as a division per use; √(1/x) is not recognised as one, and
    √x = x·√(1/x) (within a few ulp of ``sqrt``)."""
    inverse = ca.sqrt(1 / square)
    return inverse, square * inverse


def _columns(matrix):
    return [matrix[:, j] for j in range(matrix.shape[1])]


class QR:
    """A = QR (n×n SX) by modified Gram–Schmidt, R's diagonal kept as reciprocals.

    Parameters
    ----------
    matrix : SX (n, n), nonsingular
    """

    def __init__(self, matrix):
        n = matrix.shape[0]
        if matrix.shape != (n, n):
            raise ValueError(f"QR needs a square matrix, got {matrix.shape}")
        work = _columns(matrix)
        self.n, self.q, self.diag, self.inv = n, [], [], []
        self.upper = [[None] * n for _ in range(n)]
        for k in range(n):
            inverse, norm = _reciprocal_root(ca.dot(work[k], work[k]))
            qk = work[k] * inverse
            self.q.append(qk)
            self.diag.append(norm)
            self.inv.append(inverse)
            for j in range(k + 1, n):
                r = ca.dot(qk, work[j])
                self.upper[k][j] = r
                work[j] = work[j] - r * qk

    def solve(self, rhs):
        """A⁻¹ rhs (rhs SX (n,) or (n, m)): x = R⁻¹Qᵀ rhs."""
        out = []
        for b in _columns(rhs):
            y = [ca.dot(qk, b) for qk in self.q]
            x = [None] * self.n
            for i in reversed(range(self.n)):
                acc = y[i]
                for k in range(i + 1, self.n):
                    acc = acc - self.upper[i][k] * x[k]
                x[i] = acc * self.inv[i]
            out.append(ca.vertcat(*x))
        return ca.horzcat(*out)

    def solve_transpose(self, rhs):
        """A⁻ᵀ rhs (rhs SX (n,)): x = Q R⁻ᵀ rhs."""
        y = [None] * self.n
        for i in range(self.n):
            acc = rhs[i]
            for k in range(i):
                acc = acc - self.upper[k][i] * y[k]
            y[i] = acc * self.inv[i]
        x = self.q[0] * y[0]
        for k in range(1, self.n):
            x = x + self.q[k] * y[k]
        return x

    def abs_det(self):
        """|det A| = Π r_kk (every r_kk is a norm, ≥ 0)."""
        out = self.diag[0]
        for d in self.diag[1:]:
            out = out * d
        return out


class Cholesky:
    """L Lᵀ = A for a symmetric positive definite A (n×n SX; its lower triangle is read).

    No pivoting is needed for an SPD matrix; about a third of the instructions of ``ca.solve``'s
    QR (n = 6: 242 against 664 for one right-hand side)."""

    def __init__(self, matrix):
        n = matrix.shape[0]
        low = [[None] * n for _ in range(n)]
        inv = [None] * n
        for j in range(n):
            acc = matrix[j, j]
            for k in range(j):
                acc = acc - low[j][k] * low[j][k]
            inv[j], low[j][j] = _reciprocal_root(acc)
            for i in range(j + 1, n):
                acc = matrix[i, j]
                for k in range(j):
                    acc = acc - low[i][k] * low[j][k]
                low[i][j] = acc * inv[j]
        self.n, self.low, self.inv = n, low, inv

    def solve(self, rhs):
        """A⁻¹ rhs (rhs SX (n,) or (n, m)) by two triangular solves (multiplying by the kept
        reciprocals of the pivots: no division)."""
        n, low = self.n, self.low
        columns = []
        for b in _columns(rhs):
            y = [None] * n
            for i in range(n):
                acc = b[i]
                for k in range(i):
                    acc = acc - low[i][k] * y[k]
                y[i] = acc * self.inv[i]
            x = [None] * n
            for i in reversed(range(n)):
                acc = y[i]
                for k in range(i + 1, n):
                    acc = acc - low[k][i] * x[k]
                x[i] = acc * self.inv[i]
            columns.append(ca.vertcat(*x))
        return ca.horzcat(*columns)

    def inverse(self):
        """A⁻¹ (n×n, symmetric) = L⁻ᵀL⁻¹, L⁻¹ by forward substitution with the kept reciprocals."""
        n, low = self.n, self.low
        linv = [[ca.SX(0)] * n for _ in range(n)]
        for j in range(n):
            linv[j][j] = self.inv[j]
            for i in range(j + 1, n):
                acc = low[i][j] * linv[j][j]
                for k in range(j + 1, i):
                    acc = acc + low[i][k] * linv[k][j]
                linv[i][j] = -acc * self.inv[i]
        out = ca.SX(n, n)
        for i in range(n):
            for j in range(i + 1):
                acc = linv[i][i] * linv[i][j]
                for k in range(i + 1, n):
                    acc = acc + linv[k][i] * linv[k][j]
                out[i, j] = acc
                out[j, i] = acc
        return out


def spd_solve(matrix, rhs):
    """matrix⁻¹ rhs for a symmetric positive definite ``matrix`` (n×n SX; its lower triangle is
    read) by Cholesky, L Lᵀ = matrix, and two triangular solves."""
    return Cholesky(matrix).solve(rhs)


def solve3(matrix, rhs):
    """matrix⁻¹ rhs for a nonsingular 3×3 ``matrix`` (SX) by Cramer's rule in cross products:
    with rows s_i, matrix⁻¹ = [s₁ × s₂, s₂ × s₀, s₀ × s₁] / (s₀·(s₁ × s₂)), one division."""
    rows = [matrix[i, :].T for i in range(3)]
    columns = [ca.cross(rows[1], rows[2]), ca.cross(rows[2], rows[0]), ca.cross(rows[0], rows[1])]
    inverse_det = 1 / ca.dot(rows[0], columns[0])
    return (columns[0] * rhs[0] + columns[1] * rhs[1] + columns[2] * rhs[2]) * inverse_det
