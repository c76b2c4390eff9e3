/* What an engine or a tool embeds: wind (checked against the falling plate's closed form and
   the flat plate's force written out here), the force hook's normal, area and index, pins on
   bodies the host moves, pins by (u, v), and the budget. Public API only. */
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>
#include <string.h>

static const double rho = 1.2, cd = 1.0;

/* The centre-of-mass velocity of the sheet. */
static void com_velocity(const ash_sheet *s, double v[3])
{
    double p[3], m = ash_total_mass(s);
    int k;
    ash_momentum(s, p);
    for (k = 0; k < 3; k++) v[k] = p[k] / m;
}

/* Largest distance of a point from the plane z = mean z (a sheet that falls flat stays 0). */
static double z_spread(const ash_sheet *s)
{
    ash_view w = ash_get_view(s);
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    int k;
    for (k = 0; k < w.count; k++) {
        double z = (double)w.z[w.index[k]];
        if (z < lo) lo = z;
        if (z > hi) hi = z;
    }
    return hi - lo;
}

/* Seeded random refinements (none of them symmetric). */
static void refine_at_random(ash_sheet *s, unsigned seed, int patches)
{
    int k;
    srand(seed);
    for (k = 0; k < patches; k++) {
        double u = rand() / (double)RAND_MAX * 0.8, v = rand() / (double)RAND_MAX * 0.8;
        ash_refine_region(s, u, v, u + 0.05 + 0.15 * rand() / (double)RAND_MAX, v + 0.05 + 0.15 * rand() / (double)RAND_MAX,
                          1 + rand() % 3);
    }
}

/* A flat plate falling face down in still air: m dv/dt = m g - rho C_d A v^2 / 2, so
   v(t) = v_t tanh(g t / v_t) with v_t = sqrt(2 m g / (rho C_d A)), uniform and randomly
   refined: the wind's share of each mass is a quarter of each cell's force, as its mass is a
   quarter of each cell's area (the consistent rule), so under forward Euler (one rate) the
   refined plate stays flat to round-off. Multirate symplectic Euler gives a coarse mass its
   impulses at the start of its sub-step and a fine one spread over it, so a refined sheet in
   free fall bends a little by itself (5 mm after 1.5 s in vacuum, 0.5 mm with the air's drag
   on this plate): reported, not asserted. */
static void wind_plate_falls_at_its_terminal_velocity(void)
{
    int variant;
    for (variant = 0; variant < 4; variant++) {
        ash_desc d = ash_desc_default();
        ash_sheet *s;
        const double g = 9.81;
        double vt, worst = 0;
        int step;
        d.air_density = rho;
        d.wind_drag = cd;
        d.adaptive = 0;
        d.coarsen = 0;
        if (variant == 1) d.start_level = 2;
        if (variant == 2) { d.integrator = ASH_EXPLICIT_EULER; d.bending = 0; }
        ENSURE_OK(ash_create(&d, &s));
        if (variant >= 2) refine_at_random(s, 7u, 6);
        vt = sqrt(2 * d.mass * g / (rho * cd * d.size_x * d.size_y));
        for (step = 1; step <= 90; step++) {
            double v[3], want;
            ENSURE_OK(ash_step(s));
            com_velocity(s, v);
            want = -vt * tanh(g * ash_time(s) / vt);
            if (fabs(v[2] - want) > worst) worst = fabs(v[2] - want);
        }
        test_note("variant %d (%s, %d points): |v - v_t tanh(g t / v_t)| <= %.3g m/s over 1.5 s (v_t = %.4f m/s); "
                  "flatness %.2g m", variant, variant == 0 ? "level 0" : variant == 1 ? "uniform level 2" :
                  variant == 2 ? "random refinement, forward Euler" : "random refinement, multirate",
                  ash_get_view(s).count, worst, vt, z_spread(s));
        ENSURE_MSG(worst < 2e-3 * vt, "variant %d: the falling plate's velocity is off the closed form by %g m/s", variant, worst);
        if (variant < 3) ENSURE_MSG(z_spread(s) < 1e-9, "variant %d: the plate bent by %g m", variant, z_spread(s));
        ash_destroy(s);
    }
}

