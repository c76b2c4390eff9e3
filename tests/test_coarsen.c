/* Coarsening with hysteresis (issue 9): a creased sheet that is lifted flat again gives its
   masses back, without thrashing; a removal conserves momentum (and the consistent rule's
   mass), keeps the surface within the stated bound and reports its energy change; off by
   default; bad parameters are refused. */
#include "adaptive_sheet.h"
#include "test.h"
#include "tests/crossings.h"
#include <math.h>
#include <string.h>

/* examples/crease_lift.ini in code: a 10 x 10 sheet held along two opposite edges; a long box
   under it travels three quarters of a vertical circle (0.4 Hz, radius 0.3 m), so it pushes
   the sheet up into a crease over its edges, slides across, and drops away below. */
static void lift_box_path(void *user, double t, double pos[3], double quat[4])
{
    double w = 2.0 * 3.14159265358979323846 * 0.4 * (t < 1.875 ? t : 1.875);
    (void)user;
    pos[0] = 0.5; pos[1] = 0.5 + 0.3 * cos(w); pos[2] = -0.2 + 0.3 * sin(w);
    quat[0] = 1; quat[1] = quat[2] = quat[3] = 0;
}

static ash_sheet *crease_lift_sheet(ash_rule rule, int coarsen)
{
    ash_desc d = ash_desc_paper();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape sh;
    ash_sheet *s;
    int i;
    d.rule = rule;
    d.drag = 1.0;
    d.coarsen = coarsen;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    for (i = 0; i < d.nx; i++) { ash_clamp(s, i, 0, NULL, NULL); ash_clamp(s, i, d.ny - 1, NULL, NULL); }
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_BOX;
    sh.half_extents[0] = 0.7; sh.half_extents[1] = 0.05; sh.half_extents[2] = 0.05;
    bd.shapes = &sh; bd.shape_count = 1; bd.path = lift_box_path;
    bd.position[0] = 0.5; bd.position[1] = 0.8; bd.position[2] = -0.2;
    if (ash_add_body(s, &bd, NULL) != ASH_OK) { ash_destroy(s); return NULL; }
    return s;
}

static void creased_then_flat_sheet_returns_to_its_unrefined_points(void)
{
    ash_sheet *s = crease_lift_sheet(ASH_RULE_CONSISTENT, 1);
    ash_stats st;
    int k, peak = 0;
    ENSURE(s != NULL);
    for (k = 0; k < 330; k++) {
        ENSURE_OK(ash_step(s));
        st = ash_get_stats(s);
        if (st.active_points > peak) peak = st.active_points;
    }
    st = ash_get_stats(s);
    test_note("consistent rule: 100 points at rest, %d at the crease's peak, %d after 330 steps; "
              "%lld coarsenings, %lld thrash cycles, largest surface move %.3g m, energy change %.3g J, "
              "coarsening %.3g s of %.3g s",
              peak, st.active_points, (long long)st.coarsenings_sum, (long long)st.thrash_cycles_sum,
              st.coarsen_move_max, st.coarsen_energy_sum, st.sum.coarsening, st.sum.total);
    /* nothing but coarsening ever removes a point, so the drop from the peak is its work */
    ENSURE(peak >= 150);                  /* the crease did refine */
    ENSURE(st.active_points <= 110);      /* and nearly all of it went again */
    ENSURE(st.coarsenings_sum > 0);
    ENSURE(st.thrash_cycles_sum == 0);
    ash_destroy(s);
}

/* A floating sheet (no gravity) with a hand-refined middle, a gentle bump below the unsplit
   angle and a non-uniform velocity, so a removal has both momentum and shape to hand back. */
