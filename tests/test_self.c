/* Self-collision (desc.self_collision): the sheet never passes through itself. Every frame of
   seeded random crumpling sheets (both rules, adaptive and uniform, every explicit integrator
   and implicit Euler) is checked by tests/crossings.h (orientation determinants on the mesh
   ash_get_mesh returns, not the library's own tests); the same scenes without self-collision
   are the control that shows the scenes do cross. Then the invariant (linear momentum of a
   free crumpling sheet), the thickness two layers rest at, and the friction between layers
   against Coulomb's law. */
#include "adaptive_sheet.h"
#include "test.h"
#include "tests/crossings.h"
#include <stdlib.h>
#include <string.h>

typedef struct self_run {
    int frames, crossed_frames, worst, steps_done;
    long zones, freezes, impacts, contacts;
} self_run;

/* A 1 m sheet 0.3 m above the ground, thrown together: a seeded smooth random velocity field of
   amplitude amp (m/s) plus a pull of 2 /s toward its middle, so it folds over itself as it
   lands. max_level 2 when adaptive (else level 0). Every frame counted. Returns 0 or -1. */
static int self_crumple(unsigned seed, ash_rule rule, int adaptive, ash_integrator integ, int self, int n, int steps,
                        double amp, int gravity, self_run *out)
{
    ash_desc d = rule == ASH_RULE_CONSISTENT ? ash_desc_default() : ash_desc_paper();
    ash_sheet *s;
    ash_shape sh;
    ash_body_desc b;
    double A[3][3][4];
    int k, c, q, step;
    ash_view v;
    memset(out, 0, sizeof *out);
    srand(seed);
    d.nx = d.ny = n;
    d.origin[0] = d.origin[1] = -0.5;
    d.origin[2] = 0.3;
    d.self_collision = self;
    d.integrator = integ;
    d.max_level = adaptive ? 2 : 0;
    d.adaptive = adaptive;
    d.initial_room = d.max_level;
    if (rule == ASH_RULE_PAPER || integ == ASH_EXPLICIT_EULER) d.drag = 0.5;
    if (!gravity) d.gravity[2] = 0;
    if (integ == ASH_EXPLICIT_EULER && rule == ASH_RULE_PAPER) /* the margin its level borders need */
        d.substeps = (int)ceil(1.5 * d.time_step / ash_stable_substep(&d));
    if (ash_create(&d, &s) != ASH_OK) {
        char why[256];
        ash_desc_check(&d, why, sizeof why);
        test_note("ash_create: %s", why);
        return -1;
    }
    if (gravity) {
        b = test_plane_body(&sh, 0);
        if (ash_add_body(s, &b, NULL) != ASH_OK) { ash_destroy(s); return -1; }
    }
    for (c = 0; c < 3; c++)
        for (q = 0; q < 3; q++) {
            A[c][q][0] = 2.0 * rand() / RAND_MAX - 1;
            A[c][q][1] = 2.0 * rand() / RAND_MAX - 1;
            A[c][q][2] = 6.283 * rand() / RAND_MAX;
            A[c][q][3] = 3.0 * rand() / RAND_MAX;
        }
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        size_t i = (size_t)v.index[k];
        double vel[3] = {0, 0, 0}, x = v.x[i], y = v.y[i];
        for (c = 0; c < 3; c++)
            for (q = 0; q < 3; q++) vel[c] += amp * A[c][q][3] / 3 * sin(3.0 * (A[c][q][0] * x + A[c][q][1] * y) + A[c][q][2]);
        vel[0] -= 2 * x;
        vel[1] -= 2 * y;
        if (ash_set_point(s, k, NULL, vel) != ASH_OK) { ash_destroy(s); return -1; }
    }
    for (step = 1; step <= steps; step++) {
        ash_mesh m;
        cx_self_result r;
        ash_stats st;
        if (ash_step(s) != ASH_OK) { test_note("step %d: %s", step, ash_last_error(s)); break; }
        st = ash_get_stats(s);
        out->zones += st.self_zones; out->freezes += st.self_freezes;
        out->impacts += st.self_impacts; out->contacts += st.self_contacts;
        if (ash_get_mesh(s, &m) != ASH_OK) break;
        if (cx_count_self(m.positions, m.vertex_count, m.indices, m.triangle_count, &r, NULL, 0) != CX_OK) r.crossing_edges = 1;
        ash_mesh_free(s, &m);
        out->frames++;
        if (r.crossing_edges > 0) out->crossed_frames++;
        if (r.crossing_edges > out->worst) out->worst = (int)r.crossing_edges;
        out->steps_done = step;
    }
    ash_destroy(s);
    return out->steps_done == steps ? 0 : -1;
}

