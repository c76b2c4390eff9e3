/* bench_coarsen - time and error of a transient crease with and without coarsening (issue 9).

   Runs examples/crease_lift.ini (a held sheet creased over a rising box, then left to hang
   flat) four ways under the consistent rule: adaptive without coarsening, adaptive with
   coarsening (with its default look-ahead, and without one), and a uniform reference refined
   everywhere to max_level (no adaptivity). The
   error of a run is the distance between its surface and the reference's, sampled with
   ash_sample at the reference's (u, v) grid points every `every` steps: RMS and largest over
   the samples. The paper's rule is run too (with and without coarsening) for its time, points
   and thrash cycles; its uniform reference would be a different material (4^l heavier), so it
   gets no error column.
   max_level is lowered to 2 by default (--max-level) so that the uniform reference (37 x 37
   masses) runs in about a minute; the adaptive runs use the same max_level.
   Then the thrash census: every adaptive example scene in which coarsening removes anything
   (crease_lift, fig6_cup, fig7_poles; fig5_hanging is refined by hand only, so nothing can
   refine again there), as the scene file has it but with coarsening on, under
   both rules, with look-ahead 10 (the default) and 0: thrash cycles, coarsenings and time.
   CPU seconds come from clock().

   usage: bench_coarsen [--scene examples/crease_lift.ini] [--out bench-out] [--steps N]
                        [--max-level L] [--every K] [--no-census]
   writes OUT/coarsen.md and OUT/coarsen.csv. */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <math.h>
#include <sys/stat.h>

typedef struct opts { const char *scene, *out; int steps, max_level, every, census; } opts;

/* One run of the main table: under rule, coarsening on or off, with a look-ahead (steps), or
   the uniform reference. */
typedef struct config { const char *name, *rule; int coarsen, lookahead, uniform; } config;

typedef struct run_result {
    const char *name, *rule;
    int lookahead;
    int ok, samples_n;
    double cpu, coarsen_cpu, err_rms, err_max, err_end, mean_points, coarsen_energy, coarsen_move;
    int peak_points, end_points;
    long long refinements, coarsenings, thrash;
    double *samples; /* the reference's surface: 3 per grid point per sample time */
} run_result;

static double cpu_now(void *user)
{
    (void)user;
    return (double)clock() / CLOCKS_PER_SEC;
}

static ashs_scene *load(const opts *o, const config *c)
{
    ashs_scene *sc;
    ashs_error err;
    char lv[16], la[16];
    int uniform = c->uniform;
    if (ashs_load(o->scene, &sc, &err) != ASHS_OK) { fprintf(stderr, "%s\n", err.text); return NULL; }
    snprintf(lv, sizeof lv, "%d", o->max_level);
    snprintf(la, sizeof la, "%d", c->lookahead);
    if (ashs_set(sc, "adaptivity.rule", c->rule) != ASHS_OK || ashs_set(sc, "adaptivity.max_level", lv) != ASHS_OK ||
        ashs_set(sc, "adaptivity.coarsen", c->coarsen ? "true" : "false") != ASHS_OK ||
        ashs_set(sc, "adaptivity.coarsen_lookahead", la) != ASHS_OK ||
        (uniform && (ashs_set(sc, "adaptivity.start_level", lv) != ASHS_OK ||
                     ashs_set(sc, "adaptivity.initial_room", lv) != ASHS_OK ||
                     ashs_set(sc, "adaptivity.adaptive", "false") != ASHS_OK))) {
        fprintf(stderr, "%s\n", ashs_last_error(sc));
        ashs_free(sc);
        return NULL;
    }
    return sc;
}

/* The reference grid: (nx-1) 2^L + 1 points across each side. */
static int grid_side(const ashs_scene *sc, int L, int v) { return ((v ? sc->desc.ny : sc->desc.nx) - 1) * (1 << L) + 1; }

static void sample_surface(const ash_sheet *s, int w, int h, double *out)
{
    int i, j;
    for (j = 0; j < h; j++)
        for (i = 0; i < w; i++) ash_sample(s, (double)i / (w - 1), (double)j / (h - 1), out + 3 * (j * w + i), NULL);
}

