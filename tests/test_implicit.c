/* Implicit (backward) Euler against physics: the discrete analytic solution of backward Euler,
   hard cases where explicit Euler diverges (energy bounded by the work done on the sheet),
   agreement with explicit Euler at small steps, momentum, reuse of the symbolic analysis,
   the CG fallback and solver failures that leave the sheet unchanged.

   This file compiles its own private copy of the implementation (ASH_STATIC: every function
   static, so nothing clashes with impl.c) to reach the internal test hooks
   ash__implicit_force_cg / ash__implicit_test_hooks and ash__accel (the clamp's force, for
   the work it does). Build it with the same ASH_USE_CHOLMOD setting as the rest. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function" /* the static API this file does not call */
#endif
#define ASH_STATIC
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include "test.h"
#include <complex.h>
#include <string.h>
#include <stdlib.h>
#include <time.h>

#ifdef ASH_USE_CHOLMOD
#define SOLVERS 2 /* 0: CHOLMOD, 1: CG forced */
#else
#define SOLVERS 1 /* CG only */
#endif
static const char *solver_name(int cg) { return cg ? "CG" : "CHOLMOD"; }

static ash_desc implicit_desc(void)
{
    ash_desc d = ash_desc_paper();
    d.integrator = ASH_IMPLICIT_EULER;
    d.substeps = 1;
    return d;
}

static int make(const ash_desc *d, int cg, ash_sheet **s)
{
    if (ash_create(d, s) != ASH_OK) return 0;
    if (cg && ash__implicit_force_cg(*s, 1) != ASH_OK) { ash_destroy(*s); return 0; }
    return 1;
}

static double total_energy(const ash_sheet *s)
{
    double k, g, e;
    ash_energy(s, &k, &g, &e);
    return k + g + e;
}

static int all_finite(const ash_sheet *s)
{
    ash_view v = ash_get_view(s);
    int k;
    for (k = 0; k < v.count; k++) {
        int i = v.index[k];
        if (!ash__finite(v.x[i] + v.y[i] + v.z[i] + v.vx[i] + v.vy[i] + v.vz[i])) return 0;
    }
    return 1;
}

/* ---- the breathing mode against backward Euler's discrete solution ---- */

/* Entry (0,0) of B^n for a 2x2 matrix B, by its eigenvalues (independent of any stepping). */
static double power00(double B[2][2], int n)
{
    double tr = B[0][0] + B[1][1], det = B[0][0] * B[1][1] - B[0][1] * B[1][0];
    double complex disc = csqrt((double complex)(tr * tr - 4.0 * det));
    double complex l1 = 0.5 * (tr + disc), l2 = 0.5 * (tr - disc);
    double complex p1 = cpow(l1, n), p2 = cpow(l2, n);
    return creal((p1 * (B[0][0] - l2) - p2 * (B[0][0] - l1)) / (l1 - l2));
}

/* A 2 x 2 sheet stretched radially by eps: per axis delta'' = -(4k/m) delta - (4c/m) delta'
   (test_physics.c). Backward Euler's update is [[1, -h], [w2 h, 1 + g h]]^-1. The motion is
   along the springs, whose directions do not turn, so the linearised step is exact up to
   rounding (positions near 0.25 m carry ~5e-17 m). Returns simulated and analytic delta after
   `steps` steps; *cont: the continuous solution, to show the test can tell them apart. */
static void run_breathing(int cg, double h, int steps, double *sim, double *exact, double *cont)
{
    double L = 0.5, eps = 1e-4, x0 = 0.5 * L * eps, k, c, m, w2, g, det, B[2][2], wd;
    ash_desc d = implicit_desc();
    ash_sheet *s;
    ash_view v;
    int q, n;
    d.nx = d.ny = 2;
    d.size_x = d.size_y = L;
    d.origin[0] = d.origin[1] = -0.5 * L;
    d.gravity[2] = 0;
    d.time_step = h;
    d.max_level = 0;
    d.adaptive = 0;
    *sim = *exact = *cont = 1e300;
    if (!make(&d, cg, &s)) return;
    v = ash_get_view(s);
    for (q = 0; q < 4; q++) {
        double p[3];
        p[0] = v.x[v.index[q]] * (1 + eps); p[1] = v.y[v.index[q]] * (1 + eps); p[2] = 0;
        ash_set_point(s, q, p, NULL);
    }
    for (n = 0; n < steps; n++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return; }
    v = ash_get_view(s);
    *sim = v.x[v.index[3]] - 0.5 * L;
    k = d.stiffness; c = d.damping; m = d.mass / 4;
    w2 = 4 * k / m; g = 4 * c / m;
    det = 1 + g * h + w2 * h * h;
    B[0][0] = (1 + g * h) / det; B[0][1] = h / det; B[1][0] = -w2 * h / det; B[1][1] = 1 / det;
    *exact = power00(B, steps) * x0;
    wd = sqrt(w2 - 0.25 * g * g); /* underdamped: x0 e^{-g t/2} (cos wd t + g/(2 wd) sin wd t) */
    *cont = x0 * exp(-0.5 * g * h * steps) * (cos(wd * h * steps) + 0.5 * g / wd * sin(wd * h * steps));
    ash_destroy(s);
}

static void breathing_case(int cg)
{
    /* h = 2.5 ms is 5x the explicit bound of this sheet (omega h = 0.32); two sample times */
    static const int counts[2] = {40, 150};
    double h = 2.5e-3, x0 = 0.125 * 1e-4;
    int t;
    for (t = 0; t < 2; t++) {
        double sim, exact, cont;
        run_breathing(cg, h, counts[t], &sim, &exact, &cont);
        test_note("%s, %d steps of %g s: delta simulated %.15g, backward Euler %.15g, continuous %.6g",
                  solver_name(cg), counts[t], h, sim, exact, cont);
        /* tolerance 1e-9 of the initial amplitude (1.25e-14 m): 200x the rounding seen */
        ENSURE_NEAR(sim, exact, 1e-9 * x0);
        ENSURE(fabs(exact - cont) > 1e3 * 1e-9 * x0); /* the test would see a wrong integrator */
    }
}

