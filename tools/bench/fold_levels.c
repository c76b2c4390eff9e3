/* fold_levels - where a scene refines and whether the refinement follows its folds.

       fold_levels SCENE.ini [--steps N] [--every K] [--set key=value ...]

   Runs the scene as ash_run does (tools/ash_scene.h) and every K steps prints, per level, the
   active points, how many of them are above their split angle S + l dS now (the sheet's area
   that the split test would refine at that moment), the largest crease angle, and the
   coarsenings so far. With --set adaptivity.max_level=4 it shows whether refinement stops by
   itself where the grid resolves the folds (no point at the last level above its angle) or
   only at the cap. Public API only: ash_point_crease_angle and ash_get_view. */
#define _POSIX_C_SOURCE 200809L
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void report(const ash_sheet *s, int step)
{
    ash_view v = ash_get_view(s);
    int count[ASH_MAX_LEVEL + 1] = {0}, above[ASH_MAX_LEVEL + 1] = {0}, k, l, top = ash_get_desc(s).max_level;
    double worst[ASH_MAX_LEVEL + 1] = {0};
    for (k = 0; k < v.count; k++) {
        double tol, a = ash_point_crease_angle(s, k, &tol);
        l = v.level[v.index[k]];
        count[l]++;
        if (a > tol) above[l]++;
        if (a > worst[l]) worst[l] = a;
    }
    printf("%5d %6d |", step, v.count);
    for (l = 0; l <= top; l++) printf(" %5d", count[l]);
    printf(" |");
    for (l = 0; l <= top; l++) printf(" %4d", above[l]);
    printf(" |");
    for (l = 0; l <= top; l++) printf(" %4.0f", worst[l]);
    printf(" | %lld\n", (long long)ash_get_stats(s).coarsenings_sum);
    fflush(stdout); /* long runs: each line as it comes */
}

int main(int argc, char **argv)
{
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    int steps = -1, every = 10, k;
    if (argc < 2 || argv[1][0] == '-') {
        fprintf(stderr, "usage: fold_levels SCENE.ini [--steps N] [--every K] [--set key=value ...]\n");
        return 2;
    }
    if (ashs_load(argv[1], &sc, &err) != ASHS_OK) { fprintf(stderr, "fold_levels: %s\n", err.text); return 1; }
    for (k = 2; k + 1 < argc; k += 2) {
        if (!strcmp(argv[k], "--steps")) steps = atoi(argv[k + 1]);
        else if (!strcmp(argv[k], "--every")) every = atoi(argv[k + 1]) > 0 ? atoi(argv[k + 1]) : 10;
        else if (!strcmp(argv[k], "--set")) {
            if (ashs_set_arg(sc, argv[k + 1]) != ASHS_OK) { fprintf(stderr, "fold_levels: %s\n", ashs_last_error(sc)); return 1; }
        } else { fprintf(stderr, "fold_levels: unknown option '%s'\n", argv[k]); return 2; }
    }
    if (ashs_build(sc, NULL, &w) != ASHS_OK) { fprintf(stderr, "fold_levels: %s\n", w.error); return 1; }
    if (steps < 0) steps = sc->run.steps;
    printf("%s: %d steps, %d sub-steps a step\n", argv[1], steps, ash_get_desc(w.sheet).substeps);
    printf(" step points | points per level L0.. | above S + l dS per level | largest angle per level (deg) | coarsenings\n");
    for (k = 1; k <= steps; k++) {
        ash_result r = ash_step(w.sheet);
        if (r != ASH_OK) { fprintf(stderr, "fold_levels: step %d: %s\n", k, ash_last_error(w.sheet)); return 1; }
        if (k % every == 0 || k == steps) report(w.sheet, k);
    }
    ashs_world_free(&w);
    ashs_free(sc);
    return 0;
}