/* Runs one configuration; with ref NULL it records its own samples (the reference). */
static int run(const opts *o, const config *c, const run_result *ref, run_result *r)
{
    ashs_scene *sc = load(o, c);
    ashs_build_opts bo;
    ashs_world w;
    int k, gw, gh, ns = 0, nsamples = o->steps / o->every + 1;
    double *buf, sum2 = 0, worst = 0, points = 0;
    long long nsq = 0;
    if (!sc) return 0;
    memset(&bo, 0, sizeof bo);
    bo.clock = cpu_now;
    if (ashs_build(sc, &bo, &w) != ASHS_OK) { fprintf(stderr, "%s\n", w.error); ashs_free(sc); return 0; }
    gw = grid_side(sc, o->max_level, 0);
    gh = grid_side(sc, o->max_level, 1);
    buf = (double *)malloc(sizeof(double) * 3 * (size_t)gw * gh);
    if (!ref) r->samples = (double *)malloc(sizeof(double) * 3 * (size_t)gw * gh * nsamples);
    r->name = c->name;
    r->rule = c->rule;
    r->lookahead = c->coarsen ? c->lookahead : -1;
    r->peak_points = 0;
    for (k = 0; k <= o->steps; k++) {
        ash_stats st;
        if (k > 0 && ash_step(w.sheet) != ASH_OK) { fprintf(stderr, "%s: %s\n", r->name, ash_last_error(w.sheet)); break; }
        st = ash_get_stats(w.sheet);
        points += st.active_points;
        if (st.active_points > r->peak_points) r->peak_points = st.active_points;
        if (k % o->every) continue;
        sample_surface(w.sheet, gw, gh, buf);
        if (!ref) memcpy(r->samples + (size_t)ns * 3 * gw * gh, buf, sizeof(double) * 3 * (size_t)gw * gh);
        else if (ref->samples && ns < ref->samples_n) {
            const double *q = ref->samples + (size_t)ns * 3 * gw * gh;
            double last = 0;
            int m;
            for (m = 0; m < gw * gh; m++) {
                double dx = buf[3 * m] - q[3 * m], dy = buf[3 * m + 1] - q[3 * m + 1], dz = buf[3 * m + 2] - q[3 * m + 2];
                double d2 = dx * dx + dy * dy + dz * dz;
                sum2 += d2;
                last += d2;
                nsq++;
                if (d2 > worst) worst = d2;
            }
            r->err_end = sqrt(last / (gw * gh)); /* the latest sample: the settled sheet at the end */
        }
        ns++;
    }
    {
        ash_stats st = ash_get_stats(w.sheet);
        r->ok = k > o->steps;
        r->cpu = st.sum.total;
        r->coarsen_cpu = st.sum.coarsening;
        r->end_points = st.active_points;
        r->mean_points = points / (o->steps + 1);
        r->refinements = (long long)st.refinements_sum;
        r->coarsenings = (long long)st.coarsenings_sum;
        r->thrash = (long long)st.thrash_cycles_sum;
        r->coarsen_energy = st.coarsen_energy_sum;
        r->coarsen_move = st.coarsen_move_max;
    }
    if (!ref) r->samples_n = ns;
    r->err_rms = nsq ? sqrt(sum2 / nsq) : -1;
    r->err_max = nsq ? sqrt(worst) : -1;
    free(buf);
    ashs_world_free(&w);
    ashs_free(sc);
    return r->ok;
}

static int parse(int argc, char **argv, opts *o)
{
    int a;
    o->scene = "examples/crease_lift.ini"; o->out = "bench-out"; o->steps = 330; o->max_level = 2; o->every = 10;
    o->census = 1;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--scene") && a + 1 < argc) o->scene = argv[++a];
        else if (!strcmp(argv[a], "--out") && a + 1 < argc) o->out = argv[++a];
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc) o->steps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--max-level") && a + 1 < argc) o->max_level = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--every") && a + 1 < argc) o->every = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--no-census")) o->census = 0;
        else {
            fprintf(stderr, "usage: bench_coarsen [--scene F] [--out DIR] [--steps N] [--max-level L] [--every K] [--no-census]\n");
            return 0;
        }
    }
    return o->steps >= 0 && o->every >= 1 && o->max_level >= 0 && o->max_level <= ASH_MAX_LEVEL;
}

/* The thrash census (see the top): one example scene as its file has it, coarsening on. */
typedef struct census_row {
    const char *scene, *rule, *substeps; /* substeps: an override, or NULL */
    int lookahead, ok, steps, end_points;
    double cpu, coarsen_energy;
    long long coarsenings, thrash;
} census_row;