static ash_sheet *bumped_sheet(ash_rule rule, int coarsen)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    int k;
    d.rule = rule;
    d.gravity[2] = 0;
    d.adaptive = 0; /* only the explicit refinement: nothing refines it back */
    d.coarsen = coarsen;
    d.coarsen_steps = 3;
    d.unsplit_angle = 12;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    if (ash_refine_region(s, 0.3, 0.3, 0.7, 0.7, 2) != ASH_OK) { ash_destroy(s); return NULL; }
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        double u, w, pos[3], vel[3];
        int i = v.index[k];
        ash_view_uv(&v, k, &u, &w);
        pos[0] = v.x[i]; pos[1] = v.y[i];
        pos[2] = 0.02 * sin(3.0 * u) * cos(2.0 * w);
        vel[0] = 0.3 + 0.1 * w; vel[1] = -0.2 * u; vel[2] = 0.05 * u * w;
        ash_set_point(s, k, pos, vel);
        v = ash_get_view(s);
    }
    return s;
}

static double surface_gap(const ash_sheet *a, const ash_sheet *b)
{
    double worst = 0;
    int i, j;
    for (j = 0; j <= 72; j++)
        for (i = 0; i <= 72; i++) {
            double pa[3], pb[3], d;
            ash_sample(a, i / 72.0, j / 72.0, pa, NULL);
            ash_sample(b, i / 72.0, j / 72.0, pb, NULL);
            d = sqrt((pa[0] - pb[0]) * (pa[0] - pb[0]) + (pa[1] - pb[1]) * (pa[1] - pb[1]) +
                     (pa[2] - pb[2]) * (pa[2] - pb[2]));
            if (d > worst) worst = d;
        }
    return worst;
}

/* Twin sheets, one coarsening: they are the same until the first removal, so at that step the
   difference is what the removal did. */
static void coarsening_conserves_momentum_and_keeps_the_surface(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_sheet *a = bumped_sheet((ash_rule)rule, 1), *b = bumped_sheet((ash_rule)rule, 0);
        ash_desc d;
        ash_stats st;
        double pa[3], pb[3], ka, ga, ea, kb, gb, eb, gap, bound, scale;
        int k, m, before;
        ENSURE(a && b);
        d = ash_get_desc(a);
        for (k = 0; k < 20; k++) {
            before = ash_get_stats(a).active_points;
            ENSURE_OK(ash_step(a));
            ENSURE_OK(ash_step(b));
            st = ash_get_stats(a);
            if (st.coarsenings > 0) break;
            ENSURE(surface_gap(a, b) == 0.0); /* counting calm steps changes nothing */
        }
        ENSURE_MSG(k < 20, "no coarsening in 20 steps");
        ENSURE(st.active_points < before);
        ash_momentum(a, pa);
        ash_momentum(b, pb);
        scale = fabs(pb[0]) + fabs(pb[1]) + fabs(pb[2]);
        for (m = 0; m < 3; m++) ENSURE_NEAR(pa[m], pb[m], 1e-12 * scale);
        if (rule == ASH_RULE_CONSISTENT) ENSURE_NEAR(ash_total_mass(a), ash_total_mass(b), 1e-14);
        else ENSURE(ash_total_mass(a) < ash_total_mass(b)); /* the paper's particles leave */
        gap = surface_gap(a, b);
        /* the stated bound, sin(U + l dS) min(hx, hy) / 2^l, for the level-2 patches that go
           first (a level-1 patch is not a leaf until the level-2 patch at its centre has gone) */
        ENSURE(ash_get_stats(b).finest_level == 2);
        bound = sin((d.unsplit_angle + 2 * d.split_angle_step) * 3.14159265358979323846 / 180.0) *
                (d.size_x / (d.nx - 1)) / 4.0;
        ash_energy(a, &ka, &ga, &ea);
        ash_energy(b, &kb, &gb, &eb);
        test_note("%s rule: step %d removed %lld patches (%d -> %d points); momentum (%.6g %.6g %.6g) vs "
                  "(%.6g %.6g %.6g); surface moved %.3g m (reported %.3g, bound %.3g); energy change %.3g J "
                  "(reported %.3g)",
                  rule ? "consistent" : "paper", k + 1, (long long)st.coarsenings, before, st.active_points,
                  pa[0], pa[1], pa[2], pb[0], pb[1], pb[2], gap, st.coarsen_move, bound,
                  (ka + ga + ea) - (kb + gb + eb), st.coarsen_energy);
        ENSURE(gap > 0 && gap <= bound);
        ENSURE_NEAR(gap, st.coarsen_move, 1e-12); /* the surface moves most at a removed point */
        ENSURE_NEAR((ka + ga + ea) - (kb + gb + eb), st.coarsen_energy, 1e-12);
        ENSURE(st.thrash_cycles_sum == 0);
        ash_destroy(a);
        ash_destroy(b);
    }
}

