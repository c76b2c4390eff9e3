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
    ash_desc d = ash_desc_default();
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
    ash_desc d = ash_desc_default();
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

TEST_SUITE(core)
{
    TEST(grid_indexing_round_trips);
    TEST(level_bytes_after_create);
    TEST(tree_insert_remove_inorder);
    TEST(tree_depth_is_logarithmic);
    TEST(levels_and_lists_after_refinement);
}