static const char *self_names[] = {"paper", "consistent"};

/* Seeded crumples, both rules, adaptive and uniform, symplectic Euler; and the controls. */
static void crumpling_sheets_never_cross_themselves(void)
{
    int seed, rule, adaptive, control_crossed = 0, runs = 0;
    long zones = 0, impacts = 0, contacts = 0;
    for (seed = 1; seed <= 3; seed++)
        for (rule = 0; rule < 2; rule++)
            for (adaptive = 0; adaptive < 2; adaptive++) {
                self_run on, off;
                int n = adaptive ? 12 : 24;
                ENSURE_MSG(self_crumple(7u * (unsigned)seed, (ash_rule)rule, adaptive, ASH_SYMPLECTIC_EULER, 0, n, 50, 5.0, 1, &off) == 0,
                           "seed %d %s %s: the control run failed", seed, self_names[rule], adaptive ? "adaptive" : "uniform");
                ENSURE_MSG(self_crumple(7u * (unsigned)seed, (ash_rule)rule, adaptive, ASH_SYMPLECTIC_EULER, 1, n, 50, 5.0, 1, &on) == 0,
                           "seed %d %s %s: a step failed", seed, self_names[rule], adaptive ? "adaptive" : "uniform");
                control_crossed += off.crossed_frames > 0;
                ENSURE_MSG(on.crossed_frames == 0, "seed %d, %s rule, %s: the sheet crossed itself in %d of %d frames (up to %d edges; "
                           "without self-collision %d frames)", seed, self_names[rule], adaptive ? "adaptive" : "uniform",
                           on.crossed_frames, on.frames, on.worst, off.crossed_frames);
                ENSURE_MSG(on.freezes == 0, "seed %d %s %s: %ld intervals fell back to the start", seed, self_names[rule],
                           adaptive ? "adaptive" : "uniform", on.freezes);
                zones += on.zones; impacts += on.impacts; contacts += on.contacts;
                runs++;
            }
    test_note("%d runs of 50 frames, 0 frames with a crossing; without self-collision %d of the %d runs cross themselves; "
              "%ld proximity responses, %ld continuous impacts, %ld impact zones", runs, control_crossed, runs, contacts, impacts, zones);
    ENSURE_MSG(control_crossed >= runs / 3, "only %d of %d control runs crossed themselves: the scenes are too easy to test anything",
               control_crossed, runs);
}

/* The other integrators: forward Euler (one rate; the paper's rule here, the consistent rule
   in the slow test below: its finest rate for all makes it 30x dearer) and implicit Euler (one
   pass per step). */
static void self_crumple_holds(ash_integrator integ, ash_rule rule, unsigned seed, int *control)
{
    self_run on, off;
    ENSURE_MSG(self_crumple(seed, rule, 1, integ, 0, 12, 25, 5.0, 1, &off) == 0, "integrator %d %s: the control failed",
               (int)integ, self_names[rule]);
    ENSURE_MSG(self_crumple(seed, rule, 1, integ, 1, 12, 25, 5.0, 1, &on) == 0, "integrator %d %s: a step failed",
               (int)integ, self_names[rule]);
    *control += off.crossed_frames > 0;
    ENSURE_MSG(on.crossed_frames == 0, "integrator %d, %s rule: crossed itself in %d of %d frames (control: %d)", (int)integ,
               self_names[rule], on.crossed_frames, on.frames, off.crossed_frames);
    test_note("integrator %d, %s rule: 0 of %d frames crossed (without self-collision %d); %ld impacts, %ld zones", (int)integ,
              self_names[rule], on.frames, off.crossed_frames, on.impacts, on.zones);
}

static void crumples_hold_under_every_integrator(void)
{
    int control = 0;
    self_crumple_holds(ASH_EXPLICIT_EULER, ASH_RULE_PAPER, 9u, &control);
    self_crumple_holds(ASH_IMPLICIT_EULER, ASH_RULE_PAPER, 21u, &control);
    self_crumple_holds(ASH_IMPLICIT_EULER, ASH_RULE_CONSISTENT, 21u, &control);
    ENSURE_MSG(control == 3, "only %d of 3 control runs crossed themselves", control);
}

static void crumple_holds_under_forward_euler_consistent(void)
{
    int control = 0;
    self_crumple_holds(ASH_EXPLICIT_EULER, ASH_RULE_CONSISTENT, 9u, &control);
    ENSURE_MSG(control == 1, "the control run did not cross itself");
}