static void decay_matches_backward_euler(void) { breathing_case(0); }
static void cg_decay_matches_backward_euler(void) { breathing_case(1); }

/* ---- hard cases ---- */

/* Corner path: the anchor plus amp sin(2 pi freq t) along z. */
typedef struct whip { double anchor[3], amp, freq; } whip;
static void whip_path(void *user, double t, double p[3])
{
    const whip *w = (const whip *)user;
    p[0] = w->anchor[0];
    p[1] = w->anchor[1];
    p[2] = w->anchor[2] + w->amp * sin(2 * ASH__PI * w->freq * t);
}

/* The whipped corner (0,0): grid index, kinetic + gravitational energy of mass m at state
   (x, v), and the force the sheet's springs and dashpots exert on it: m a - m g + drag m v from
   ash__accel (the paper's rule), the scattered leaf-spring force (the consistent rule). */
static size_t corner(const ash_sheet *s) { return ash__idx(&s->g, 0, 0); }
static double corner_energy(const ash_sheet *s, double m, const double x[3], const double v[3])
{
    return 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) -
           m * (s->desc.gravity[0] * x[0] + s->desc.gravity[1] * x[1] + s->desc.gravity[2] * x[2]);
}
static void corner_state(const ash_sheet *s, double x[3], double v[3])
{
    const ash__buf *b = &s->g.buf[s->cur];
    size_t i = corner(s);
    x[0] = b->x[i]; x[1] = b->y[i]; x[2] = b->z[i];
    v[0] = b->vx[i]; v[1] = b->vy[i]; v[2] = b->vz[i];
}
static void corner_spring_force(ash_sheet *s, double f[3])
{
    const ash__buf *b = &s->g.buf[s->cur];
    size_t i = corner(s);
    double a[3], m = s->g.mass[i], v[3];
    int k;
    if (s->desc.rule == ASH_RULE_CONSISTENT) {
        ash__spring_forces(s, b);
        f[0] = s->g.fx[i]; f[1] = s->g.fy[i]; f[2] = s->g.fz[i];
        return;
    }
    v[0] = b->vx[i]; v[1] = b->vy[i]; v[2] = b->vz[i];
    ash__accel(s, b, i, s->g.level[i], s->time, a);
    for (k = 0; k < 3; k++) f[k] = m * a[k] - m * s->desc.gravity[k] + s->desc.drag * m * v[k];
}

/* Power bound of the one-sided springs (refined sheets only). ash_energy counts a spring felt
   by one mass as a quarter of k ext^2 and it acts on that mass alone, so it exchanges power
   F . (v_p + v_q) / 2 (spring) and F_c . v_p (dashpot) with no energy store: the model
   itself does not conserve this energy across level borders (explicit Euler at a small step
   shows the same). Returns h * sum of |F| (|v_p| + |v_q|) over them, a bound of that work. */
static double one_sided_bound(const ash_sheet *s, double h)
{
    const ash__grid *g = &s->g;
    const ash__buf *b = &g->buf[s->cur];
    double sum = 0;
    int k, d;
    if (s->desc.rule == ASH_RULE_CONSISTENT) return 0; /* leaf springs: every force has its reaction */
    for (k = 0; k < s->level_start[ASH_MAX_LEVEL + 1]; k++) {
        size_t p = (size_t)g->active[k], q;
        int l = g->level[p];
        for (d = 0; d < ASH__DIRS; d++) {
            double st[6], e[3], len, rate, vp, vq;
            q = (size_t)((ptrdiff_t)p + s->off[l][d]);
            if (g->level[q] == l || !ash__neighbour(s, b, p, l, d, st)) continue; /* mutual or outside */
            e[0] = st[0] - b->x[p]; e[1] = st[1] - b->y[p]; e[2] = st[2] - b->z[p];
            len = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            if (!(len > 0)) continue;
            rate = ((st[3] - b->vx[p]) * e[0] + (st[4] - b->vy[p]) * e[1] + (st[5] - b->vz[p]) * e[2]) / len;
            vp = sqrt(b->vx[p] * b->vx[p] + b->vy[p] * b->vy[p] + b->vz[p] * b->vz[p]);
            vq = sqrt(st[3] * st[3] + st[4] * st[4] + st[5] * st[5]);
            sum += fabs(s->k[l] * (len - s->rest[l][d]) + s->c[l] * rate) * (vp + vq);
        }
    }
    return sum * h;
}

typedef struct hard_result {
    int steps_ok, finite, refinements;
    double e0, worst_excess, work, bound, refine, e_end; /* worst of E_n - E_0 - W_n - B_n - R_n */
    int64_t analyses;
} hard_result;

/* Runs `steps` steps. After each: the step returned ASH_OK, every point is finite, and
   E_n - E_0 - W_n - B_n - R_n is recorded. W_n is the work done on the sheet by the whipping
   clamp (if any): per step the change of the clamp mass's own kinetic + gravitational energy
   (at its mass after the step) minus F_s . dx, F_s the force of the sheet on it at the end of
   the step (the discrete work for which backward Euler is dissipative: its energy balance is
   -F_s(x1) . dx plus negative terms). B_n = 0 on a uniform sheet and under the consistent
   rule; on a sheet refined under the paper's rule it bounds the work of the one-sided springs
   (one_sided_bound). R_n is the energy refinement itself added to the start states (new and
   re-lumped masses, split springs), summed by the track_energy hook: the model's doing, not
   the integrator's. */
