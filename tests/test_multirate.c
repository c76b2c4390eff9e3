/* Multirate stepping of the consistent rule (symplectic Euler): every spring and bending pair
   at its own level's sub-step. Linear momentum to round-off, bounded energy without damping,
   no energy gain with damping, stability of each level at the automatic sub-step, and a step
   that costs each spring its own rate. */
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>
#include <string.h>

static ash_sheet *refined_free_sheet(double damping, double bending, int deep)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    d.rule = ASH_RULE_CONSISTENT;
    d.integrator = ASH_SYMPLECTIC_EULER;
    d.gravity[2] = 0;
    d.damping = damping;
    d.bending = bending;
    d.adaptive = 0;
    d.max_level = 3;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    if (!deep && ash_refine_region(s, 0.3, 0.3, 0.6, 0.6, 2) != ASH_OK) { ash_destroy(s); return NULL; }
    if (deep && ash_refine_region(s, 0.44, 0.44, 0.45, 0.45, 3) != ASH_OK) { ash_destroy(s); return NULL; }
    return s;
}

static void shake(ash_sheet *s, unsigned seed, double dx, double dv)
{
    ash_view v = ash_get_view(s);
    int q, a;
    srand(seed);
    for (q = 0; q < v.count; q++) {
        int i = v.index[q];
        double p[3], w[3];
        p[0] = v.x[i]; p[1] = v.y[i]; p[2] = v.z[i];
        for (a = 0; a < 3; a++) { p[a] += dx * (rand() / (double)RAND_MAX - 0.5); w[a] = dv * (rand() / (double)RAND_MAX - 0.5); }
        ash_set_point(s, q, p, w);
    }
}

static double total_energy(const ash_sheet *s)
{
    double k, g, e;
    ash_energy(s, &k, &g, &e);
    return k + g + e;
}

static void multirate_keeps_momentum_and_bounds_energy(void)
{
    ash_sheet *s = refined_free_sheet(0.0, 1e-5, 1);
    double p0[3], p1[3], e0, lo = 1e300, hi = -1e300, lo2 = 1e300, hi2 = -1e300;
    int k, steps, per;
    ENSURE(s != NULL);
    shake(s, 3, 0.01, 0.2);
    per = ash_get_desc(s).substeps << 3;
    steps = (10000 + per - 1) / per;
    ash_momentum(s, p0);
    e0 = total_energy(s);
    for (k = 0; k < steps; k++) {
        double e;
        ENSURE_OK(ash_step(s));
        e = total_energy(s);
        if (k < steps / 2) { if (e < lo) lo = e; if (e > hi) hi = e; }
        else { if (e < lo2) lo2 = e; if (e > hi2) hi2 = e; }
    }
    ash_momentum(s, p1);
    test_note("%d points, %d steps of %d finest sub-steps: |dp| %.2g kg m/s; energy %.6g J, first half [%.6g, %.6g], "
              "second half [%.6g, %.6g]", ash_get_view(s).count, steps, per,
              fabs(p1[0] - p0[0]) + fabs(p1[1] - p0[1]) + fabs(p1[2] - p0[2]), e0, lo, hi, lo2, hi2);
    ENSURE(fabs(p1[0] - p0[0]) + fabs(p1[1] - p0[1]) + fabs(p1[2] - p0[2]) < 1e-13);
    ENSURE(hi2 <= hi + 0.1 * (hi - lo) && lo2 >= lo - 0.1 * (hi - lo));
    ash_destroy(s);
}

/* With dashpots the energy falls: the largest rise between steps, against the fall. */
static void multirate_with_damping_loses_energy(void)
{
    ash_sheet *s = refined_free_sheet(0.2, 1e-5, 1);
    double e0, prev, rise = 0;
    int k;
    ENSURE(s != NULL);
    shake(s, 4, 0.01, 0.2);
    e0 = prev = total_energy(s);
    for (k = 0; k < 120; k++) {
        double e;
        ENSURE_OK(ash_step(s));
        e = total_energy(s);
        if (e - prev > rise) rise = e - prev;
        prev = e;
    }
    test_note("energy %.6g J -> %.6g J over 120 steps; largest rise between steps %.3g J", e0, prev, rise);
    ENSURE(prev < 0.5 * e0);
    ENSURE(rise <= 1e-3 * e0);
    ash_destroy(s);
}

/* A spring of level l is evaluated 2^l times per level-0 sub-step: a sheet with one small
   level-3 patch costs far fewer evaluations than the same sheet stepped at its finest rate
   (explicit Euler, single rate). */
static void multirate_costs_each_spring_its_own_rate(void)
{
    int deep;
    for (deep = 0; deep < 2; deep++) {
        ash_sheet *s = refined_free_sheet(0.2, 0, deep);
        ash_desc d;
        ash_sheet *e;
        long long multi, single;
        ENSURE(s != NULL);
        d = ash_get_desc(s);
        d.integrator = ASH_EXPLICIT_EULER;
        d.substeps = 0;
        d.drag = 0;
        ENSURE_OK(ash_create(&d, &e));
        if (!deep) ENSURE_OK(ash_refine_region(e, 0.3, 0.3, 0.6, 0.6, 2));
        if (deep) ENSURE_OK(ash_refine_region(e, 0.44, 0.44, 0.45, 0.45, 3));
        ENSURE_OK(ash_step(s));
        ENSURE_OK(ash_step(e));
        /* per level-0 sub-step: explicit Euler's own bound may ask for another count */
        multi = (long long)ash_get_stats(s).spring_evals / ash_get_desc(s).substeps;
        single = (long long)ash_get_stats(e).spring_evals / ash_get_desc(e).substeps;
        test_note("%s: multirate %lld spring evaluations a level-0 sub-step, single rate %lld (%.2fx); %d sub-steps", deep ? "patch to level 3" : "patch to level 2",
                  multi, single, (double)single / multi, ash_get_desc(s).substeps);
        ENSURE(multi < single);
        if (deep) ENSURE(3 * multi < single); /* one small level-3 patch in a level-0 sheet */
        ash_destroy(s);
        ash_destroy(e);
    }
}

