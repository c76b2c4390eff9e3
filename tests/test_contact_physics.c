/* Contact parameters against their physical effect, each against an analytic expectation:
   Coulomb friction on a slope (static and kinetic coefficients, and their order), restitution
   of a flat sheet dropped on a plane, the resting height a thickness gives; and three facts of
   refinement the contact fix will lean on: the split test at a level-1 crease (S + dS), the
   velocity of masses created on a moving sheet, and linear momentum of a refined sheet under
   the consistent rule. Only the public API; no randomness but a fixed-seed generator. */
#include "adaptive_sheet.h"
#include "test.h"
#include <string.h>
#include <stdint.h>

#define CP_PI 3.14159265358979323846
#define CP_G 9.81

static double cp_rad(double deg) { return deg * CP_PI / 180.0; }
static double cp_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* A plane through the origin tilted by a (radians) about y: normal (sin a, 0, cos a); its
   downhill direction is (cos a, 0, -sin a). */
static ash_result cp_add_slope(ash_sheet *s, double a, double mus, double muk, double e)
{
    ash_shape sh;
    ash_body_desc b = test_plane_body(&sh, a);
    b.friction_static = mus;
    b.friction_kinetic = muk;
    b.restitution = e;
    return ash_add_body(s, &b, NULL);
}

/* A small unrefined sheet (3 x 3 masses, 0.1 m) lying on the slope at distance `thickness`
   from it, centred on the origin: no bending, so it moves as a block. */
static ash_desc cp_block_on_slope(double a)
{
    ash_desc d = ash_desc_paper();
    int k;
    d.nx = d.ny = 3;
    d.size_x = d.size_y = 0.1;
    d.adaptive = 0;
    d.max_level = 0;
    d.drag = 0;
    d.axis_u[0] = cos(a); d.axis_u[1] = 0; d.axis_u[2] = -sin(a);
    d.axis_v[0] = 0; d.axis_v[1] = 1; d.axis_v[2] = 0;
    for (k = 0; k < 3; k++) d.origin[k] = -0.05 * d.axis_u[k] - 0.05 * d.axis_v[k];
    d.origin[0] += d.thickness * sin(a);
    d.origin[2] += d.thickness * cos(a);
    return d;
}

/* Runs the block on a slope of `deg` degrees for `steps` steps with an integrator, all points
   starting at speed v0 downhill; returns how far its centre moved downhill (m), or -1e300 on an
   error; *t_out gets the time run, *dt_out the sub-step. */
static double cp_slide(ash_integrator integ, double deg, double mus, double muk, double v0, int steps, double *t_out,
                       double *dt_out)
{
    double a = cp_rad(deg), c0[3], c1[3], down[3], d01[3];
    ash_desc d = cp_block_on_slope(a);
    ash_sheet *s;
    int k, sub;
    d.integrator = integ;
    memcpy(down, d.axis_u, sizeof down);
    if (ash_create(&d, &s) != ASH_OK) return -1e300;
    if (cp_add_slope(s, a, mus, muk, 0.0) != ASH_OK) { ash_destroy(s); return -1e300; }
    if (v0 != 0) {
        ash_view v = ash_get_view(s);
        double vel[3];
        for (k = 0; k < 3; k++) vel[k] = v0 * down[k];
        for (k = 0; k < v.count; k++) ash_set_point(s, k, NULL, vel);
    }
    ash_sample(s, 0.5, 0.5, c0, NULL);
    for (k = 0; k < steps; k++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return -1e300; }
    ash_sample(s, 0.5, 0.5, c1, NULL);
    *t_out = ash_time(s);
    sub = ash_get_desc(s).substeps;
    *dt_out = d.time_step / (sub > 0 ? sub : 1);
    ash_destroy(s);
    for (k = 0; k < 3; k++) d01[k] = c1[k] - c0[k];
    return cp_dot(d01, down);
}

static const char *cp_integrator_name(ash_integrator i)
{
    return i == ASH_EXPLICIT_EULER ? "explicit" : i == ASH_SYMPLECTIC_EULER ? "symplectic" : "implicit";
}