/* The flat plate's force written out: n unit normal, u the wind relative to the plate. */
static void plate_force(double area, const double n[3], const double u[3], double cl, double f[3])
{
    double um = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    int k;
    for (k = 0; k < 3; k++) f[k] = 0.5 * rho * area * (cd * um * un * n[k] + cl * un * (um * n[k] - un * u[k] / um));
}

/* A heavy plate (its velocity barely changes in a step) tilted by 30 degrees in an oblique
   wind, no gravity: the momentum it gains in one step is T times the force of the closed form,
   at every refinement under the consistent rule and on uniform grids under the paper's (whose
   one-sided border springs make momentum no measure of the force on a refined sheet). */
static void wind_force_on_a_tilted_plate_is_the_same_at_every_refinement(void)
{
    const double a = 30.0 * 3.14159265358979323846 / 180.0;
    double ref[3] = {0, 0, 0};
    int variant;
    for (variant = 0; variant < 5; variant++) {
        ash_desc d = variant < 3 ? ash_desc_default() : ash_desc_paper();
        ash_sheet *s;
        double p[3], f[3], want[3], n[3], u[3], err = 0;
        int k;
        d.gravity[0] = d.gravity[1] = d.gravity[2] = 0;
        d.mass = 10000;
        d.stiffness = 1e6; /* heavy and stiff, so the explicit sub-steps are few */
        d.axis_u[0] = cos(a); d.axis_u[1] = 0; d.axis_u[2] = sin(a);
        d.wind[0] = 9; d.wind[1] = 2; d.wind[2] = -1;
        d.air_density = rho;
        d.wind_drag = cd;
        d.wind_lift = 0.7;
        d.time_step = 1e-3;
        d.adaptive = 0;
        d.coarsen = 0;
        if (variant == 1) d.start_level = 2;
        if (variant == 4) d.start_level = 1;
        ENSURE_OK(ash_create(&d, &s));
        if (variant == 2) refine_at_random(s, 11u, 5);
        ENSURE_OK(ash_step(s));
        ash_momentum(s, p);
        n[0] = -sin(a); n[1] = 0; n[2] = cos(a); /* axis_u x axis_v */
        for (k = 0; k < 3; k++) u[k] = d.wind[k];
        plate_force(d.size_x * d.size_y, n, u, d.wind_lift, want);
        for (k = 0; k < 3; k++) {
            f[k] = p[k] / d.time_step;
            if (fabs(f[k] - want[k]) > err) err = fabs(f[k] - want[k]);
        }
        if (variant == 0) memcpy(ref, f, sizeof f);
        test_note("%s %s: force (%.6f, %.6f, %.6f) N, closed form (%.6f, %.6f, %.6f); |diff| %.2g N",
                  variant < 3 ? "consistent" : "paper", variant == 0 || variant == 3 ? "level 0" : variant == 1 ? "level 2" : variant == 4 ? "level 1" : "refined",
                  f[0], f[1], f[2], want[0], want[1], want[2], err);
        ENSURE_MSG(err < 1e-4 * sqrt(want[0] * want[0] + want[1] * want[1] + want[2] * want[2]),
                   "variant %d: the plate's force is off the closed form by %g N", variant, err);
        for (k = 0; k < 3; k++) ENSURE_NEAR(f[k], ref[k], 1e-4 * fabs(ref[k]) + 1e-9);
        ash_destroy(s);
    }
}

typedef struct gust { double mean, amplitude, period; int bad; } gust;

