/* Physical consistency of the estimates Θ̂: each adapted body's pseudo-inertia kept positive
 * definite, by projection.
 *
 * A body's parameters are realisable by a positive mass distribution exactly when its
 * pseudo-inertia P is positive semi-definite (Wensing, Kim and Slotine, "Linear matrix
 * inequalities for physically consistent inertial parameter identification", IEEE RA-L 2018):
 *   spatial link or object (m, m c, I about its frame's origin):  P = [[Σ, m c], [m cᵀ, m]],
 *                                                                  Σ = ½ tr(I) 1 − I;
 *   planar link (m, m c, I about the joint):         P = [[I, m c], [m c, m]];
 *   planar object (m, I):                            P = [[I, 0], [0, m]].
 * P ⪰ 0 holds the mass positive and the principal moments to the triangle inequalities
 * (Σ ⪰ 0 ⇔ I_k + I_l ≥ I_j about the centre of mass). Where an adapted body's P has an eigenvalue
 * below PYCOOP_MIN_PSEUDO_INERTIA / 2, those below PYCOOP_MIN_PSEUDO_INERTIA are raised to it: the
 * nearest such P in the Frobenius norm. Bodies are found by name (symbolic/layout.py): an entry named "<body>.m"
 * starts one, and its length (10, 3 or 2 entries) says which kind it is. */
#include <math.h>
#include <string.h>

#include "internal.h"

#define DIM 4

/* 1 if the name ends in ".m": the first entry of a body's parameters. */
static int starts_body(const char *name)
{
    const size_t k = strlen(name);
    return k >= 2 && name[k - 2] == '.' && name[k - 1] == 'm';
}

/* 1 if the symmetric d×d matrix P − floor·1 (not changed) has a Cholesky factorisation with non-negative pivots. */
static int at_least(double P[DIM][DIM], int d, double floor)
{
    double L[DIM][DIM];
    int i, j, k;
    if (d == 2) { /* the planar bodies, every tick of the planar controller: no square root */
        const double a = P[0][0] - floor, c = P[1][1] - floor;
        return a > 0.0 && c > 0.0 && a * c > P[0][1] * P[0][1];
    }
    for (j = 0; j < d; ++j) {
        double pivot = P[j][j] - floor;
        for (k = 0; k < j; ++k) pivot -= L[j][k] * L[j][k];
        if (!(pivot > 0.0)) return 0;
        L[j][j] = sqrt(pivot);
        for (i = j + 1; i < d; ++i) {
            double v = P[i][j];
            for (k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
            L[i][j] = v / L[j][j];
        }
    }
    return 1;
}

/* P replaced by V max(Λ, floor) Vᵀ (cyclic Jacobi: P = V Λ Vᵀ, to round-off). */
static void raise_eigenvalues(double P[DIM][DIM], int d, double floor)
{
    double V[DIM][DIM] = {{0.0}}, out[DIM][DIM];
    int sweep, p, q, i, j;
    for (i = 0; i < d; ++i) V[i][i] = 1.0;
    for (sweep = 0; sweep < 50; ++sweep) {
        double off = 0.0, scale = 0.0;
        for (i = 0; i < d; ++i)
            for (j = 0; j < d; ++j) {
                if (i == j) scale += fabs(P[i][j]);
                else off += fabs(P[i][j]);
            }
        if (!(off > 1e-300) || off <= 1e-17 * scale) break;
        for (p = 0; p < d; ++p)
            for (q = p + 1; q < d; ++q) {
                double theta, t, c, s;
                if (P[p][q] == 0.0) continue;
                theta = (P[q][q] - P[p][p]) / (2.0 * P[p][q]);
                t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (i = 0; i < d; ++i) { /* P ← P G, then Gᵀ P; V ← V G */
                    const double a = P[i][p], b = P[i][q];
                    P[i][p] = c * a - s * b, P[i][q] = s * a + c * b;
                }
                for (i = 0; i < d; ++i) {
                    const double a = P[p][i], b = P[q][i];
                    P[p][i] = c * a - s * b, P[q][i] = s * a + c * b;
                }
                for (i = 0; i < d; ++i) {
                    const double a = V[i][p], b = V[i][q];
                    V[i][p] = c * a - s * b, V[i][q] = s * a + c * b;
                }
            }
    }
    for (i = 0; i < d; ++i)
        for (j = 0; j < d; ++j) {
            int k;
            double v = 0.0;
            for (k = 0; k < d; ++k) v += V[i][k] * (P[k][k] > floor ? P[k][k] : floor) * V[j][k];
            out[i][j] = v;
        }
    for (i = 0; i < d; ++i)
        for (j = 0; j < d; ++j) P[i][j] = 0.5 * (out[i][j] + out[j][i]);
}

/* Body x (its `count` entries from "<body>.m") within the floor, projected if not; 1 if projected.
 * Inertia entries in Pinocchio's order Ixx, Ixy, Iyy, Ixz, Iyz, Izz. */
static int project_body(double *x, int count)
{
    double P[DIM][DIM] = {{0.0}};
    const double floor = PYCOOP_MIN_PSEUDO_INERTIA;
    const int spatial = count == 10, h = count == 10 || count == 3;
    const int d = spatial ? 4 : 2;
    if (spatial) {
        const double *I = x + 4;
        const double half = 0.5 * (I[0] + I[2] + I[5]);
        P[0][0] = half - I[0], P[1][1] = half - I[2], P[2][2] = half - I[5];
        P[0][1] = P[1][0] = -I[1], P[0][2] = P[2][0] = -I[3], P[1][2] = P[2][1] = -I[4];
        P[0][3] = P[3][0] = x[1], P[1][3] = P[3][1] = x[2], P[2][3] = P[3][2] = x[3];
        P[3][3] = x[0];
    } else {
        P[0][0] = x[count - 1], P[1][1] = x[0];
        if (h) P[0][1] = P[1][0] = x[1];
    }
    /* half the floor: a body the last step projected (to the floor, up to round-off) passes until
     * the adaptation moves it out again */
    if (at_least(P, d, 0.5 * floor)) return 0;
    raise_eigenvalues(P, d, floor);
    if (spatial) {
        double *I = x + 4;
        const double trace = P[0][0] + P[1][1] + P[2][2];
        I[0] = trace - P[0][0], I[2] = trace - P[1][1], I[5] = trace - P[2][2];
        I[1] = -P[0][1], I[3] = -P[0][2], I[4] = -P[1][2];
        x[1] = P[0][3], x[2] = P[1][3], x[3] = P[2][3];
        x[0] = P[3][3];
    } else {
        x[count - 1] = P[0][0], x[0] = P[1][1];
        if (h) x[1] = P[0][1];
    }
    return 1;
}

int pycoop_project_estimates(const pycoop_model *m, const double *gain, double *theta)
{
    int j, mask = 0;
    for (j = 0; j < m->n_theta; ++j) {
        int start = j, end = j + 1, count, body = 0, k;
        if (gain[j] == 0.0) continue;
        while (start > 0 && !starts_body(m->theta_names[start])) --start;
        while (end < m->n_theta && !starts_body(m->theta_names[end])) ++end;
        j = end - 1; /* the body is done: go on after it */
        count = end - start;
        if (!starts_body(m->theta_names[start]) || (count != 10 && count != 3 && count != 2) ||
            !project_body(theta + start, count))
            continue;
        for (k = 0; k < start; ++k) body += starts_body(m->theta_names[k]);
        mask |= 1 << (body < 30 ? body : 30);
    }
    return mask;
}
