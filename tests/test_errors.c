/* Bad input: every entry point rejects wrong values with its specific code and leaves the
   sheet exactly as it was; allocation failure is injected at every allocation. */
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>
#include <string.h>

/* An allocator that fails the n-th allocation from now and counts what is outstanding. */
typedef struct { long countdown; long live; size_t bytes; } fail_alloc;
static void *fa_alloc(void *u, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    void *p;
    if (f->countdown == 0) return NULL;
    if (f->countdown > 0) f->countdown--;
    p = malloc(n);
    if (p) { f->live++; f->bytes += n; }
    return p;
}
static void fa_free(void *u, void *p, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    if (!p) return;
    f->live--;
    f->bytes -= n;
    free(p);
}


static void create_rejects_non_finite_and_out_of_range(void)
{
    double bad[3];
    int v, field, tried = 0;
    ash_sheet *s = (ash_sheet *)1;
    bad[0] = nan(""); bad[1] = HUGE_VAL; bad[2] = -HUGE_VAL;
    ENSURE(ash_create(NULL, &s) == ASH_ERR_NULL);
    for (field = 0; field < 14; field++)
        for (v = 0; v < 3; v++) {
            ash_desc d = ash_desc_default();
            double *f[14];
            f[0] = &d.size_x; f[1] = &d.size_y; f[2] = &d.mass; f[3] = &d.stiffness; f[4] = &d.damping;
            f[5] = &d.time_step; f[6] = &d.split_angle; f[7] = &d.split_angle_step; f[8] = &d.thickness;
            f[9] = &d.drag; f[10] = &d.gravity[1]; f[11] = &d.origin[2]; f[12] = &d.axis_u[0]; f[13] = &d.axis_v[2];
            *f[field] = bad[v];
            s = (ash_sheet *)1;
            ENSURE_MSG(ash_create(&d, &s) == ASH_ERR_NOT_FINITE && s == NULL, "field %d value %g", field, bad[v]);
            tried++;
        }
    {
        struct { const char *what; int code; } cases[16];
        int n = 0, k;
        for (k = 0; k < 13; k++) {
            ash_desc d = ash_desc_default();
            switch (k) {
            case 0: d.mass = -1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative mass"; break;
            case 1: d.mass = 0; cases[n].code = ASH_ERR_RANGE; cases[n].what = "zero mass"; break;
            case 2: d.size_x = 0; cases[n].code = ASH_ERR_RANGE; cases[n].what = "zero size"; break;
            case 3: d.size_y = -2; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative size"; break;
            case 4: d.nx = 1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "nx = 1"; break;
            case 5: d.ny = -5; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative ny"; break;
            case 6: d.nx = 100000; cases[n].code = ASH_ERR_SIZE; cases[n].what = "nx too large"; break;
            case 7: d.nx = d.ny = 60000; d.max_level = 3; cases[n].code = ASH_ERR_SIZE; cases[n].what = "grid overflows"; break;
            case 8: d.max_level = ASH_MAX_LEVEL + 1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "max_level too large"; break;
            case 9: d.max_level = -1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative max_level"; break;
            case 10: d.stiffness = 1e7; d.substeps = 1; cases[n].code = ASH_ERR_UNSTABLE; cases[n].what = "unstable step"; break;
            case 11: d.integrator = ASH_IMPLICIT_EULER; cases[n].code = ASH_OK; /* CG when no CHOLMOD */
                cases[n].what = "implicit accepted with or without CHOLMOD"; break;
            default: d.axis_u[0] = 2; cases[n].code = ASH_ERR_RANGE; cases[n].what = "axis not unit"; break;
            }
            s = NULL;
            ENSURE_MSG((int)ash_create(&d, &s) == cases[n].code, "%s", cases[n].what);
            if (s) ash_destroy(s);
            n++;
            tried++;
        }
    }
    test_note("%d bad descs rejected with their codes", tried);
}

static void sheet_calls_reject_bad_input_and_keep_state(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    uint64_t h;
    double nanv = nan(""), p[3] = {0, 0, 0}, q[3];
    int k, tried = 0;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    for (k = 0; k < 20; k++) ENSURE_OK(ash_step(s));
    h = ash_state_hash(s);
#define BAD(call, code) do { ENSURE_MSG((call) == (code), "%s", #call); ENSURE_MSG(ash_state_hash(s) == h, "state changed by %s", #call); \
    ENSURE(ash_last_error(s)[0] != 0 || (code) == ASH_ERR_NULL); tried++; } while (0)
    BAD(ash_clamp(s, -1, 0, NULL, NULL), ASH_ERR_RANGE);
    BAD(ash_clamp(s, 0, 10, NULL, NULL), ASH_ERR_RANGE);
    BAD(ash_clamp(NULL, 0, 0, NULL, NULL), ASH_ERR_NULL);
    BAD(ash_unclamp(s, 5, 5), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, nanv, 0, 1, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0, 0, HUGE_VAL, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0, -HUGE_VAL, 1, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0.6, 0, 0.5, 1, 1), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, -0.1, 0, 0.5, 1, 1), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, 0, 0, 1, 1, 4), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, 0, 0, 1, 1, -1), ASH_ERR_RANGE);
    BAD(ash_refine_region(NULL, 0, 0, 1, 1, 1), ASH_ERR_NULL);
    q[0] = nanv; q[1] = 0; q[2] = 0;
    BAD(ash_set_point(s, 0, q, NULL), ASH_ERR_NOT_FINITE);
    q[0] = 0; q[1] = HUGE_VAL;
    BAD(ash_set_point(s, 0, p, q), ASH_ERR_NOT_FINITE);
    BAD(ash_set_point(s, -1, p, NULL), ASH_ERR_RANGE);
    BAD(ash_set_point(s, 100000, p, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, nanv, 0.5, q, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, 1.5, 0.5, q, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, 0.5, 0.5, NULL, NULL), ASH_ERR_NULL);
    BAD(ash_get_mesh(s, NULL), ASH_ERR_NULL);
    {
        int w, hh;
        uint8_t small[4];
        BAD(ash_get_cell_levels(s, small, 4, &w, &hh), ASH_ERR_RANGE);
    }
    BAD(ash_step(NULL), ASH_ERR_NULL);
