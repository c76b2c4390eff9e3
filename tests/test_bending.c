/* Bending: the energy of a uniformly bent sheet against B k^2 A / 2 at every level and under
   refinement; momentum, angular momentum and energy of a free bending sheet; a sheet stepped in
   two rotated frames; Peirce's cantilever against the heavy elastica (tests/elastica.h, solved
   independently of the library); implicit Euler with bending; bad values refused. */
#include "adaptive_sheet.h"
#include "test.h"
#include "elastica.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* A sheet over [0,1]^2 with nothing but bending (and springs, which a bend does not need). */
static ash_desc bending_sheet(int nx, int level, double B)
{
    ash_desc d = ash_desc_paper();
    d.nx = d.ny = nx;
    d.rule = ASH_RULE_CONSISTENT;
    d.bending = B;
    d.adaptive = 0;
    d.coarsen = 0;
    d.max_level = level > 3 ? level : 3;
    d.initial_room = d.max_level;
    d.start_level = level;
    d.gravity[2] = 0;
    d.integrator = ASH_SYMPLECTIC_EULER;
    return d;
}

/* The isometric cylinder of curvature k around an axis at angle phi in the (u, v) plane. */
static void cylinder(double u, double v, double k, double phi, double out[3])
{
    double s = u * cos(phi) + v * sin(phi), t = -u * sin(phi) + v * cos(phi);
    double x = sin(k * s) / k;
    out[0] = x * cos(phi) - t * sin(phi);
    out[1] = x * sin(phi) + t * cos(phi);
    out[2] = (1 - cos(k * s)) / k;
}

static void wrap_on_cylinder(ash_sheet *s, double k, double phi)
{
    ash_view v = ash_get_view(s);
    int q;
    for (q = 0; q < v.count; q++) {
        double u, w, p[3], z[3] = {0, 0, 0};
        ash_view_uv(&v, q, &u, &w);
        cylinder(u, w, k, phi, p);
        ash_set_point(s, q, p, z);
    }
}

/* Refinement patterns the energy must not see: none, half the sheet, random patches. */
static void refine_pattern(ash_sheet *s, int pattern, unsigned seed)
{
    int r;
    if (pattern == 1) ash_refine_region(s, 0.0, 0.0, 0.5, 1.0, 2);
    if (pattern == 2) {
        srand(seed);
        for (r = 0; r < 12; r++) {
            double u = rand() / (double)RAND_MAX * 0.8, v = rand() / (double)RAND_MAX * 0.8;
            ash_refine_region(s, u, v, u + 0.15, v + 0.15, 1 + r % 3);
        }
    }
}

static void uniform_bend_stores_b_k2_a_over_2_at_every_level_and_refinement(void)
{
    const double B = 2e-5, k = 2.0, phis[3] = {0.0, 0.3, PI / 4}, want = 0.5 * B * k * k;
    double worst = 0;
    int level, pattern, p;
    for (p = 0; p < 3; p++) {
        for (level = 0; level <= 3; level++) {
            ash_sheet *s;
            double e;
            ash_desc d = bending_sheet(10, level, B);
            ENSURE_OK(ash_create(&d, &s));
            wrap_on_cylinder(s, k, phis[p]);
            e = ash_bending_energy(s);
            test_note("phi %.2f level %d: %.5g J against %.5g J (%+.3f %%)", phis[p], level, e, want, 100 * (e / want - 1));
            ENSURE_MSG(fabs(e / want - 1) < 0.02, "level %d phi %g: %g against %g", level, phis[p], e, want);
            if (fabs(e / want - 1) > worst) worst = fabs(e / want - 1);
            ash_destroy(s);
        }
        for (pattern = 1; pattern <= 2; pattern++) {
            unsigned seed;
            for (seed = 1; seed <= (pattern == 2 ? 4u : 1u); seed++) {
                ash_sheet *s;
                double e;
                ash_desc d = bending_sheet(10, 0, B);
                ENSURE_OK(ash_create(&d, &s));
                refine_pattern(s, pattern, seed);
                wrap_on_cylinder(s, k, phis[p]);
                e = ash_bending_energy(s);
                test_note("phi %.2f pattern %d seed %u (%d points): %+.3f %%", phis[p], pattern, seed,
                          ash_get_view(s).count, 100 * (e / want - 1));
                ENSURE_MSG(fabs(e / want - 1) < 0.02, "pattern %d: %g against %g", pattern, e, want);
                ash_destroy(s);
            }
        }
    }
    test_note("largest deviation %.3f %%", 100 * worst);
}