static void census_run(census_row *c)
{
    ashs_scene *sc;
    ashs_error err;
    ashs_build_opts bo;
    ashs_world w;
    char la[16];
    int k;
    c->ok = 0;
    if (ashs_load(c->scene, &sc, &err) != ASHS_OK) { fprintf(stderr, "%s\n", err.text); return; }
    snprintf(la, sizeof la, "%d", c->lookahead);
    if ((c->substeps && ashs_set(sc, "solver.substeps", c->substeps) != ASHS_OK) ||
        ashs_set(sc, "adaptivity.rule", c->rule) != ASHS_OK || ashs_set(sc, "adaptivity.coarsen", "true") != ASHS_OK ||
        ashs_set(sc, "adaptivity.coarsen_lookahead", la) != ASHS_OK) {
        fprintf(stderr, "%s: %s\n", c->scene, ashs_last_error(sc));
        ashs_free(sc);
        return;
    }
    memset(&bo, 0, sizeof bo);
    bo.clock = cpu_now;
    if (ashs_build(sc, &bo, &w) != ASHS_OK) { fprintf(stderr, "%s: %s\n", c->scene, w.error); ashs_free(sc); return; }
    c->steps = sc->run.steps;
    for (k = 0; k < c->steps; k++)
        if (ash_step(w.sheet) != ASH_OK) { fprintf(stderr, "%s: %s\n", c->scene, ash_last_error(w.sheet)); break; }
    {
        ash_stats st = ash_get_stats(w.sheet);
        c->ok = k == c->steps;
        c->cpu = st.sum.total;
        c->end_points = st.active_points;
        c->coarsenings = (long long)st.coarsenings_sum;
        c->thrash = (long long)st.thrash_cycles_sum;
        c->coarsen_energy = st.coarsen_energy_sum;
    }
    printf("census %-26s %-10s look-ahead %2d: cpu %7.2f s  end %5d  coarsenings %4lld  thrash %3lld\n", c->scene, c->rule,
           c->lookahead, c->cpu, c->end_points, c->coarsenings, c->thrash);
    ashs_world_free(&w);
    ashs_free(sc);
}

static int census(census_row *rows)
{
    /* fig7_poles runs the paper rule at 10 sub-steps (its file says why); the consistent rule's
       lighter refined masses need the automatic count */
    static const struct { const char *scene, *rule, *substeps; } list[] = {
        {"examples/crease_lift.ini", "consistent", NULL}, {"examples/crease_lift.ini", "paper", NULL},
        {"examples/fig6_cup.ini", "consistent", NULL},    {"examples/fig6_cup.ini", "paper", NULL},
        {"examples/fig7_poles.ini", "consistent", "0"},   {"examples/fig7_poles.ini", "paper", NULL},
    };
    int k, a, n = 0;
    for (k = 0; k < (int)(sizeof list / sizeof list[0]); k++)
        for (a = 0; a < 2; a++) {
            census_row *c = &rows[n++];
            memset(c, 0, sizeof *c);
            c->scene = list[k].scene; c->rule = list[k].rule; c->substeps = list[k].substeps;
            c->lookahead = a ? 0 : 10;
            census_run(c);
        }
    return n;
}