/* In zero gravity with no bodies, a sheet thrown together keeps its linear momentum through
   every contact between its layers (every response is an impulse between two sides): the
   consistent rule refined, the paper's rule on a uniform grid (its refined borders' one-sided
   forces change momentum by themselves, THE MODEL). */
static void self_contacts_keep_linear_momentum(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = rule ? ash_desc_default() : ash_desc_paper();
        ash_sheet *s;
        double p0[3], p1[3], scale;
        int k, c, step;
        long responses = 0;
        ash_view v;
        srand(5);
        d.nx = d.ny = 12;
        d.gravity[2] = 0;
        d.self_collision = 1;
        d.max_level = rule ? 1 : 0;
        d.adaptive = rule;
        d.initial_room = d.max_level;
        ENSURE_OK(ash_create(&d, &s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            size_t i = (size_t)v.index[k];
            double vel[3];
            /* the two halves close like a book, unevenly */
            vel[0] = -4.0 * (v.x[i] - 0.5) + 0.3;
            vel[1] = 0.5 * (rand() / (double)RAND_MAX - 0.5);
            vel[2] = 6.0 * fabs(v.x[i] - 0.5) * (1 + 0.3 * sin(7.0 * v.y[i]));
            ENSURE_OK(ash_set_point(s, k, NULL, vel));
        }
        ash_momentum(s, p0);
        scale = ash_total_mass(s) * 3.0;
        for (step = 0; step < 25; step++) {
            ash_stats st;
            ENSURE_OK(ash_step(s));
            st = ash_get_stats(s);
            responses += st.self_contacts + st.self_impacts + st.self_zones;
            ENSURE(st.self_freezes == 0);
        }
        ash_momentum(s, p1);
        for (c = 0; c < 3; c++)
            ENSURE_MSG(fabs(p1[c] - p0[c]) <= 1e-12 * scale, "%s rule: momentum %c changed by %.3g N s over %ld self responses",
                       self_names[rule], "xyz"[c], p1[c] - p0[c], responses);
        test_note("%s rule: %ld self responses in 25 steps, momentum change (%.2g, %.2g, %.2g) N s", self_names[rule], responses,
                  p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]);
        ENSURE_MSG(responses > 50, "%s rule: only %ld self responses: the sheet never met itself", self_names[rule], responses);
        ash_destroy(s);
    }
}

/* A strip lying on the ground folded back over itself: a thickness apart. The top layer (the
   far half of the strip) starts 4 thicknesses above the bottom one and falls on it. After
   settling its points are one thickness (the collision distance) above the layer under them;
   without self-collision it falls through to the ground. */
/* The strip, its top layer starting `lift` above the thickness over the bottom one, runs
   `steps` steps under gravity tilted by `tilt` degrees toward +y (along the fold line). gap: the
   top layer's height above the bottom one at the end; dy: how far the top layer moved along
   the fold relative to the bottom one. */
static ash_result self_folded_strip(int self, double friction, double lift, double tilt, int steps, double *gap_out, double *dy_out)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_shape sh;
    ash_body_desc b;
    ash_view v;
    double th, top = 0, bot = 0, dyt = 0, dyb = 0, a = tilt * 3.14159265358979 / 180, r;
    int k, step, ntop = 0, nbot = 0;
    d.nx = 25; d.ny = 5;
    d.size_x = 1.2; d.size_y = 0.2;
    d.self_collision = self;
    d.self_friction = friction;
    d.max_level = 0; d.adaptive = 0; d.initial_room = 0;
    d.gravity[1] = 9.81 * sin(a); d.gravity[2] = -9.81 * cos(a);
    th = d.thickness;
    r = 0.5 * (th + lift); /* the fold's radius */
    if (ash_create(&d, &s) != ASH_OK) return ASH_ERR_STATE;
    b = test_plane_body(&sh, 0);
    b.friction_static = b.friction_kinetic = 2.0; /* the bottom layer stays put */
    if (ash_add_body(s, &b, NULL) != ASH_OK) { ash_destroy(s); return ASH_ERR_STATE; }
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        size_t i = (size_t)v.index[k];
        double u = v.x[i], pos[3];
        /* fold at x = 0.6 round a half circle of radius r: the bottom layer at th, the top at th + 2 r */
        if (u <= 0.6) { pos[0] = u; pos[2] = th; }
        else if (u < 0.6 + r * 3.14159265) {
            double an = (u - 0.6) / r;
            pos[0] = 0.6 + r * sin(an); pos[2] = th + r - r * cos(an);
        } else { pos[0] = 0.6 - (u - 0.6 - r * 3.14159265); pos[2] = th + 2 * r; }
        pos[1] = v.y[i];
        if (ash_set_point(s, k, pos, NULL) != ASH_OK) { ash_destroy(s); return ASH_ERR_STATE; }
    }
    for (step = 0; step < steps; step++) {
        ash_stats st;
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return ASH_ERR_STATE; }
        st = ash_get_stats(s);
        if (st.self_freezes) { ash_destroy(s); return ASH_ERR_STATE; }
    }
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        size_t i = (size_t)v.index[k];
        double u, w;
        ash_view_uv(&v, k, &u, &w);
        if (u * 1.2 > 0.75 && u < 0.999) { top += v.z[i]; dyt += v.y[i] - w * 0.2; ntop++; }
        if (u * 1.2 > 0.05 && u * 1.2 < 0.45) { bot += v.z[i]; dyb += v.y[i] - w * 0.2; nbot++; } /* the bottom layer under it */
    }
    *gap_out = ntop && nbot ? top / ntop - bot / nbot : 0;
    *dy_out = ntop && nbot ? dyt / ntop - dyb / nbot : 0;
    ash_destroy(s);
    return ASH_OK;
}