/* Peirce's cantilever: a strip of width h0 clamped flat over [0, h0] (every mass there pinned)
   overhangs l = 4 h0 and droops under its own weight until drag has settled it. Its tip-chord
   angle is measured from two clamp edges: chord[0] from the last pinned column (u = h0), over
   the overhang l; chord[1] from the middle of the last pinned segment (u = h0 - h_L / 2, h_L
   the level's spacing), over l + h_L / 2. The second is where the discrete clamp is: the
   bending stencil at the last pinned mass sees a flat segment behind it and a free one ahead,
   as a clamp at that segment's middle (the staggered clamp of finite differences).
   overhang[] gets the two lengths in bending lengths. Returns 0 on failure. */
static int cantilever(double l_over_c, int level, ash_integrator integ, double chord[2], double overhang[2])
{
    const double B = 1e-5, rho = 0.1, w = rho * 9.81, c = cbrt(B / w), l = l_over_c * c, h0 = l / 4;
    const double hl = h0 * ldexp(1.0, -level);
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    double edge[2][2] = {{0, 0}, {0, 0}}, tip[2] = {0, 0};
    int q, ne[2] = {0, 0}, nt = 0, step, e;
    d.nx = 6; d.ny = 2;
    d.size_x = 5 * h0; d.size_y = h0;
    d.mass = rho * d.size_x * d.size_y;
    d.rule = ASH_RULE_CONSISTENT;
    d.integrator = integ;
    d.bending = B;
    d.drag = 10;      /* settles it; the dashpots stay light: c/m of a 1 m sheet's default on */
    d.damping = 2e-3; /* a 5 cm strip would cost 50 times the sub-steps */
    d.adaptive = 0; d.coarsen = 0;
    d.max_level = level > 0 ? level : 1;
    d.initial_room = d.max_level;
    d.start_level = level;
    d.substeps = integ == ASH_IMPLICIT_EULER ? 2 : 0;
    overhang[0] = l / c;
    overhang[1] = (l + 0.5 * hl) / c;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    v = ash_get_view(s);
    for (q = 0; q < v.count; q++) {
        double u, vv;
        ash_view_uv(&v, q, &u, &vv);
        if (u * d.size_x <= h0 * (1 + 1e-9)) ash_pin(s, q, NULL, NULL);
    }
    for (step = 0; step < 180; step++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return 0; }
    v = ash_get_view(s);
    for (q = 0; q < v.count; q++) {
        double u, vv, um;
        int i = v.index[q];
        ash_view_uv(&v, q, &u, &vv);
        um = u * d.size_x;
        for (e = 0; e < 2; e++)
            if (fabs(um - h0) < 1e-9 * h0 || (e && fabs(um - (h0 - hl)) < 1e-9 * h0)) {
                edge[e][0] += v.x[i]; edge[e][1] += v.z[i]; ne[e]++;
            }
        if (u > 1 - 1e-12) { tip[0] += v.x[i]; tip[1] += v.z[i]; nt++; }
    }
    ash_destroy(s);
    if (!ne[0] || !ne[1] || !nt) return 0;
    for (e = 0; e < 2; e++)
        chord[e] = atan2(-(tip[1] / nt - edge[e][1] / ne[e]), tip[0] / nt - edge[e][0] / ne[e]);
    return 1;
}