#undef BAD
    test_note("%d bad calls rejected with the state hash unchanged", tried);
    ash_destroy(s);
}

/* A step above the stability bound (check disabled) blows up; the step that produces a
   non-finite value is rolled back and reported. */
static void diverging_step_is_rolled_back(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    int k;
    uint64_t h = 0;
    ash_result r = ASH_OK;
    d.stiffness = 1e6;
    d.substeps = 1;
    d.check_stability = 0;
    d.adaptive = 0;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    for (k = 0; k < 2000 && r == ASH_OK; k++) {
        h = ash_state_hash(s);
        r = ash_step(s);
    }
    test_note("diverged at step %d: %s", k, ash_last_error(s));
    ENSURE(r == ASH_ERR_DIVERGED);
    ENSURE(ash_state_hash(s) == h);
    ash_destroy(s);
    d.check_stability = 1;
    ENSURE(ash_create(&d, &s) == ASH_ERR_UNSTABLE);
}

/* Allocation failure at every allocation of a create, a refinement that regenerates the grid,
   and a step that refines: an error is returned, nothing leaks, the state is intact. */
static void allocation_failure_everywhere(void)
{
    long n;
    int failures = 0;
    for (n = 0; n < 64; n++) {
        fail_alloc fa = {0, 0, 0};
        ash_desc d = ash_desc_default();
        ash_sheet *s = NULL;
        ash_result r;
        fa.countdown = n;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        r = ash_create(&d, &s);
        if (r == ASH_OK) { ash_destroy(s); ENSURE(fa.live == 0 && fa.bytes == 0); break; }
        ENSURE(r == ASH_ERR_NOMEM && s == NULL);
        ENSURE_MSG(fa.live == 0 && fa.bytes == 0, "create failing at allocation %ld leaked %ld blocks", n, fa.live);
        failures++;
    }
    for (n = 0; n < 64; n++) {
        fail_alloc fa = {-1, 0, 0};
        ash_desc d = ash_desc_default();
        ash_sheet *s = NULL;
        ash_result r;
        uint64_t h;
        int k;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        ENSURE_OK(ash_create(&d, &s));
        for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s));
        h = ash_state_hash(s);
        fa.countdown = n;
        r = ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 3); /* room 2 -> 3 regenerates */
        if (r == ASH_OK) {
            ash_destroy(s);
            ENSURE(fa.live == 0);
            break;
        }
        ENSURE(r == ASH_ERR_NOMEM);
        ENSURE_MSG(ash_state_hash(s) == h, "refinement failing at allocation %ld changed the state", n);
        fa.countdown = -1;
        for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s)); /* and the sheet still works */
        ash_destroy(s);
        ENSURE_MSG(fa.live == 0, "leak after refinement failure %ld", n);
        failures++;
    }
    for (n = 0; n < 64; n++) {
        fail_alloc fa = {-1, 0, 0};
        ash_desc d = ash_desc_default();
        ash_sheet *s = NULL;
        ash_result r = ASH_OK;
        uint64_t h = 0;
        int k, i;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        d.split_angle = 5; d.split_angle_step = 2; /* refines fast, to level 3 */
        d.nx = d.ny = 5;
        ENSURE_OK(ash_create(&d, &s));
        for (i = 0; i < 5; i++) ash_clamp(s, i, 4, NULL, NULL);
        fa.countdown = n;
        for (k = 0; k < 40 && r == ASH_OK; k++) {
            h = ash_state_hash(s);
            r = ash_step(s);
        }
        if (r == ASH_OK) { ash_destroy(s); ENSURE(fa.live == 0); break; }
        ENSURE(r == ASH_ERR_NOMEM);
        ENSURE_MSG(ash_state_hash(s) == h, "step failing at allocation %ld changed the state", n);
        ash_destroy(s);
        ENSURE(fa.live == 0);
        failures++;
    }
    test_note("%d injected allocation failures: each returned NOMEM, no leak, state intact", failures);
    ENSURE(failures >= 3);
}

TEST_SUITE(errors)
{
    TEST(create_rejects_non_finite_and_out_of_range);
    TEST(sheet_calls_reject_bad_input_and_keep_state);
    TEST(diverging_step_is_rolled_back);
    TEST(allocation_failure_everywhere);
}
