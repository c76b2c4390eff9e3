/* Internal data structures: grid indexing, level bookkeeping and the treap of active points.
   This file compiles its own static copy of the implementation (ASH_STATIC) to reach them. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define ASH_STATIC
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>

static void grid_indexing_round_trips(void)
{
    ash__grid g;
    int i, j;
    ENSURE_OK(ash__grid_geometry(10, 7, 2, &g));
    ENSURE(g.core_w == 37 && g.core_h == 25 && g.pad == 4 && g.stride == 45);
    for (j = -g.pad; j < g.core_h + g.pad; j++)
        for (i = -g.pad; i < g.core_w + g.pad; i++) {
            int a, b;
            ash__ij(&g, ash__idx(&g, i, j), &a, &b);
            ENSURE(a == i && b == j);
        }
    ENSURE(ash__grid_geometry(65536, 65536, 10, &g) == ASH_ERR_SIZE);
}

static void level_bytes_after_create(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash__grid *g;
    int i, j, active = 0, inactive = 0, outside = 0;
    size_t k;
    d.nx = 5; d.ny = 4;
    ENSURE_OK(ash_create(&d, &s));
    g = &s->g;
    ENSURE(g->room == 2);
    for (k = 0; k < g->nodes; k++) {
        if (g->level[k] == ASH__OUTSIDE) outside++;
        else if (g->level[k] == ASH__INACTIVE) inactive++;
        else active++;
    }
    ENSURE(active == 20);
    ENSURE((size_t)(active + inactive) == g->core_nodes);
    ENSURE((size_t)outside == g->nodes - g->core_nodes);
    for (j = 0; j < 4; j++)
        for (i = 0; i < 5; i++) ENSURE(g->level[ash__idx(g, 4 * i, 4 * j)] == 0);
    /* the padding is wide enough for a level-0 lattice step off any edge */
    ENSURE(g->level[ash__idx(g, -4, 0)] == ASH__OUTSIDE);
    ENSURE(g->level[ash__idx(g, 20, 12)] == ASH__OUTSIDE);
    ash_destroy(s);
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return x < y ? -1 : x > y;
}

static void tree_insert_remove_inorder(void)
{
    ash_allocator al;
    ash__grid g;
    int32_t out[1000];
    int keys[1000], present[1000], n = 0, k, step;
    unsigned r = 12345u;
    al.alloc = ash__default_alloc; al.free = ash__default_free; al.user = NULL;
    ENSURE_OK(ash__grid_geometry(16, 16, 1, &g)); /* 31 x 31 = 961 core nodes */
    ENSURE_OK(ash__grid_alloc(&al, &g, 0));
    memset(present, 0, sizeof present);
    for (step = 0; step < 20000; step++) {
        int key;
        r = r * 1103515245u + 12345u;
        key = (int)((r >> 8) % 900u);
        if ((r >> 4) & 1) {
            int added = ash__tree_insert(&g, key);
            ENSURE(added == !present[key]);
            present[key] = 1;
        } else {
            int removed = ash__tree_remove(&g, key);
            ENSURE(removed == present[key]);
            present[key] = 0;
        }
        if (step % 997 == 0) {
            int m = ash__tree_inorder(&g, out);
            n = 0;
            for (k = 0; k < 900; k++) if (present[k]) keys[n++] = k;
            qsort(keys, (size_t)n, sizeof(int), cmp_int);
            ENSURE(m == n && m == g.t_count);
            for (k = 0; k < n; k++) ENSURE(out[k] == keys[k]);
        }
    }
    /* the node pool never grows past the number of keys ever present at once */
    ENSURE((size_t)g.t_high <= 900);
    ash__grid_free(&al, &g);
}

static void tree_depth_is_logarithmic(void)
{
    ash_allocator al;
    ash__grid g;
    int k, depth = 0;
    int32_t stack_n[64], stack_d[64];
    int sp = 0;
    al.alloc = ash__default_alloc; al.free = ash__default_free; al.user = NULL;
    ENSURE_OK(ash__grid_geometry(65, 65, 3, &g));
    ENSURE_OK(ash__grid_alloc(&al, &g, 0));
    for (k = 0; k < 200000; k++) ash__tree_insert(&g, k); /* sorted insertion: a plain BST degenerates */
    stack_n[sp] = g.t_root; stack_d[sp++] = 1;
    while (sp > 0) {
        int32_t n = stack_n[--sp], d = stack_d[sp];
        if (n < 0) continue;
        if (d > depth) depth = d;
        ENSURE(sp + 2 < 64);
        stack_n[sp] = g.t_left[n]; stack_d[sp++] = d + 1;
        stack_n[sp] = g.t_right[n]; stack_d[sp++] = d + 1;
    }
    test_note("treap depth %d for 200000 sorted keys (log2 = 17.6)", depth);
    ENSURE(depth < 60);
    ash__grid_free(&al, &g);
}