/* Keeps going until the bumped sheet is back at level 0: every patch goes, level by level,
   each after its own calm window. */
static void a_flat_sheet_coarsens_level_by_level_to_level_zero(void)
{
    ash_sheet *s = bumped_sheet(ASH_RULE_CONSISTENT, 1);
    ash_stats st;
    int k, first2 = -1, first1 = -1;
    ENSURE(s != NULL);
    for (k = 0; k < 40; k++) {
        ENSURE_OK(ash_step(s));
        st = ash_get_stats(s);
        if (st.finest_level < 2 && first2 < 0) first2 = k + 1;
        if (st.finest_level < 1 && first1 < 0) first1 = k + 1;
    }
    test_note("level 2 gone after step %d, level 1 after step %d (coarsen_steps 3); %d points", first2, first1,
              st.active_points);
    ENSURE(st.active_points == 100 && st.finest_level == 0);
    ENSURE(first2 >= 3 && first1 >= first2 + 3); /* each level waits its own window */
    ash_destroy(s);
}

/* The thrash counter can see a cycle: refining a patch again right after its removal is one,
   and the guard then makes that patch wait twice as long before it goes again. */
static void a_patch_refined_again_inside_its_window_is_a_thrash_cycle(void)
{
    ash_sheet *s = bumped_sheet(ASH_RULE_CONSISTENT, 1);
    ash_stats st;
    int k, before, first = -1, later = -1;
    ENSURE(s != NULL);
    for (k = 0; k < 20 && first < 0; k++) {
        ENSURE_OK(ash_step(s));
        if (ash_get_stats(s).coarsenings > 0) first = k + 1;
    }
    ENSURE(first > 0);
    before = ash_get_stats(s).active_points;
    ENSURE_OK(ash_refine_region(s, 0.3, 0.3, 0.7, 0.7, 2)); /* the same patches again */
    ENSURE_OK(ash_step(s));
    st = ash_get_stats(s);
    ENSURE(st.thrash_cycles > 0);
    for (k = 1; k < 40 && later < 0; k++) {
        ENSURE_OK(ash_step(s));
        if (ash_get_stats(s).active_points <= before) later = k + 1;
    }
    test_note("first removal after step %d; refined again, %lld thrash cycles; back to %d points %d steps later "
              "(coarsen_steps 3)", first, (long long)st.thrash_cycles, before, later);
    ENSURE(later >= 2 * 3); /* the doubled window */
    ash_destroy(s);
}

/* A floating flat sheet with a refined middle stays calm until, one step before its window is
   full, it is set folding along its middle line u = 1/2: each half turns as a rigid body at
   4 rad/s (v_z = 4 |u - 1/2| m/s), so no spring resists. The patches are still flat when their
   window fills (the fold is 3.8 deg on the coarse lattice then), and the coarse lattice passes
   the split angle S = 25 deg about 6 steps later. Without the look-ahead the patches go and
   come back (thrash cycles); with the default look-ahead the fold is seen coming and they
   stay. Returns the thrash cycles. */