static void run_hard(ash_sheet *s, int whipped, int steps, hard_result *res)
{
    int n;
    memset(res, 0, sizeof *res);
    res->e0 = res->e_end = total_energy(s);
    res->finite = 1;
    if (!ash__implicit_get(s)) return;
    s->implicit->track_energy = 1;
    s->implicit->refine_energy = 0;
    for (n = 0; n < steps; n++) {
        double x0[3], v0[3], x1[3], v1[3], f[3], ex, m;
        corner_state(s, x0, v0);
        if (ash_step(s) != ASH_OK) { test_note("step %d: %s", n, ash_last_error(s)); break; }
        if (!all_finite(s)) { res->finite = 0; break; }
        if (whipped) {
            corner_state(s, x1, v1);
            m = s->g.mass[corner(s)];
            corner_spring_force(s, f);
            res->work += corner_energy(s, m, x1, v1) - corner_energy(s, m, x0, v0) -
                         (f[0] * (x1[0] - x0[0]) + f[1] * (x1[1] - x0[1]) + f[2] * (x1[2] - x0[2]));
        }
        res->bound += one_sided_bound(s, s->desc.time_step / s->desc.substeps);
        res->refine = s->implicit->refine_energy;
        res->e_end = total_energy(s);
        ex = res->e_end - res->e0 - res->work - res->bound - res->refine;
        if (ex > res->worst_excess) res->worst_excess = ex;
        if (!(res->e_end < 1e6)) { res->finite = 0; break; } /* blown up (the sheets hold < 100 J) */
        res->steps_ok++;
    }
    res->refinements = (int)ash_get_stats(s).refinements_sum;
    res->analyses = ash_get_stats(s).solver_analyses;
}

/* The control: explicit Euler with the same desc and step (stability check off) diverges. */
static int explicit_diverges(ash_desc d, void (*setup)(ash_sheet *, whip *), whip *w, int steps)
{
    ash_sheet *s;
    int n, diverged = 0;
    d.integrator = ASH_EXPLICIT_EULER;
    d.check_stability = 0;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    setup(s, w);
    for (n = 0; n < steps && !diverged; n++) {
        ash_result r = ash_step(s);
        diverged = r == ASH_ERR_DIVERGED || (r == ASH_OK && !all_finite(s));
    }
    ash_destroy(s);
    return diverged;
}

/* Scenes: hanging from the two top corners; free and stretched 50 % about its centre (with a
   small out-of-plane ripple so it may crumple); hanging from corner (0,0) that whips. */
static void setup_hanging(ash_sheet *s, whip *w)
{
    (void)w;
    ash_clamp(s, 0, s->desc.ny - 1, NULL, NULL);
    ash_clamp(s, s->desc.nx - 1, s->desc.ny - 1, NULL, NULL);
}
static void setup_stretched(ash_sheet *s, whip *w)
{
    ash_view v = ash_get_view(s);
    int k;
    (void)w;
    for (k = 0; k < v.count; k++) {
        double p[3], u, t;
        ash_view_uv(&v, k, &u, &t);
        p[0] = 0.5 + 1.5 * (v.x[v.index[k]] - 0.5);
        p[1] = 0.5 + 1.5 * (v.y[v.index[k]] - 0.5);
        p[2] = 0.01 * sin(7.0 * u + 3.0 * t);
        ash_set_point(s, k, p, NULL);
    }
}
static void setup_whipped(ash_sheet *s, whip *w)
{
    const ash__buf *b = &s->g.buf[s->cur];
    size_t i = corner(s);
    w->anchor[0] = b->x[i]; w->anchor[1] = b->y[i]; w->anchor[2] = b->z[i];
    w->amp = 0.2;
    w->freq = 5.0;
    ash_clamp(s, 0, 0, whip_path, w);
}

/* ASH_TEST_QUICK=1 (the sanitizer run): the refined variants run fewer steps. */
static int quick_run(void)
{
    const char *q = getenv("ASH_TEST_QUICK");
    return q && q[0] == '1';
}

/* The variants of a hard case: rule, refinement, solver (CG forced, or the only one), level-0
   masses across, max_level, steps (quick runs: 30). */
typedef struct hard_variant { ash_rule rule; int adaptive, cg, n, max_level, steps; } hard_variant;
static const hard_variant hard_variants[] = {
    {ASH_RULE_PAPER, 0, 0, 10, 3, 1000},
    {ASH_RULE_PAPER, 0, 1, 10, 3, 1000},
    {ASH_RULE_CONSISTENT, 1, 0, 5, 2, 1000},
    {ASH_RULE_PAPER, 1, 0, 5, 2, 300},
    {ASH_RULE_CONSISTENT, 1, 1, 5, 1, 300},
};

/* One hard case: first the control (explicit Euler diverges on it at the same step), then
   every variant with the solvers compiled in, each with no NaN and the energy never above its
   start plus the work done on the sheet (run_hard), to a tolerance of 1e-9 of the energies
   involved. (Where one linearised step is not dissipative: whipped_corner_linearisation_limit.) */
static void hard_case(const char *name, ash_desc d0, void (*setup)(ash_sheet *, whip *), int whipped)
{
    size_t v;
    whip w;
    if (!quick_run()) /* the control is physics, not memory safety: not under the sanitizers */
        ENSURE_MSG(explicit_diverges(d0, setup, &w, 1000), "%s: explicit Euler did not diverge: not a hard case", name);
    for (v = 0; v < sizeof hard_variants / sizeof hard_variants[0]; v++) {
        const hard_variant *hv = &hard_variants[v];
        ash_desc d = d0;
        ash_sheet *s;
        hard_result res;
        int use_cg = SOLVERS == 1 ? 1 : hv->cg, steps = quick_run() ? 30 : hv->steps;
        double tol, c0 = (double)clock();
        if (SOLVERS == 1 && hv->cg) continue; /* CG is the only solver: the first rows cover it */
        d.rule = hv->rule;
        d.adaptive = hv->adaptive;
        d.nx = d.ny = hv->n;
        d.max_level = hv->max_level;
        ENSURE(make(&d, use_cg, &s));
        setup(s, &w);
        run_hard(s, whipped, steps, &res);
        tol = 1e-9 * (fabs(res.e0) + fabs(res.work) + res.bound + fabs(res.refine)) + 1e-12;
        test_note("%s, %s rule, %dx%d, %s, refinement %s: %d steps, E %.6g -> %.6g J, clamp work %.4g J, "
                  "one-sided bound %.3g J, refinement adds %.3g J, worst excess %.3g J (tolerance %.2g), "
                  "%d refinements, %lld analyses, %.2f s",
                  name, hv->rule == ASH_RULE_PAPER ? "paper" : "consistent", hv->n, hv->n, solver_name(use_cg),
                  hv->adaptive ? "on" : "off", res.steps_ok, res.e0, res.e_end, res.work, res.bound, res.refine,
                  res.worst_excess, tol, res.refinements, (long long)res.analyses, ((double)clock() - c0) / CLOCKS_PER_SEC);
        ENSURE_MSG(res.steps_ok == steps && res.finite, "%s: stopped at step %d", name, res.steps_ok);
        ENSURE_MSG(res.worst_excess <= tol, "%s: energy rose %.3g J above start + work", name, res.worst_excess);
        ash_destroy(s);
    }
}