/* Coulomb friction with mu_s = 0.6 (30.96 deg) and mu_k = 0.3 (16.70 deg), three cases, under
   each integrator:
   - at rest on 24 deg (between the two angles) it sticks. A contact answered once a sub-step
     cannot hold a point exactly: in the sub-step in which it gains g sin a dt downhill it has
     already moved by that velocity times dt before the contact cancels it, so a sticking block
     creeps by at most g sin a dt per unit time (twice that allows for a contact only every
     other sub-step): bound 2 g sin a dt t, dt the sub-step (a few cm in 1 s here, against the
     0.65 m it would slide at mu_k);
   - from rest on 40 deg it slides with a = g (sin a - mu_k cos a): x = a t^2 / 2, within 15 %;
   - started at 0.5 m/s downhill on 24 deg it keeps sliding and speeds up, since sliding is
     resisted by mu_k < tan 24 deg: x = v0 t + g (sin a - mu_k cos a) t^2 / 2, within 15 %.
   A library that swapped the coefficients (sticking decided by mu_k = 0.3, sliding resisted by
   mu_s = 0.6) fails both sliding cases: from rest on 40 deg it would cover
   g (sin 40 - 0.6 cos 40) t^2 / 2 = 0.225 m instead of 0.506 m in 0.5 s, and the moving block
   on 24 deg would decelerate at g (0.6 cos 24 - sin 24) = 1.39 m/s^2 and stop after 0.09 m
   instead of covering 0.41 m. (Its stick case would still stick: a per-sub-step impulse of
   mu_k dvn = 0.6 g cos a dt exceeds the g sin a dt gained, so that case alone cannot tell.)
   A library that used one coefficient for both fails one of the sliding cases or the stick.
   (Checked by running this block with mu_s = mu_k = 0.6, which slides as the swapped library
   would: 0.225 m from rest on 40 deg and 0.092 m moving on 24 deg, explicit Euler; with
   mu_s = mu_k = 0.3 it slides 0.65 m from rest on 24 deg.)

   This test found a library bug, now fixed: under explicit Euler the block at rest on 24 deg
   slid 0.57 m in 1 s, nearly the 0.65 m of sliding at mu_k. A resting point pushed out to
   exactly the thickness was not in contact at the next sub-step (d < thickness failed by
   rounding), so the velocity its springs and the slope gave it built up without friction until
   it exceeded mu_s times one sub-step's normal impulse. A point at the thickness now counts as
   touching (ash__point_vs_body). Measured before the fix on this 3 x 3 block: it stuck up to
   20 deg and slid at 21-25 and 28-30 deg; a 5 x 5 block slid from 20 deg. */
static void coulomb_friction_sticks_between_the_angles_and_slides_at_mu_k(void)
{
    const double mus = 0.6, muk = 0.3, tol = 0.15;
    const ash_integrator integ[3] = {ASH_EXPLICIT_EULER, ASH_SYMPLECTIC_EULER, ASH_IMPLICIT_EULER};
    int q;
    for (q = 0; q < 3; q++) {
        const char *name = cp_integrator_name(integ[q]);
        double t, dt, x, a, expect, bound;
        /* sticks */
        a = cp_rad(24);
        x = cp_slide(integ[q], 24, mus, muk, 0.0, 60, &t, &dt);
        bound = 2 * CP_G * sin(a) * dt * t;
        test_note("%s: 24 deg from rest (atan mu_k = %.2f < 24 < atan mu_s = %.2f deg): moved %.4g m in %.3f s (bound %.3g m; "
                  "sliding at mu_k: %.3f m)", name, atan(muk) * 180 / CP_PI, atan(mus) * 180 / CP_PI, x, t, bound,
                  0.5 * CP_G * (sin(a) - muk * cos(a)) * t * t);
        ENSURE(x > -1e300);
        if (!(fabs(x) <= bound)) /* reported, and the other cases still run */
            test_failed(__FILE__, __LINE__, "a block at rest between the friction angles slides (see the comment above)");
        /* slides from rest above the static angle */
        x = cp_slide(integ[q], 40, mus, muk, 0.0, 30, &t, &dt);
        a = cp_rad(40);
        expect = 0.5 * CP_G * (sin(a) - muk * cos(a)) * t * t;
        test_note("%s: 40 deg from rest: moved %.4f m in %.3f s, g (sin a - mu_k cos a) t^2 / 2 = %.4f m (%+.1f %%)", name,
                  x, t, expect, 100 * (x / expect - 1));
        ENSURE(x > -1e300);
        ENSURE_MSG(fabs(x / expect - 1) <= tol, "%s, 40 deg: %.4f m against %.4f m", name, x, expect);
        /* keeps sliding between the angles once moving */
        x = cp_slide(integ[q], 24, mus, muk, 0.5, 30, &t, &dt);
        a = cp_rad(24);
        expect = 0.5 * t + 0.5 * CP_G * (sin(a) - muk * cos(a)) * t * t;
        test_note("%s: 24 deg at 0.5 m/s: moved %.4f m in %.3f s, v0 t + g (sin a - mu_k cos a) t^2 / 2 = %.4f m (%+.1f %%)",
                  name, x, t, expect, 100 * (x / expect - 1));
        ENSURE(x > -1e300);
        ENSURE_MSG(fabs(x / expect - 1) <= tol, "%s, 24 deg moving: %.4f m against %.4f m", name, x, expect);
    }
}

