/* Two code paths that must give the same bits: the thin-feature test through the leaf hash and
   through the filtered list of near leaves (ash__features_vs_sheet). This file compiles its own
   static copy of the implementation (ASH_STATIC) to switch between them. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define ASH_STATIC
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>
#include <string.h>

/* A cloth dropped over four poles at seeded random places (radius 0 to 2 cm), stepped with
   the given feature path; the state hash every 5 steps into h. */
static int poles_run(unsigned seed, int scan_limit, int steps, uint64_t *h)
{
    ash_desc d = ash_desc_default();
    ash_body_desc bd = ash_body_desc_default();
    ash_shape poles[4];
    ash_sheet *s;
    int k;
    d.origin[0] = -0.5; d.origin[1] = -0.5; d.origin[2] = 0.4;
    d.max_level = 2;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    s->feature_scan = scan_limit;
    srand(seed);
    memset(poles, 0, sizeof poles);
    for (k = 0; k < 4; k++) {
        poles[k].type = ASH_SHAPE_CYLINDER;
        poles[k].center[0] = 0.7 * (rand() / (double)RAND_MAX - 0.5);
        poles[k].center[1] = 0.7 * (rand() / (double)RAND_MAX - 0.5);
        poles[k].center[2] = 0.175;
        poles[k].radius = 0.02 * rand() / (double)RAND_MAX;
        poles[k].half_height = 0.175;
    }
    bd.shapes = poles;
    bd.shape_count = 4;
    if (ash_add_body(s, &bd, NULL) != ASH_OK) { ash_destroy(s); return 0; }
    for (k = 0; k < steps; k++) {
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return 0; }
        if (k % 5 == 4) h[k / 5] = ash_state_hash(s);
    }
    ash_destroy(s);
    return 1;
}

static void thin_features_list_and_hash_agree(void)
{
    unsigned seed;
    for (seed = 1; seed <= 3; seed++) {
        uint64_t a[8], b[8];
        int k;
        ENSURE(poles_run(seed, 0, 40, a));
        ENSURE(poles_run(seed, 1 << 30, 40, b));
        for (k = 0; k < 8; k++) ENSURE_MSG(a[k] == b[k], "seed %u: the two feature paths differ at step %d", seed, 5 * k + 5);
    }
    test_note("3 seeded pole layouts, 40 steps each: the hash and the near-leaf list give the same state at every 5th step");
}

TEST_SUITE(paths)
{
    TEST_SLOW(thin_features_list_and_hash_agree); /* 4 s, 16 s under ASan */
}
