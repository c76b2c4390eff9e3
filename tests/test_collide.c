/* Collisions against physics: resting on a box, no penetration, thin poles, Section 5's
   momentum exchange, two-way coupling and Coulomb friction. */
#include "adaptive_sheet.h"
#include "test.h"
#include "tests/crossings.h"
#include <math.h>
#include <string.h>

static int add_box(ash_sheet *s, double cx, double cy, double cz, double hx, double hy, double hz, double mus, double muk)
{
    ash_shape sh;
    ash_body_desc b = ash_body_desc_default();
    int id = -1;
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_BOX;
    sh.half_extents[0] = hx; sh.half_extents[1] = hy; sh.half_extents[2] = hz;
    b.shapes = &sh; b.shape_count = 1;
    b.position[0] = cx; b.position[1] = cy; b.position[2] = cz;
    b.friction_static = mus; b.friction_kinetic = muk;
    if (ash_add_body(s, &b, &id) != ASH_OK) return -1;
    return id;
}

static double kinetic(ash_sheet *s)
{
    double k;
    ash_energy(s, &k, NULL, NULL);
    return k;
}

/* The drop both box tests make: the sheet of d (max_level 2, and air drag 3/s to settle the
   hanging flaps: dashpots do not damp swinging) starts 5 cm above a box of 0.5 x 0.5 x `top` m
   under its centre and runs 150 steps. *worst gets the largest sphere overlap after any step,
   *ke_late the largest kinetic energy in the last 30. */
static ash_result drop_on_a_box(ash_desc d, double top, ash_sheet **out, double *worst, double *ke_late)
{
    ash_result r;
    int k;
    d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = top + 0.05;
    d.drag = 3.0;
    d.max_level = 2;
    *worst = *ke_late = 0;
    if ((r = ash_create(&d, out)) != ASH_OK) return r;
    if (add_box(*out, 0, 0, top / 2, 0.25, 0.25, top / 2, 0.6, 0.5) != 0) return ASH_ERR_RANGE;
    for (k = 0; k < 150; k++) {
        double p;
        if ((r = ash_step(*out)) != ASH_OK) return r;
        p = ash_max_penetration(*out);
        if (p > *worst) *worst = p;
        if (k >= 120 && kinetic(*out) > *ke_late) *ke_late = kinetic(*out);
    }
    return ASH_OK;
}

/* A sheet dropped on a box settles on it: never through it, no jitter afterwards. Run on an
   unrefined and on a uniformly refined (level 2) sheet, where every spring acts on both ends. */
static void sheet_rests_on_a_box(void)
{
    int start;
    for (start = 0; start <= 2; start += 2) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s = NULL;
        double worst, ke_max_late, top = 0.3, c[3];
        d.start_level = start;
        d.adaptive = 0;
        ENSURE_MSG(drop_on_a_box(d, top, &s, &worst, &ke_max_late) == ASH_OK, "level %d sheet: %s", start,
                   s ? ash_last_error(s) : "ash_create failed");
        ENSURE_OK(ash_sample(s, 0.5, 0.5, c, NULL));
        test_note("level %d sheet: centre at z = %.4f (box top %.3f), max sphere overlap %.2g m (thickness %.3g), "
                  "kinetic energy in the last 30 steps <= %.3g J", start, c[2], top, worst, d.thickness, ke_max_late);
        ENSURE(c[2] > top && c[2] < top + 2 * d.thickness);
        ENSURE(worst < 0.5 * d.thickness);
        ENSURE(ke_max_late < 1e-3); /* 0.1 kg sheet: below 1 mJ, speeds of a few cm/s */
        ash_destroy(s);
    }
}

/* The same drop with adaptive refinement. Forces across level borders are one-sided (see the
   header's border rules), which feeds energy into the hanging flaps: this test measures the
   residual motion and bounds only what must hold (no penetration, no blow-up). */