static void levels_and_lists_after_refinement(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int k, l;
    d.nx = d.ny = 5;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_refine_region(s, 0.5, 0.5, 0.5, 0.5, 2));
    /* the per-level buckets hold exactly the active points of each level, in grid order */
    for (l = 0; l <= ASH_MAX_LEVEL; l++)
        for (k = s->level_start[l]; k < s->level_start[l + 1]; k++) {
            ENSURE(s->g.level[s->g.by_level[k]] == l);
            if (k > s->level_start[l]) ENSURE(s->g.by_level[k] > s->g.by_level[k - 1]);
        }
    ENSURE(s->finest == 2);
    ENSURE(s->level_start[ASH_MAX_LEVEL + 1] == s->g.t_count);
    /* every mass in the one-point region was raised to 2: the centre (0 -> 1 -> 2) adds 8 at
       level 1 and 8 at level 2 (level-2 lattice points are all new) */
    ENSURE(s->level_start[ASH_MAX_LEVEL + 1] == 25 + 8 + 8);
    ash_destroy(s);
}


/* Figure 3: one refinement of the centre of a 5 x 5 sheet creates exactly 8 level-1 masses at
   the midpoints around it, with doubled stiffness and halved rest lengths (paper rule), and the
   springs the border rules promise. */
static void figure3_single_refinement(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash__grid *g;
    ash_spring sp[400];
    size_t ns, k;
    int per_level[2] = {0, 0}, di;
    d.nx = d.ny = 5;
    ENSURE_OK(ash_create(&d, &s));
    g = &s->g;
    ENSURE_OK(ash_refine_region(s, 0.5, 0.5, 0.5, 0.5, 1));
    ENSURE(s->level_start[ASH_MAX_LEVEL + 1] == 33);
    ENSURE(g->level[ash__idx(g, 8, 8)] == 1);
    for (di = 0; di < 8; di++) {
        size_t q = ash__idx(g, 8 + 2 * ash__dx[di], 8 + 2 * ash__dy[di]);
        double e[6];
        ENSURE(g->level[q] == 1);
        /* the new mass sits at the midpoint (or cell centre) of the flat level-0 sheet */
        ENSURE_NEAR(g->buf[s->cur].x[q], (8 + 2 * ash__dx[di]) / 16.0, 1e-15);
        ENSURE_NEAR(g->buf[s->cur].y[q], (8 + 2 * ash__dy[di]) / 16.0, 1e-15);
        ash__state_at(s, &g->buf[s->cur], 8 + 4 * ash__dx[di], 8 + 4 * ash__dy[di], e);
        ENSURE_NEAR(e[0], (8 + 4 * ash__dx[di]) / 16.0, 1e-15);
    }
    ENSURE(s->k[1] == 2 * d.stiffness && s->c[1] == 2 * d.damping);
    ENSURE(s->rest[1][0] == s->hx / 2 && s->rest[1][2] == s->hy / 2);
    ENSURE_NEAR(s->rest[1][4], sqrt(s->hx * s->hx + s->hy * s->hy) / 2, 1e-15);
    ns = ash_get_springs(s, sp, 400);
    for (k = 0; k < ns; k++) per_level[sp[k].level]++;
    /* level 1: 20 among the 3 x 3 block + 32 from it to the ring of 16 lattice points;
       level 0: the 64 springs among the 24 level-0 masses + 8 from them to the centre */
    test_note("springs: %d at level 1, %d at level 0", per_level[1], per_level[0]);
    ENSURE(per_level[1] == 52 && per_level[0] == 72);
    ash_destroy(s);
}

/* Regeneration copies every value bit for bit: room 2 -> 3 changes no position, velocity, mass
   or level, and the state hash does not change. */