/* Mean vertical velocity of the sheet: momentum over mass. */
static double cp_mean_vz(const ash_sheet *s)
{
    double p[3];
    ash_momentum(s, p);
    return p[2] / ash_total_mass(s);
}

/* Makes d a flat unrefined sheet of n x n masses over size x size m, level at height z and
   centred over the origin (the level plane's tests). */
static void cp_level_sheet(ash_desc *d, int n, double size, double z)
{
    d->nx = d->ny = n;
    d->size_x = d->size_y = size;
    d->adaptive = 0;
    d->max_level = 0;
    d->origin[0] = d->origin[1] = -size / 2;
    d->origin[2] = z;
}

/* A flat unrefined sheet (5 x 5, 0.3 m, no drag) falls h0 = 0.2 m onto a level plane; all its
   points strike at once, so no spring is strained and it bounces as one body. The impact
   speed is the largest downward mean speed before the first contact, the rebound speed the
   largest upward one after it; each is read once a step, so each may fall short of the true
   value by up to g T (T = 1/600 s: 0.016 m/s against an impact speed of 1.98 m/s), hence a
   tolerance of 0.03 on the ratio. Expected: rebound / impact = e. */
static void restitution_returns_e_of_the_impact_speed(void)
{
    const double es[3] = {0.0, 0.5, 1.0}, h0 = 0.2;
    int t;
    for (t = 0; t < 3; t++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_shape sh;
        ash_body_desc b = test_plane_body(&sh, 0);
        double v_impact = 0, v_rebound = -1e300, ratio;
        int k, touched = 0;
        cp_level_sheet(&d, 5, 0.3, d.thickness + h0);
        d.drag = 0;
        d.time_step = 1.0 / 600;
        ENSURE_OK(ash_create(&d, &s));
        b.restitution = es[t];
        ENSURE_OK(ash_add_body(s, &b, NULL));
        for (k = 0; k < 600; k++) { /* 1 s: the fall takes 0.2 s, an elastic rebound 0.4 s more */
            double vz;
            ENSURE_OK(ash_step(s));
            vz = cp_mean_vz(s);
            if (!touched && ash_get_stats(s).contacts > 0) touched = 1;
            if (!touched && -vz > v_impact) v_impact = -vz;
            if (touched && vz > v_rebound) v_rebound = vz;
            if (touched && k > 0 && vz < -0.5 * v_impact) break; /* falling again */
        }
        ENSURE(touched);
        ratio = v_rebound / v_impact;
        test_note("e = %.1f: impact %.4f m/s (sqrt(2 g h0) = %.4f), rebound %.4f m/s, ratio %.4f", es[t], v_impact,
                  sqrt(2 * CP_G * h0), v_rebound, ratio);
        ENSURE_MSG(fabs(ratio - es[t]) <= 0.03, "e = %.1f: rebound / impact = %.4f", es[t], ratio);
        ash_destroy(s);
    }
}

/* A sheet settles on a level plane with its points at height = thickness (a point is a
   sphere of that radius). Between contacts a resting point falls for one sub-step, so it may
   sit up to g dt^2 below (explicit Euler moves with the old velocity, then takes g dt): the
   tolerance is 2 g dt^2 + 1e-9 m, dt the finest sub-step. Two thicknesses. */
