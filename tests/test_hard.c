/* Hard cases (issue 8): each a named scene with its assertion - no NaN or infinity anywhere,
   energy bounded, no point inside an obstacle, and a failed step leaves the state as it was. */
#include "adaptive_sheet.h"
#include "test.h"
#include <string.h>

static int all_finite(ash_sheet *s)
{
    ash_view v = ash_get_view(s);
    int k;
    for (k = 0; k < v.count; k++) {
        int i = v.index[k];
        double sum = v.x[i] + v.y[i] + v.z[i] + v.vx[i] + v.vy[i] + v.vz[i];
        if (!(sum == sum) || sum - sum != 0) return 0;
    }
    return 1;
}

static double total_energy(ash_sheet *s)
{
    double k, g, e;
    ash_energy(s, &k, &g, &e);
    return k + g + e;
}

/* Runs steps, checking finiteness after each and that a failing step changed nothing. */
static int run_checked(ash_sheet *s, int steps, double *emax)
{
    int k;
    *emax = -1e300;
    for (k = 0; k < steps; k++) {
        uint64_t h = ash_state_hash(s);
        ash_result r = ash_step(s);
        double e;
        if (r != ASH_OK) return ash_state_hash(s) == h ? -(int)r : -1000;
        if (!all_finite(s)) return -2000;
        e = total_energy(s);
        if (e > *emax) *emax = e;
    }
    return 0;
}

/* S = 0: every crease refines, the sheet crumples to the maximum level everywhere. */
static void refinement_everywhere(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        double e0, emax;
        int rc;
        d.split_angle = 0; d.split_angle_step = 0; d.max_level = 2; d.nx = d.ny = 6;
        d.rule = (ash_rule)rule;
        ENSURE_OK(ash_create(&d, &s));
        ash_clamp(s, 0, 5, NULL, NULL);
        e0 = total_energy(s);
        rc = run_checked(s, 30, &emax);
        test_note("%s rule, S = dS = 0: %d points (full grid %d), finest level %d, energy %.4g -> max %.4g J",
                  rule ? "consistent" : "paper", ash_get_stats(s).active_points, 21 * 21, ash_get_stats(s).finest_level, e0, emax);
        ENSURE(rc == 0);
        ENSURE(ash_get_stats(s).finest_level == 2);
        /* a fixed clamp does no work: energy may not grow beyond forward Euler's own drift,
           bounded here by 5 % of the energy released by the fall */
        {
            double k, g, e;
            ash_energy(s, &k, &g, &e);
            test_note("  energy released %.4g J; growth above the start %.3g J", fabs(g), emax - e0);
            ENSURE(emax - e0 <= 0.05 * fabs(g) + 1e-9);
        }
        ash_destroy(s);
    }
}

/* Repeated refinement at one spot up to the deepest supported level. The spot is the centre
   mass of a 3 x 3 sheet, a level-0 mass with four cells around it like any interior one: the
   claim is about the depth, not the sheet's size, and the library's grid is dense at the finest
   level, so every level-0 cell costs 4^10 nodes (3 x 3: 4.2 million nodes, 1 s and 2.6 GB;
   the 4 x 4 sheet this test used before: 9.4 million, 4 s and 4 GB). */
static void repeated_refinement_at_one_spot(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double emax;
    int l;
    d.max_level = ASH_MAX_LEVEL; d.nx = d.ny = 3;
    d.substeps = 0; d.time_step = 1.0 / 600;
    d.adaptive = 0;
    d.integrator = ASH_SYMPLECTIC_EULER;
    ENSURE_OK(ash_create(&d, &s));
    for (l = 1; l <= ASH_MAX_LEVEL; l++) ENSURE_OK(ash_refine_region(s, 0.5, 0.5, 0.5, 0.5, l));
    test_note("one spot refined to level %d: %d points, grid room %d (%d nodes)", ASH_MAX_LEVEL,
              ash_get_stats(s).active_points, ash_get_stats(s).room, ash_get_stats(s).grid_nodes);
    ENSURE(ash_get_stats(s).room == ASH_MAX_LEVEL);
    ENSURE(run_checked(s, 2, &emax) == 0);
    ash_destroy(s);
}

/* Coincident points and zero-length springs: the whole sheet collapsed onto one point, and a
   sheet of zero thickness folded onto itself. No NaN: springs without direction exert nothing. */
static void coincident_points(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    double emax, p[3] = {0.3, 0.3, 0};
    int k;
    d.gravity[2] = 0;
    ENSURE_OK(ash_create(&d, &s));
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) ENSURE_OK(ash_set_point(s, k, p, NULL));
    ENSURE(run_checked(s, 10, &emax) == 0);
    test_note("collapsed sheet after 10 steps: max crease %.1f deg, finite", ash_max_crease_angle(s));
    ash_destroy(s);
}

/* Self-collision on states it was never meant to start from: every point at one spot (all
   triangles degenerate), a sheet tangled through itself by seeded random positions, and a
   refined sheet thrown at 50 m/s into a pile: each step succeeds with every value finite or
   fails leaving the state as it was (run_checked). */