static int64_t thrash_of_a_rising_middle(int lookahead, int *removed_while_rising)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    int k, m;
    int64_t thrash;
    d.gravity[2] = 0;
    d.rule = ASH_RULE_CONSISTENT;
    d.coarsen = 1;
    d.coarsen_steps = 10;
    d.coarsen_lookahead = lookahead;
    if (ash_create(&d, &s) != ASH_OK) return -1;
    if (ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 1) != ASH_OK) { ash_destroy(s); return -1; }
    for (k = 0; k < d.coarsen_steps - 1; k++)
        if (ash_step(s) != ASH_OK || ash_get_stats(s).coarsenings_sum != 0) { ash_destroy(s); return -1; }
    v = ash_get_view(s);
    for (m = 0; m < v.count; m++) {
        double u, w, pos[3], vel[3];
        int i = v.index[m];
        ash_view_uv(&v, m, &u, &w);
        pos[0] = v.x[i]; pos[1] = v.y[i]; pos[2] = v.z[i];
        vel[0] = vel[1] = 0;
        vel[2] = 4.0 * fabs(u - 0.5);
        ash_set_point(s, m, pos, vel);
        v = ash_get_view(s);
    }
    *removed_while_rising = 0;
    for (k = 0; k < 2 * d.coarsen_steps; k++) {
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return -1; }
        if (k < 3) *removed_while_rising += (int)ash_get_stats(s).coarsenings;
    }
    thrash = ash_get_stats(s).thrash_cycles_sum;
    test_note("look-ahead %d steps: %d patches removed in the 3 steps after the kick, %lld thrash cycles, "
              "largest crease %.1f deg, finest level %d", lookahead, *removed_while_rising, (long long)thrash,
              ash_max_crease_angle(s), ash_get_stats(s).finest_level);
    ash_destroy(s);
    return thrash;
}

static void a_fold_on_its_way_is_seen_before_the_patch_goes(void)
{
    int gone0 = 0, gone10 = 0;
    int64_t without = thrash_of_a_rising_middle(0, &gone0), with = thrash_of_a_rising_middle(10, &gone10);
    ENSURE(without >= 0 && with >= 0);
    ENSURE(gone0 > 0 && without > 0); /* the scene thrashes when nothing looks ahead */
    ENSURE(gone10 == 0 && with == 0);
}

/* A clamp keeps its patch: the refined corner round a clamped mass stays. */
static void a_clamped_centre_is_never_coarsened(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_view v;
    int k, kept = 0;
    d.gravity[2] = 0;
    d.adaptive = 0;
    d.coarsen = 1;
    d.coarsen_steps = 2;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_clamp(s, 0, 0, NULL, NULL));
    ENSURE_OK(ash_refine_region(s, 0.0, 0.0, 0.0, 0.0, 1)); /* just the clamped corner */
    for (k = 0; k < 10; k++) ENSURE_OK(ash_step(s));
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++)
        if (v.index[k] == (v.pad * v.stride + v.pad)) kept = v.level[v.index[k]] == 1;
    ENSURE(kept);
    ENSURE(ash_get_stats(s).coarsenings_sum == 0);
    ash_destroy(s);
}

/* A sheet at rest on a table keeps its refinement where it touches (a contact needs it). */
static void a_patch_in_contact_is_never_coarsened(void)
{
    ash_desc d = ash_desc_paper();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape plane;
    ash_sheet *s;
    int k;
    d.adaptive = 0;
    d.coarsen = 1;
    d.coarsen_steps = 2;
    d.origin[2] = 0.004; /* inside 2 x thickness of the table */
    d.gravity[2] = 0;
    memset(&plane, 0, sizeof plane);
    plane.type = ASH_SHAPE_PLANE;
    bd.shapes = &plane; bd.shape_count = 1;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_add_body(s, &bd, NULL));
    ENSURE_OK(ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 1));
    for (k = 0; k < 10; k++) ENSURE_OK(ash_step(s));
    ENSURE(ash_get_stats(s).coarsenings_sum == 0);
    ENSURE(ash_get_stats(s).finest_level == 1);
    ash_destroy(s);
}

/* With coarsen_in_contact a patch in contact may go, but only while the coarse surface stays
   outside the body. A sheet lies on a table with a level-2 patch in its middle: flat on the
   table, the patch goes (without the option it stays). The same sheet over a ball whose top
   stands 2 cm above the table under the patch: every mesh vertex and triangle centroid stays
   outside the ball at every step, measured here from the mesh and the ball's own geometry. */