static void gust_wind(void *user, double t, const double pos[3], double w[3])
{
    const gust *g = (const gust *)user;
    /* a gust front moving downwind at the mean speed */
    w[0] = g->mean * (1 + g->amplitude * sin(2 * 3.14159265358979323846 * (t - pos[0] / g->mean) / g->period));
    w[1] = 0;
    w[2] = g->bad && t > 0.2 ? sqrt(-1.0 - t) : 0;
}

/* A flag on a pole in gusty wind: the pole is a capsule body, the flag's edge u = 0 pinned to
   it (ash_pin_to_body, found by ash_find_point); after 3 s of 8 m/s wind with +-30 % gusts the
   flag streams downwind, its energy finite, and a wind field returning NaN is named. */
static void flag_streams_downwind_in_gusts(void)
{
    ash_desc d = ash_desc_default();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape pole;
    ash_sheet *s;
    gust g = {8.0, 0.3, 0.7, 0};
    double xsum = 0, ysum = 0, ke, pe, ee;
    int j, k, step, id;
    ash_view w;
    d.nx = 13; d.ny = 9; d.size_x = 0.9; d.size_y = 0.6;
    d.origin[0] = 0; d.origin[1] = 0; d.origin[2] = 1.0;
    d.axis_u[0] = 0; d.axis_u[1] = 1; d.axis_u[2] = 0;
    d.axis_v[0] = 0; d.axis_v[1] = 0; d.axis_v[2] = 1; /* across the wind, in the y-z plane */
    d.wind_fn = gust_wind; d.wind_user = &g;
    d.wind[0] = g.mean; /* the stability bound's wind */
    d.wind_drag = 1.0; d.wind_lift = 0.5;
    d.drag = 0.5;
    d.max_level = 1; /* a streaming flag flaps and refines everywhere: keep the test short */
    ENSURE_OK(ash_create(&d, &s));
    memset(&pole, 0, sizeof pole);
    pole.type = ASH_SHAPE_CAPSULE; pole.radius = 0.02; pole.half_height = 0.6;
    bd.shapes = &pole; bd.shape_count = 1;
    bd.position[1] = -0.03; bd.position[2] = 1.2;
    ENSURE_OK(ash_add_body(s, &bd, &id));
    for (j = 0; j < d.ny; j++) {
        ENSURE_OK(ash_find_point(s, 0.0, j / (double)(d.ny - 1), &k));
        ENSURE_OK(ash_pin_to_body(s, k, id, NULL));
    }
    for (step = 0; step < 180; step++) ENSURE_OK(ash_step(s));
    w = ash_get_view(s);
    for (k = 0; k < w.count; k++) {
        xsum += (double)w.x[w.index[k]] * (double)w.area[w.index[k]];
        ysum += fabs((double)w.y[w.index[k]]) * (double)w.area[w.index[k]];
    }
    xsum /= d.size_x * d.size_y;
    ysum /= d.size_x * d.size_y;
    ash_energy(s, &ke, &pe, &ee);
    test_note("after 3 s of gusty wind: %d points, area-weighted mean x %.3f m (streaming flat: 0.45 m; at the start 0), "
              "mean |y| %.3f m (at the start 0.45 m), kinetic %.3g J", w.count, xsum, ysum, ke);
    /* it turned about the pole to stream downwind */
    ENSURE_MSG(xsum > 0.3 && ysum < 0.15, "the flag does not stream downwind: mean x %g m, mean |y| %g m", xsum, ysum);
    ENSURE(ke == ke && ke < 10);
    {
        uint64_t h = ash_state_hash(s);
        g.bad = 1;
        ENSURE(ash_step(s) == ASH_ERR_NOT_FINITE);
        ENSURE_MSG(strstr(ash_last_error(s), "desc.wind_fn") != NULL, "message: %s", ash_last_error(s));
        ENSURE(ash_state_hash(s) == h);
    }
    ash_destroy(s);
}

