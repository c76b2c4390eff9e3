/* libFuzzer harness for the API: the input bytes are read as a small desc and then a sequence
   of operations; after each, the invariants are checked: a call either succeeds with every
   active point finite, or fails and leaves the state hash unchanged. Built without libFuzzer
   (ASH_FUZZ_MAIN), a main replays files or directories of inputs (tests/fuzz/fuzz_main.h). */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include "tests/fuzz/fuzz_check.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

typedef struct { const uint8_t *p; size_t n; } cursor;

static unsigned take(cursor *c)
{
    unsigned v;
    if (c->n == 0) return 0;
    v = c->p[0];
    c->p++; c->n--;
    return v;
}

/* A double from a byte: mostly ordinary values, sometimes the hostile ones. */
static double take_value(cursor *c, double scale)
{
    unsigned b = take(c);
    switch (b % 16) {
    case 0: return nan("");
    case 1: return HUGE_VAL;
    case 2: return -HUGE_VAL;
    case 3: return 0.0;
    case 4: return -scale;
    case 5: return 1e300;
    default: return scale * (double)(b % 97) / 48.0;
    }
}

static void wind_gust(void *user, double t, const double pos[3], double w[3])
{
    const double *g = (const double *)user; /* mean wind, amplitude: any value, hostile included */
    w[0] = g[0] * (1 + g[1] * sin(7 * t + pos[0]));
    w[1] = g[1];
    w[2] = 0;
}

/* The embedding calls (bytes 248..255 as the op byte, so older inputs keep their meaning):
   pins on bodies and by (u, v), host poses, body removal, caller-owned meshes, contact
   queries, and a second sheet with wind, gusts and a budget. */
static ash_result embed_op(ash_sheet *s, cursor *c, unsigned op)
{
    int k = (int)(take(c) % 128) - 2, id = (int)(take(c) % 4) - 1;
    double v[4];
    switch (op) {
    case 0:
        v[0] = take_value(c, 0.5); v[1] = take_value(c, 0.5); v[2] = take_value(c, 0.5);
        return ash_pin_to_body(s, k, id, take(c) % 2 ? v : NULL);
    case 1: {
        ash_result r = ash_find_point(s, take_value(c, 1), take_value(c, 1), &k);
        return r == ASH_OK ? ash_pin(s, k, NULL, NULL) : r;
    }
    case 2: {
        double q[4], w[3];
        v[0] = take_value(c, 1); v[1] = take_value(c, 1); v[2] = take_value(c, 1);
        q[0] = take_value(c, 1); q[1] = take_value(c, 1); q[2] = q[3] = 0;
        w[0] = take_value(c, 3); w[1] = w[2] = 0;
        return ash_set_body_pose(s, id, v, q, w, take(c) % 2 ? w : NULL);
    }
    case 3: return ash_remove_body(s, id);
    case 4: return ash_unpin(s, k);
    case 5: {
        static float pos[8 * 64];
        static uint32_t idx[3 * 128];
        ash_mesh_buffers b;
        memset(&b, 0, sizeof b);
        b.positions = pos; b.normals = pos + 3; b.uvs = pos + 6; b.indices = idx;
        b.stride = take(c) % 2 ? 8 : 0;
        b.vertex_capacity = (int)(take(c) % 64);
        b.triangle_capacity = (int)(take(c) % 128);
        if (b.stride == 0) { b.normals = NULL; b.uvs = NULL; }
        ash_get_mesh_into(s, &b); /* RANGE when short: both are fine */
        return ASH_OK;
    }
    case 6: {
        int count;
        double imp[3];
        ash_result r = ash_get_body_contacts(s, id, &count, imp);
        fz_check(r != ASH_OK || (imp[0] == imp[0] && imp[1] == imp[1] && imp[2] == imp[2]));
        return ASH_OK;
    }
    default: { /* a second, windy sheet under a budget */
        ash_desc d = ash_desc_default();
        ash_sheet *w;
        double g[2];
        int n;
        d.nx = 2 + (int)(take(c) % 4); d.ny = 2 + (int)(take(c) % 4);
        d.max_level = (int)(take(c) % 3);
        d.wind[0] = take_value(c, 20); d.wind_drag = take_value(c, 2); d.wind_lift = take_value(c, 1);
        d.air_density = take_value(c, 1.2);
        d.max_points = (int)(take(c) % 64);
        g[0] = take_value(c, 20); g[1] = take_value(c, 1);
        if (take(c) % 2) { d.wind_fn = wind_gust; d.wind_user = g; }
        if (ash_create(&d, &w) != ASH_OK) return ASH_OK;
        for (n = 0; n < 2; n++) {
            uint64_t h = ash_state_hash(w);
            ash_result r = ash_step(w);
            fz_check(r == ASH_OK || ash_state_hash(w) == h);
            if (r == ASH_OK) fz_check_finite(w);
            fz_check(d.max_points == 0 || ash_get_stats(w).active_points <= d.max_points);
        }
        ash_destroy(w);
        return ASH_OK;
    }
    }
}