/* Where the energy bound stops holding: one Newton step (linearised backward Euler) is not
   dissipative for a strongly nonlinear motion. A 6 x 6 sheet with the whipped corner's patch
   refined to level 2: the corner moves 0.1 m in its first step of 1/60 s, four fine spacings.
   Measured: an excess of 1.45 J at step 1, against 40.8 J of clamp work over 100 steps (3.6 %),
   none at 4 sub-steps per step. Stated tolerance at 1 sub-step: 5 % of the clamp work; at 4
   sub-steps the strict bound of hard_case. 100 steps each (the excess appears at step 1). */
static void whipped_corner_linearisation_limit(void)
{
    int sub;
    for (sub = 1; sub <= 4; sub += 3) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        hard_result res;
        whip w;
        d.rule = ASH_RULE_CONSISTENT;
        d.adaptive = 0;
        d.nx = d.ny = 6;
        d.max_level = 2;
        d.substeps = sub;
        ENSURE(make(&d, 0, &s));
        ENSURE_OK(ash_refine_region(s, 0, 0, 0.5, 0.5, 1));
        ENSURE_OK(ash_refine_region(s, 0, 0, 0.3, 0.3, 2));
        setup_whipped(s, &w);
        run_hard(s, 1, 100, &res);
        test_note("%d sub-step(s): E %.6g -> %.6g J, clamp work %.4g J, worst excess %.3g J", sub, res.e0, res.e_end,
                  res.work, res.worst_excess);
        ENSURE(res.steps_ok == 100 && res.finite);
        if (sub == 1) ENSURE(res.worst_excess <= 0.05 * res.work);
        else ENSURE(res.worst_excess <= 1e-9 * (fabs(res.e0) + fabs(res.work)) + 1e-12);
        ash_destroy(s);
    }
}

static void hard_stiff_k1e4(void)
{
    ash_desc d = implicit_desc();
    d.stiffness = 1e4; /* 100 x the default example, at T = 1/60 s in one step */
    hard_case("k = 1e4", d, setup_hanging, 0);
}

static void hard_step_10x_explicit_bound(void)
{
    ash_desc d = implicit_desc(), e = ash_desc_paper();
    double bound = ash_stable_substep(&e);
    d.time_step = 10.0 * bound;
    test_note("explicit bound %.4g s; implicit step %.4g s", bound, d.time_step);
    hard_case("10 x explicit bound", d, setup_hanging, 0);
}

static void hard_stretched_50_percent(void)
{
    ash_desc d = implicit_desc();
    hard_case("stretched 50 %", d, setup_stretched, 0);
}

static void hard_whipped_corner(void)
{
    ash_desc d = implicit_desc();
    hard_case("corner whipped 0.2 m at 5 Hz", d, setup_whipped, 1);
}

/* ---- agreement with explicit Euler ---- */

/* Hanging sheet, no adaptive refinement (optionally a band refined to level 1: explicit
   Euler then runs multirate under the paper's rule and implicit solves the one-sided border
   springs; under the consistent rule both use the leaf springs), both integrators at level-0
   sub-step T / substeps for `steps` steps: both are first order, so the largest position
   difference must be small and halve with the step. */
static double max_difference(ash_rule rule, int substeps, int refined, int steps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *se, *si;
    ash_view ve, vi;
    double worst = 0;
    int n, k;
    d.adaptive = 0;
    d.rule = rule;
    d.max_level = refined;
    d.substeps = substeps;
    if (ash_create(&d, &se) != ASH_OK) return 1e300;
    d.integrator = ASH_IMPLICIT_EULER;
    if (ash_create(&d, &si) != ASH_OK) return 1e300;
    if (refined && (ash_refine_region(se, 0.3, 0.0, 0.6, 1.0, 1) != ASH_OK || ash_refine_region(si, 0.3, 0.0, 0.6, 1.0, 1) != ASH_OK))
        return 1e300;
    setup_hanging(se, NULL);
    setup_hanging(si, NULL);
    for (n = 0; n < steps; n++)
        if (ash_step(se) != ASH_OK || ash_step(si) != ASH_OK) worst = 1e300;
    ve = ash_get_view(se);
    vi = ash_get_view(si);
    for (k = 0; k < ve.count; k++) {
        int i = ve.index[k];
        double dx = ve.x[i] - vi.x[i], dy = ve.y[i] - vi.y[i], dz = ve.z[i] - vi.z[i];
        double e = sqrt(dx * dx + dy * dy + dz * dz);
        if (e > worst) worst = e;
    }
    ash_destroy(se);
    ash_destroy(si);
    return worst;
}

/* The gentle scene: the default hanging sheet over 10 steps (167 ms, it falls ~0.1 m; 2 steps
   with a band refined), at 2 and 4 times the explicit sub-step count n0 (the smallest stable
   one; 1 and 2 times with the band). Tolerance: the two
   integrators differ by under 1 mm at 4 n0 (0.1 % of the 1 m sheet), and the difference halves
   with the step (ratio in 1.8 .. 2.2: both first order, converging to the same motion). */