typedef struct hook_log { int calls, bad_normal, bad_index, bad_area; double area, n[3]; const ash_sheet *s; double pressure; } hook_log;

static void pressure_hook(void *user, const ash_force_point *p, double f[3])
{
    hook_log *h = (hook_log *)user;
    ash_view w = ash_get_view(h->s);
    double u, v, dot = p->normal[0] * h->n[0] + p->normal[1] * h->n[1] + p->normal[2] * h->n[2];
    int k;
    h->calls++;
    if (!(fabs(dot - 1) < 1e-12)) h->bad_normal++;
    ash_view_uv(&w, p->index, &u, &v);
    if (p->index < 0 || p->index >= w.count || u != p->u || v != p->v || (double)w.level[w.index[p->index]] != p->level) h->bad_index++;
    if ((double)w.area[w.index[p->index]] != p->area || (double)w.mass[w.index[p->index]] != p->mass) h->bad_area++;
    h->area += p->area;
    for (k = 0; k < 3; k++) f[k] = h->pressure * p->area * p->normal[k];
}

/* The force hook gets the point's normal, area, index and level, the same as the view's: a
   pressure hook (pressure x area x normal) on a tilted, randomly refined sheet pushes it with
   pressure x sheet area along the normal. */
static void force_hook_sees_normal_area_and_index(void)
{
    const double a = 0.4;
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    hook_log h;
    double p[3], want;
    memset(&h, 0, sizeof h);
    d.gravity[0] = d.gravity[1] = d.gravity[2] = 0;
    d.axis_v[0] = 0; d.axis_v[1] = cos(a); d.axis_v[2] = sin(a);
    d.adaptive = 0;
    d.coarsen = 0;
    d.integrator = ASH_EXPLICIT_EULER; /* every mass at every sub-step: one call per point per sub-step */
    d.bending = 0;
    d.drag = 0;
    d.force = pressure_hook;
    d.force_user = &h;
    h.pressure = 2.0;
    h.n[0] = 0; h.n[1] = -sin(a); h.n[2] = cos(a);
    ENSURE_OK(ash_create(&d, &s));
    refine_at_random(s, 5u, 4);
    h.s = s;
    ENSURE_OK(ash_step(s));
    ash_momentum(s, p);
    want = h.pressure * d.size_x * d.size_y * d.time_step;
    test_note("%d hook calls, %d with a wrong normal, %d a wrong index, %d a wrong area or mass; area per sub-step %.12f m^2",
              h.calls, h.bad_normal, h.bad_index, h.bad_area, h.area / (h.calls / ash_get_view(s).count));
    ENSURE(h.calls > 0 && h.bad_normal == 0 && h.bad_index == 0 && h.bad_area == 0);
    ENSURE_NEAR(p[1], want * h.n[1], 1e-9);
    ENSURE_NEAR(p[2], want * h.n[2], 1e-9);
    ENSURE_NEAR(p[0], 0, 1e-12);
    ash_destroy(s);
}


static void host_pose(double t, double pos[3], double q[4], double vel[3], double w[3])
{
    const double om = 1.0, r = 0.2, spin = 1.0;
    pos[0] = r * cos(om * t); pos[1] = r * sin(om * t); pos[2] = 0.5 + 0.1 * t;
    vel[0] = -r * om * sin(om * t); vel[1] = r * om * cos(om * t); vel[2] = 0.1;
    q[0] = cos(0.5 * spin * t); q[1] = 0; q[2] = 0; q[3] = sin(0.5 * spin * t);
    w[0] = 0; w[1] = 0; w[2] = spin;
}