static double worst_inside_ball(const ash_sheet *s, const double c[3], double r)
{
    ash_mesh m;
    double worst = 0;
    int t, k, a;
    if (ash_get_mesh(s, &m) != ASH_OK) return 1e300;
    for (t = 0; t < m.triangle_count; t++)
        for (k = 0; k < 4; k++) { /* three corners and the centroid */
            double p[3] = {0, 0, 0}, d2 = 0;
            for (a = 0; a < 3; a++) {
                if (k < 3) p[a] = m.positions[3 * m.indices[3 * t + k] + a];
                else p[a] = (m.positions[3 * m.indices[3 * t] + a] + m.positions[3 * m.indices[3 * t + 1] + a] + m.positions[3 * m.indices[3 * t + 2] + a]) / 3;
                d2 += (p[a] - c[a]) * (p[a] - c[a]);
            }
            if (r - sqrt(d2) > worst) worst = r - sqrt(d2);
        }
    ash_mesh_free(s, &m);
    return worst;
}

static void coarsening_in_contact_keeps_the_surface_outside(void)
{
    int ball, allow;
    for (ball = 0; ball < 2; ball++)
        for (allow = 0; allow < 2; allow++) {
            ash_desc d = ash_desc_default();
            ash_body_desc bd = ash_body_desc_default();
            ash_shape sh[2];
            ash_sheet *s;
            const double c[3] = {0.5, 0.5, -0.08}, r = 0.1; /* top at z = 0.02 */
            double worst = 0;
            int k, n0;
            d.adaptive = 0;
            d.coarsen_in_contact = allow;
            d.coarsen_steps = 5;
            d.origin[2] = 0.0051 + (ball ? 0.02 : 0);
            d.drag = 1;
            memset(sh, 0, sizeof sh);
            sh[0].type = ASH_SHAPE_PLANE;
            sh[1].type = ASH_SHAPE_SPHERE;
            sh[1].radius = r;
            sh[1].center[0] = c[0]; sh[1].center[1] = c[1]; sh[1].center[2] = c[2];
            bd.shapes = sh; bd.shape_count = ball ? 2 : 1;
            ENSURE_OK(ash_create(&d, &s));
            ENSURE_OK(ash_add_body(s, &bd, NULL));
            ENSURE_OK(ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 2));
            n0 = ash_get_view(s).count;
            for (k = 0; k < 90; k++) {
                double w;
                ENSURE_OK(ash_step(s));
                if (ball && (w = worst_inside_ball(s, c, r)) > worst) worst = w;
            }
            test_note("%s, coarsen_in_contact %d: %d points -> %d, %lld coarsenings; deepest mesh point inside the ball %.2g m",
                      ball ? "over a ball" : "flat on the table", allow, n0, ash_get_view(s).count,
                      (long long)ash_get_stats(s).coarsenings_sum, worst);
            if (!ball) ENSURE(allow ? ash_get_stats(s).coarsenings_sum > 0 : ash_get_stats(s).coarsenings_sum == 0);
            if (ball) ENSURE_MSG(worst < 1e-3, "the surface went %.3g m into the ball", worst);
            ash_destroy(s);
        }
}

/* A cloth dropped on a table with 0.2 m hanging over its straight edge (examples/
   edge_drape_cloth.ini's setting, shortened): coarsening in contact may take patches off the
   table's top but never the band folded over the edge, whose coarse triangles would cut the
   corner while every mass stays outside. Counted independently (tests/crossings.h): no box
   edge pierces the sheet's mesh at any step. Before the check for body edges under a patch,
   the file's run had a box edge through the sheet in 48 of 120 steps. */
