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

TEST_SUITE(thin)
{
    TEST_SLOW(random_poles_never_pierce_the_sheet);
}