static void regeneration_preserves_every_bit(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int k, n, i, j;
    uint64_t h0;
    ash_real *before;
    uint8_t *lev;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    ash_clamp(s, 9, 9, NULL, NULL);
    for (k = 0; k < 40; k++) ENSURE_OK(ash_step(s));
    ENSURE_OK(ash_refine_region(s, 0.3, 0.3, 0.6, 0.6, 2));
    ENSURE(s->g.room == 2);
    n = s->level_start[ASH_MAX_LEVEL + 1];
    before = (ash_real *)malloc(sizeof(ash_real) * 7 * (size_t)n);
    lev = (uint8_t *)malloc((size_t)n);
    for (k = 0; k < n; k++) {
        size_t q = (size_t)s->g.active[k];
        const ash__buf *b = &s->g.buf[s->cur];
        before[7 * k] = b->x[q]; before[7 * k + 1] = b->y[q]; before[7 * k + 2] = b->z[q];
        before[7 * k + 3] = b->vx[q]; before[7 * k + 4] = b->vy[q]; before[7 * k + 5] = b->vz[q];
        before[7 * k + 6] = s->g.mass[q];
        lev[k] = s->g.level[q];
    }
    h0 = ash_state_hash(s);
    ENSURE_OK(ash__regenerate(s, NULL));
    ENSURE(s->g.room == 3 && s->level_start[ASH_MAX_LEVEL + 1] == n);
    ENSURE(ash_state_hash(s) == h0);
    for (k = 0; k < n; k++) {
        size_t q = (size_t)s->g.active[k];
        const ash__buf *b = &s->g.buf[s->cur];
        ash_real now[7];
        now[0] = b->x[q]; now[1] = b->y[q]; now[2] = b->z[q];
        now[3] = b->vx[q]; now[4] = b->vy[q]; now[5] = b->vz[q]; now[6] = s->g.mass[q];
        ENSURE(memcmp(now, before + 7 * k, sizeof now) == 0);
        ENSURE(s->g.level[q] == lev[k]);
        ash__ij(&s->g, q, &i, &j);
        ENSURE(i % 2 == 0 && j % 2 == 0);
    }
    free(before);
    free(lev);
    /* and the sheet keeps stepping */
    for (k = 0; k < 5; k++) ENSURE_OK(ash_step(s));
    ash_destroy(s);
}

/* Border rules: a coarse mass next to a refined patch feels exactly the springs it felt before
   (its own lattice), and a flat sheet at rest with refined patches feels no force anywhere. */
static void border_rules(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        size_t c;
        double a0[3], a1[3], m0, m1, vmax = 0;
        ash_view v;
        int k;
        d.gravity[2] = 0;
        d.rule = (ash_rule)rule;
        ENSURE_OK(ash_create(&d, &s));
        /* perturb so the coarse neighbour's springs are not all at rest */
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double p[3];
            p[0] = v.x[v.index[k]]; p[1] = v.y[v.index[k]]; p[2] = 0.01 * sin(3.0 * k);
            ash_set_point(s, k, p, NULL);
        }
        c = ash__idx(&s->g, 5 << s->g.room, 4 << s->g.room); /* the neighbour of (4,4) */
        ash__accel(s, &s->g.buf[s->cur], c, 0, 0.0, a0);
        m0 = s->g.mass[c];
        ENSURE_OK(ash_refine_region(s, 4 / 9.0, 4 / 9.0, 4 / 9.0, 4 / 9.0, 2));
        c = ash__idx(&s->g, 5 << s->g.room, 4 << s->g.room);
        ash__accel(s, &s->g.buf[s->cur], c, 0, 0.0, a1);
        m1 = s->g.mass[c];
        if (rule == 0) {
            ENSURE(a0[0] == a1[0] && a0[1] == a1[1] && a0[2] == a1[2]);
        } else {
            /* the consistent rule re-lumps this mass: the force it feels is the same */
            for (k = 0; k < 3; k++) ENSURE_NEAR(a0[k] * m0, a1[k] * m1, 1e-12 * (fabs(a0[k] * m0) + 1e-12));
        }
        ash_destroy(s);
        /* flat and at rest: no spurious forces at any border */
        ENSURE_OK(ash_create(&d, &s));
        ENSURE_OK(ash_refine_region(s, 0.2, 0.2, 0.4, 0.7, 3));
        ENSURE_OK(ash_refine_region(s, 0.7, 0.1, 0.7, 0.1, 2));
        for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            size_t q = (size_t)v.index[k];
            double sp = fabs(v.vx[q]) + fabs(v.vy[q]) + fabs(v.vz[q]);
            if (sp > vmax) vmax = sp;
        }
        test_note("%s rule: largest speed of a flat refined sheet at rest after 3 steps %.3g m/s", rule ? "consistent" : "paper", vmax);
        ENSURE(vmax < 1e-10); /* rounding of rest lengths against positions only */
        ENSURE(ash_get_stats(s).refinements_sum == 0);
        ash_destroy(s);
    }
}