static void coarsening_keeps_the_fold_over_a_box_edge(void)
{
    ash_desc d = ash_desc_default();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape box;
    ash_sheet *s;
    const double c[3] = {-0.2, 0, 0.2}, h[3] = {0.3, 0.5, 0.2};
    double seg[12 * 6];
    int k, ns = 0, a, s1, s2, pierced = 0;
    d.size_x = d.size_y = 0.6;
    d.mass = 0.072;
    d.stiffness = 20;
    d.damping = 0.06;
    d.bending = 3.1e-5;
    d.drag = 1;
    d.thickness = 0.004;
    d.origin[0] = -0.3; d.origin[1] = -0.3; d.origin[2] = 0.414;
    memset(&box, 0, sizeof box);
    box.type = ASH_SHAPE_BOX;
    box.half_extents[0] = h[0]; box.half_extents[1] = h[1]; box.half_extents[2] = h[2];
    bd.shapes = &box; bd.shape_count = 1;
    bd.position[0] = c[0]; bd.position[1] = c[1]; bd.position[2] = c[2];
    bd.friction_static = 0.6; bd.friction_kinetic = 0.5;
    for (a = 0; a < 3; a++)
        for (s1 = -1; s1 <= 1; s1 += 2)
            for (s2 = -1; s2 <= 1; s2 += 2, ns++) {
                int b = (a + 1) % 3, e = (a + 2) % 3;
                seg[6 * ns + a] = c[a] - h[a]; seg[6 * ns + 3 + a] = c[a] + h[a];
                seg[6 * ns + b] = seg[6 * ns + 3 + b] = c[b] + s1 * h[b];
                seg[6 * ns + e] = seg[6 * ns + 3 + e] = c[e] + s2 * h[e];
            }
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_add_body(s, &bd, NULL));
    for (k = 0; k < 120; k++) {
        ash_mesh m;
        cx_segment_result r;
        ENSURE_OK(ash_step(s));
        ENSURE_OK(ash_get_mesh(s, &m));
        ENSURE(cx_count_segments(m.positions, m.vertex_count, m.indices, m.triangle_count, seg, ns, &r, NULL) == CX_OK);
        if (r.pierces) pierced++;
        ash_mesh_free(s, &m);
    }
    test_note("120 steps: %d points at the end, %lld coarsenings, box edges through the sheet in %d steps",
              ash_get_view(s).count, (long long)ash_get_stats(s).coarsenings_sum, pierced);
    ENSURE(ash_get_stats(s).coarsenings_sum > 0);
    ENSURE(pierced == 0);
    ash_destroy(s);
}

/* Near a thin feature with feature refinement on, the refinement stays: coarsening it would
   only have the feature test refine it again (a thrash cycle every window). */
static void a_patch_near_a_refining_feature_is_never_coarsened(void)
{
    ash_desc d = ash_desc_paper();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape box;
    ash_sheet *s;
    ash_stats st;
    int k;
    d.gravity[2] = 0;
    d.max_level = 2;
    d.thickness = 0.002;
    d.coarsen = 1;
    d.coarsen_steps = 2;
    memset(&box, 0, sizeof box);
    box.type = ASH_SHAPE_BOX;
    box.half_extents[0] = box.half_extents[1] = box.half_extents[2] = 0.1;
    bd.shapes = &box; bd.shape_count = 1;
    /* top 1.5 mm below: inside the broad phase (thickness 2 mm), so the feature test runs; the
       contact margin (4 mm) covers only the points over the top, the feature reach more */
    bd.position[0] = 0.5; bd.position[1] = 0.5; bd.position[2] = -0.1015;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_add_body(s, &bd, NULL));
    ENSURE_OK(ash_set_feature_refinement(s, 0.1));
    for (k = 0; k < 8; k++) ENSURE_OK(ash_step(s));
    st = ash_get_stats(s);
    test_note("%d points, finest level %d, %lld coarsenings, %lld thrash cycles", st.active_points, st.finest_level,
              (long long)st.coarsenings_sum, (long long)st.thrash_cycles_sum);
    ENSURE(st.finest_level >= 1);
    /* every patch here is within the documented reach (feature distance + two level-(l-1)
       diagonals) of a box corner or edge; without that rule 76 of them go (measured) */
    ENSURE(st.coarsenings_sum == 0);
    ENSURE(st.thrash_cycles_sum == 0);
    ash_destroy(s);
}

static double not_a_number(void)
{
    volatile double z = 0.0;
    return z / z;
}

/* Off by default, and when off its parameters are not even read: the paper's reference run
   (tests/test_determinism.c) gives its stored hash with nonsense in them. */
