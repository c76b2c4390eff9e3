/* Thin obstacles wherever they stand: seeded random layouts of four vertical poles (radius 0 to
   2 cm) under a sheet dropped from several heights, both rules, adaptive and uniform; every
   5th step the mesh is checked by tests/crossings.h (orientation determinants, not the
   library's own tests): no pole axis may pass through a sheet triangle. Before the axis and
   tip tests (ash__axes_vs_sheet) tools/bench/bench_contacts.c counted a pierced axis in 79-104
   of 120 frames of every configuration of its quick run. */
#include "adaptive_sheet.h"
#include "test.h"
#include "tests/crossings.h"
#include <stdlib.h>
#include <string.h>

enum { THIN_POLES = 4, THIN_STEPS = 50 };

/* One run; returns the frames with a pierced axis, or -1 if a call failed. */
static int thin_run(unsigned seed, ash_rule rule, int adaptive, int *frames, int *n_out)
{
    static const double drops[3] = {0.02, 0.10, 0.30};
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double seg[6 * THIN_POLES], h;
    int q, k, pierced = 0, n;
    srand(seed);
    n = 10 + rand() % 7; /* 10 .. 16 */
    *n_out = n;
    d.nx = d.ny = n;
    d.mass = 0.2; d.stiffness = 30; d.damping = 0.09; d.drag = 0.5; d.thickness = 0.004;
    d.rule = rule;
    d.max_level = adaptive ? 2 : 0;
    d.adaptive = adaptive;
    d.initial_room = d.max_level;
    d.origin[0] = d.origin[1] = -0.5;
    d.origin[2] = 1.0 + d.thickness + drops[rand() % 3];
    h = ash_stable_substep(&d);
    d.substeps = (int)ceil(d.time_step / h - 1e-9);
    if (rule == ASH_RULE_PAPER) d.substeps = (int)ceil(1.5 * d.substeps); /* its level borders' margin */
    if (ash_create(&d, &s) != ASH_OK) return -1;
    for (q = 0; q < THIN_POLES; q++) {
        ash_body_desc b = ash_body_desc_default();
        ash_shape sh;
        double x = 0.76 * (rand() / (double)RAND_MAX - 0.5), y = 0.76 * (rand() / (double)RAND_MAX - 0.5);
        memset(&sh, 0, sizeof sh);
        sh.type = ASH_SHAPE_CYLINDER;
        sh.radius = 0.02 * rand() / (double)RAND_MAX;
        sh.half_height = 0.5;
        b.shapes = &sh; b.shape_count = 1;
        b.position[0] = x; b.position[1] = y; b.position[2] = 0.5;
        b.friction_static = 0.9; b.friction_kinetic = 0.7;
        if (ash_add_body(s, &b, NULL) != ASH_OK) { ash_destroy(s); return -1; }
        seg[6 * q] = seg[6 * q + 3] = x;
        seg[6 * q + 1] = seg[6 * q + 4] = y;
        seg[6 * q + 2] = 0; seg[6 * q + 5] = 1.0;
    }
    *frames = 0;
    for (k = 1; k <= THIN_STEPS; k++) {
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return -1; }
        if (k % 5 == 0) {
            ash_mesh m;
            cx_segment_result r;
            if (ash_get_mesh(s, &m) != ASH_OK) { ash_destroy(s); return -1; }
            if (cx_count_segments(m.positions, m.vertex_count, m.indices, m.triangle_count, seg, THIN_POLES, &r, NULL) != CX_OK) r.crossing_segments = 1;
            ash_mesh_free(s, &m);
            pierced += r.crossing_segments > 0;
            (*frames)++;
        }
    }
    ash_destroy(s);
    return pierced;
}