static void folded_layers_rest_a_thickness_apart(void)
{
    double gap_on, gap_off, dy, th = ash_desc_default().thickness;
    ENSURE_OK(self_folded_strip(1, 0.3, 3 * th, 0, 60, &gap_on, &dy));
    ENSURE_OK(self_folded_strip(0, 0.3, 3 * th, 0, 60, &gap_off, &dy));
    test_note("top layer above the bottom one: %.5f m with self-collision (thickness %.3f), %.5f m without", gap_on, th, gap_off);
    ENSURE_MSG(fabs(gap_on - th) < 0.2 * th, "the top layer rests %.5f m above the bottom one, not the thickness %.4f", gap_on, th);
    ENSURE_MSG(gap_off < 0.5 * th, "without self-collision the top layer should fall onto the ground through the bottom one (gap %.5f)", gap_off);
}

/* Friction between layers: gravity tilted by 20 degrees along the fold line of the folded
   strip pulls its top layer along the bottom one, which the ground holds. In 0.1 s without
   friction the top layer slides d0 (a little less than g sin a t^2 / 2: the fold holds it
   back); with Coulomb friction mu < tan a the force along the fold is m g (sin a - mu cos a),
   so it slides d0 (1 - mu / tan a); with mu > tan a it sticks. */
static void layers_slide_with_coulomb_friction(void)
{
    static const double mus[3] = {0.1, 0.2, 0.8};
    double gap, d0, a = 20 * 3.14159265358979 / 180, t = 6 * ash_desc_default().time_step;
    int q;
    ENSURE_OK(self_folded_strip(1, 0.0, 0, 20, 6, &gap, &d0));
    test_note("frictionless: the top layer slid %.5f m in %.2f s (free slide g sin a t^2 / 2 = %.5f m)", d0, t, 9.81 * sin(a) * t * t / 2);
    ENSURE_MSG(d0 > 0.5 * 9.81 * sin(a) * t * t / 2, "the frictionless top layer slid only %.5f m", d0);
    for (q = 0; q < 3; q++) {
        double d, want = mus[q] < tan(a) ? d0 * (1 - mus[q] / tan(a)) : 0;
        ENSURE_OK(self_folded_strip(1, mus[q], 0, 20, 6, &gap, &d));
        test_note("mu %.1f: slid %.5f m, Coulomb %.5f m (%+.1f %% of the frictionless slide)", mus[q], d, want, 100 * (d - want) / d0);
        if (mus[q] < tan(a)) ENSURE_MSG(fabs(d - want) <= 0.15 * want, "mu %.1f: slid %.5f m, Coulomb's law %.5f m", mus[q], d, want);
        else ENSURE_MSG(d <= 0.3 * d0, "mu %.1f > tan a: the top layer should stick, yet slid %.5f m of the frictionless %.5f m", mus[q], d, d0);
    }
}

TEST_SUITE(self)
{
    TEST_SLOW(crumpling_sheets_never_cross_themselves); /* 25 s; 84 s under the sanitizers */
    TEST(crumples_hold_under_every_integrator);
    TEST_SLOW(crumple_holds_under_forward_euler_consistent);
    TEST(self_contacts_keep_linear_momentum);
    TEST(folded_layers_rest_a_thickness_apart);
    TEST(layers_slide_with_coulomb_friction);
}