static void off_by_default_leaves_the_stored_hash(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    uint64_t h;
    int i;
    ENSURE(d.coarsen == 0);
    d.unsplit_angle = not_a_number();
    d.coarsen_steps = -7;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    ash_clamp(s, 9, 9, NULL, NULL);
    for (i = 0; i < 40; i++) ENSURE_OK(ash_step(s));
    h = ash_state_hash(s);
#ifndef ASH_ACCUM
    ENSURE_MSG(h == 0x7c9fb15d55367935ull, "paper rule hash %016llx", (unsigned long long)h);
#endif
    ENSURE(ash_get_stats(s).sum.coarsening == 0 && ash_get_stats(s).coarsenings_sum == 0);
    ash_destroy(s);
}

static void bad_coarsening_parameters_are_refused(void)
{
    struct { int coarsen; double unsplit; int steps, ahead; ash_result want; const char *what; } cases[] = {
        {2, 10, 30, 10, ASH_ERR_RANGE, "coarsen = 2"},
        {-1, 10, 30, 10, ASH_ERR_RANGE, "coarsen = -1"},
        {1, 0, 30, 10, ASH_ERR_NOT_FINITE, "unsplit NaN"},
        {1, 0, 30, 10, ASH_ERR_NOT_FINITE, "unsplit +inf"},
        {1, -1, 30, 10, ASH_ERR_RANGE, "unsplit < 0"},
        {1, 25, 30, 10, ASH_ERR_RANGE, "unsplit = split_angle"},
        {1, 40, 30, 10, ASH_ERR_RANGE, "unsplit > split_angle"},
        {1, 10, 0, 10, ASH_ERR_RANGE, "coarsen_steps = 0"},
        {1, 10, 65536, 10, ASH_ERR_RANGE, "coarsen_steps = 65536"},
        {1, 10, 30, -1, ASH_ERR_RANGE, "coarsen_lookahead = -1"},
        {1, 10, 30, 65536, ASH_ERR_RANGE, "coarsen_lookahead = 65536"},
    };
    size_t c;
    cases[2].unsplit = not_a_number();
    cases[3].unsplit = 1e300 * 1e300;
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s = (ash_sheet *)&d; /* must come back NULL */
        ash_result r;
        d.coarsen = cases[c].coarsen;
        d.unsplit_angle = cases[c].unsplit;
        d.coarsen_steps = cases[c].steps;
        d.coarsen_lookahead = cases[c].ahead;
        r = ash_create(&d, &s);
        ENSURE_MSG(r == cases[c].want, "%s: got %d (%s), want %d", cases[c].what, (int)r, ash_result_string(r),
                   (int)cases[c].want);
        ENSURE(s == NULL);
    }
    {   /* the edges that are allowed */
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        d.coarsen = 1; d.unsplit_angle = 0; d.coarsen_steps = 65535; d.coarsen_lookahead = 65535;
        ENSURE_OK(ash_create(&d, &s));
        ash_destroy(s);
        d.coarsen_steps = 1; d.coarsen_lookahead = 0;
        ENSURE_OK(ash_create(&d, &s));
        ash_destroy(s);
    }
}

TEST_SUITE(coarsen)
{
    TEST_SLOW(creased_then_flat_sheet_returns_to_its_unrefined_points);
    TEST(coarsening_conserves_momentum_and_keeps_the_surface);
    TEST(a_flat_sheet_coarsens_level_by_level_to_level_zero);
    TEST(a_patch_refined_again_inside_its_window_is_a_thrash_cycle);
    TEST(a_fold_on_its_way_is_seen_before_the_patch_goes);
    TEST(a_clamped_centre_is_never_coarsened);
    TEST(a_patch_in_contact_is_never_coarsened);
    TEST(coarsening_in_contact_keeps_the_surface_outside);
    TEST_SLOW(coarsening_keeps_the_fold_over_a_box_edge);
    TEST(a_patch_near_a_refining_feature_is_never_coarsened);
    TEST(off_by_default_leaves_the_stored_hash);
    TEST(bad_coarsening_parameters_are_refused);
}