static double elastica_chord(double l_over_c)
{
    el_solution ref;
    return el_solve_dimensionless(l_over_c, 0, NULL, &ref) == EL_OK ? ref.chord_angle : -1;
}

/* Implicit Euler settles the strip fast (its equilibrium does not depend on the integrator;
   implicit_cantilever_settles_where_explicit_does checks that). */
static void peirce_cantilever_matches_the_heavy_elastica(void)
{
    const double ratios[3] = {1, 2, 3};
    int r, level;
    for (r = 0; r < 3; r++) {
        double prev = 1e9;
        for (level = 0; level <= 3; level++) {
            double chord[2], len[2], ref[2], err[2];
            int e;
            ENSURE(cantilever(ratios[r], level, ASH_IMPLICIT_EULER, chord, len));
            for (e = 0; e < 2; e++) {
                ref[e] = elastica_chord(len[e]);
                ENSURE(ref[e] > 0);
                err[e] = fabs(chord[e] / ref[e] - 1);
            }
            test_note("l/c = %g, level %d: chord %.3f deg against the elastica's %.3f deg (clamp edge mid-segment): "
                      "%.2f %%; from the last pinned column %.3f against %.3f deg: %.2f %%",
                      ratios[r], level, chord[1] * 180 / PI, ref[1] * 180 / PI, 100 * err[1], chord[0] * 180 / PI,
                      ref[0] * 180 / PI, 100 * err[0]);
            if (level == 3) ENSURE_MSG(err[1] < 0.02, "l/c %g level 3: %.2f %% off", ratios[r], 100 * err[1]);
            ENSURE_MSG(err[1] < prev || err[1] < 1e-3, "l/c %g: error %.3g at level %d after %.3g", ratios[r], err[1], level, prev);
            prev = err[1];
        }
    }
}

/* A free sheet with bending, no gravity, drag or dashpots, crumpled at random (seeded) and
   let go with random velocities: the forces are pair forces along the line between masses,
   so linear and angular momentum stay (symplectic Euler keeps angular momentum exactly for
   such forces), and the energy stays bounded over 10,000 sub-steps. */
static ash_sheet *crumpled_free_sheet(ash_rule rule, int refined, unsigned seed)
{
    ash_desc d = bending_sheet(8, 0, 5e-4);
    ash_sheet *s;
    ash_view v;
    int q;
    d.rule = rule;
    d.damping = 0;
    d.integrator = ASH_SYMPLECTIC_EULER;
    d.check_stability = 1;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    if (refined) ash_refine_region(s, 0.2, 0.3, 0.6, 0.7, 2);
    srand(seed);
    v = ash_get_view(s);
    for (q = 0; q < v.count; q++) {
        double p[3], w[3];
        int i = v.index[q], a;
        p[0] = v.x[i]; p[1] = v.y[i]; p[2] = v.z[i];
        for (a = 0; a < 3; a++) { p[a] += 0.01 * (rand() / (double)RAND_MAX - 0.5); w[a] = 0.2 * (rand() / (double)RAND_MAX - 0.5); }
        ash_set_point(s, q, p, w);
    }
    return s;
}

static void angular_momentum(const ash_sheet *s, double L[3])
{
    ash_view v = ash_get_view(s);
    int q;
    L[0] = L[1] = L[2] = 0;
    (void)v;
    for (q = 0; q < v.count; q++) {
        int i = v.index[q];
        double m = v.mass[i];
        L[0] += m * (v.y[i] * v.vz[i] - v.z[i] * v.vy[i]);
        L[1] += m * (v.z[i] * v.vx[i] - v.x[i] * v.vz[i]);
        L[2] += m * (v.x[i] * v.vy[i] - v.y[i] * v.vx[i]);
    }
}

/* Symplectic Euler does not keep the energy itself but a nearby one: near the stability bound
   the energy swings by tens of per cent within a few sub-steps. Bounded means it does not
   drift: the range of the last 2000 sub-steps stays inside that of the first 2000. */