static void adaptive_sheet_on_a_box(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s = NULL;
        double worst, ke_max_late;
        d.rule = (ash_rule)rule;
        ENSURE_MSG(drop_on_a_box(d, 0.3, &s, &worst, &ke_max_late) == ASH_OK, "%s rule: %s", rule ? "consistent" : "paper",
                   s ? ash_last_error(s) : "ash_create failed");
        test_note("%s rule, adaptive: %d points, max sphere overlap %.2g m, kinetic energy in the last 30 steps <= %.3g J "
                  "(uniform sheets: < 1e-3 J)", rule ? "consistent" : "paper", ash_get_stats(s).active_points, worst, ke_max_late);
        ENSURE(worst < 0.5 * d.thickness);
        ENSURE(ke_max_late < 0.5);
        if (rule == ASH_RULE_CONSISTENT) ENSURE(ke_max_late < 1e-3); /* reciprocal forces settle */
        ash_destroy(s);
    }
}

static void add_pole(ash_sheet *s, double x, double y, double r, double h)
{
    ash_shape sh;
    ash_body_desc b = ash_body_desc_default();
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_CYLINDER;
    sh.radius = r;
    sh.half_height = h / 2;
    b.shapes = &sh; b.shape_count = 1;
    b.position[0] = x; b.position[1] = y; b.position[2] = h / 2;
    ash_add_body(s, &b, NULL);
}

/* The peer scene "poles" at N = 10: each pole stands inside a cell, 0.039 m from the nearest
   particle, so particle tests alone let the sheet fall through. The sheet must be caught by
   the four pole tips, and no pole's axis may pass through the sheet's mesh in any step
   (counted by tests/crossings.h, not by the library). A second run drops it at 5 m/s. (The
   paper rule's refined sheet, 53x heavier, slides off the poles between steps 50 and 70, at
   a step that moves with any change of the contact code; the point over a pole is reported,
   not asserted.) */
static void poles_do_not_tunnel(void)
{
    int fast;
    for (fast = 0; fast < 2; fast++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        double zmin = 1e9, p[3], held = 1e9;
        int k, q, steps = 60, pierced = 0;
        d.mass = 1.0; d.stiffness = 1000; d.damping = 0.1;
        d.integrator = ASH_SYMPLECTIC_EULER; /* forward Euler needs dt < c/k = 1e-4 s here */
        /* paper rule: a fully refined sheet is 53x heavier and slides off the poles after ~70
           steps, so 60 steps here */
        d.origin[0] = 0; d.origin[1] = -0.5; d.origin[2] = 1.5;
        d.thickness = 0.01;
        d.split_angle = 25; d.split_angle_step = 15; d.max_level = 3;
        ENSURE_OK(ash_create(&d, &s));
        for (q = 0; q < 4; q++) add_pole(s, 0.5 + (q & 1 ? 0.25 : -0.25), q & 2 ? 0.25 : -0.25, 0.02, 1.0);
        if (fast) {
            v = ash_get_view(s);
            for (k = 0; k < v.count; k++) {
                double vel[3] = {0, 0, -5};
                ash_set_point(s, k, NULL, vel);
            }
        }
        for (k = 0; k < steps; k++) {
            ash_mesh m;
            double seg[24];
            cx_segment_result cr;
            ENSURE_OK(ash_step(s));
            ENSURE_OK(ash_sample(s, 0.75, 0.75, p, NULL));
            if (k < 30 && p[2] < held) held = p[2];
            for (q = 0; q < 4; q++) {
                seg[6 * q] = seg[6 * q + 3] = 0.5 + (q & 1 ? 0.25 : -0.25);
                seg[6 * q + 1] = seg[6 * q + 4] = q & 2 ? 0.25 : -0.25;
                seg[6 * q + 2] = 0; seg[6 * q + 5] = 1.0;
            }
            ENSURE_OK(ash_get_mesh(s, &m));
            ENSURE(cx_count_segments(m.positions, m.vertex_count, m.indices, m.triangle_count, seg, 4, &cr, NULL) == CX_OK);
            ash_mesh_free(s, &m);
            pierced += cr.crossing_segments > 0;
        }
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) if (v.z[v.index[k]] < zmin) zmin = v.z[v.index[k]];
        ENSURE_OK(ash_sample(s, 0.5 + 0.25 / 1.0, 0.5 + 0.25, p, NULL)); /* material point above a pole */
        test_note("%s drop: after %d steps the sheet's point over a pole is at z = %.3f (pole top 1.0), lowest point %.3f, "
                  "%d points, finest level %d, max overlap %.3g m", fast ? "5 m/s" : "rest", steps, p[2], zmin,
                  ash_get_stats(s).active_points, ash_get_stats(s).finest_level, ash_max_penetration(s));
        test_note("%s drop: lowest z of that point in the first 30 steps %.3f; steps with a pole axis through the sheet: %d of %d",
                  fast ? "5 m/s" : "rest", held, pierced, steps);
        /* caught by the tip for half a second after impact; the 5 m/s impact on the paper rule's
           53x heavier sheet is violent (momentum swinging by +-50 kg m/s) and it may slide off
           later, which is not tunnelling */
        ENSURE(held > 0.97);
        ENSURE(pierced == 0);
        ENSURE(ash_max_penetration(s) < 0.5 * d.thickness);
        ash_destroy(s);
    }
}