static void one_op(ash_sheet *s, cursor *c, int *steps)
{
    uint64_t h = ash_state_hash(s);
    ash_result r = ASH_OK;
    unsigned byte = take(c), op = byte % 8;
    if (byte >= 248) {
        r = embed_op(s, c, byte - 248);
        fz_check(r == ASH_OK || ash_state_hash(s) == h);
        if (r == ASH_OK) fz_check_finite(s);
        return;
    }
    if ((op == 0 || op == 1) && ++*steps > 4) return;
    switch (op) {
    case 0: case 1: r = ash_step(s); break;
    case 2: r = ash_refine_region(s, take_value(c, 1), take_value(c, 1), take_value(c, 1) + 0.5, take_value(c, 1) + 0.5, (int)(take(c) % 5)); break;
    case 3: r = ash_clamp(s, (int)(take(c) % 12) - 1, (int)(take(c) % 12) - 1, NULL, NULL); break;
    case 4: {
        double p[3];
        p[0] = take_value(c, 1); p[1] = take_value(c, 1); p[2] = take_value(c, 1);
        r = ash_set_point(s, (int)(take(c) % 128) - 2, p, NULL);
        break;
    }
    case 5: {
        ash_mesh m;
        r = ash_get_mesh(s, &m);
        if (r == ASH_OK) ash_mesh_free(s, &m);
        break;
    }
    case 6: {
        ash_shape sh;
        ash_body_desc b = ash_body_desc_default();
        double pts[12];
        int k;
        memset(&sh, 0, sizeof sh);
        sh.type = (ash_shape_type)(take(c) % 6);
        sh.radius = take_value(c, 0.3); sh.half_height = take_value(c, 0.3);
        sh.half_extents[0] = sh.half_extents[1] = sh.half_extents[2] = take_value(c, 0.3);
        if (sh.type == ASH_SHAPE_HULL) { /* a tetrahedron of any size, hostile ones included */
            double scale = take_value(c, 0.3);
            for (k = 0; k < 12; k++) pts[k] = (k % 3 == k / 3 ? scale : 0) - (k >= 9 ? scale : 0);
            sh.points = pts; sh.point_count = 4;
        }
        b.shapes = &sh; b.shape_count = 1;
        b.position[2] = take_value(c, 1) - 0.5;
        r = ash_add_body(s, &b, NULL);
        break;
    }
    default: {
        double p[3];
        r = ash_sample(s, take_value(c, 1), take_value(c, 1), p, NULL);
        fz_check(r != ASH_OK || p[0] == p[0]);
        r = ASH_OK;
        break;
    }
    }
    fz_check(r == ASH_OK || ash_state_hash(s) == h); /* a failed call (a step: rolled back) left the state alone */
    if (r == ASH_OK) fz_check_finite(s); /* a successful call left every value finite */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    cursor c;
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int ops = 0, steps = 0;
    c.p = data; c.n = size;
    /* small sheets and few steps: one input must run in well under a second */
    d.nx = 2 + (int)(take(&c) % 5);
    d.ny = 2 + (int)(take(&c) % 5);
    d.max_level = (int)(take(&c) % 4);
    d.rule = (ash_rule)(take(&c) % 2);
    {   /* one byte: the integrator, coarsening with a short window and look-ahead, and
           self-collision (after every level-0 sub-step or twice a step) */
        unsigned mode = take(&c);
        d.integrator = (ash_integrator)(mode % 2);
        d.coarsen = (int)((mode >> 1) & 1);
        d.coarsen_steps = 1 + (int)((mode >> 2) % 3);
        d.coarsen_lookahead = (int)((mode >> 4) % 3);
        d.self_collision = (int)((mode >> 6) & 1);
        d.self_passes = (int)((mode >> 7) & 1) * 2;
    }
    d.split_angle = take_value(&c, 40);
    d.unsplit_angle = 0.4 * d.split_angle; /* NaN stays NaN: create refuses it */
    d.time_step = 1.0 / 60.0;
    d.substeps = (int)(take(&c) % 4); /* 0: automatic */
    if (ash_create(&d, &s) != ASH_OK) return 0;
    while (c.n > 0 && ops++ < 16) one_op(s, &c, &steps);
    ash_destroy(s);
    return 0;
}

#ifdef ASH_FUZZ_MAIN
#include "tests/fuzz/fuzz_main.h"
#endif
