/* One accumulation type's throughput kernels for tools/bench.c: compiled once per ASH_ACCUM
   value with ASH_STATIC, so four implementations live in one benchmark binary. */
#define _POSIX_C_SOURCE 200809L
#define ASH_STATIC
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <time.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define NAME(x) CAT(x, ASH_ACCUM)

static double bk_now(void *u)
{
    struct timespec t;
    (void)u;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); /* CPU time: the machine is shared */
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ns per spring evaluation per sub-step on a uniform 73 x 73 sheet (level 3), median of reps;
   *evals_per_substep: spring evaluations in one sub-step (each spring is felt from both ends).
   time_step > 0 replaces the default 1/60 s (fewer sub-steps per step, for the tiny run). */
double NAME(bench_uniform_ns_)(int rule, int steps, int reps, double time_step, double *evals_per_substep)
{
    double best[32], med;
    int r, k, i, n = reps < 32 ? reps : 32;
    for (r = 0; r < n; r++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        double t0;
        long long ev = 0, sub = 0;
        d.start_level = 3; d.adaptive = 0; d.rule = (ash_rule)rule; d.clock = bk_now;
        if (time_step > 0) d.time_step = time_step;
        if (ash_create(&d, &s) != ASH_OK) return -1;
        for (i = 0; i < 10; i++) ash_clamp(s, i, 9, NULL, NULL);
        t0 = bk_now(NULL);
        for (k = 0; k < steps; k++) { ash_step(s); ev += ash_get_stats(s).spring_evals; sub += ash_get_stats(s).substeps; }
        best[r] = (bk_now(NULL) - t0) / (double)ev * 1e9;
        if (evals_per_substep) *evals_per_substep = sub > 0 ? (double)ev / (double)sub : 0;
        ash_destroy(s);
    }
    for (r = 1; r < n; r++) { double v = best[r]; for (k = r; k > 0 && best[k - 1] > v; k--) best[k] = best[k - 1]; best[k] = v; }
    med = best[n / 2];
    return med;
}

/* ns per spring evaluation per sub-step of a 10 x 10 sheet with one refined patch, in a grid
   with `room` levels of room: the active tree keeps it flat as the grid grows. */
double NAME(bench_room_ns_)(int room, int steps, int reps)
{
    double v[32];
    int r, k, n = reps < 32 ? reps : 32;
    for (r = 0; r < n; r++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        double t0;
        long long ev = 0;
        d.max_level = room; d.initial_room = room; d.adaptive = 0; d.clock = bk_now;
        if (ash_create(&d, &s) != ASH_OK) return -1;
        ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 2);
        ash_clamp(s, 0, 9, NULL, NULL); ash_clamp(s, 9, 9, NULL, NULL);
        t0 = bk_now(NULL);
        for (k = 0; k < steps; k++) { ash_step(s); ev += ash_get_stats(s).spring_evals; }
        v[r] = (bk_now(NULL) - t0) / (double)ev * 1e9;
        ash_destroy(s);
    }
    for (r = 1; r < n; r++) { double x = v[r]; for (k = r; k > 0 && v[k - 1] > x; k--) v[k] = v[k - 1]; v[k] = x; }
    return v[n / 2];
}