/* The peer scene "poles" with its exact parameters (forward Euler, uniform N = 10, k = 1000 N/m):
   static poles do no work, so the sheet's total energy may never rise above its start. Before the
   thin-feature response kept the sheet on the side where it started, a triangle hanging edge-on
   beside a pole's top was thrown across the tip and the energy rose from 14.7 J to 67 J. */
static void poles_never_add_energy(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double e0, top = -1e300, ke, pe, el, p[3];
    int k, q, steps = 120;
    d.mass = 1.0; d.stiffness = 1000; d.damping = 0.1; d.drag = 0;
    d.origin[0] = 0; d.origin[1] = -0.5; d.origin[2] = 1.5;
    d.thickness = 0.01;
    d.adaptive = 0; d.max_level = 0;
    ENSURE_OK(ash_create(&d, &s));
    for (q = 0; q < 4; q++) add_pole(s, 0.5 + (q & 1 ? 0.25 : -0.25), q & 2 ? 0.25 : -0.25, 0.02, 1.0);
    ash_energy(s, &ke, &pe, &el);
    e0 = ke + pe + el;
    for (k = 0; k < steps; k++) {
        ENSURE_OK(ash_step(s));
        ash_energy(s, &ke, &pe, &el);
        if (ke + pe + el > top) top = ke + pe + el;
    }
    ENSURE_OK(ash_sample(s, 0.75, 0.75, p, NULL)); /* the material point over a pole */
    test_note("peer poles N = 10, forward Euler: energy %.4f J at start, at most %.4f J, %.4f J after %d steps; "
              "point over a pole at z = %.3f", e0, top, ke + pe + el, steps, p[2]);
    ENSURE(top <= e0 + 1e-3 * fabs(e0));
    ENSURE(p[2] > 0.97);
    ENSURE(ash_max_penetration(s) < 0.5 * d.thickness);
    ash_destroy(s);
}

/* Section 5: a heavy plate striking a free sheet (gravity off) receives the same momentum from
   an unrefined sheet and from one with a refined patch under it, under both rules. */
static void section5_momentum_independent_of_refinement(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        double dp[2];
        int refined;
        for (refined = 0; refined < 2; refined++) {
            ash_desc d = ash_desc_paper();
            ash_sheet *s;
            ash_shape sh;
            ash_body_desc b = ash_body_desc_default();
            double v1[3];
            int k;
            d.gravity[2] = 0;
            d.rule = (ash_rule)rule;
            d.adaptive = 0;
            d.origin[0] = -0.5; d.origin[1] = -0.5;
            ENSURE_OK(ash_create(&d, &s));
            if (refined) ENSURE_OK(ash_refine_region(s, 0.3, 0.3, 0.7, 0.7, 2));
            memset(&sh, 0, sizeof sh);
            sh.type = ASH_SHAPE_BOX;
            sh.half_extents[0] = sh.half_extents[1] = 0.8; sh.half_extents[2] = 0.05;
            b.shapes = &sh; b.shape_count = 1;
            b.dynamic = 1; b.mass = 1.0; b.inertia[0] = b.inertia[1] = b.inertia[2] = 0.2;
            b.position[2] = 0.06; b.velocity[2] = -1.0;
            b.friction_static = b.friction_kinetic = 0;
            ENSURE_OK(ash_add_body(s, &b, NULL));
            for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s));
            ash_get_body(s, 0, NULL, NULL, v1, NULL);
            dp[refined] = 1.0 * (v1[2] + 1.0);
            ash_destroy(s);
        }
        test_note("%s rule: momentum received by the plate %.6f (unrefined) vs %.6f kg m/s (refined patch), "
                  "differ by %.3f %%; inelastic with the whole 0.1 kg sheet would give %.6f",
                  rule ? "consistent" : "paper", dp[0], dp[1], 100 * fabs(dp[1] - dp[0]) / fabs(dp[0]), 0.1 / 1.1);
        ENSURE(fabs(dp[1] - dp[0]) <= 0.01 * fabs(dp[0]));
    }
}