/* Applies quaternion q (w, x, y, z) to v. */
static void rotate(const double q[4], const double v[3], double o[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                   2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    int k;
    for (k = 0; k < 3; k++) o[k] = R[3 * k] * v[0] + R[3 * k + 1] * v[1] + R[3 * k + 2] * v[2];
}

/* How far corner c (u = c, v = 1) is from body id's current pose carried to offset. */
static double corner_error(const ash_sheet *s, int id, int c, const double off[3])
{
    ash_view v = ash_get_view(s);
    double bp[3], bq[4], want[3];
    int kk, m;
    if (ash_get_body(s, id, bp, bq, NULL, NULL) != ASH_OK || ash_find_point(s, c ? 1.0 : 0.0, 1.0, &kk) != ASH_OK) return HUGE_VAL;
    rotate(bq, off, want);
    for (m = 0; m < 3; m++) want[m] += bp[m];
    return fabs((double)v.x[v.index[kk]] - want[0]) + fabs((double)v.y[v.index[kk]] - want[1]) + fabs((double)v.z[v.index[kk]] - want[2]);
}

static double pin_error(const ash_sheet *s, int id, double off[2][3])
{
    return fmax(corner_error(s, id, 0, off[0]), corner_error(s, id, 1, off[1]));
}

/* A cape on a character the host moves: two corners pinned to a host-driven body (turning and
   moving on a circle) sit at the body's pose times their offsets after every step, under every
   integrator; unpinning one lets it go; removing the body releases the other, and a pin on a
   later body follows its id down. */
static void pins_on_a_host_body_follow_it(void)
{
    int integ;
    for (integ = 0; integ < ASH_INTEGRATOR_COUNT; integ++) {
        ash_desc d = ash_desc_default();
        ash_body_desc bd = ash_body_desc_default();
        ash_shape sh;
        ash_sheet *s;
        double off[2][3], worst = 0, pos[3], q[4], vel[3], w[3];
        int k[2], id, id2, step, c;
        d.integrator = (ash_integrator)integ;
        if (integ == ASH_EXPLICIT_EULER) { d.bending = 0; d.rule = ASH_RULE_PAPER; }
        d.origin[0] = -0.5; d.origin[1] = -0.5;
        ENSURE_OK(ash_create(&d, &s));
        memset(&sh, 0, sizeof sh);
        sh.type = ASH_SHAPE_SPHERE; sh.radius = 0.05;
        bd.shapes = &sh; bd.shape_count = 1;
        bd.position[2] = 3.0; /* a far body first, so the character is id 1 */
        ENSURE_OK(ash_add_body(s, &bd, &id2));
        bd.position[2] = 0.5;
        ENSURE_OK(ash_add_body(s, &bd, &id));
        host_pose(0, pos, q, vel, w);
        ENSURE_OK(ash_set_body_pose(s, id, pos, q, vel, w));
        ENSURE_OK(ash_find_point(s, 0.0, 1.0, &k[0]));
        ENSURE_OK(ash_find_point(s, 1.0, 1.0, &k[1]));
        { /* corner 0 at its offset from the body (the body turns from identity), corner 1 where it is */
            ash_view v = ash_get_view(s);
            for (c = 0; c < 2; c++) {
                off[c][0] = (double)v.x[v.index[k[c]]] - pos[0];
                off[c][1] = (double)v.y[v.index[k[c]]] - pos[1];
                off[c][2] = (double)v.z[v.index[k[c]]] - pos[2];
            }
        }
        ENSURE_OK(ash_pin_to_body(s, k[0], id, off[0]));
        ENSURE_OK(ash_pin_to_body(s, k[1], id, NULL));
        for (step = 1; step <= 30; step++) {
            ENSURE_OK(ash_step(s));
            worst = fmax(worst, pin_error(s, id, off));
            host_pose(ash_time(s), pos, q, vel, w);
            ENSURE_OK(ash_set_body_pose(s, id, pos, q, vel, w));
        }
        test_note("integrator %d: pinned corners off the body's pose by at most %.3g m over 30 steps", integ, worst);
        ENSURE_MSG(worst < 1e-12, "integrator %d: a pin is %g m off its body", integ, worst);
        /* unpin corner 0: it falls away from the body; remove body 0: the pin on the
           character (now id 0) still holds */
        ENSURE_OK(ash_find_point(s, 0.0, 1.0, &k[0]));
        ENSURE_OK(ash_unpin(s, k[0]));
        ENSURE_OK(ash_remove_body(s, id2));
        id = 0;
        for (step = 0; step < 10; step++) {
            ENSURE_OK(ash_step(s));
            host_pose(ash_time(s), pos, q, vel, w);
            ENSURE_OK(ash_set_body_pose(s, id, pos, q, vel, w));
        }
        {
            ENSURE_OK(ash_step(s));
            ENSURE_MSG(corner_error(s, id, 1, off[1]) < 1e-12, "the pin on the renumbered body lost it by %g m", corner_error(s, id, 1, off[1]));
            ENSURE_MSG(corner_error(s, id, 0, off[0]) > 1e-3, "the unpinned corner stayed on the body");
        }
        /* removing the body releases the remaining pin */
        ENSURE_OK(ash_remove_body(s, id));
        ENSURE_OK(ash_find_point(s, 1.0, 1.0, &k[1]));
        ENSURE(ash_unpin(s, k[1]) == ASH_ERR_RANGE);
        ENSURE(ash_pin_to_body(s, k[1], 0, NULL) == ASH_ERR_RANGE);
        ENSURE_MSG(strstr(ash_last_error(s), "ash_pin_to_body") != NULL, "message: %s", ash_last_error(s));
        ash_destroy(s);
    }
}

/* A 10 x 10 cloth dropped on a ball, n steps; returns the most active points seen, and in
   *rest the height of the sheet's centre at the end (the ball's top is at 0.25 m). */
static int drape(ash_desc d, int steps, ash_stats *st, int *bound_steps, double *rest)
{
    ash_body_desc bd = ash_body_desc_default();
    ash_shape ball;
    ash_sheet *s;
    int k, most = 0;
    d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = 0.3;
    if (ash_create(&d, &s) != ASH_OK) return -1;
    memset(&ball, 0, sizeof ball);
    ball.type = ASH_SHAPE_SPHERE; ball.radius = 0.25;
    bd.shapes = &ball; bd.shape_count = 1;
    if (ash_add_body(s, &bd, NULL) != ASH_OK) { ash_destroy(s); return -1; }
    *bound_steps = 0;
    for (k = 0; k < steps; k++) {
        ash_stats now;
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return -1; }
        now = ash_get_stats(s);
        if (now.active_points > most) most = now.active_points;
        *bound_steps += now.budget_bound;
    }
    *st = ash_get_stats(s);
    {
        double c[3];
        ash_sample(s, 0.5, 0.5, c, NULL);
        *rest = ash_max_penetration(s) > d.thickness ? -1.0 : c[2];
    }
    ash_destroy(s);
    return most;
}