static void random_poles_never_pierce_the_sheet(void)
{
    unsigned seed;
    int rule, adaptive, total = 0, frames_all = 0, runs = 0;
    for (seed = 1; seed <= 6; seed++)
        for (rule = 0; rule < 2; rule++)
            for (adaptive = 0; adaptive < 2; adaptive++) {
                int frames, n, p = thin_run(seed * 7919u, (ash_rule)rule, adaptive, &frames, &n);
                ENSURE_MSG(p >= 0, "layout %u, %s rule, %s: a call failed", seed, rule ? "consistent" : "paper", adaptive ? "adaptive" : "uniform");
                ENSURE_MSG(p == 0, "layout %u (%d x %d), %s rule, %s: a pole axis through the sheet in %d of %d frames", seed, n, n,
                           rule ? "consistent" : "paper", adaptive ? "adaptive" : "uniform", p, frames);
                total += p;
                frames_all += frames;
                runs++;
            }
    test_note("%d runs (6 seeded layouts x both rules x adaptive and uniform), %d frames: %d with a pole axis through the sheet",
              runs, frames_all, total);
}

typedef struct sweep { double y0, z, v; } sweep;

/* A box turned 45 degrees about x (an edge leading), moving along +y. */
static void sweep_path(void *user, double t, double pos[3], double q[4])
{
    const sweep *w = (const sweep *)user;
    const double h = 0.5 * 0.78539816339744831; /* half of 45 degrees */
    pos[0] = 0; pos[1] = w->y0 + w->v * t; pos[2] = w->z;
    q[0] = cos(h); q[1] = sin(h); q[2] = 0; q[3] = 0;
}

/* The 1.4 m x 2 cm x 2 cm box at the path's pose at time t: its 8 corners and 12 face
   triangles, and its 12 edges (6 doubles each). */
static void sweep_box(const sweep *w, double t, double corners[24], uint32_t tri[36], double edges[72])
{
    static const uint32_t faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
    double pos[3], q[4], cr, sr;
    int c, f, n = 0, a, b;
    sweep_path((void *)w, t, pos, q);
    cr = q[0] * q[0] - q[1] * q[1]; sr = 2 * q[0] * q[1]; /* the rotation about x */
    for (c = 0; c < 8; c++) {
        double p[3];
        p[0] = c & 1 ? 0.7 : -0.7; p[1] = c & 2 ? 0.01 : -0.01; p[2] = c & 4 ? 0.01 : -0.01;
        corners[3 * c] = pos[0] + p[0];
        corners[3 * c + 1] = pos[1] + cr * p[1] - sr * p[2];
        corners[3 * c + 2] = pos[2] + sr * p[1] + cr * p[2];
    }
    for (f = 0; f < 6; f++) {
        tri[6 * f] = faces[f][0]; tri[6 * f + 1] = faces[f][1]; tri[6 * f + 2] = faces[f][2];
        tri[6 * f + 3] = faces[f][0]; tri[6 * f + 4] = faces[f][2]; tri[6 * f + 5] = faces[f][3];
    }
    for (a = 0; a < 8; a++) /* corners that differ in one coordinate */
        for (b = a + 1; b < 8; b++)
            if (((a ^ b) & ((a ^ b) - 1)) == 0) {
                for (c = 0; c < 3; c++) { edges[6 * n + c] = corners[3 * a + c]; edges[6 * n + 3 + c] = corners[3 * b + c]; }
                n++;
            }
}

/* Box edges through the sheet's triangles, and the sheet's edges through the box's faces. */
static int sweep_count(const ash_sheet *s, const sweep *w, long *box_through, long *sheet_through)
{
    ash_mesh m;
    double corners[24], edges[72], *seg;
    uint32_t tri[36];
    cx_segment_result r;
    int t, j, ok;
    if (ash_get_mesh(s, &m) != ASH_OK) return 0;
    sweep_box(w, ash_time(s), corners, tri, edges);
    ok = cx_count_segments(m.positions, m.vertex_count, m.indices, m.triangle_count, edges, 12, &r, NULL) == CX_OK;
    *box_through = r.crossing_segments;
    seg = (double *)malloc(sizeof(double) * 18 * (size_t)(m.triangle_count + 1));
    ok = ok && seg;
    for (t = 0; ok && t < m.triangle_count; t++)
        for (j = 0; j < 3; j++) {
            const float *a = m.positions + 3 * m.indices[3 * t + j], *b = m.positions + 3 * m.indices[3 * t + (j + 1) % 3];
            int c;
            for (c = 0; c < 3; c++) { seg[18 * t + 6 * j + c] = a[c]; seg[18 * t + 6 * j + 3 + c] = b[c]; }
        }
    ok = ok && cx_count_segments_d(corners, 8, tri, 12, seg, 3 * m.triangle_count, &r, NULL) == CX_OK;
    *sheet_through = r.crossing_segments;
    free(seg);
    ash_mesh_free(s, &m);
    return ok;
}

