/* Physics against physics: discrete analytic solutions of explicit and symplectic Euler, the
   continuous oscillator period, free fall, momentum and energy. */
#include "adaptive_sheet.h"
#include "test.h"
#include <complex.h>
#include <string.h>

static ash_desc bare(int nx, int ny, double dt, ash_integrator integ)
{
    ash_desc d = ash_desc_paper();
    d.nx = nx; d.ny = ny;
    d.time_step = dt;
    d.substeps = 1;
    d.max_level = 0;
    d.adaptive = 0;
    d.integrator = integ;
    return d;
}

/* Entry (0,0) and (0,1) of A^n for the 2x2 update matrix A, by its eigenvalues:
   A^n = (l1^n (A - l2 I) - l2^n (A - l1 I)) / (l1 - l2). Independent of the stepping loop. */
static void matrix_power_row0(double A[2][2], int n, double out[2])
{
    double tr = A[0][0] + A[1][1], det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    double complex disc = csqrt((double complex)(tr * tr - 4.0 * det));
    double complex l1 = 0.5 * (tr + disc), l2 = 0.5 * (tr - disc);
    double complex p1 = cpow(l1, n), p2 = cpow(l2, n);
    out[0] = creal((p1 * (A[0][0] - l2) - p2 * (A[0][0] - l1)) / (l1 - l2));
    out[1] = creal((p1 * A[0][1] - p2 * A[0][1]) / (l1 - l2));
}

/* A square 2 x 2 sheet stretched radially by eps oscillates in one exact linear mode:
   per axis delta'' = -(4k/m) delta - (4c/m) delta' (edge and diagonal springs keep their
   directions by symmetry). */
static void run_breathing(ash_integrator integ, int steps, double *sim, double *exact)
{
    double L = 0.5, eps = 0.01, dt = 1e-3, k, c, m, w2, g, A[2][2], row[2];
    ash_desc d = bare(2, 2, dt, integ);
    ash_sheet *s;
    ash_view v;
    int q, n;
    d.size_x = d.size_y = L;
    d.gravity[2] = 0;
    d.origin[0] = d.origin[1] = -0.5 * L;
    k = d.stiffness; c = d.damping; m = d.mass / 4;
    *sim = *exact = 1e300;
    if (ash_create(&d, &s) != ASH_OK) return;
    v = ash_get_view(s);
    for (q = 0; q < 4; q++) {
        double p[3];
        int idx = v.index[q];
        p[0] = v.x[idx] * (1 + eps); p[1] = v.y[idx] * (1 + eps); p[2] = 0;
        ash_set_point(s, q, p, NULL);
    }
    for (n = 0; n < steps; n++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return; }
    v = ash_get_view(s);
    *sim = v.x[v.index[3]] - 0.5 * L; /* corner (1,1): delta along x */
    w2 = 4 * k / m; g = 4 * c / m;
    if (integ == ASH_EXPLICIT_EULER) {
        A[0][0] = 1; A[0][1] = dt; A[1][0] = -w2 * dt; A[1][1] = 1 - g * dt;
    } else {
        A[0][0] = 1 - w2 * dt * dt; A[0][1] = dt * (1 - g * dt); A[1][0] = -w2 * dt; A[1][1] = 1 - g * dt;
    }
    matrix_power_row0(A, steps, row);
    *exact = row[0] * (0.5 * L * eps);
    ash_destroy(s);
}

static void damped_spring_explicit_matches_discrete_solution(void)
{
    double sim, exact;
    run_breathing(ASH_EXPLICIT_EULER, 400, &sim, &exact);
    test_note("explicit: delta(400 dt) simulated %.15g, analytic %.15g", sim, exact);
    ENSURE_NEAR(sim, exact, 1e-12 + 1e-9 * fabs(exact));
}

static void damped_spring_symplectic_matches_discrete_solution(void)
{
    double sim, exact;
    run_breathing(ASH_SYMPLECTIC_EULER, 400, &sim, &exact);
    test_note("symplectic: delta(400 dt) simulated %.15g, analytic %.15g", sim, exact);
    ENSURE_NEAR(sim, exact, 1e-12 + 1e-9 * fabs(exact));
}

/* Undamped breathing mode with symplectic Euler at a small step: the period between upward
   zero crossings matches 2 pi / omega within 0.1 %. */
