/* Implicit against explicit Euler at equal error, on a sheet hanging from its two top corners
   (no adaptive refinement, so both integrate the same points). Error: the largest distance of
   any point from a reference run (explicit Euler at 8x its smallest stable sub-step count), over
   every step end of `seconds` simulated seconds. Cost: CPU seconds per simulated second.
   Explicit runs at 1, 2 and 4 times its smallest stable count n0; implicit at 1, 2, 4, ... solves
   per step of 1/60 s, until it costs more than explicit at n0. Explicit cannot go below n0 (it
   diverges), so for any accepted error above its error at n0 it costs its n0 run; implicit
   beats it for an accepted error e when an implicit run with error <= e is cheaper. The
   report gives, per scene, the most accurate implicit run that is still cheaper than explicit
   at n0 (the error from which implicit wins, its step and speed ratio) and the one-solve-per-
   frame run.

   make bench-implicit   (or: build/bench_implicit [--seconds S] [--csv FILE])
   Scenes: the paper's 10 x 10 sheet (k = 100 N/m), the same 100x stiffer, and the 10 x 10
   sheet refined everywhere to level 2 (37 x 37 masses; level-2 springs under the paper's
   rule are 4x stiffer). */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct scene { const char *name; double stiffness; int level; } scene;

typedef struct run {
    int steps;
    double *pos; /* 3 per point per step end */
    int points;
    double cpu;  /* s */
    ash_stats st;
} run;

static double cpu_now(void) { return (double)clock() / CLOCKS_PER_SEC; }

static ash_sheet *make_sheet(const scene *sc, ash_integrator integ, int substeps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int l;
    d.integrator = integ;
    d.substeps = substeps;
    d.stiffness = sc->stiffness;
    d.adaptive = 0;
    d.max_level = sc->level;
    d.initial_room = sc->level;
    d.check_stability = 0; /* the reference is well inside the bound; n0 itself is resolved below */
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    for (l = 1; l <= sc->level; l++)
        if (ash_refine_region(s, 0, 0, 1, 1, l) != ASH_OK) { ash_destroy(s); return NULL; }
    if (ash_clamp(s, 0, d.ny - 1, NULL, NULL) != ASH_OK || ash_clamp(s, d.nx - 1, d.ny - 1, NULL, NULL) != ASH_OK) {
        ash_destroy(s);
        return NULL;
    }
    return s;
}

/* Runs `steps` steps, keeping every point's position at every step end. */
static int do_run(const scene *sc, ash_integrator integ, int substeps, int steps, run *out)
{
    ash_sheet *s = make_sheet(sc, integ, substeps);
    ash_view v;
    int n, k;
    double c0;
    if (!s) return 0;
    v = ash_get_view(s);
    out->steps = steps;
    out->points = v.count;
    out->pos = (double *)malloc(sizeof(double) * 3 * (size_t)v.count * (size_t)steps);
    if (!out->pos) { ash_destroy(s); return 0; }
    out->cpu = 0;
    for (n = 0; n < steps; n++) {
        double *p = out->pos + 3 * (size_t)v.count * (size_t)n;
        c0 = cpu_now();
        if (ash_step(s) != ASH_OK) { fprintf(stderr, "%s: %s\n", sc->name, ash_last_error(s)); ash_destroy(s); return 0; }
        out->cpu += cpu_now() - c0;
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            int i = v.index[k];
            p[3 * k] = v.x[i]; p[3 * k + 1] = v.y[i]; p[3 * k + 2] = v.z[i];
        }
    }
    out->st = ash_get_stats(s);
    ash_destroy(s);
    return 1;
}

static double max_error(const run *a, const run *ref)
{
    size_t k, n = 3 * (size_t)a->points * (size_t)a->steps;
    double worst = 0;
    for (k = 0; k < n; k += 3) {
        double dx = a->pos[k] - ref->pos[k], dy = a->pos[k + 1] - ref->pos[k + 1], dz = a->pos[k + 2] - ref->pos[k + 2];
        double e = sqrt(dx * dx + dy * dy + dz * dz);
        if (!(e <= worst)) worst = e; /* NaN counts as worst */
    }
    return worst;
}

static int smallest_stable(const scene *sc)
{
    ash_desc d = ash_desc_paper();
    d.stiffness = sc->stiffness;
    d.max_level = sc->level;
    return (int)ceil(d.time_step / (0.9 * ash_stable_substep(&d)));
}