/* A box edge swept across a coarse hanging sheet (10 x 10, 1 m, held along its top edge): a
   2 cm box, an edge leading, passes through it at 0.5 m/s; every step no box edge may pass
   through the sheet's triangles and no sheet edge through the box's faces (tests/crossings.h:
   a long box edge parallel to the sheet slices it without piercing a triangle, the second
   count sees that). Control: the same box moved without the sheet knowing must be counted
   through it. Before the box edges were tested against the
   sheet's edges, the adaptive sheet had a box edge through it in 54-67 of 120 frames
   (bench_contacts part c). */
static void swept_box_edge_never_cuts_the_sheet(void)
{
    int rule, adaptive, control;
    for (control = 0; control < 2; control++)
        for (rule = 0; rule < 2; rule++)
            for (adaptive = 0; adaptive < 2; adaptive++) {
                ash_desc d = ash_desc_paper();
                ash_sheet *s;
                sweep w = {-0.3, 0.7, 0.5};
                double h;
                int i, k, through = 0;
                if (control && (rule || adaptive)) continue;
                d.mass = 0.2; d.stiffness = 30; d.damping = 0.09; d.drag = 0.5; d.thickness = 0.004;
                d.rule = (ash_rule)rule;
                d.max_level = adaptive ? 2 : 0;
                d.adaptive = adaptive;
                d.initial_room = d.max_level;
                d.origin[0] = -0.5; d.origin[1] = 0; d.origin[2] = 0.2;
                d.axis_v[0] = 0; d.axis_v[1] = 0; d.axis_v[2] = 1;
                h = ash_stable_substep(&d);
                d.substeps = (int)ceil(d.time_step / h - 1e-9);
                if (rule == ASH_RULE_PAPER) d.substeps = (int)ceil(1.5 * d.substeps);
                ENSURE_OK(ash_create(&d, &s));
                for (i = 0; i < d.nx; i++) ENSURE_OK(ash_clamp(s, i, d.ny - 1, NULL, NULL));
                if (!control) {
                    ash_body_desc b = ash_body_desc_default();
                    ash_shape sh;
                    memset(&sh, 0, sizeof sh);
                    sh.type = ASH_SHAPE_BOX;
                    sh.half_extents[0] = 0.7; sh.half_extents[1] = sh.half_extents[2] = 0.01;
                    b.shapes = &sh; b.shape_count = 1;
                    b.path = sweep_path; b.path_user = &w;
                    sweep_path(&w, 0, b.position, b.orientation);
                    ENSURE_OK(ash_add_body(s, &b, NULL));
                }
                for (k = 1; k <= 120; k++) {
                    long bt, st;
                    ENSURE_OK(ash_step(s));
                    ENSURE(sweep_count(s, &w, &bt, &st));
                    through += bt > 0 || st > 0;
                }
                test_note("%s, %s rule, %s: a box edge through the sheet in %d of 120 steps", control ? "control (box not simulated)" : "box",
                          rule ? "consistent" : "paper", adaptive ? "adaptive" : "uniform", through);
                if (control) ENSURE_MSG(through > 0, "the counter did not see the unsimulated box pass through the sheet");
                else ENSURE_MSG(through == 0, "%s rule, %s: a box edge through the sheet in %d of 120 steps", rule ? "consistent" : "paper",
                                adaptive ? "adaptive" : "uniform", through);
                ash_destroy(s);
            }
}

TEST_SUITE(thin)
{
    TEST_SLOW(random_poles_never_pierce_the_sheet);
    TEST(swept_box_edge_never_cuts_the_sheet);
}