static double tick_clock(void *user)
{
    double *t = (double *)user;
    return *t += 1.0; /* one second per reading: any budget below a second binds at once */
}

/* The budget: with desc.max_points the drape never has more active points than the cap (it
   has 14x more without) and still rests on the ball, the stats count what waited, under the
   three integrators; a time budget on a clock that runs fast defers every refinement; a cap
   below the level-0 sheet is refused by name. */
static void budget_caps_points_and_time(void)
{
    ash_desc d = ash_desc_default();
    ash_stats st;
    char msg[256];
    int free_most, capped_most, bound, bound_free, integ;
    double fake = 0, rest;
    free_most = drape(d, 25, &st, &bound_free, &rest);
    ENSURE(free_most > 0 && st.deferred_sum == 0 && bound_free == 0 && rest > 0.25);
    ENSURE_MSG(free_most > 300, "the uncapped drape refines too little to test the cap (%d points)", free_most);
    for (integ = 0; integ < ASH_INTEGRATOR_COUNT; integ++) {
        d = ash_desc_default();
        d.integrator = (ash_integrator)integ;
        if (integ == ASH_EXPLICIT_EULER) d.drag = 1;
        if (integ == ASH_IMPLICIT_EULER) d.substeps = 4;
        d.max_points = 250;
        capped_most = drape(d, 25, &st, &bound, &rest);
        test_note("drape on a ball, 25 steps, integrator %d: %d points at most uncapped (symplectic); with max_points 250: "
                  "%d at most, %lld candidates deferred, the budget bound in %d steps, the centre at %.4f m (ball top 0.25 m)",
                  integ, free_most, capped_most, (long long)st.deferred_sum, bound, rest);
        ENSURE_MSG(capped_most > 0 && capped_most <= 250, "integrator %d: the cap let %d points in", integ, capped_most);
        ENSURE(st.deferred_sum > 0 && bound > 0);
        ENSURE_MSG(rest > 0.25, "integrator %d: with the cap the sheet went into or through the ball (centre at %g m)", integ, rest);
    }
    d = ash_desc_default();
    d.step_budget = 0.5;
    d.clock = tick_clock;
    d.clock_user = &fake;
    capped_most = drape(d, 10, &st, &bound, &rest);
    test_note("step_budget 0.5 s on a clock of 1 s per reading: %d points at most, %lld deferred", capped_most, (long long)st.deferred_sum);
    ENSURE(capped_most == 100 && st.deferred_sum > 0 && bound > 0);
    d = ash_desc_default();
    d.max_points = 99;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_ERR_RANGE);
    ENSURE_MSG(strstr(msg, "desc.max_points") != NULL, "message: %s", msg);
}