static void free_bending_sheet_keeps_momentum_angular_momentum_and_energy(void)
{
    int rule, refined;
    for (rule = 0; rule < 2; rule++)
        for (refined = 0; refined < 2; refined++) {
            ash_sheet *s;
            if (!rule && refined) continue; /* the paper's multirate borders gain energy (THE MODEL) */
            s = crumpled_free_sheet(rule ? ASH_RULE_CONSISTENT : ASH_RULE_PAPER, refined, 5u + (unsigned)refined);
            double p0[3], p1[3], L0[3], L1[3], e0, ke, ge, ee, dp = 0, dL = 0, Lsize;
            double first[2] = {1e300, -1e300}, last[2] = {1e300, -1e300};
            int k, a, substeps, steps;
            ENSURE(s != NULL);
            substeps = ash_get_desc(s).substeps << ash_get_stats(s).finest_level;
            steps = (10000 + substeps - 1) / substeps;
            ash_momentum(s, p0);
            angular_momentum(s, L0);
            ash_energy(s, &ke, &ge, &ee);
            e0 = ke + ge + ee;
            for (k = 0; k < steps; k++) {
                double *r = k < steps / 5 ? first : k >= steps - steps / 5 ? last : NULL, e;
                ENSURE_OK(ash_step(s));
                ash_energy(s, &ke, &ge, &ee);
                e = ke + ge + ee;
                ENSURE(e == e);
                if (r && e < r[0]) r[0] = e;
                if (r && e > r[1]) r[1] = e;
            }
            ash_momentum(s, p1);
            angular_momentum(s, L1);
            Lsize = sqrt(L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2]);
            for (a = 0; a < 3; a++) { dp += fabs(p1[a] - p0[a]); dL += fabs(L1[a] - L0[a]); }
            test_note("%s rule, %s: %d points, %d steps of %d sub-steps: |dp| %.2g kg m/s, |dL| %.2g of %.3g kg m^2/s; "
                      "energy %.6g J at the start, first fifth [%.6g, %.6g], last fifth [%.6g, %.6g]",
                      rule ? "consistent" : "paper", refined ? "refined" : "uniform", ash_get_view(s).count, steps,
                      substeps, dp, dL, Lsize, e0, first[0], first[1], last[0], last[1]);
            ENSURE(dp < 1e-13);
            ENSURE(dL < 1e-13 * (1 + Lsize));
            ENSURE(last[1] <= first[1] + 0.1 * (first[1] - first[0]) + 1e-12);
            ENSURE(last[0] >= first[0] - 0.1 * (first[1] - first[0]) - 1e-12);
            ash_destroy(s);
        }
}

/* A sheet hanging from two corners with bending, stepped in two frames rotated against each
   other (origin, axes and gravity turned by one rotation): the states agree to round-off
   grown by the dynamics, far below the sheet's size. */