/* Gravity off, a uniform sheet and a dynamic ball: the total momentum of sheet plus ball is
   conserved through the impact. */
static void two_way_coupling_conserves_momentum(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_shape sh;
    ash_body_desc b = ash_body_desc_default();
    double p0[3], p1[3], v[3], vb[3], pb0, worst = 0;
    int k;
    d.gravity[2] = 0;
    d.adaptive = 0;
    d.rule = ASH_RULE_CONSISTENT;
    d.origin[0] = -0.5; d.origin[1] = -0.5;
    ENSURE_OK(ash_create(&d, &s));
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_SPHERE;
    sh.radius = 0.15;
    b.shapes = &sh; b.shape_count = 1;
    b.dynamic = 1; b.mass = 0.2; b.inertia[0] = b.inertia[1] = b.inertia[2] = 0.4 * 0.2 * 0.15 * 0.15;
    b.position[0] = 0.05; b.position[2] = 0.2; b.velocity[2] = -2.0; b.velocity[0] = 0.3;
    ENSURE_OK(ash_add_body(s, &b, NULL));
    ash_momentum(s, p0);
    pb0 = 0.2 * -2.0;
    for (k = 0; k < 40; k++) {
        double tot;
        ENSURE_OK(ash_step(s));
        ash_momentum(s, p1);
        ash_get_body(s, 0, NULL, NULL, vb, NULL);
        tot = p1[2] + 0.2 * vb[2];
        if (fabs(tot - (p0[2] + pb0)) > worst) worst = fabs(tot - (p0[2] + pb0));
    }
    ash_get_body(s, 0, NULL, NULL, v, NULL);
    test_note("ball vz %.4f -> %.4f m/s, sheet pz %.4f -> %.4f; total pz drift at most %.3g kg m/s (of %.3g)",
              -2.0, v[2], p0[2], p1[2], worst, fabs(pb0));
    ENSURE(v[2] > -2.0 + 0.1);     /* the sheet pushed back */
    ENSURE(worst < 1e-6 * fabs(pb0) + 1e-12);
    ash_destroy(s);
}

/* Coulomb friction on a slope: a sheet lying on a plane tilted below the friction angle stays;
   tilted above it, it slides. */
static void friction_on_a_slope(void)
{
    double angles[2] = {15, 35};
    int t;
    for (t = 0; t < 2; t++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_shape sh;
        ash_body_desc b;
        double a = angles[t] * 3.14159265358979 / 180, c0[3], c1[3], moved;
        int k;
        d.nx = d.ny = 5;
        d.size_x = d.size_y = 0.4;
        d.adaptive = 0;
        d.axis_u[0] = cos(a); d.axis_u[2] = -sin(a); /* the sheet lies on the slope */
        d.origin[0] = -0.2 * cos(a); d.origin[1] = -0.2; d.origin[2] = 0.2 * sin(a) + d.thickness;
        ENSURE_OK(ash_create(&d, &s));
        b = test_plane_body(&sh, a); /* normal (sin a, 0, cos a) */
        b.friction_static = 0.5; b.friction_kinetic = 0.4; /* friction angle atan(0.5) = 26.6 deg */
        ENSURE_OK(ash_add_body(s, &b, NULL));
        ENSURE_OK(ash_sample(s, 0.5, 0.5, c0, NULL));
        for (k = 0; k < 60; k++) ENSURE_OK(ash_step(s));
        ENSURE_OK(ash_sample(s, 0.5, 0.5, c1, NULL));
        moved = sqrt((c1[0] - c0[0]) * (c1[0] - c0[0]) + (c1[2] - c0[2]) * (c1[2] - c0[2]));
        test_note("slope %.0f deg (friction angle 26.6): centre moved %.4f m in 1 s", angles[t], moved);
        if (t == 0) ENSURE(moved < 0.01);
        else ENSURE(moved > 0.5); /* (g sin a - mu_k g cos a) t^2 / 2 = 1.2 m with no sheet drag */
        ash_destroy(s);
    }
}