static void resting_height_is_the_thickness(void)
{
    const double th[2] = {0.005, 0.02};
    int t;
    for (t = 0; t < 2; t++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_shape sh;
        ash_body_desc b = test_plane_body(&sh, 0);
        ash_view v;
        double lo = 1e300, hi = -1e300, dt, tol;
        int k;
        cp_level_sheet(&d, 6, 0.5, th[t] + 0.01);
        d.drag = 2.0; /* settles the drop */
        d.thickness = th[t];
        ENSURE_OK(ash_create(&d, &s));
        ENSURE_OK(ash_add_body(s, &b, NULL));
        for (k = 0; k < 120; k++) ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double z = v.z[v.index[k]];
            if (z < lo) lo = z;
            if (z > hi) hi = z;
        }
        dt = d.time_step / ash_get_desc(s).substeps;
        tol = 2 * CP_G * dt * dt + 1e-9;
        test_note("thickness %.3f m: %d points at z in [%.7f, %.7f] m after 2 s (tolerance %.2g m)", th[t], v.count, lo, hi,
                  tol);
        ENSURE_MSG(fabs(lo - th[t]) <= tol && fabs(hi - th[t]) <= tol, "thickness %.3f: z in [%.7f, %.7f]", th[t], lo, hi);
        ash_destroy(s);
    }
}

/* Split test at level 1: the sheet starts refined to level 1 everywhere (start_level = 1), so
   every mass is at level 1 and its threshold is S + dS = 25 + 15 = 40 deg. Bent along the
   level-1 line u = 1/2 (masses born at level 1; the level-0 lines are at k/9) by 40.25 deg it
   must refine there (level-2 masses appear, only near the line); bent by 39.75 deg it must not
   (a library that tested level-1 masses against S alone would refine at both). A step of
   1e-6 s keeps the bend as set. Both rules. */
static void level1_crease_splits_above_s_plus_ds_only(void)
{
    const double bend[2] = {40.25, 39.75};
    int rule, t;
    for (rule = 0; rule < 2; rule++)
        for (t = 0; t < 2; t++) {
            ash_desc d = ash_desc_paper();
            ash_sheet *s;
            ash_view v;
            double ang;
            int k, near = 0, far = 0, level1 = 0;
            d.rule = (ash_rule)rule;
            d.start_level = 1;
            d.max_level = 2;
            ENSURE_OK(test_bent_sheet(d, 0.5, bend[t], &s));
            v = ash_get_view(s);
            for (k = 0; k < v.count; k++) level1 += v.level[v.index[k]] == 1;
            ENSURE(level1 == v.count);
            ang = ash_max_crease_angle(s);
            ENSURE_NEAR(ang, bend[t], 1e-9);
            ENSURE_OK(ash_step(s));
            v = ash_get_view(s);
            for (k = 0; k < v.count; k++) {
                double u, w;
                if (v.level[v.index[k]] < 2) continue;
                ash_view_uv(&v, k, &u, &w);
                if (fabs(u - 0.5) <= 1.01 / 18) near++;
                else far++;
            }
            test_note("%s rule, bent %.2f deg (S + dS = 40): %d level-2 masses on the line, %d elsewhere, finest level %d",
                      rule ? "consistent" : "paper", bend[t], near, far, ash_get_stats(s).finest_level);
            if (t == 0) ENSURE(near > 0 && far == 0);
            else ENSURE(near == 0 && far == 0 && ash_get_stats(s).finest_level == 1);
            ash_destroy(s);
        }
}

/* A sheet moving uniformly (gravity off, every point at V) keeps V, and the masses that
   ash_refine_region creates while it moves get exactly V: they are interpolated from masses
   that all move at V. The sheet is dyadic (9 x 9 masses over 1 m: spacing 1/8; V and the
   sub-step powers of two) so that translation is exact and no spring is ever strained by
   rounding: every velocity must equal V to the bit, before and after refinement. Refined twice
   (to level 1, then a part to level 2) after 8 and 16 steps, under both rules. */