static void rotated_frames_agree(void)
{
    const double R[9] = {0.36, 0.48, -0.80, -0.80, 0.60, 0.0, 0.48, 0.64, 0.60}; /* a rotation */
    ash_sheet *s[2];
    double worst = 0;
    int f, k, q;
    for (f = 0; f < 2; f++) {
        ash_desc d = ash_desc_paper();
        d.rule = ASH_RULE_CONSISTENT;
        d.bending = 2e-5;
        d.integrator = ASH_SYMPLECTIC_EULER;
        d.drag = 0.5;
        d.max_level = 1;
        if (f) {
            double o[3] = {0, 0, 0}, u[3], v[3], g[3];
            int a;
            for (a = 0; a < 3; a++) {
                u[a] = R[3 * a] * d.axis_u[0] + R[3 * a + 1] * d.axis_u[1] + R[3 * a + 2] * d.axis_u[2];
                v[a] = R[3 * a] * d.axis_v[0] + R[3 * a + 1] * d.axis_v[1] + R[3 * a + 2] * d.axis_v[2];
                g[a] = R[3 * a] * d.gravity[0] + R[3 * a + 1] * d.gravity[1] + R[3 * a + 2] * d.gravity[2];
                o[a] = R[3 * a] * d.origin[0] + R[3 * a + 1] * d.origin[1] + R[3 * a + 2] * d.origin[2];
            }
            memcpy(d.axis_u, u, sizeof u); memcpy(d.axis_v, v, sizeof v);
            memcpy(d.gravity, g, sizeof g); memcpy(d.origin, o, sizeof o);
        }
        ENSURE_OK(ash_create(&d, &s[f]));
        ENSURE_OK(ash_clamp(s[f], 0, d.ny - 1, NULL, NULL));
        ENSURE_OK(ash_clamp(s[f], d.nx - 1, d.ny - 1, NULL, NULL));
    }
    for (k = 0; k < 90; k++) {
        ash_view v0, v1;
        for (f = 0; f < 2; f++) ENSURE_OK(ash_step(s[f]));
        v0 = ash_get_view(s[0]);
        v1 = ash_get_view(s[1]);
        ENSURE_MSG(v0.count == v1.count, "step %d: %d against %d points", k, v0.count, v1.count);
        for (q = 0; q < v0.count; q++) {
            int i = v0.index[q], j = v1.index[q], a;
            double p0[3], d2 = 0;
            p0[0] = v0.x[i]; p0[1] = v0.y[i]; p0[2] = v0.z[i];
            for (a = 0; a < 3; a++) {
                double r = R[3 * a] * p0[0] + R[3 * a + 1] * p0[1] + R[3 * a + 2] * p0[2];
                double c = a == 0 ? v1.x[j] : a == 1 ? v1.y[j] : v1.z[j];
                d2 += (r - c) * (r - c);
            }
            if (sqrt(d2) > worst) worst = sqrt(d2);
        }
        if (k == 29 || k == 59 || k == 89) test_note("step %d: %d points, largest distance %.3g m", k + 1, v0.count, worst);
    }
    ENSURE(worst < 1e-6);
    for (f = 0; f < 2; f++) ash_destroy(s[f]);
}

static void bad_bending_is_refused_naming_the_field(void)
{
    const double bad[4] = {-1e-5, 0.0 / 0.0, 1.0 / 0.0, -1.0 / 0.0};
    int k;
    for (k = 0; k < 4; k++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s = (ash_sheet *)&d; /* must come back NULL */
        char msg[256];
        ash_result r, want = k == 0 ? ASH_ERR_RANGE : ASH_ERR_NOT_FINITE;
        d.bending = bad[k];
        ENSURE(ash_desc_check(&d, msg, sizeof msg) == want);
        ENSURE_MSG(strstr(msg, "desc.bending") != NULL, "message: %s", msg);
        r = ash_create(&d, &s);
        ENSURE(r == want);
        ENSURE(s == NULL);
    }
}

/* Implicit Euler takes bending's constant Jacobian exactly: the cantilever settles to the same
   shape as explicit stepping. */
static void implicit_cantilever_settles_where_explicit_does(void)
{
    double a[2], b[2], len[2];
    ENSURE(cantilever(2, 1, ASH_SYMPLECTIC_EULER, a, len));
    ENSURE(cantilever(2, 1, ASH_IMPLICIT_EULER, b, len));
    test_note("l/c = 2, level 1: symplectic %.5f deg, implicit %.5f deg", a[1] * 180 / PI, b[1] * 180 / PI);
    ENSURE(fabs(a[1] - b[1]) < 1e-4 * a[1]);
}

/* The automatic sub-step count with bending: seeded random refinements of a stiff-bending sheet
   (bending, not the springs, sets the bound: 270-972 sub-steps here against 17-27 without it),
   shaken and let go: no step diverges and the energy, which the dashpots and drag only take
   away, never grows above its start. The bound is conservative: measured in development, these
   sheets stay stable with a tenth of it (a tenth of the sub-steps' squared frequency). */