/* A scene without bodies never enters the collision code. */
static void no_bodies_no_collision_work(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int k;
    ENSURE_OK(ash_create(&d, &s));
    for (k = 0; k < 5; k++) ENSURE_OK(ash_step(s));
    ENSURE(ash_get_stats(s).collision_tests == 0 && ash_get_stats(s).contacts == 0);
    ash_destroy(s);
}


/* A kinematic paddle on a path sweeps into a hanging sheet: the body follows its path exactly,
   pushes the sheet, and no point ends inside it. */
static void paddle_path(void *user, double t, double pos[3], double q[4])
{
    double t0 = *(const double *)user;
    pos[0] = 0.5; pos[1] = 1.3 - 0.5 * (t - t0); pos[2] = -0.6; /* toward the sheet at 0.5 m/s */
    q[0] = 1; q[1] = q[2] = q[3] = 0;
}

static void kinematic_body_pushes_the_sheet(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_shape sh;
    ash_body_desc b = ash_body_desc_default();
    double pos[3], c0[3], c1[3], worst = 0, t0;
    int k, i;
    d.drag = 2;
    ENSURE_OK(ash_create(&d, &s));
    for (i = 0; i < 10; i++) ash_clamp(s, i, 9, NULL, NULL);
    for (k = 0; k < 120; k++) ENSURE_OK(ash_step(s)); /* let it hang: y ~ 1, z in [-1, 0] */
    ENSURE_OK(ash_sample(s, 0.5, 0.3, c0, NULL));
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_BOX;
    sh.half_extents[0] = 0.2; sh.half_extents[1] = 0.05; sh.half_extents[2] = 0.2;
    b.shapes = &sh; b.shape_count = 1;
    b.path = paddle_path;
    t0 = ash_time(s);
    b.path_user = &t0;
    ENSURE_OK(ash_add_body(s, &b, NULL));
    for (k = 0; k < 60; k++) {
        double p;
        ENSURE_OK(ash_step(s));
        p = ash_max_penetration(s);
        if (p > worst) worst = p;
    }
    ENSURE_OK(ash_get_body(s, 0, pos, NULL, NULL, NULL));
    ENSURE_OK(ash_sample(s, 0.5, 0.3, c1, NULL));
    test_note("paddle at y = %.4f (path: %.4f); sheet point moved %.3f m in y; max sphere overlap %.2g m",
              pos[1], 1.3 - 0.5 * (ash_time(s) - t0), c1[1] - c0[1], worst);
    ENSURE_NEAR(pos[1], 1.3 - 0.5 * (ash_time(s) - t0), 1e-12);
    ENSURE(c1[1] - c0[1] < -0.1); /* pushed toward -y by the paddle */
    ENSURE(worst < 0.5 * d.thickness);
    ash_destroy(s);
}

/* Contact-driven refinement: with the crease test off (S = 180), a sheet lying over a pole tip
   refines only near the tip when feature refinement is on, and not at all when it is off. */