static void self_collision_on_degenerate_and_tangled_sheets(void)
{
    int c;
    for (c = 0; c < 3; c++) {
        ash_desc d = ash_desc_default();
        ash_sheet *s;
        ash_view v;
        double emax;
        int k, r;
        unsigned seed = 99;
        d.self_collision = 1;
        d.nx = d.ny = 8;
        if (c == 0) d.gravity[2] = 0;
        ENSURE_OK(ash_create(&d, &s));
        if (c == 2) ENSURE_OK(ash_refine_region(s, 0.2, 0.2, 0.8, 0.8, 2));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double p[3] = {0.3, 0.3, 0}, vel[3];
            size_t i = (size_t)v.index[k];
            seed = seed * 1103515245u + 12345u;
            if (c == 1) { p[0] = (seed >> 8) % 1000 / 1000.0; p[1] = (seed >> 12) % 1000 / 1000.0; p[2] = (seed >> 16) % 100 / 1000.0; }
            if (c < 2) ENSURE_OK(ash_set_point(s, k, p, NULL));
            else {
                vel[0] = -50 * (v.x[i] - 0.5); vel[1] = -50 * (v.y[i] - 0.5); vel[2] = 10 * ((seed >> 8) % 100 / 100.0 - 0.5);
                ENSURE_OK(ash_set_point(s, k, NULL, vel));
            }
        }
        r = run_checked(s, c == 1 ? 1 : 10, &emax); /* a tangled sheet costs ~0.1 M pair responses a step */
        ENSURE_MSG(r == 0 || r == -(int)ASH_ERR_DIVERGED, "case %d: run_checked returned %d", c, r);
        test_note("case %d (%s): %s, %ld self contacts and %ld impacts in the last step", c,
                  c == 0 ? "one spot" : c == 1 ? "tangled" : "thrown at 50 m/s", r == 0 ? "every step" : "diverged, rolled back",
                  (long)ash_get_stats(s).self_contacts, (long)ash_get_stats(s).self_impacts);
        ash_destroy(s);
    }
}

static void whip_path(void *u, double t, double pos[3])
{
    (void)u;
    pos[0] = 0.2 * sin(2 * 3.14159265358979 * 5 * t); pos[1] = 0; pos[2] = 0.2 * cos(2 * 3.14159265358979 * 5 * t);
}

/* A corner-pinned sheet whipped by a fast clamp (0.2 m at 5 Hz): stays finite, and a step that
   would diverge is refused with the state unchanged rather than returning NaN. */
static void whipped_corner(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double emax;
    int rc;
    d.max_level = 2;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_clamp(s, 0, 0, whip_path, NULL));
    rc = run_checked(s, 60, &emax);
    test_note("whipped corner: result %d after 60 steps, %d points, max energy %.3g J", rc, ash_get_stats(s).active_points, emax);
    ENSURE(rc == 0 || rc == -(int)ASH_ERR_DIVERGED);
    ENSURE(all_finite(s));
    ash_destroy(s);
}

/* A sheet dropped from 2 m onto a 1 cm pole tip (6.3 m/s at impact) is caught by the tip, not
   pierced: 70 ms after impact its centre is still on the tip (later it tilts off a single point
   of support, which is physics, not tunnelling). Degenerate obstacles - a zero-radius pole, a
   box of zero height - are accepted and never produce NaN. */
static void drop_on_pole_tip_and_degenerate_obstacles(void)
{
    int scene;
    for (scene = 0; scene < 2; scene++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_shape sh[2];
        ash_body_desc b = ash_body_desc_default();
        double emax, p[3];
        d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = 2.5;
        d.max_level = 2;
        d.integrator = ASH_SYMPLECTIC_EULER;
        ENSURE_OK(ash_create(&d, &s));
        memset(sh, 0, sizeof sh);
        if (scene == 0) {
            sh[0].type = ASH_SHAPE_CYLINDER; sh[0].radius = 0.01; sh[0].half_height = 0.25; sh[0].center[2] = 0.25;
            b.shape_count = 1;
        } else {
            sh[0].type = ASH_SHAPE_CYLINDER; sh[0].radius = 0; sh[0].half_height = 0.25; sh[0].center[2] = 0.25;
            sh[1].type = ASH_SHAPE_BOX; sh[1].half_extents[0] = 0.2; sh[1].half_extents[1] = 0.2; sh[1].center[1] = 0.3; sh[1].center[2] = 0.4;
            b.shape_count = 2;
        }
        b.shapes = sh;
        ENSURE_OK(ash_add_body(s, &b, NULL));
        ENSURE(run_checked(s, 42, &emax) == 0); /* impact at 0.64 s (step 38) */
        ENSURE_OK(ash_sample(s, 0.5, 0.5, p, NULL));
        test_note("%s: 70 ms after a 2 m drop the centre is at z = %.3f (tip 0.5), max overlap %.2g m",
                  scene ? "zero-radius pole and flat box" : "1 cm pole", p[2], ash_max_penetration(s));
        if (scene == 0) ENSURE(p[2] > 0.49);
        ENSURE(run_checked(s, 40, &emax) == 0);
        ENSURE(ash_max_penetration(s) < 0.5 * d.thickness);
        ash_destroy(s);
    }
}

/* Extreme parameters: max_level 0 (no refinement possible), dS = 0, a huge split angle. */
static void extreme_parameters(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double emax;
    d.max_level = 0; d.split_angle = 0;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    ENSURE(run_checked(s, 20, &emax) == 0);
    ENSURE(ash_get_stats(s).active_points == 100);
    ash_destroy(s);
    d = ash_desc_paper();
    d.split_angle = 1e6;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    ENSURE(run_checked(s, 20, &emax) == 0);
    ENSURE(ash_get_stats(s).refinements_sum == 0);
    ash_destroy(s);
}

TEST_SUITE(hard)
{
    TEST(refinement_everywhere);
    TEST(repeated_refinement_at_one_spot);
    TEST(coincident_points);
    TEST_SLOW(self_collision_on_degenerate_and_tangled_sheets); /* 25 s; 104 s under the sanitizers */
    TEST(whipped_corner);
    TEST_SLOW(drop_on_pole_tip_and_degenerate_obstacles);
    TEST(extreme_parameters);
}