/* ash_find_point against a brute-force search over the view (distances in metres on a
   1.6 m x 0.5 m sheet, seeded random (u, v) on a randomly refined sheet), and its errors. */
static void find_point_is_the_nearest_in_metres(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_view w;
    int trial, k;
    d.size_x = 1.6; d.size_y = 0.5;
    ENSURE_OK(ash_create(&d, &s));
    refine_at_random(s, 3u, 5);
    w = ash_get_view(s);
    srand(99);
    for (trial = 0; trial < 500; trial++) {
        double u = rand() / (double)RAND_MAX, v = rand() / (double)RAND_MAX, best = HUGE_VAL;
        int want = -1, got;
        for (k = 0; k < w.count; k++) {
            double pu, pv, d2;
            ash_view_uv(&w, k, &pu, &pv);
            d2 = (pu - u) * (pu - u) * 1.6 * 1.6 + (pv - v) * (pv - v) * 0.25;
            if (d2 < best) { best = d2; want = k; }
        }
        ENSURE_OK(ash_find_point(s, u, v, &got));
        ENSURE_MSG(got == want, "(%g, %g): got point %d, the nearest is %d", u, v, got, want);
    }
    ENSURE(ash_find_point(s, 1.5, 0.5, &k) == ASH_ERR_RANGE && k == -1);
    ENSURE_MSG(strstr(ash_last_error(s), "ash_find_point") != NULL, "message: %s", ash_last_error(s));
    ENSURE(ash_find_point(s, nan(""), 0.5, &k) == ASH_ERR_RANGE);
    ENSURE(ash_find_point(s, 0.5, 0.5, NULL) == ASH_ERR_NULL);
    ash_destroy(s);
}

TEST_SUITE(embed)
{
    TEST(wind_plate_falls_at_its_terminal_velocity);
    TEST(wind_force_on_a_tilted_plate_is_the_same_at_every_refinement);
    TEST(flag_streams_downwind_in_gusts);
    TEST(force_hook_sees_normal_area_and_index);
    TEST(pins_on_a_host_body_follow_it);
    TEST_SLOW(budget_caps_points_and_time); /* 5 s, 18 s under ASan: the sanitizers' quick run skips it */
    TEST(find_point_is_the_nearest_in_metres);
}