static void agrees_with_explicit_at_small_steps(void)
{
    int c;
    for (c = 0; c < 3; c++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        int n0, refined = c > 0;
        ash_rule rule = c == 2 ? ASH_RULE_CONSISTENT : ASH_RULE_PAPER;
        double d1, d2, c0;
        d.rule = rule;
        d.max_level = refined;
        ENSURE_OK(ash_create(&d, &s));
        n0 = ash_get_desc(s).substeps;
        ash_destroy(s);
        c0 = (double)clock();
        if (!refined) n0 *= 2;
        d1 = max_difference(rule, n0, refined, refined ? 2 : 10);
        d2 = max_difference(rule, 2 * n0, refined, refined ? 2 : 10);
        test_note("%s rule, %s, %d steps: sub-steps %d: max |x_explicit - x_implicit| %.4g m; %d: %.4g m (ratio %.3f), %.2f s",
                  rule == ASH_RULE_PAPER ? "paper" : "consistent", refined ? "band refined to level 1" : "uniform",
                  refined ? 2 : 10, n0, d1, 2 * n0, d2, d1 / d2, ((double)clock() - c0) / CLOCKS_PER_SEC);
        ENSURE(d2 < 1e-3);
        ENSURE(d1 / d2 > 1.8 && d1 / d2 < 2.2);
    }
}

/* ---- momentum and dissipation ---- */

static void free_sheet_conserves_momentum(void)
{
    int cg;
    for (cg = 0; cg < SOLVERS; cg++) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        ash_view v;
        double p0[3], p1[3], prev, e;
        int k, n, use_cg = SOLVERS == 1 ? 1 : cg;
        d.gravity[2] = 0;
        d.adaptive = 0;
        ENSURE(make(&d, use_cg, &s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double vel[3];
            vel[0] = 0.3 * sin(1.7 * k); vel[1] = 0.2 * cos(0.9 * k); vel[2] = 0.5 * sin(0.37 * k * k);
            ash_set_point(s, k, NULL, vel);
        }
        ash_momentum(s, p0);
        prev = total_energy(s);
        for (n = 0; n < 60; n++) {
            ENSURE_OK(ash_step(s));
            e = total_energy(s);
            ENSURE_MSG(e <= prev * (1 + 1e-12), "%s: energy grew at step %d: %g -> %g", solver_name(use_cg), n, prev, e);
            prev = e;
        }
        ash_momentum(s, p1);
        test_note("%s: momentum drift %.3g %.3g %.3g kg m/s, energy -> %.4g J", solver_name(use_cg),
                  p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2], prev);
        /* the matrix's rows sum to the mass (springs cancel), so momentum moves only by the
           solver's error: rounding with CHOLMOD, a 1e-10 relative residual with CG */
        ENSURE_NEAR(p1[0], p0[0], use_cg ? 1e-9 : 1e-13);
        ENSURE_NEAR(p1[1], p0[1], use_cg ? 1e-9 : 1e-13);
        ENSURE_NEAR(p1[2], p0[2], use_cg ? 1e-9 : 1e-13);
        ash_destroy(s);
    }
}

/* ---- solver bookkeeping ---- */

static void symbolic_analysis_reused(void)
{
    int cg;
    for (cg = 0; cg < SOLVERS; cg++) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        ash_stats st;
        int n, use_cg = SOLVERS == 1 ? 1 : cg;
        d.adaptive = 0;
        d.substeps = 2;
        ENSURE(make(&d, use_cg, &s));
        setup_hanging(s, NULL);
        for (n = 0; n < 20; n++) ENSURE_OK(ash_step(s));
        st = ash_get_stats(s);
        test_note("%s: after 20 steps of 2 sub-steps: %lld analyses, %lld factorisations", solver_name(use_cg),
                  (long long)st.solver_analyses, (long long)st.solver_factorizations);
        ENSURE(st.solver_analyses == 1);
        ENSURE(st.solver_factorizations == 40);
        ENSURE_OK(ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 2));
        ENSURE_OK(ash_step(s));
        ENSURE(ash_get_stats(s).solver_analyses == 2);
        for (n = 0; n < 10; n++) ENSURE_OK(ash_step(s));
        ENSURE(ash_get_stats(s).solver_analyses == 2);
        ENSURE_OK(ash_unclamp(s, 0, d.ny - 1)); /* a clamp change alters the unknowns too */
        ENSURE_OK(ash_step(s));
        ENSURE(ash_get_stats(s).solver_analyses == 3);
        ENSURE(ash_get_stats(s).solver_factorizations == 40 + 2 * 12);
        ash_destroy(s);
    }
}

/* Adaptive run: every refinement re-runs the step and forces a new analysis; the crease
   check runs on every active point after each step. */
static void refinement_redoes_step_and_analysis(void)
{
    int cg;
    for (cg = 0; cg < SOLVERS; cg++) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        ash_stats st;
        whip w;
        int n, use_cg = SOLVERS == 1 ? 1 : cg;
        ENSURE(make(&d, use_cg, &s));
        setup_whipped(s, &w);
        for (n = 0; n < 15; n++) ENSURE_OK(ash_step(s));
        st = ash_get_stats(s);
        test_note("%s: %lld refinements, %lld backups (re-run steps), %lld analyses, %lld factorisations, finest %d, "
                  "%d points", solver_name(use_cg), (long long)st.refinements_sum, (long long)st.backups_sum,
                  (long long)st.solver_analyses, (long long)st.solver_factorizations, st.finest_level, st.active_points);
        ENSURE(st.refinements_sum > 0);
        ENSURE(st.backups_sum > 0);
        /* one analysis at the start and one per re-run (each follows a refinement) */
        ENSURE(st.solver_analyses == 1 + st.backups_sum);
        ENSURE(st.solver_factorizations == 15 + st.backups_sum);
        ENSURE(all_finite(s));
        ash_destroy(s);
    }
}

#ifdef ASH_USE_CHOLMOD
/* CG (forced) and CHOLMOD take the same step from the same state: a free sheet stretched 50 %
   (no clamp, no time dependence) after 20 CHOLMOD steps, copied into a CG sheet, one step each.
   Uniform (one solve) and with a band at level 2 (GMRES, preconditioned by CHOLMOD or by CG).
   They agree within 1e-9 m and 1e-7 m/s: CG and GMRES stop at a 1e-10 relative residual. */