static void bending_sheets_are_stable_at_the_automatic_count(void)
{
    unsigned seed;
    for (seed = 1; seed <= 6; seed++) {
        ash_desc d = bending_sheet(6 + (int)seed % 3, 0, 0.5);
        ash_sheet *s;
        ash_view v;
        double e0, emax = 0, ke, ge, ee;
        int q, k, r;
        d.damping = 0.05;
        d.drag = 0.5;
        ENSURE_OK(ash_create(&d, &s));
        srand(seed);
        for (r = 0; r < 4; r++) {
            double u = rand() / (double)RAND_MAX * 0.8, w = rand() / (double)RAND_MAX * 0.8;
            if (r == 0 && seed % 2) u = w = 0; /* a corner */
            ENSURE_OK(ash_refine_region(s, u, w, u + 0.2, w + 0.2, 1 + (int)(seed + (unsigned)r) % 3));
        }
        v = ash_get_view(s);
        for (q = 0; q < v.count; q++) {
            double p[3];
            int i = v.index[q];
            p[0] = v.x[i]; p[1] = v.y[i]; p[2] = v.z[i] + 0.02 * (rand() / (double)RAND_MAX - 0.5);
            ash_set_point(s, q, p, NULL);
        }
        ash_energy(s, &ke, &ge, &ee);
        e0 = ke + ge + ee;
        for (k = 0; k < 4; k++) { /* 1,000-4,000 level-0 sub-steps (8x that at level 3): an unstable mode grows by far */
            ENSURE_OK(ash_step(s));
            ash_energy(s, &ke, &ge, &ee);
            if (ke + ge + ee > emax) emax = ke + ge + ee;
        }
        test_note("seed %u: %d points, %d sub-steps, energy %.4g J at the start, at most %.4g J", seed,
                  ash_get_view(s).count, ash_get_desc(s).substeps, e0, emax);
        ENSURE(emax <= e0 * (1 + 1e-9));
        ash_destroy(s);
    }
}

/* Refinement converges once the sheet has a bending length: a 1 m cloth draped over a ball,
   run uniformly at levels 0, 1 and 2. A smooth surface bends by an angle proportional to the
   spacing, so the angle between opposite springs halves per level; a membrane (B = 0) wrinkles
   at the grid's own scale wherever its skirt gathers, so its angles do not fall. The angles are
   measured here from the positions alone (the four opposite pairs of every interior mass), not
   with the library's split test. */
static double opposite_angle(const ash_view *v, int i, int j, int di, int dj)
{
    int a = (j + dj + v->pad) * v->stride + (i + di + v->pad), c = (j - dj + v->pad) * v->stride + (i - di + v->pad);
    int m = (j + v->pad) * v->stride + (i + v->pad);
    double p[3] = {v->x[a] - v->x[m], v->y[a] - v->y[m], v->z[a] - v->z[m]};
    double q[3] = {v->x[c] - v->x[m], v->y[c] - v->y[m], v->z[c] - v->z[m]};
    double cr[3] = {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
    return atan2(sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]), -(p[0] * q[0] + p[1] * q[1] + p[2] * q[2])) * 180 / PI;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The 90th percentile and the mean of the interior masses' largest opposite-spring angle after
   the drape, degrees; 0 on failure. */