static void feature_refinement_near_a_pole(void)
{
    int on;
    for (on = 0; on < 2; on++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        int k, near = 0, far = 0;
        d.split_angle = 180;
        d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = 0.52;
        d.gravity[2] = -1;
        ENSURE_OK(ash_create(&d, &s));
        add_pole(s, 0.03, 0.02, 0.01, 0.5);
        if (on) ENSURE_OK(ash_set_feature_refinement(s, 0.1));
        for (k = 0; k < 20; k++) ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            int q = v.index[k];
            double dx = v.x[q] - 0.03, dy = v.y[q] - 0.02;
            if (v.level[q] == 0) continue;
            if (sqrt(dx * dx + dy * dy) < 0.35) near++;
            else far++;
        }
        test_note("feature refinement %s: %d refined masses within 0.35 m of the pole, %d elsewhere", on ? "on" : "off", near, far);
        if (on) ENSURE(near > 0 && far == 0);
        else ENSURE(near == 0 && far == 0);
        ash_destroy(s);
    }
}

/* Contact queries: a sheet resting on a box gets from it, each step, the impulse that holds its
   weight (M g T along +z, within 2 % once settled), every point is flagged in the view, and a
   body it does not touch reports no contact. */
static void contact_queries_report_the_weight_held(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_view v;
    ash_shape ball;
    ash_body_desc bd = ash_body_desc_default();
    double J[3], J2[3], weight;
    int k, n, n2, touching = 0;
    d.origin[0] = d.origin[1] = -0.3;
    d.origin[2] = 0.0551;
    d.size_x = d.size_y = 0.6;
    d.coarsen = 0;
    d.drag = 1;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE(add_box(s, 0, 0, 0, 0.5, 0.5, 0.05, 0.8, 0.6) == 0);
    memset(&ball, 0, sizeof ball);
    ball.type = ASH_SHAPE_SPHERE;
    ball.radius = 0.1;
    bd.shapes = &ball; bd.shape_count = 1;
    bd.position[0] = 2;
    ENSURE_OK(ash_add_body(s, &bd, NULL));
    for (k = 0; k < 60; k++) ENSURE_OK(ash_step(s));
    ENSURE_OK(ash_get_body_contacts(s, 0, &n, J));
    ENSURE_OK(ash_get_body_contacts(s, 1, &n2, J2));
    ENSURE(ash_get_body_contacts(s, 2, NULL, NULL) == ASH_ERR_RANGE);
    weight = ash_total_mass(s) * 9.81 * d.time_step;
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) touching += v.contact[v.index[k]];
    test_note("resting on the box: %d contacts in the step, impulse (%.3g, %.3g, %.5g) N s against M g T = %.5g; %d of %d points touching; "
              "the far ball: %d contacts", n, J[0], J[1], J[2], weight, touching, v.count, n2);
    ENSURE(n > 0 && n2 == 0 && J2[0] == 0 && J2[1] == 0 && J2[2] == 0);
    ENSURE(fabs(J[2] / weight - 1) < 0.02 && fabs(J[0]) < 0.02 * weight && fabs(J[1]) < 0.02 * weight);
    ENSURE(touching == v.count);
    ash_destroy(s);
}

/* A body the host moves: ash_set_body_pose makes a static box host-driven, it moves at the
   velocity it was given (its pose after a step is the set pose plus velocity times the step),
   and a sheet resting on it with sticking friction is carried along with it. Bad arguments are
   refused naming them, the state unchanged; a body with a path is not the host's. */