static void masses_created_on_a_moving_sheet_take_its_velocity(void)
{
    const double V[3] = {0.25, -0.125, 0.5};
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        int k, phase, created = 0, before = 0, wrong = 0;
        d.nx = d.ny = 9;
        d.gravity[2] = 0;
        d.rule = (ash_rule)rule;
        d.adaptive = 0;
        d.max_level = 2;
        d.time_step = 1.0 / 64;
        d.substeps = 64; /* above the stable count (20 paper, 60 consistent rule); a power of two */
        ENSURE_OK(ash_create(&d, &s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) ENSURE_OK(ash_set_point(s, k, NULL, V));
        before = v.count;
        for (phase = 0; phase < 2; phase++) {
            for (k = 0; k < 8; k++) ENSURE_OK(ash_step(s));
            if (phase == 0) ENSURE_OK(ash_refine_region(s, 0.25, 0.25, 0.75, 0.75, 1));
            else ENSURE_OK(ash_refine_region(s, 0.375, 0.375, 0.625, 0.5, 2));
        }
        v = ash_get_view(s);
        created = v.count - before;
        for (k = 0; k < v.count; k++) {
            int i = v.index[k];
            if (v.vx[i] != V[0] || v.vy[i] != V[1] || v.vz[i] != V[2]) {
                if (wrong == 0)
                    test_note("%s rule: point %d (level %d) moves at (%.17g %.17g %.17g)", rule ? "consistent" : "paper", k,
                              v.level[i], v.vx[i], v.vy[i], v.vz[i]);
                wrong++;
            }
        }
        test_note("%s rule: %d masses created on the moving sheet, %d of %d points not at V exactly",
                  rule ? "consistent" : "paper", created, wrong, v.count);
        ENSURE(created > 0);
        ENSURE(wrong == 0);
        ash_destroy(s);
    }
}

/* A fixed-seed generator (splitmix64) for uneven initial velocities. */
static double cp_random(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

/* Under the consistent rule every force has its reaction (the leaf-cell springs pass forces to
   the masses they are interpolated from), so with gravity off and no bodies a refined sheet
   keeps its linear momentum to rounding while it steps, refines further and unfolds. The sheet
   is refined by hand in two patches (levels 1 and 2), given seeded random velocities (a mean
   drift plus +-0.3 m/s) and stepped 150 times with adaptive refinement on (max_level 2, so
   the crumpling refines further). Bound: 1e-12 of sum (M / N) |v| over the N points (rounding
   of a few thousand terms a sub-step is some 1e-16 of it a step). The paper's rule, whose
   border springs are one-sided and whose refinements add particles, run the same way drifts by
   1.04 of it. */
static void refined_sheet_keeps_momentum_under_the_consistent_rule(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    uint64_t seed = 12345;
    double p0[3], p1[3], scale = 0, drift, m0;
    int k, q, refinements;
    d.gravity[2] = 0;
    d.rule = ASH_RULE_CONSISTENT;
    d.max_level = 2;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_refine_region(s, 0.1, 0.2, 0.45, 0.6, 1));
    ENSURE_OK(ash_refine_region(s, 0.6, 0.5, 0.8, 0.9, 2));
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        double vel[3];
        for (q = 0; q < 3; q++) vel[q] = 0.05 * (q + 1) + 0.6 * (cp_random(&seed) - 0.5);
        ENSURE_OK(ash_set_point(s, k, NULL, vel));
    }
    ash_momentum(s, p0);
    m0 = ash_total_mass(s);
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) scale += m0 / v.count * (fabs(v.vx[v.index[k]]) + fabs(v.vy[v.index[k]]) + fabs(v.vz[v.index[k]]));
    for (k = 0; k < 150; k++) ENSURE_OK(ash_step(s));
    ash_momentum(s, p1);
    refinements = (int)ash_get_stats(s).refinements_sum;
    drift = sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) + (p1[2] - p0[2]) * (p1[2] - p0[2]));
    test_note("momentum (%.15g %.15g %.15g) -> (%.15g %.15g %.15g) kg m/s after 150 steps (%d refinements, %d points): "
              "|drift| %.3g, %.3g of sum |m v| (mass %.15g -> %.15g kg)",
              p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], refinements, ash_get_stats(s).active_points, drift, drift / scale, m0,
              ash_total_mass(s));
    ENSURE_NEAR(ash_total_mass(s), m0, 1e-14);
    ENSURE(drift <= 1e-12 * scale);
    ash_destroy(s);
}

TEST_SUITE(contact_physics)
{
    TEST(coulomb_friction_sticks_between_the_angles_and_slides_at_mu_k);
    TEST(restitution_returns_e_of_the_impact_speed);
    TEST(resting_height_is_the_thickness);
    TEST(level1_crease_splits_above_s_plus_ds_only);
    TEST(masses_created_on_a_moving_sheet_take_its_velocity);
    TEST_SLOW(refined_sheet_keeps_momentum_under_the_consistent_rule);
}