static void cg_matches_cholmod(void)
{
    int refined;
    for (refined = 0; refined < 2; refined++) {
        ash_desc d = implicit_desc();
        ash_sheet *a, *b;
        ash_view va, vb;
        double dx = 0, dv = 0;
        int n, k;
        d.adaptive = 0;
        ENSURE(make(&d, 0, &a));
        ENSURE(make(&d, 1, &b));
        if (refined) {
            ENSURE_OK(ash_refine_region(a, 0.3, 0.0, 0.6, 1.0, 1));
            ENSURE_OK(ash_refine_region(a, 0.3, 0.0, 0.6, 1.0, 2));
            ENSURE_OK(ash_refine_region(b, 0.3, 0.0, 0.6, 1.0, 1));
            ENSURE_OK(ash_refine_region(b, 0.3, 0.0, 0.6, 1.0, 2));
        }
        setup_stretched(a, NULL);
        for (n = 0; n < 20; n++) ENSURE_OK(ash_step(a));
        va = ash_get_view(a);
        vb = ash_get_view(b);
        ENSURE(va.count == vb.count);
        for (k = 0; k < va.count; k++) {
            int i = va.index[k];
            double p[3], v[3];
            ENSURE(vb.index[k] == i);
            p[0] = va.x[i]; p[1] = va.y[i]; p[2] = va.z[i];
            v[0] = va.vx[i]; v[1] = va.vy[i]; v[2] = va.vz[i];
            ENSURE_OK(ash_set_point(b, k, p, v));
        }
        ENSURE_OK(ash_step(a));
        ENSURE_OK(ash_step(b));
        va = ash_get_view(a);
        vb = ash_get_view(b);
        for (k = 0; k < va.count; k++) {
            int i = va.index[k];
            double ex = fabs(va.x[i] - vb.x[i]) + fabs(va.y[i] - vb.y[i]) + fabs(va.z[i] - vb.z[i]);
            double ev = fabs(va.vx[i] - vb.vx[i]) + fabs(va.vy[i] - vb.vy[i]) + fabs(va.vz[i] - vb.vz[i]);
            if (ex > dx) dx = ex;
            if (ev > dv) dv = ev;
        }
        test_note("%s, %d points: one step from the same state: max |x_CHOLMOD - x_CG| %.3g m, |v| %.3g m/s; "
                  "CG iterations %d, GMRES iterations %d (CHOLMOD) %d (CG)", refined ? "band at level 2" : "uniform",
                  va.count, dx, dv, b->implicit->cg_iterations, a->implicit->gmres_iterations, b->implicit->gmres_iterations);
        ENSURE(refined == (a->implicit->gmres_iterations > 0));
        ENSURE(dx < 1e-9);
        ENSURE(dv < 1e-7);
        ash_destroy(a);
        ash_destroy(b);
    }
}
#endif

/* Two identical runs give identical states, bit for bit. */
static void deterministic(void)
{
    int cg;
    for (cg = 0; cg < SOLVERS; cg++) {
        uint64_t h[2];
        int r, n, use_cg = SOLVERS == 1 ? 1 : cg;
        for (r = 0; r < 2; r++) {
            ash_desc d = implicit_desc();
            ash_sheet *s;
            whip w;
            ENSURE(make(&d, use_cg, &s));
            setup_whipped(s, &w);
            for (n = 0; n < 10; n++) ENSURE_OK(ash_step(s));
            h[r] = ash_state_hash(s);
            ash_destroy(s);
        }
        ENSURE(h[0] == h[1]);
    }
}

/* ---- refined borders ---- */

/* The paper's rule: a hanging sheet with a patch refined to level 2 (borders 0-1 and 1-2) and
   to level 3, at h = 1/60 s. Taking one-sided ends as given (the test hook) diverges; the exact
   step (GMRES on the one-sided Jacobian) stays finite with the energy bound of run_hard.
   Steps: 100 with CHOLMOD (30 for the level-3 patch), 20 with CG (GMRES over an inner CG is
   slow; tests/bench timings); the control blows up within tens of steps. (The consistent rule has no one-sided
   springs: its refined sheets are the hard cases' refined variants.) */
static void refined_borders_stay_stable(void)
{
    static const struct { int top, cg, given, steps; } runs[] = {
        {2, 0, 1, 300}, {2, 0, 0, 100}, {3, 0, 0, 30}, {2, 1, 0, 20},
    };
    size_t r;
    for (r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        hard_result res;
        int l, use_cg = SOLVERS == 1 ? 1 : runs[r].cg, steps = runs[r].steps;
        double c0 = (double)clock();
        if (SOLVERS == 1 && runs[r].cg) continue;
        if (quick_run() && !runs[r].given) steps /= 5;
        d.adaptive = 0;
        ENSURE(make(&d, use_cg, &s));
        for (l = 1; l <= runs[r].top; l++) ENSURE_OK(ash_refine_region(s, 0.3, 0.3, 0.6, 0.6, l));
        ENSURE_OK(ash__implicit_test_hooks(s, 0, 0, runs[r].given));
        setup_hanging(s, NULL);
        run_hard(s, 0, steps, &res);
        test_note("patch to level %d, %s, %s: %d steps%s, E %.4g -> %.4g J, bound %.3g J, worst excess %.3g J, %.2f s",
                  runs[r].top, solver_name(use_cg), runs[r].given ? "ends given (the first plan)" : "exact",
                  res.steps_ok, res.finite ? "" : " (non-finite)", res.e0, res.e_end, res.bound, res.worst_excess,
                  ((double)clock() - c0) / CLOCKS_PER_SEC);
        if (runs[r].given) ENSURE_MSG(!res.finite, "the control did not diverge");
        else {
            ENSURE(res.steps_ok == steps && res.finite);
            ENSURE(res.worst_excess <= 1e-9 * (fabs(res.e0) + res.bound) + 1e-12);
        }
        ash_destroy(s);
    }
}

/* ---- collisions ---- */