static void oscillator_period(void)
{
    double L = 0.5, eps = 0.01, dt = 2e-5, w, T, prev = 0, t_first = -1, t_last = -1;
    ash_desc d = bare(2, 2, dt, ASH_SYMPLECTIC_EULER);
    ash_sheet *s;
    ash_view v;
    int q, n, crossings = 0;
    d.size_x = d.size_y = L;
    d.gravity[2] = 0;
    d.damping = 0;
    d.origin[0] = d.origin[1] = -0.5 * L;
    ENSURE_OK(ash_create(&d, &s));
    v = ash_get_view(s);
    for (q = 0; q < 4; q++) {
        double p[3];
        int idx = v.index[q];
        p[0] = v.x[idx] * (1 + eps); p[1] = v.y[idx] * (1 + eps); p[2] = 0;
        ash_set_point(s, q, p, NULL);
    }
    w = sqrt(4 * d.stiffness / (d.mass / 4));
    T = 2 * 3.14159265358979 / w;
    for (n = 1; n * dt < 10.5 * T; n++) {
        double x;
        ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        x = v.x[v.index[3]] - 0.5 * L;
        if (prev < 0 && x >= 0) {
            double tc = (n - 1 + prev / (prev - x)) * dt;
            if (t_first < 0) t_first = tc;
            t_last = tc;
            crossings++;
        }
        prev = x;
    }
    ENSURE(crossings >= 10);
    test_note("period %.6f s, analytic 2 pi / omega = %.6f s", (t_last - t_first) / (crossings - 1), T);
    ENSURE_NEAR((t_last - t_first) / (crossings - 1), T, 1e-3 * T);
    ash_destroy(s);
}

/* A free sheet with springs at rest falls as one body: z_n = z0 - g dt^2 n(n-1)/2 for explicit
   Euler, n(n+1)/2 for symplectic, with dt the sub-step. */
static void free_fall(void)
{
    int integ;
    for (integ = 0; integ < 2; integ++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        int n, k, N = 50;
        double dt, exact, worst = 0;
        d.integrator = (ash_integrator)integ;
        ENSURE_OK(ash_create(&d, &s));
        for (n = 0; n < N; n++) ENSURE_OK(ash_step(s));
        dt = d.time_step / ash_get_desc(s).substeps;
        n = N * ash_get_desc(s).substeps;
        exact = -9.81 * dt * dt * (integ == 0 ? n * (n - 1.0) : n * (n + 1.0)) / 2;
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double e = fabs(v.z[v.index[k]] - exact);
            if (e > worst) worst = e;
        }
        test_note("%s: drop %.9f m after %d sub-steps, max error %.3g m", integ ? "symplectic" : "explicit", -exact, n, worst);
        ENSURE(worst < 1e-9);
        ENSURE(ash_get_stats(s).refinements_sum == 0); /* a flat fall never creases */
        ash_destroy(s);
    }
}

/* A free uniform sheet, gravity off, kicked unevenly: momentum is conserved to rounding,
   energy never grows (dashpots only remove it). */
static void uniform_sheet_conserves_momentum_and_dissipates(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    double p0[3], p1[3], e0, e1, k, g, el, prev;
    int k2, n;
    d.gravity[2] = 0;
    d.adaptive = 0;
    ENSURE_OK(ash_create(&d, &s));
    v = ash_get_view(s);
    for (k2 = 0; k2 < v.count; k2++) {
        double vel[3];
        vel[0] = 0.3 * sin(1.7 * k2); vel[1] = 0.2 * cos(0.9 * k2); vel[2] = 0.5 * sin(0.37 * k2 * k2);
        ash_set_point(s, k2, NULL, vel);
    }
    ash_momentum(s, p0);
    ash_energy(s, &k, &g, &el);
    e0 = prev = k + el;
    for (n = 0; n < 60; n++) {
        ENSURE_OK(ash_step(s));
        ash_energy(s, &k, &g, &el);
        ENSURE_MSG(k + el <= prev * (1 + 1e-9), "energy grew at step %d: %g -> %g", n, prev, k + el);
        prev = k + el;
    }
    ash_momentum(s, p1);
    e1 = prev;
    test_note("momentum drift %.3g %.3g %.3g kg m/s; energy %.4g -> %.4g J", p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2], e0, e1);
    ENSURE_NEAR(p1[0], p0[0], 1e-12);
    ENSURE_NEAR(p1[1], p0[1], 1e-12);
    ENSURE_NEAR(p1[2], p0[2], 1e-12);
    ash_destroy(s);
}

TEST_SUITE(physics)
{
    TEST(damped_spring_explicit_matches_discrete_solution);
    TEST(damped_spring_symplectic_matches_discrete_solution);
    TEST(oscillator_period);
    TEST(free_fall);
    TEST(uniform_sheet_conserves_momentum_and_dissipates);
}