static int draped_angles(int level, double B, double *p90, double *mean)
{
    ash_desc d = ash_desc_default();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape ball;
    ash_sheet *s;
    ash_view v;
    double *ang;
    int k, n = 0, step = 0, cells, i, j;
    d.origin[0] = d.origin[1] = -0.5;
    d.origin[2] = 0.2;
    d.drag = 2;
    d.bending = B;
    d.adaptive = 0;
    d.coarsen = 0;
    d.max_level = d.start_level = d.initial_room = level;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    memset(&ball, 0, sizeof ball);
    ball.type = ASH_SHAPE_SPHERE;
    ball.radius = 0.15;
    bd.shapes = &ball;
    bd.shape_count = 1;
    if (ash_add_body(s, &bd, NULL) != ASH_OK) { ash_destroy(s); return 0; }
    for (k = 0; k < 75; k++) if (ash_step(s) != ASH_OK) { ash_destroy(s); return 0; }
    v = ash_get_view(s);
    step = 1 << (v.room - level);
    cells = 9 << level;
    ang = (double *)malloc(sizeof(double) * (size_t)(cells + 1) * (size_t)(cells + 1));
    if (!ang) { ash_destroy(s); return 0; }
    *mean = 0;
    for (j = step; j < cells * step; j += step)
        for (i = step; i < cells * step; i += step) {
            double a = 0, b;
            b = opposite_angle(&v, i, j, step, 0); if (b > a) a = b;
            b = opposite_angle(&v, i, j, 0, step); if (b > a) a = b;
            b = opposite_angle(&v, i, j, step, step); if (b > a) a = b;
            b = opposite_angle(&v, i, j, step, -step); if (b > a) a = b;
            ang[n++] = a;
            *mean += a;
        }
    *mean /= n;
    qsort(ang, (size_t)n, sizeof(double), cmp_double);
    *p90 = ang[(9 * n) / 10];
    free(ang);
    ash_destroy(s);
    return 1;
}

/* Levels 0..2 in make test (4 s); ASH_FOLD_LEVEL=3 adds the 73 x 73 runs (40 s). */
static void draped_folds_halve_per_level_with_bending(void)
{
    const double B = 9.8e-4; /* bending length (B / w)^(1/3) = 10 cm at 100 g/m^2: resolved from level 1 (5.6 cm) */
    const char *env = getenv("ASH_FOLD_LEVEL");
    int top = env && atoi(env) == 3 ? 3 : 2, b, l;
    double p90[2][4], mean[2][4];
    for (b = 0; b < 2; b++)
        for (l = 0; l <= top; l++) {
            ENSURE(draped_angles(l, b ? B : 0.0, &p90[b][l], &mean[b][l]));
            test_note("%s, uniform level %d (spacing %.1f cm): opposite-spring angle mean %.1f deg, 90th percentile %.1f deg",
                      b ? "bending 9.8e-4 N m" : "no bending", l, 100.0 / 9 / (1 << l), mean[b][l], p90[b][l]);
        }
    for (l = 1; l <= top; l++)
        ENSURE_MSG(mean[1][l] < 0.75 * mean[1][l - 1], "with bending the mean angle fell only %.1f -> %.1f deg from level %d", mean[1][l - 1], mean[1][l], l - 1);
    ENSURE_MSG(mean[1][top] < pow(0.65, top - 1) * mean[1][1], "with bending, level 1 -> %d: mean %.1f -> %.1f deg", top, mean[1][1], mean[1][top]);
    /* the contrast that makes the scene a test: the membrane's angles do not fall */
    ENSURE_MSG(mean[0][top] > 0.65 * mean[0][1], "without bending the angles fell too (mean %.1f -> %.1f deg)", mean[0][1], mean[0][top]);
}

TEST_SUITE(bending)
{
    TEST(uniform_bend_stores_b_k2_a_over_2_at_every_level_and_refinement);
    TEST(free_bending_sheet_keeps_momentum_angular_momentum_and_energy);
    TEST_SLOW(rotated_frames_agree);
    TEST(bad_bending_is_refused_naming_the_field);
    TEST_SLOW(peirce_cantilever_matches_the_heavy_elastica);
    TEST(implicit_cantilever_settles_where_explicit_does);
    TEST_SLOW(bending_sheets_are_stable_at_the_automatic_count);
    TEST_SLOW(draped_folds_halve_per_level_with_bending);
}