/* The ball the sheets below are dropped on: radius 0.2 m, its top at z = 0. */
static ash_result add_ball(ash_sheet *s)
{
    ash_body_desc b = ash_body_desc_default();
    ash_shape sh;
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_SPHERE;
    sh.radius = 0.2;
    b.shapes = &sh; b.shape_count = 1;
    b.position[2] = -0.2;
    return ash_add_body(s, &b, NULL);
}

/* The collision hook runs after each implicit step as after an explicit sub-step: a sheet
   dropped from 0.3 m onto a sphere (radius 0.2 m, top at z = 0) with refinement on, two solves
   per 1/60 s step, both rules. After 40 steps the material point over the top rests on it
   (within 1 cm) and no point overlaps the sphere by more than half the thickness. (One solve
   per step: implicit_contacts_hold_at_one_solve_per_step.) */
static void implicit_collides_with_a_sphere(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = implicit_desc();
        ash_sheet *s;
        double p[3];
        int k;
        d.rule = rule ? ASH_RULE_CONSISTENT : ASH_RULE_PAPER;
        d.max_level = 1;
        d.substeps = 2;
        d.thickness = 0.01;
        d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = 0.3;
        ENSURE(make(&d, 0, &s));
        ENSURE_OK(add_ball(s));
        for (k = 0; k < 40; k++) ENSURE_OK(ash_step(s));
        ENSURE(all_finite(s));
        ENSURE_OK(ash_sample(s, 0.5, 0.5, p, NULL));
        test_note("%s rule: centre at z = %.4f m, max overlap %.3g m, %d points, finest level %d, %lld contacts in the last step",
                  rule ? "consistent" : "paper", p[2], ash_max_penetration(s), ash_get_stats(s).active_points,
                  ash_get_stats(s).finest_level, (long long)ash_get_stats(s).contacts);
        ENSURE(p[2] > 0 && p[2] < 0.01 + d.thickness);
        ENSURE(ash_max_penetration(s) < 0.5 * d.thickness);
        ENSURE(ash_get_stats(s).refinements_sum > 0);
        ash_destroy(s);
    }
}

/* Corner (0, 0) from where it lies (z = 0.01 m), straight up at 0.5 m/s from time *t0. */
static void lift_path(void *user, double t, double pos[3])
{
    const double *t0 = (const double *)user;
    pos[0] = 0; pos[1] = 0; pos[2] = 0.01 + 0.5 * (t - *t0);
}

/* Contacts inside the solve (>>implicit contacts): at one solve per 1/60 s step (before them,
   the whole sheet went through the sphere by step 40), a sheet dropped on the sphere at the
   centre and at seeded random offsets up to 4 cm rests on it after 60 steps, both rules and
   both solvers; and the constraint does not glue: a sheet lying on a plane whose corner is
   lifted at 0.5 m/s comes up with it, its neighbour point well off the plane. */
static void implicit_contacts_hold_at_one_solve_per_step(void)
{
    int rule, cg, trial;
    for (cg = 0; cg < SOLVERS; cg++)
        for (rule = 0; rule < 2; rule++)
            for (trial = 0; trial < 3; trial++) {
                ash_desc d = implicit_desc();
                ash_sheet *s;
                double p[3], dx = 0, dy = 0;
                int k, use_cg = SOLVERS == 1 ? 1 : cg;
                if (trial > 0) {
                    srand(31u * (unsigned)trial + (unsigned)rule);
                    dx = 0.08 * (rand() / (double)RAND_MAX - 0.5);
                    dy = 0.08 * (rand() / (double)RAND_MAX - 0.5);
                }
                d.rule = rule ? ASH_RULE_CONSISTENT : ASH_RULE_PAPER;
                d.max_level = 1;
                d.substeps = 1;
                d.thickness = 0.01;
                d.origin[0] = -0.5 + dx; d.origin[1] = -0.5 + dy; d.origin[2] = 0.3;
                ENSURE(make(&d, use_cg, &s));
                ENSURE_OK(add_ball(s));
                for (k = 0; k < 60; k++) ENSURE_OK(ash_step(s));
                ENSURE(all_finite(s));
                ENSURE_OK(ash_sample(s, 0.5 - dx, 0.5 - dy, p, NULL)); /* the material point nearest the top */
                test_note("%s, %s rule, offset (%.3f, %.3f) m: the point over the top at z = %.4f m, max overlap %.3g m",
                          use_cg ? "CG" : "CHOLMOD", rule ? "consistent" : "paper", dx, dy, p[2], ash_max_penetration(s));
                ENSURE_MSG(p[2] > 0 && p[2] < 0.02 + d.thickness, "the sheet left the sphere: z = %g m", p[2]);
                ENSURE(ash_max_penetration(s) < 0.5 * d.thickness);
                ash_destroy(s);
            }
    for (cg = 0; cg < SOLVERS; cg++) {
        ash_desc d = implicit_desc();
        ash_body_desc b = ash_body_desc_default();
        ash_shape sh;
        ash_sheet *s;
        ash_view v;
        double t0;
        int k, use_cg = SOLVERS == 1 ? 1 : cg;
        d.thickness = 0.01;
        d.origin[2] = d.thickness; /* resting on the plane z = 0 */
        d.adaptive = 0;
        ENSURE(make(&d, use_cg, &s));
        memset(&sh, 0, sizeof sh);
        sh.type = ASH_SHAPE_PLANE;
        b.shapes = &sh; b.shape_count = 1;
        ENSURE_OK(ash_add_body(s, &b, NULL));
        for (k = 0; k < 10; k++) ENSURE_OK(ash_step(s));
        t0 = ash_time(s);
        ENSURE_OK(ash_clamp(s, 0, 0, lift_path, &t0));
        for (k = 0; k < 40; k++) ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double u, w;
            ash_view_uv(&v, k, &u, &w);
            if (u > 0.1 && u < 0.12 && w == 0) break; /* the level-0 point next to the corner */
        }
        ENSURE(k < v.count);
        test_note("%s: the corner's neighbour at z = %.4f m after the corner rose 0.33 m", use_cg ? "CG" : "CHOLMOD", (double)v.z[v.index[k]]);
        ENSURE_MSG((double)v.z[v.index[k]] > 0.1, "the sheet is glued to the plane: z = %g m", (double)v.z[v.index[k]]);
        ash_destroy(s);
    }
}