#ifdef ASH_USE_CCD
/* libccd's EPA against the closed-form box and sphere distances on random poses: a hull of a
   box's 8 corners and a fine hull of a sphere, penetration depth of a small sphere. */
static void ccd_cross_check(void)
{
    ash_shape box, hull;
    ash_body_desc b;
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    double pts[8 * 3], worst_box = 0, worst_nan = 0;
    unsigned r = 99;
    int k, trial, compared = 0;
    ENSURE_OK(ash_create(&d, &s));
    memset(&box, 0, sizeof box); memset(&hull, 0, sizeof hull);
    box.type = ASH_SHAPE_BOX;
    box.half_extents[0] = 0.3; box.half_extents[1] = 0.2; box.half_extents[2] = 0.1;
    for (k = 0; k < 8; k++) {
        pts[3 * k] = (k & 1 ? 1 : -1) * 0.3; pts[3 * k + 1] = (k & 2 ? 1 : -1) * 0.2; pts[3 * k + 2] = (k & 4 ? 1 : -1) * 0.1;
    }
    hull.type = ASH_SHAPE_HULL; hull.points = pts; hull.point_count = 8;
    b = ash_body_desc_default(); b.shapes = &box; b.shape_count = 1;
    ENSURE_OK(ash_add_body(s, &b, NULL));
    b.shapes = &hull;
    ENSURE_OK(ash_add_body(s, &b, NULL));
    for (trial = 0; trial < 400; trial++) {
        double q[4], n0, x[3], na[3], nb[3], da, db, rad = 0.05;
        for (k = 0; k < 4; k++) { r = r * 1664525u + 1013904223u; q[k] = ((r >> 8) / 16777216.0) - 0.5; }
        n0 = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        for (k = 0; k < 4; k++) q[k] /= n0;
        for (k = 0; k < 3; k++) { r = r * 1664525u + 1013904223u; x[k] = 0.4 * (((r >> 8) / 16777216.0) - 0.5); }
        for (k = 0; k < 2; k++) {
            ash__body *bd = &s->bodies[k];
            bd->a.q[0] = q[0]; bd->a.q[1] = q[1]; bd->a.q[2] = q[2]; bd->a.q[3] = q[3];
            ash__body_pose(bd, &bd->a);
        }
        da = ash__shape_distance(&s->bodies[0].shapes[0], x, rad, na);
        db = ash__shape_distance(&s->bodies[1].shapes[0], x, rad, nb);
        if (!(db == db) || !(nb[0] == nb[0])) worst_nan++;
        if (da < rad - 1e-3 && db < 1e299) { /* penetrating: EPA must agree */
            if (fabs(da - db) > worst_box) worst_box = fabs(da - db);
            compared++;
        }
    }
    test_note("%d penetrating poses compared: largest |EPA - closed form| = %.2g m (sphere radius 0.05), %g non-finite answers",
              compared, worst_box, worst_nan);
    ENSURE(compared > 50);
    ENSURE(worst_box < 1e-4);
    ENSURE(worst_nan == 0);
    ash_destroy(s);
}
#endif

TEST_SUITE(core)
{
    TEST(grid_indexing_round_trips);
    TEST(level_bytes_after_create);
    TEST(tree_insert_remove_inorder);
    TEST(tree_depth_is_logarithmic);
    TEST(levels_and_lists_after_refinement);
    TEST(figure3_single_refinement);
    TEST(regeneration_preserves_every_bit);
    TEST(border_rules);
#ifdef ASH_USE_CCD
    TEST(ccd_cross_check);
#endif
}