static void write_census(FILE *f, const census_row *c, int n)
{
    int k;
    fprintf(f, "\n## Thrash census: example scenes with coarsening on\n\n"
               "Each scene as its file has it (fig7_poles under the consistent rule at the automatic sub-step\n"
               "count), with `coarsen = true` and the look-ahead given. A thrash cycle is a patch refined again\n"
               "within coarsen_steps steps of its removal.\n\n"
               "| scene | rule | look-ahead steps | steps | CPU s | end points | coarsenings | thrash cycles | energy change J |\n"
               "|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < n; k++)
        fprintf(f, "| %s%s | %s | %d | %d | %.2f | %d | %lld | %lld | %.3g |\n", c[k].scene, c[k].ok ? "" : " (failed)", c[k].rule,
                c[k].lookahead, c[k].steps, c[k].cpu, c[k].end_points, c[k].coarsenings, c[k].thrash, c[k].coarsen_energy);
}

static void write_reports(const opts *o, const run_result *r, int n, const census_row *c, int nc)
{
    char path[1024];
    FILE *f;
    int k;
    snprintf(path, sizeof path, "%s/coarsen.csv", o->out);
    f = fopen(path, "w");
    if (f) {
        fprintf(f, "run,rule,lookahead,ok,cpu_s,coarsening_s,mean_points,peak_points,end_points,refinements,coarsenings,thrash_cycles,"
                   "coarsen_energy_J,coarsen_move_max_m,err_rms_m,err_max_m,err_end_rms_m\n");
        for (k = 0; k < n; k++)
            fprintf(f, "%s,%s,%d,%d,%.4f,%.4f,%.1f,%d,%d,%lld,%lld,%lld,%.4g,%.4g,%.4g,%.4g,%.4g\n", r[k].name, r[k].rule, r[k].lookahead, r[k].ok, r[k].cpu,
                    r[k].coarsen_cpu, r[k].mean_points, r[k].peak_points, r[k].end_points, r[k].refinements, r[k].coarsenings,
                    r[k].thrash, r[k].coarsen_energy, r[k].coarsen_move, r[k].err_rms, r[k].err_max, r[k].err_end);
        fclose(f);
    }
    snprintf(path, sizeof path, "%s/coarsen.md", o->out);
    f = fopen(path, "w");
    if (!f) { fprintf(stderr, "cannot write %s\n", path); return; }
    fprintf(f, "# Coarsening (issue 9): %s, %d steps, max_level %d\n\n", o->scene, o->steps, o->max_level);
    fprintf(f, "CPU seconds of the simulation (clock()); points = active masses. Error: distance from the uniform\n"
               "reference's surface at its (u, v) grid points, every %d steps (ash_sample): RMS and largest over\n"
               "all samples, and RMS at the last sample (the settled sheet). The paper's rule has no error\n"
               "column: its uniform reference is a different material (4^l heavier per area). Written by\n"
               "tools/bench/bench_coarsen.c.\n\n", o->every);
    fprintf(f, "| run | rule | look-ahead | CPU s | coarsening s | mean points | peak | end | refinements | coarsenings | "
               "thrash cycles | energy change J | largest move m | error RMS m | error max m | error at end m |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < n; k++) {
        char rms[32], mx[32], end[32], la[16];
        if (r[k].err_rms >= 0) {
            snprintf(rms, sizeof rms, "%.3g", r[k].err_rms);
            snprintf(mx, sizeof mx, "%.3g", r[k].err_max);
            snprintf(end, sizeof end, "%.3g", r[k].err_end);
        } else {
            strcpy(rms, "-"); strcpy(mx, "-"); strcpy(end, "-");
        }
        if (r[k].lookahead >= 0) snprintf(la, sizeof la, "%d", r[k].lookahead);
        else strcpy(la, "-");
        fprintf(f, "| %s%s | %s | %s | %.2f | %.3f | %.0f | %d | %d | %lld | %lld | %lld | %.3g | %.3g | %s | %s | %s |\n", r[k].name,
                r[k].ok ? "" : " (failed)", r[k].rule, la, r[k].cpu, r[k].coarsen_cpu, r[k].mean_points, r[k].peak_points,
                r[k].end_points, r[k].refinements, r[k].coarsenings, r[k].thrash, r[k].coarsen_energy, r[k].coarsen_move, rms, mx, end);
    }
    if (nc > 0) write_census(f, c, nc);
    fclose(f);
    printf("wrote %s/coarsen.md and %s/coarsen.csv\n", o->out, o->out);
}

int main(int argc, char **argv)
{
    static const config configs[] = {
        {"uniform reference", "consistent", 0, 0, 1},
        {"adaptive", "consistent", 0, 0, 0},
        {"adaptive + coarsening", "consistent", 1, 10, 0},
        {"adaptive + coarsening, no look-ahead", "consistent", 1, 0, 0},
        {"adaptive", "paper", 0, 0, 0},
        {"adaptive + coarsening", "paper", 1, 10, 0},
        {"adaptive + coarsening, no look-ahead", "paper", 1, 0, 0},
    };
    enum { NRUNS = sizeof configs / sizeof configs[0] };
    opts o;
    run_result r[NRUNS];
    census_row c[12];
    int k, nc = 0, bad = 0;
    if (!parse(argc, argv, &o)) return 2;
    mkdir(o.out, 0777);
    memset(r, 0, sizeof r);
    for (k = 0; k < NRUNS; k++) {
        /* the paper's rule has no reference of its own material, so it records none */
        int paper = !strcmp(configs[k].rule, "paper");
        run(&o, &configs[k], configs[k].uniform || paper ? NULL : &r[0], &r[k]);
        if (configs[k].uniform || paper) r[k].err_rms = r[k].err_max = r[k].err_end = -1;
        printf("%-38s %-10s cpu %7.2f s  mean points %6.0f  end %5d  coarsenings %4lld  thrash %3lld  err rms %.3g max %.3g end %.3g\n",
               r[k].name, r[k].rule, r[k].cpu, r[k].mean_points, r[k].end_points, r[k].coarsenings, r[k].thrash, r[k].err_rms,
               r[k].err_max, r[k].err_end);
    }
    if (o.census) nc = census(c);
    write_reports(&o, r, NRUNS, c, nc);
    for (k = 0; k < NRUNS; k++) { free(r[k].samples); bad |= !r[k].ok; }
    for (k = 0; k < nc; k++) bad |= !c[k].ok;
    return bad;
}