/* ---- failures ---- */

/* A matrix made indefinite (mass term negated by the test hook), or CG capped at 1 iteration,
   returns ASH_ERR_SOLVER with the sheet exactly as before; clearing the hook, the step runs. */
static void solver_failure_leaves_state_unchanged(void)
{
    int cg, mode;
    for (cg = 0; cg < SOLVERS; cg++)
        for (mode = 0; mode < 3; mode++) {
            ash_desc d = implicit_desc();
            ash_sheet *s;
            uint64_t h;
            double t;
            int n, use_cg = SOLVERS == 1 ? 1 : cg;
            if (mode == 2 && !use_cg) continue;
            ENSURE(make(&d, use_cg, &s));
            if (mode == 1) setup_stretched(s, NULL); /* transverse stiffness: diagonal blocks stay PD */
            else setup_hanging(s, NULL);
            for (n = 0; n < 5; n++) ENSURE_OK(ash_step(s));
            h = ash_state_hash(s);
            t = ash_time(s);
            ENSURE_OK(ash__implicit_test_hooks(s, mode < 2, mode == 2 ? 1 : 0, 0));
            ENSURE_MSG(ash_step(s) == ASH_ERR_SOLVER, "%s mode %d", solver_name(use_cg), mode);
            test_note("%s, %s: %s", solver_name(use_cg),
                      mode == 0 ? "mass negated" : mode == 1 ? "mass negated, stretched" : "CG capped", ash_last_error(s));
            ENSURE(ash_state_hash(s) == h);
            ENSURE(ash_time(s) == t);
            ENSURE(strstr(ash_last_error(s), "rolled back") != NULL);
            ENSURE(strstr(ash_last_error(s), mode == 2 ? "converge" : "positive definite") != NULL);
            ENSURE_OK(ash__implicit_test_hooks(s, 0, 0, 0));
            ENSURE_OK(ash_step(s));
            ENSURE(ash_state_hash(s) != h);
            ash_destroy(s);
        }
}

/* Counting allocator that fails once its countdown reaches 0 (as in test_errors.c). */
typedef struct { long countdown; long live; } fail_alloc;
static void *fa_alloc(void *u, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    void *p;
    if (f->countdown == 0) return NULL;
    if (f->countdown > 0) f->countdown--;
    p = malloc(n);
    if (p) f->live++;
    return p;
}
static void fa_free(void *u, void *p, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    (void)n;
    if (!p) return;
    f->live--;
    free(p);
}

/* Allocation failure at every allocation of the implicit path (solver state, pattern, block
   map, spring ends, clamps, GMRES workspace; refinements and regenerations in between): each
   returns ASH_ERR_NOMEM with the state unchanged, and nothing leaks. (CHOLMOD's own
   allocations do not go through the allocator.) */
static void implicit_allocation_failure(void)
{
    int cg, failures = 0;
    for (cg = 0; cg < SOLVERS; cg++) {
        long n;
        for (n = 0; n < 400; n++) {
            fail_alloc fa = {-1, 0};
            ash_desc d = implicit_desc();
            ash_sheet *s = NULL;
            ash_result r = ASH_OK;
            uint64_t h = 0;
            int k, i, use_cg = SOLVERS == 1 ? 1 : cg;
            d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
            d.split_angle = 5; d.split_angle_step = 2; /* refines fast, to level 3 */
            d.nx = d.ny = 5;
            ENSURE(make(&d, use_cg, &s));
            for (i = 0; i < 5; i++) ash_clamp(s, i, 4, NULL, NULL);
            fa.countdown = n;
            for (k = 0; k < 10 && r == ASH_OK; k++) {
                h = ash_state_hash(s);
                r = ash_step(s);
            }
            if (r == ASH_OK) { ash_destroy(s); ENSURE(fa.live == 0); break; }
            ENSURE_MSG(r == ASH_ERR_NOMEM, "%s, allocation %ld: %s", solver_name(use_cg), n, ash_last_error(s));
            ENSURE_MSG(ash_state_hash(s) == h, "step failing at allocation %ld changed the state", n);
            fa.countdown = -1; /* memory is back: the same step now succeeds */
            ENSURE_MSG(ash_step(s) == ASH_OK, "no recovery after failure at allocation %ld: %s", n, ash_last_error(s));
            ash_destroy(s);
            ENSURE_MSG(fa.live == 0, "leak after failure at allocation %ld", n);
            failures++;
        }
    }
    test_note("%d injected allocation failures: each returned NOMEM, no leak, state intact", failures);
    ENSURE(failures >= 10);
}

/* The implicit integrator is accepted with or without CHOLMOD, and substeps = 0 means 1. */
static void implicit_accepted_without_cholmod(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    d.integrator = ASH_IMPLICIT_EULER;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE(ash_get_desc(s).substeps == 1);
    ENSURE_OK(ash_step(s));
    ash_destroy(s);
}

TEST_SUITE(implicit)
{
    TEST(decay_matches_backward_euler);
    TEST(cg_decay_matches_backward_euler);
    TEST(hard_stiff_k1e4);
    TEST(hard_step_10x_explicit_bound);
    TEST(hard_stretched_50_percent);
    TEST(hard_whipped_corner);
    TEST(whipped_corner_linearisation_limit);
    TEST_SLOW(agrees_with_explicit_at_small_steps); /* physics only: not under the sanitizers */
    TEST(free_sheet_conserves_momentum);
    TEST(symbolic_analysis_reused);
    TEST(refinement_redoes_step_and_analysis);
    TEST(refined_borders_stay_stable);
#ifdef ASH_USE_CHOLMOD
    TEST(cg_matches_cholmod);
#endif
    TEST_SLOW(deterministic);
    TEST(implicit_collides_with_a_sphere);
    TEST(implicit_contacts_hold_at_one_solve_per_step);
    TEST(solver_failure_leaves_state_unchanged);
    TEST(implicit_accepted_without_cholmod);
    TEST(implicit_allocation_failure);
}