/* The automatic sub-step count against the real limit. Uniform undamped sheets (levels 0 and 2,
   nothing to refine) shaken at random so every mode is excited stay bounded at the automatic
   count and blow up at three quarters of it with the stability check off: the count is within
   4/3 of the smallest stable one. Seeded random refinements with a refined corner, where the
   bound takes the multirate borders' margin, keep their energy in the range of the first
   tenth over 10,000 finest sub-steps. */
static ash_sheet *shaken_sheet(int pattern, int substeps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int r;
    d.rule = ASH_RULE_CONSISTENT;
    d.integrator = ASH_SYMPLECTIC_EULER;
    d.gravity[2] = 0;
    d.damping = 0;
    d.adaptive = 0;
    d.start_level = pattern == 1 ? 2 : 0;
    if (pattern < 2) d.max_level = d.start_level;
    d.initial_room = d.max_level;
    d.substeps = substeps;
    d.check_stability = substeps == 0;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    srand(20u + (unsigned)pattern);
    for (r = 0; pattern >= 2 && r < 4; r++) {
        double u = r == 0 ? 0.0 : rand() / (double)RAND_MAX * 0.7, v = r == 0 ? 0.0 : rand() / (double)RAND_MAX * 0.7;
        if (ash_refine_region(s, u, v, u + 0.25, v + 0.25, 1 + (pattern + r) % 3) != ASH_OK) { ash_destroy(s); return NULL; }
    }
    shake(s, 7u + (unsigned)pattern, 0.002, 0);
    return s;
}

static int stays_bounded(ash_sheet *s, int steps, double *growth)
{
    double e0 = total_energy(s), e = e0;
    int k;
    *growth = 1;
    for (k = 0; k < steps; k++) {
        if (ash_step(s) != ASH_OK) { *growth = 1e300; return 0; }
        e = total_energy(s);
        if (e / e0 > *growth) *growth = e / e0;
        if (*growth > 10) return 0;
    }
    return 1;
}

/* The energy's range over the last tenth of `steps` against the first tenth's. */
static double late_energy_growth(ash_sheet *s, int steps)
{
    double first[2] = {1e300, -1e300}, last[2] = {1e300, -1e300};
    int k;
    for (k = 0; k < steps; k++) {
        double *r = k < steps / 10 ? first : k >= steps - steps / 10 ? last : NULL, e;
        if (ash_step(s) != ASH_OK) return 1e300;
        e = total_energy(s);
        if (r && e < r[0]) r[0] = e;
        if (r && e > r[1]) r[1] = e;
    }
    return (last[1] - first[1]) / (first[1] - first[0] + 1e-300);
}

static void automatic_substeps_are_near_the_limit(void)
{
    int pattern;
    for (pattern = 0; pattern < 5; pattern++) {
        ash_sheet *s = shaken_sheet(pattern, 0);
        int n, low, steps;
        double g_auto, g_low;
        ENSURE(s != NULL);
        n = ash_get_desc(s).substeps;
        if (pattern >= 2) {
            steps = (10000 + (n << 3) - 1) / (n << 3);
            g_auto = late_energy_growth(s, steps);
            test_note("pattern %d (%d points, finest level %d): automatic %d sub-steps, over %d steps the last tenth's "
                      "highest energy is %.3f of the first tenth's range above its highest",
                      pattern, ash_get_view(s).count, ash_get_stats(s).finest_level, n, steps, g_auto);
            ENSURE_MSG(g_auto < 0.1, "pattern %d: energy grows at the automatic %d sub-steps (%.3g)", pattern, n, g_auto);
            ash_destroy(s);
            continue;
        }
        ENSURE_MSG(stays_bounded(s, 40, &g_auto), "pattern %d: unstable at the automatic %d sub-steps (energy x%.3g)", pattern, n, g_auto);
        ash_destroy(s);
        low = (3 * n) / 4;
        s = shaken_sheet(pattern, low);
        ENSURE(s != NULL);
        ENSURE_MSG(!stays_bounded(s, 40, &g_low), "pattern %d: still stable at %d of the automatic %d sub-steps", pattern, low, n);
        test_note("pattern %d (%d points, finest level %d): automatic %d sub-steps, energy at most x%.3f; at %d it grows x%.3g",
                  pattern, ash_get_view(s).count, ash_get_stats(s).finest_level, n, g_auto, low, g_low);
        ash_destroy(s);
    }
}

TEST_SUITE(multirate)
{
    TEST(multirate_keeps_momentum_and_bounds_energy);
    TEST(multirate_with_damping_loses_energy);
    TEST(multirate_costs_each_spring_its_own_rate);
    TEST_SLOW(automatic_substeps_are_near_the_limit);
}