static void host_moves_a_body_and_carries_the_sheet(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_view v;
    double p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0}, vel[3] = {0.3, 0, 0}, pos[3], cx0 = 0, cx1 = 0, bad[4];
    uint64_t h;
    int id, k, a, steps = 30;
    d.origin[0] = d.origin[1] = -0.3;
    d.origin[2] = 0.0551; /* on the box's top at z = 0.05, a thickness above it */
    d.size_x = d.size_y = 0.6;
    d.coarsen = 0;
    ENSURE_OK(ash_create(&d, &s));
    id = add_box(s, 0, 0, 0, 0.5, 0.5, 0.05, 1.5, 1.2);
    ENSURE(id == 0);
    for (k = 0; k < 20; k++) ENSURE_OK(ash_step(s)); /* settle */
    h = ash_state_hash(s);
    for (k = 0; k < 4; k++) {
        memcpy(bad, q0, sizeof bad);
        bad[k] = nan("");
        ENSURE(ash_set_body_pose(s, id, p0, bad, vel, NULL) == ASH_ERR_NOT_FINITE);
        ENSURE(strstr(ash_last_error(s), "quat[") != NULL && ash_state_hash(s) == h);
    }
    ENSURE(ash_set_body_pose(s, 1, p0, q0, vel, NULL) == ASH_ERR_RANGE && ash_state_hash(s) == h);
    bad[0] = 2; bad[1] = bad[2] = bad[3] = 0;
    ENSURE(ash_set_body_pose(s, id, p0, bad, vel, NULL) == ASH_ERR_RANGE && ash_state_hash(s) == h);
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) cx0 += v.x[v.index[k]] / v.count;
    ENSURE_OK(ash_set_body_pose(s, id, p0, q0, vel, NULL));
    for (k = 0; k < steps; k++) ENSURE_OK(ash_step(s));
    ENSURE_OK(ash_get_body(s, id, pos, NULL, NULL, NULL));
    for (a = 0; a < 3; a++) ENSURE_NEAR(pos[a], p0[a] + vel[a] * steps * d.time_step, 1e-12);
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) cx1 += v.x[v.index[k]] / v.count;
    test_note("box moved %.4f m in %d steps; the sheet's mean x moved %.4f m", pos[0] - p0[0], steps, cx1 - cx0);
    ENSURE(fabs((cx1 - cx0) - (pos[0] - p0[0])) < 0.1 * (pos[0] - p0[0]));
    ash_destroy(s);
}

/* Removing a body: the ones after it move down one id, and a sheet resting on the removed
   one falls freely. */
static void removing_a_body_drops_the_sheet(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    double pos[3], z0 = 0, z1 = 0;
    ash_view v;
    int k;
    d.origin[0] = d.origin[1] = -0.3;
    d.origin[2] = 0.0551;
    d.size_x = d.size_y = 0.6;
    d.coarsen = 0;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE(add_box(s, 0, 0, 0, 0.5, 0.5, 0.05, 0.5, 0.4) == 0);
    ENSURE(add_box(s, 3, 0, 0, 0.1, 0.1, 0.1, 0.5, 0.4) == 1);
    for (k = 0; k < 10; k++) ENSURE_OK(ash_step(s));
    ENSURE(ash_remove_body(s, 2) == ASH_ERR_RANGE && ash_body_count(s) == 2);
    ENSURE_OK(ash_remove_body(s, 0));
    ENSURE(ash_body_count(s) == 1);
    ENSURE_OK(ash_get_body(s, 0, pos, NULL, NULL, NULL));
    ENSURE(pos[0] == 3);
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) z0 += v.z[v.index[k]] / v.count;
    for (k = 0; k < 12; k++) ENSURE_OK(ash_step(s));
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) z1 += v.z[v.index[k]] / v.count;
    test_note("after the removal the sheet fell %.4f m in 0.2 s (free fall: %.4f m)", z0 - z1, 0.5 * 9.81 * 0.2 * 0.2);
    ENSURE(z0 - z1 > 0.8 * 0.5 * 9.81 * 0.2 * 0.2 && z0 - z1 < 1.05 * 0.5 * 9.81 * 0.2 * 0.2);
    ash_destroy(s);
}

TEST_SUITE(collide)
{
    TEST_SLOW(sheet_rests_on_a_box);
    TEST_SLOW(adaptive_sheet_on_a_box);
    TEST_SLOW(poles_do_not_tunnel);
    TEST(poles_never_add_energy);
    TEST(section5_momentum_independent_of_refinement);
    TEST(two_way_coupling_conserves_momentum);
    TEST(friction_on_a_slope);
    TEST(no_bodies_no_collision_work);
    TEST(kinematic_body_pushes_the_sheet);
    TEST(feature_refinement_near_a_pole);
    TEST(contact_queries_report_the_weight_held);
    TEST(host_moves_a_body_and_carries_the_sheet);
    TEST(removing_a_body_drops_the_sheet);
}