int main(int argc, char **argv)
{
    static const scene scenes[] = {
        {"10x10, k = 100 N/m", 100.0, 0},
        {"10x10, k = 1e4 N/m", 1e4, 0},
        {"37x37 (level 2 everywhere), k = 100 N/m", 100.0, 2},
    };
    double seconds = 1.0;
    const char *csv_path = NULL;
    FILE *csv = NULL;
    size_t q;
    int a;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--seconds") && a + 1 < argc) seconds = atof(argv[++a]);
        else if (!strcmp(argv[a], "--csv") && a + 1 < argc) csv_path = argv[++a];
        else { fprintf(stderr, "usage: %s [--seconds S] [--csv FILE]\n", argv[0]); return 2; }
    }
    if (csv_path && !(csv = fopen(csv_path, "w"))) { perror(csv_path); return 1; }
    if (csv) fprintf(csv, "scene,integrator,substeps,step_s,max_error_m,cpu_s_per_sim_s,factorizations\n");
#ifdef ASH_USE_CHOLMOD
    printf("implicit solves: CHOLMOD (simplicial, single-threaded)\n");
#else
    printf("implicit solves: built-in conjugate gradient (no ASH_USE_CHOLMOD)\n");
#endif
    for (q = 0; q < sizeof scenes / sizeof scenes[0]; q++) {
        const scene *sc = &scenes[q];
        int steps = (int)(seconds * 60.0 + 0.5), n0 = smallest_stable(sc), m, best_m = 0;
        run ref, ex[3], im;
        double ex_err[3], ex_cost[3], best_cost = 0, best_err = 0, one_err = 0, one_cost = 0;
        memset(&ref, 0, sizeof ref);
        if (!do_run(sc, ASH_EXPLICIT_EULER, 8 * n0, steps, &ref)) return 1;
        printf("\n%s, %d points, %g s simulated; reference: explicit, %d sub-steps per 1/60 s step\n", sc->name, ref.points,
               seconds, 8 * n0);
        printf("  %-9s %9s %12s %14s %16s\n", "", "sub-steps", "step (s)", "max error (m)", "CPU s / sim s");
        for (m = 0; m < 3; m++) {
            int sub = n0 << m;
            if (!do_run(sc, ASH_EXPLICIT_EULER, sub, steps, &ex[m])) return 1;
            ex_err[m] = max_error(&ex[m], &ref);
            ex_cost[m] = ex[m].cpu / seconds;
            printf("  %-9s %9d %12.3g %14.3g %16.4g\n", "explicit", sub, 1.0 / 60.0 / sub, ex_err[m], ex_cost[m]);
            if (csv) fprintf(csv, "%s,explicit,%d,%.6g,%.6g,%.6g,0\n", sc->name, sub, 1.0 / 60.0 / sub, ex_err[m], ex_cost[m]);
            free(ex[m].pos);
        }
        for (m = 1; m <= 4 * n0; m *= 2) {
            double err, cost;
            if (!do_run(sc, ASH_IMPLICIT_EULER, m, steps, &im)) return 1;
            err = max_error(&im, &ref);
            cost = im.cpu / seconds;
            printf("  %-9s %9d %12.3g %14.3g %16.4g   (%.3gx explicit at n0; %lld factorisations, %lld analyses)\n", "implicit", m,
                   1.0 / 60.0 / m, err, cost, ex_cost[0] / cost, (long long)im.st.solver_factorizations, (long long)im.st.solver_analyses);
            if (csv) fprintf(csv, "%s,implicit,%d,%.6g,%.6g,%.6g,%lld\n", sc->name, m, 1.0 / 60.0 / m, err, cost,
                             (long long)im.st.solver_factorizations);
            free(im.pos);
            if (m == 1) { one_err = err; one_cost = cost; }
            if (cost >= ex_cost[0] || err <= ex_err[0]) break; /* no longer cheaper, or as accurate */
            best_m = m; best_cost = cost; best_err = err;
        }
        if (best_m)
            printf("  => implicit beats explicit for an accepted error >= %.3g m (explicit at n0 = %d: %.3g m): %d solve(s) per step, "
                   "h = %.3g s (%.0fx explicit's sub-step), speed ratio %.2f; one solve per 1/60 s frame: error %.3g m, speed ratio %.2f\n",
                   best_err, n0, ex_err[0], best_m, 1.0 / 60.0 / best_m, (double)n0 / best_m, ex_cost[0] / best_cost, one_err,
                   ex_cost[0] / one_cost);
        else
            printf("  => implicit never beats explicit here: one solve per 1/60 s frame already costs %.3gx explicit at n0 "
                   "(error %.3g m against %.3g m)\n", one_cost / ex_cost[0], one_err, ex_err[0]);
        free(ref.pos);
    }
    if (csv) fclose(csv);
    return 0;
}
