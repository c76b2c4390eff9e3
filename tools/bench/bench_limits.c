/* bench_limits - two measurements of the library as it is, on every scene file in examples/.

   1. substeps: the automatic sub-step count against the real stability limit.
      For each scene (as its file has it) and for the peer hang at N = 37 (symplectic, under
      both rules) the automatic count is read back after ashs_build with solver.substeps = 0
      (ash_get_desc(sheet).substeps). Then, with solver.check_stability = false, the smallest
      count that runs stably is searched: doubling from the automatic count until a count is
      stable, bisection below it, then a check of the neighbourhood (N-1, N+1..N+4, 1.1 N and
      1.25 N, the last two only below the automatic count), because chaotic scenes need not be
      monotone. The answer is the smallest N such that N-1 was tried and is unstable and every
      tried count >= N is stable; if a probe above the bisected count is unstable, the search
      bisects again above it and checks the new neighbourhood.

      STABLE over a horizon means both:
        a. every ash_step returns ASH_OK (the library's own test: no non-finite value and no
           point faster than 10^4 sheet sizes per step, ASH_ERR_DIVERGED; any other error
           counts as unstable too), and
        b. the total energy per kilogram, e = (kinetic + gravity + elastic) / active mass
           (ash_energy, ash_total_mass), never rises above its starting value by more than
           |g| L, L the longer side of the sheet: the energy of lifting every kilogram of the
           sheet by its own size.
      Why (b) and why that bound. Gravity is inside e, so it does no net work on e; dashpots,
      drag and inelastic contacts only remove energy; static clamps do no work. What can add
      energy in the example scenes is a kinematic driver (crease_lift's box lifts and
      stretches its sheet) and the paper rule's refinement (new, stiffer springs on
      interpolated positions hold elastic energy): a bounded amount, below the work of lifting
      the sheet by its size. An unstable mode grows geometrically per sub-step, so a run that
      gains more than that is on its way up even if it has not yet diverged. Per kilogram
      because the paper rule adds mass as it refines (a 10 x 10 sheet refined to 73 x 73
      weighs 53 times more), which moves the total energy without any instability. The
      largest gain of every run, in units of |g| L, is reported, so the margin between stable
      and unstable runs can be read off.

      TWO HORIZONS. Short: the scene's run.steps, capped at --cap-seconds of simulated time
      (2 s; the measure). Long: --long-seconds (10 s; the scene carries on as set up),
      searched from the short answer up (a count that fails the short horizon fails the long
      one at the same step: the runs are deterministic). The long search is there because an
      explicit integrator just past its limit gains energy slowly: a count can pass 2 s and
      diverge at 5 s. It is run in full where one run at the short answer, scaled to the long
      horizon, costs at most --long-budget CPU s (10); otherwise the short horizon's stable
      counts from its answer up are run long, at most three, until one passes: it is the long
      answer if the count below it failed; if none passes, the long answer is left open.
      Limit: "stable" means stable over the horizon run, no more.

   2. costs: each example scene as its file says (rule, integrator, sub-steps), run for its
      run.steps steps, timed with the thread's CPU clock (also given to the sheet, so its phase
      times are thread CPU too): the median CPU time of one ash_step, steps per CPU second
      (steps / total CPU), ns per spring evaluation (stats.sum.dynamics /
      stats.spring_evals_sum: the library's count, which under the paper rule counts a spring
      once from each mass that feels it), ns per point per sub-step of collision
      (stats.sum.collision / the sum over steps of active points x stats.substeps), ns per
      collision test (stats.collision_tests: point-shape distance queries), bytes per active
      point (the bytes the library holds through desc.allocator, counted by a hook, over the
      active points: at the end, and the peak), finest level and active points.
      The machine's CPU model (/proc/cpuinfo) and load average (/proc/loadavg, at the start
      and the end) head both reports: the machine is shared, so only CPU times are given.

   usage: bench_limits [--examples DIR] [--out DIR] [--only substeps|costs] [--cap-seconds S]
                       [--long-seconds S] [--long-budget CPU_S]
   The whole run takes about 10 minutes of CPU on a 2-core EPYC (most of it in fig6_cup and
   fig7_poles, whose runs cost 4-16 CPU s each). Writes OUT/substeps.md, OUT/substeps.csv,
   OUT/costs.md and OUT/costs.csv. */
#define _POSIX_C_SOURCE 200809L
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include "tools/bench/bench.h"
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

enum { MAX_OVERRIDES = 8, MAX_TRIALS = 64, MAX_CASES = 64 };

typedef struct opts {
    const char *examples, *out, *only;
    double cap_seconds;  /* the short horizon's cap, simulated s */
    double long_seconds; /* the long horizon, simulated s */
    double long_budget;  /* CPU s one long run may cost for a full search there */
} opts;

/* Copies src into dst (n bytes), cut short if it does not fit. */
static void copy_text(char *dst, size_t n, const char *src)
{
    size_t len = strlen(src);
    if (len >= n) len = n - 1;
    memcpy(dst, src, len);
    dst[len] = 0;
}

/* ---- the machine and the clock ---------------------------------------------------------- */

typedef struct machine { char cpu[256], load_start[64], load_end[64], commit[96]; int ncpu; } machine;

static double thread_cpu(void *user)
{
    struct timespec t;
    (void)user;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); /* the machine is shared: CPU time, not wall */
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double wall_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void read_machine(machine *m)
{
    FILE *f = fopen("/proc/cpuinfo", "r");
    char line[512];
    snprintf(m->cpu, sizeof m->cpu, "unknown CPU");
    m->ncpu = 0;
    if (f) {
        while (fgets(line, sizeof line, f))
            if (!strncmp(line, "model name", 10)) {
                char *c = strchr(line, ':');
                if (c && m->ncpu == 0) { copy_text(m->cpu, sizeof m->cpu, c + 2); m->cpu[strcspn(m->cpu, "\n")] = 0; }
                m->ncpu++;
            }
        fclose(f);
    }
    bench_load_average(m->load_start, sizeof m->load_start);
    copy_text(m->load_end, sizeof m->load_end, m->load_start);
    snprintf(m->commit, sizeof m->commit, "unknown");
    f = popen("git rev-parse --short=12 HEAD 2>/dev/null", "r");
    if (f) {
        if (fgets(line, sizeof line, f)) { line[strcspn(line, "\n")] = 0; copy_text(m->commit, sizeof m->commit, line); }
        pclose(f);
    }
    f = popen("git status --porcelain --untracked-files=no 2>/dev/null", "r");
    if (f) {
        if (fgets(line, sizeof line, f)) strncat(m->commit, " (with uncommitted changes)", sizeof m->commit - strlen(m->commit) - 1);
        pclose(f);
    }
}

static void write_machine(FILE *f, const machine *m)
{
    fprintf(f, "Machine: %s (%d logical CPUs), load average %s at the start, %s at the end; commit %s.\n"
               "Written by tools/bench/bench_limits.c (nice'd run; CPU times are the thread's own).\n\n",
            m->cpu, m->ncpu, m->load_start, m->load_end, m->commit);
}

/* OUT/NAME opened for writing, or NULL. */
static FILE *open_out(const char *out, const char *name)
{
    char path[1100];
    snprintf(path, sizeof path, "%s/%s", out, name);
    return fopen(path, "w");
}

/* OUT/NAME opened for writing and headed by its title and the machine; NULL, said on stderr,
   if it cannot be written (the CSV beside it is optional, the report is not). */
static FILE *open_report(const char *out, const char *name, const char *title, const machine *m)
{
    FILE *f = open_out(out, name);
    if (!f) { fprintf(stderr, "cannot write %s/%s\n", out, name); return NULL; }
    fprintf(f, "# %s\n\n", title);
    write_machine(f, m);
    return f;
}

/* ---- the library's memory: an allocator hook that counts what it holds -------------------- */

typedef struct alloc_count { size_t now, peak; long long calls; } alloc_count;

static void *count_alloc(void *user, size_t size)
{
    alloc_count *c = (alloc_count *)user;
    void *p = malloc(size ? size : 1);
    if (!p) return NULL;
    c->now += size;
    c->calls++;
    if (c->now > c->peak) c->peak = c->now;
    return p;
}

static void count_free(void *user, void *p, size_t size)
{
    alloc_count *c = (alloc_count *)user;
    c->now -= size; /* the library passes the size it allocated */
    free(p);
}

/* ---- scenes --------------------------------------------------------------------------------- */

/* A scene file with its overrides ("section.key=value"), applied together. */
typedef struct scene_spec {
    char file[ASHS_MAX_PATH], label[128];
    const char *over[MAX_OVERRIDES];
    int nover;
} scene_spec;

/* Loads spec with its overrides and the extra ones; NULL with the reason in err. */
static ashs_scene *load_spec(const scene_spec *spec, const char *const *extra, int nextra, char *err, size_t errn)
{
    ashs_scene *sc;
    ashs_error e;
    const char *all[2 * MAX_OVERRIDES];
    int k, n = 0;
    if (ashs_load(spec->file, &sc, &e) != ASHS_OK) { copy_text(err, errn, e.text); return NULL; }
    for (k = 0; k < spec->nover; k++) all[n++] = spec->over[k];
    for (k = 0; k < nextra && n < 2 * MAX_OVERRIDES; k++) all[n++] = extra[k];
    if (n > 0 && ashs_set_args(sc, all, n) != ASHS_OK) {
        copy_text(err, errn, ashs_last_error(sc));
        ashs_free(sc);
        return NULL;
    }
    return sc;
}

/* Builds the world with the thread CPU clock and, if count is given, the counting allocator.
   The allocator is not a scene-file key, so it is set on the scene's desc after every
   override (ashs_set rebuilds the desc from the file's values). */
static int build(ashs_scene *sc, alloc_count *count, ashs_world *w, char *err, size_t errn)
{
    ashs_build_opts bo;
    memset(&bo, 0, sizeof bo);
    bo.clock = thread_cpu;
    if (count) {
        memset(count, 0, sizeof *count);
        sc->desc.allocator.alloc = count_alloc;
        sc->desc.allocator.free = count_free;
        sc->desc.allocator.user = count;
    }
    if (ashs_build(sc, &bo, w) != ASHS_OK) { copy_text(err, errn, w->error); return 0; }
    return 1;
}

static const char *rule_name(ash_rule r) { return r == ASH_RULE_CONSISTENT ? "consistent" : "paper"; }
static const char *integrator_name(ash_integrator i)
{
    return i == ASH_IMPLICIT_EULER ? "implicit" : i == ASH_SYMPLECTIC_EULER ? "symplectic" : "explicit";
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

/* The .ini files of dir in name order, as specs without overrides. */
static int list_examples(const char *dir, scene_spec *out, int cap)
{
    glob_t g;
    char pattern[ASHS_MAX_PATH];
    size_t k;
    int n = 0;
    snprintf(pattern, sizeof pattern, "%s/*.ini", dir);
    if (glob(pattern, 0, NULL, &g) != 0) return 0;
    qsort(g.gl_pathv, g.gl_pathc, sizeof g.gl_pathv[0], cmp_str);
    for (k = 0; k < g.gl_pathc && n < cap; k++) {
        memset(&out[n], 0, sizeof out[n]);
        copy_text(out[n].file, sizeof out[n].file, g.gl_pathv[k]);
        copy_text(out[n].label, sizeof out[n].label, base_name(g.gl_pathv[k]));
        n++;
    }
    globfree(&g);
    return n;
}

/* ---- 1. sub-steps against the real limit --------------------------------------------------- */

typedef enum failure { FAIL_NONE = 0, FAIL_STEP, FAIL_ENERGY, FAIL_BUILD } failure;

typedef struct trial {
    int n;                 /* level-0 sub-steps per step */
    int ok, steps_done;    /* steps completed (all of them when ok) */
    int fail_step;         /* the step that failed (1-based), 0 if none */
    failure why;
    ash_result code;       /* with FAIL_STEP */
    double gain_max;       /* largest (e - e0) / (|g| L) over the steps run */
    double speed_max;      /* fastest active point, m/s */
    double cpu;            /* thread CPU s of the run */
    int seeded;            /* copied from the short horizon (failed there, so here too) */
} trial;

/* One search: every trial at one run length, and its answer. */
typedef struct horizon {
    int steps;
    int full;              /* 1: the whole search; 0: only the short horizon's answer checked */
    trial trials[MAX_TRIALS];
    int ntrials;
    int smallest;          /* the smallest stable count (see the top); 0 if none was settled */
    double cpu;            /* thread CPU s of its trials */
} horizon;

enum { SHORT = 0, LONG = 1 };

typedef struct sub_case {
    scene_spec spec;
    char error[512];       /* why the scene was skipped ("" if not) */
    int auto_n, file_steps;
    ash_rule rule;
    ash_integrator integrator;
    double time_step, scale; /* scale: |g| L, J/kg */
    horizon h[2];
} sub_case;

/* Total energy per kilogram of active mass, J/kg. */
static double specific_energy(const ash_sheet *s)
{
    double k, g, e, m = ash_total_mass(s);
    ash_energy(s, &k, &g, &e);
    return m > 0 ? (k + g + e) / m : 0.0;
}

static double fastest_point(const ash_sheet *s)
{
    ash_view v = ash_get_view(s);
    double best = 0;
    int k;
    for (k = 0; k < v.count; k++) {
        int32_t i = v.index[k];
        double s2 = (double)v.vx[i] * v.vx[i] + (double)v.vy[i] * v.vy[i] + (double)v.vz[i] * v.vz[i];
        if (s2 > best) best = s2;
    }
    return sqrt(best);
}

/* One run of steps steps at n sub-steps with check_stability off, stopped at its first failure. */
static void run_trial(const sub_case *c, int steps, int n, trial *t)
{
    char sub[48], err[512];
    const char *extra[2];
    ashs_scene *sc;
    ashs_world w;
    double e0, c0;
    int k;
    memset(t, 0, sizeof *t);
    t->n = n;
    snprintf(sub, sizeof sub, "solver.substeps=%d", n);
    extra[0] = sub;
    extra[1] = "solver.check_stability=false";
    sc = load_spec(&c->spec, extra, 2, err, sizeof err);
    if (!sc || !build(sc, NULL, &w, err, sizeof err)) {
        fprintf(stderr, "%s at %d sub-steps: %s\n", c->spec.label, n, err);
        t->why = FAIL_BUILD;
        if (sc) ashs_free(sc);
        return;
    }
    c0 = thread_cpu(NULL);
    e0 = specific_energy(w.sheet);
    for (k = 0; k < steps; k++) {
        ash_result r = ash_step(w.sheet);
        double gain, speed;
        if (r != ASH_OK) { t->why = FAIL_STEP; t->code = r; t->fail_step = k + 1; break; }
        gain = (specific_energy(w.sheet) - e0) / c->scale;
        speed = fastest_point(w.sheet);
        if (gain > t->gain_max) t->gain_max = gain;
        if (speed > t->speed_max) t->speed_max = speed;
        t->steps_done = k + 1;
        if (gain > 1.0) { t->why = FAIL_ENERGY; t->fail_step = k + 1; break; }
    }
    t->cpu = thread_cpu(NULL) - c0;
    t->ok = t->why == FAIL_NONE;
    ashs_world_free(&w);
    ashs_free(sc);
}

/* The trial at n on horizon h, run once and remembered; NULL when the table is full. */
static const trial *trial_at(const sub_case *c, horizon *h, int n)
{
    int k;
    trial *t;
    for (k = 0; k < h->ntrials; k++)
        if (h->trials[k].n == n) return &h->trials[k];
    if (h->ntrials == MAX_TRIALS) return NULL;
    t = &h->trials[h->ntrials++];
    run_trial(c, h->steps, n, t);
    h->cpu += t->cpu;
    printf("  %-30s %4d steps %6d sub-steps: %-8s (%d steps, gain %.3g |g|L, fastest %.3g m/s, %.2f s)\n", c->spec.label,
           h->steps, n, t->ok ? "stable" : "UNSTABLE", t->steps_done, t->gain_max, t->speed_max, t->cpu);
    fflush(stdout);
    return t;
}

static int stable_at(const sub_case *c, horizon *h, int n)
{
    const trial *t = trial_at(c, h, n);
    return t && t->ok;
}

/* The largest tried count that was unstable (0 if none). */
static int largest_unstable(const horizon *h)
{
    int k, u = 0;
    for (k = 0; k < h->ntrials; k++)
        if (!h->trials[k].ok && h->trials[k].n > u) u = h->trials[k].n;
    return u;
}

/* The smallest tried count above u that was stable (0 if none). */
static int smallest_stable_above(const horizon *h, int u)
{
    int k, best = 0;
    for (k = 0; k < h->ntrials; k++)
        if (h->trials[k].ok && h->trials[k].n > u && (best == 0 || h->trials[k].n < best)) best = h->trials[k].n;
    return best;
}

/* Between an unstable count lo (0: none) and hi, doubling hi until it is stable, the smallest
   stable count if stability is monotone between them; 0 if no stable count was found. */
static int bisect(const sub_case *c, horizon *h, int lo, int hi)
{
    while (!stable_at(c, h, hi)) {
        lo = hi;
        if (hi > 64 * c->auto_n || h->ntrials >= MAX_TRIALS) return 0;
        hi *= 2;
    }
    while (hi - lo > 1 && h->ntrials < MAX_TRIALS) {
        int mid = lo + (hi - lo) / 2;
        if (stable_at(c, h, mid)) hi = mid;
        else lo = mid;
    }
    return hi;
}

/* The search described at the top of the file, on one horizon. */
static void search(const sub_case *c, horizon *h)
{
    int lo = largest_unstable(h), hi, round;
    hi = bisect(c, h, lo, c->auto_n > lo ? c->auto_n : 2 * lo);
    for (round = 0; hi > 0 && round < 8; round++) {
        int probes[7], k, u;
        probes[0] = hi - 1; probes[1] = hi + 1; probes[2] = hi + 2; probes[3] = hi + 3; probes[4] = hi + 4;
        probes[5] = (int)ceil(1.1 * hi); probes[6] = (int)ceil(1.25 * hi);
        for (k = 0; k < 7; k++)
            if (probes[k] >= 1 && (k < 5 || probes[k] <= c->auto_n)) stable_at(c, h, probes[k]);
        u = largest_unstable(h);
        if (u < hi) break; /* hi - 1 unstable, every tried count from hi up stable */
        /* a count above the candidate failed: the threshold is above it */
        hi = smallest_stable_above(h, u);
        hi = bisect(c, h, u, hi ? hi : 2 * u);
    }
    h->smallest = 0;
    if (hi > 0 && largest_unstable(h) < hi && stable_at(c, h, hi)) h->smallest = largest_unstable(h) + 1;
}

/* The indices of h's trials in increasing count. */
static void sort_trials(const horizon *h, int *order)
{
    int a, b;
    for (a = 0; a < h->ntrials; a++) order[a] = a;
    for (a = 1; a < h->ntrials; a++)
        for (b = a; b > 0 && h->trials[order[b]].n < h->trials[order[b - 1]].n; b--) {
            int tmp = order[b]; order[b] = order[b - 1]; order[b - 1] = tmp;
        }
}

static const trial *find_trial(const horizon *h, int n)
{
    int k;
    for (k = 0; k < h->ntrials; k++)
        if (h->trials[k].n == n) return &h->trials[k];
    return NULL;
}

/* The long horizon: the short one's failures fail here too (the same deterministic run, cut
   later), so they are copied. A full search if one run at the short answer, scaled to the long
   horizon, fits in budget CPU seconds. Otherwise the short horizon's stable counts are run long
   in increasing order, at most LONG_WALK of them, up to the first that passes: it is the answer
   if the count below it failed; else the answer is left open. */
enum { LONG_WALK = 3 };
static void search_long(sub_case *c, double budget)
{
    const horizon *s = &c->h[SHORT];
    horizon *h = &c->h[LONG];
    const trial *at = NULL;
    int order[MAX_TRIALS], k, walked = 0;
    for (k = 0; k < s->ntrials; k++) {
        if (!s->trials[k].ok && h->ntrials < MAX_TRIALS) {
            h->trials[h->ntrials] = s->trials[k];
            h->trials[h->ntrials++].seeded = 1;
        }
        if (s->trials[k].n == s->smallest) at = &s->trials[k];
    }
    if (!at) return;
    h->full = at->cpu * h->steps / (double)s->steps <= budget;
    if (h->full) { search(c, h); return; }
    sort_trials(s, order);
    h->smallest = 0;
    for (k = 0; k < s->ntrials && walked < LONG_WALK; k++) {
        const trial *below;
        int n = s->trials[order[k]].n;
        if (!s->trials[order[k]].ok || n < s->smallest) continue;
        walked++;
        if (!stable_at(c, h, n)) continue;
        below = find_trial(h, n - 1);
        if (below && !below->ok) h->smallest = n;
        return;
    }
}

/* Reads the automatic count and the run's length, then searches both horizons. */
static void substeps_case(sub_case *c, double cap_seconds, double long_seconds, double long_budget)
{
    const char *extra[1] = {"solver.substeps=0"};
    ashs_scene *sc;
    ashs_world w;
    ash_desc d;
    int cap;
    sc = load_spec(&c->spec, extra, 1, c->error, sizeof c->error);
    if (!sc) return;
    if (!build(sc, NULL, &w, c->error, sizeof c->error)) { ashs_free(sc); return; }
    d = ash_get_desc(w.sheet);
    c->auto_n = d.substeps;
    c->rule = d.rule;
    c->integrator = d.integrator;
    c->time_step = d.time_step;
    c->file_steps = sc->run.steps;
    cap = (int)ceil(cap_seconds / d.time_step - 1e-9);
    c->h[SHORT].steps = c->file_steps < cap ? c->file_steps : cap;
    c->h[LONG].steps = (int)ceil(long_seconds / d.time_step - 1e-9);
    c->scale = sqrt(d.gravity[0] * d.gravity[0] + d.gravity[1] * d.gravity[1] + d.gravity[2] * d.gravity[2]) *
               (d.size_x > d.size_y ? d.size_x : d.size_y);
    if (!(c->scale > 0)) c->scale = 1.0; /* no gravity: 1 J/kg */
    ashs_world_free(&w);
    ashs_free(sc);
    if (c->integrator == ASH_IMPLICIT_EULER) { snprintf(c->error, sizeof c->error, "implicit: no explicit stability limit"); return; }
    if (d.air_density > 0 && (d.wind_drag > 0 || d.wind_lift > 0) &&
        (d.wind_fn || d.wind[0] != 0 || d.wind[1] != 0 || d.wind[2] != 0)) { /* examples/flag.ini */
        snprintf(c->error, sizeof c->error, "driven by wind: the wind does work on the sheet, so the energy test of "
                 "stability does not apply");
        return;
    }
    search(c, &c->h[SHORT]);
    if (c->h[SHORT].smallest > 0 && c->h[LONG].steps > c->h[SHORT].steps) search_long(c, long_budget);
}

static const char *failure_text(const trial *t)
{
    static const char *const text[] = {"stable", "ash_step failed", "energy gain above |g| L", "build failed"};
    return text[t->why];
}

/* "N (ratio)" for a table cell, or why there is none. */
static void answer_cell(char *out, size_t n, const sub_case *c, const horizon *h, int which)
{
    if (h->steps == 0 || (which == LONG && h->ntrials == 0)) snprintf(out, n, "not run");
    else if (h->smallest > 0) snprintf(out, n, "%d | %.2f", h->smallest, (double)c->auto_n / h->smallest);
    else if (which == LONG && !h->full) snprintf(out, n, "above %d | -", largest_unstable(h));
    else snprintf(out, n, "not found | -");
    if (which == LONG && h->ntrials > 0 && !h->full) strncat(out, " (walk, not searched)", n - strlen(out) - 1);
}

/* The largest energy gain of any stable run of the case, |g| L. */
static double largest_stable_gain(const sub_case *c)
{
    double g = 0;
    int w, k;
    for (w = 0; w < 2; w++)
        for (k = 0; k < c->h[w].ntrials; k++)
            if (c->h[w].trials[k].ok && c->h[w].trials[k].gain_max > g) g = c->h[w].trials[k].gain_max;
    return g;
}

/* Runs made on a horizon (not copied from the short one). */
static int runs_made(const horizon *h)
{
    int k, n = 0;
    for (k = 0; k < h->ntrials; k++) n += !h->trials[k].seeded;
    return n;
}

/* The long horizon's failures after the short horizon's last step, in one list line. */
static void write_late_failures(FILE *f, const sub_case *c)
{
    const horizon *h = &c->h[LONG];
    int order[MAX_TRIALS], k, any = 0;
    if (c->error[0]) return;
    sort_trials(h, order);
    for (k = 0; k < h->ntrials; k++) {
        const trial *t = &h->trials[order[k]];
        if (t->ok || t->fail_step <= c->h[SHORT].steps) continue;
        if (!any) fprintf(f, "- %s:", c->spec.label);
        fprintf(f, "%s %d (step %d, %.1f s)", any ? "," : "", t->n, t->fail_step, t->fail_step * c->time_step);
        any = 1;
    }
    if (any) fprintf(f, "\n");
}

static void write_tried(FILE *f, const sub_case *c, const horizon *h)
{
    int order[MAX_TRIALS], a;
    sort_trials(h, order);
    fprintf(f, "- %s (%s, %s), %d steps:", c->spec.label, rule_name(c->rule), integrator_name(c->integrator), h->steps);
    for (a = 0; a < h->ntrials; a++) {
        const trial *t = &h->trials[order[a]];
        if (t->ok)
            fprintf(f, " %d (%.2g)%s", t->n, t->gain_max, h->smallest > 0 && t->n < h->smallest ? " (non-monotone)" : "");
        else
            fprintf(f, " %d%s [%d]", t->n, t->why == FAIL_ENERGY ? "^" : t->why == FAIL_STEP ? "!" : "?", t->fail_step);
        fprintf(f, a + 1 < h->ntrials ? "," : "\n");
    }
}

static void write_substeps(const char *out, const machine *m, const sub_case *cases, int n, const opts *o, const char *skipped)
{
    FILE *f = open_out(out, "substeps.csv");
    int k, j, w;
    if (f) {
        fprintf(f, "scene,rule,integrator,horizon_steps,auto,substeps,stable,failure,result,fail_step,gain_max_gL,speed_max_m_s,cpu_s,"
                   "from_short\n");
        for (k = 0; k < n; k++)
            for (w = 0; w < 2; w++)
                for (j = 0; j < cases[k].h[w].ntrials; j++) {
                    const trial *t = &cases[k].h[w].trials[j];
                    fprintf(f, "%s,%s,%s,%d,%d,%d,%d,%s,%s,%d,%.4g,%.4g,%.4f,%d\n", cases[k].spec.label, rule_name(cases[k].rule),
                            integrator_name(cases[k].integrator), cases[k].h[w].steps, cases[k].auto_n, t->n, t->ok,
                            failure_text(t), t->why == FAIL_STEP ? ash_result_string(t->code) : "", t->fail_step, t->gain_max,
                            t->speed_max, t->cpu, t->seeded);
                }
        fclose(f);
    }
    f = open_report(out, "substeps.md", "Automatic sub-steps against the smallest stable count", m);
    if (!f) return;
    fprintf(f, "Automatic: `ash_get_desc(sheet).substeps` after `ashs_build` with `solver.substeps = 0` (level-0\n"
               "sub-steps per step), the scene otherwise as its file says. Smallest stable: with\n"
               "`solver.check_stability = false`, doubling from the automatic count until a count is stable,\n"
               "bisection below it, then N-1, N+1..N+4, 1.1 N and 1.25 N; the answer is the smallest N such that N-1\n"
               "was tried and is unstable and every tried count >= N is stable (a failed probe above moves it up).\n\n"
               "Stable over a horizon means: every `ash_step` returns ASH_OK, and the total energy per kilogram of\n"
               "active mass, (kinetic + gravity + elastic) / mass (`ash_energy`, `ash_total_mass`), never rises\n"
               "above its start by more than |g| L (L: the sheet's longer side), the energy of lifting the whole\n"
               "sheet by its own size. Gravity is inside that energy, so it does no net work on it; dashpots, drag\n"
               "and contacts remove energy; per kilogram because the paper rule adds mass as it refines. What a\n"
               "stable run does gain (the column \"largest stable gain\") comes from kinematic drivers (crease_lift's\n"
               "box lifts and stretches its sheet) and from the paper rule's refinement (new, stiffer springs on\n"
               "interpolated positions hold elastic energy).\n\n"
               "Two horizons. Short: the scene's run.steps, capped at %g s of simulated time (the issue's\n"
               "measure). Long: %g s (the scene carries on as set up: paths stop where the file says, the sheet\n"
               "settles), searched again from the short answer up, because an explicit integrator just past its\n"
               "limit gains energy slowly and can pass a short run (the counts that failed only after the short\n"
               "horizon are listed below the table). Where one long run would cost more than %g CPU s, the long\n"
               "horizon is not searched but walked: the short horizon's stable counts from its answer up, at most\n"
               "three, until one passes (the answer if the count below it failed; `above N` if none passed).\n\n"
               "CPU s: thread CPU time of one short-horizon run at that count (with the energy test).\n\n",
            o->cap_seconds, o->long_seconds, o->long_budget);
    if (skipped[0]) fprintf(f, "Skipped scene files:\n\n%s\n", skipped);
    fprintf(f, "| scene | rule | integrator | automatic | steps, short (file) | smallest stable, short | automatic / smallest | "
               "steps, long | smallest stable, long | automatic / smallest | largest stable gain, \\|g\\| L | CPU s at automatic | "
               "CPU s at smallest | runs, short + long | search CPU s |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < n; k++) {
        const sub_case *c = &cases[k];
        const trial *ta, *ts;
        char shortc[96], longc[96];
        if (c->error[0]) {
            fprintf(f, "| %s | skipped: %s | | | | | | | | | | | | | |\n", c->spec.label, c->error);
            continue;
        }
        ta = find_trial(&c->h[SHORT], c->auto_n);
        ts = find_trial(&c->h[SHORT], c->h[SHORT].smallest);
        answer_cell(shortc, sizeof shortc, c, &c->h[SHORT], SHORT);
        answer_cell(longc, sizeof longc, c, &c->h[LONG], LONG);
        fprintf(f, "| %s | %s | %s | %d | %d (%d) | %s | %d | %s | %.3g | %.2f | %.2f | %d + %d | %.1f |\n", c->spec.label,
                rule_name(c->rule), integrator_name(c->integrator), c->auto_n, c->h[SHORT].steps, c->file_steps, shortc, c->h[LONG].steps,
                longc, largest_stable_gain(c), ta ? ta->cpu : -1.0, ts ? ts->cpu : -1.0, runs_made(&c->h[SHORT]), runs_made(&c->h[LONG]),
                c->h[SHORT].cpu + c->h[LONG].cpu);
    }
    fprintf(f, "\nCounts that pass the short horizon but fail on the long one (the step they fail at):\n\n");
    for (k = 0; k < n; k++) write_late_failures(f, &cases[k]);
    fprintf(f, "\n## Every count tried\n\n"
               "Per scene and horizon, in increasing count: `N (gain)` stable, with its largest energy gain in\n"
               "units of |g| L; `N! [s]` unstable through ash_step (ASH_ERR_DIVERGED) at step s; `N^ [s]` unstable\n"
               "through the energy test at step s. Stable counts below the answer are marked `(non-monotone)`.\n"
               "The long horizon's list starts with the short one's failures (they fail at the same step).\n\n");
    for (w = 0; w < 2; w++) {
        fprintf(f, "%s horizon:\n\n", w == SHORT ? "Short" : "Long");
        for (k = 0; k < n; k++)
            if (!cases[k].error[0] && cases[k].h[w].ntrials > 0) write_tried(f, &cases[k], &cases[k].h[w]);
        fprintf(f, "\n");
    }
    fclose(f);
    printf("wrote %s/substeps.md and %s/substeps.csv\n", out, out);
}

/* ---- 2. per-scene costs ---------------------------------------------------------------------- */

typedef struct cost_row {
    scene_spec spec;
    char error[512];
    ash_rule rule;
    ash_integrator integrator;
    int substeps, steps, steps_done, bodies;
    double median_step, total_cpu, dynamics, collision, self_collision, phases_total;
    long long spring_evals, point_substeps, collision_tests;
    size_t bytes_end, bytes_peak;
    int points_end, points_peak, finest_end, finest_max, room, grid_nodes;
} cost_row;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void cost_case(cost_row *r)
{
    ashs_scene *sc = load_spec(&r->spec, NULL, 0, r->error, sizeof r->error);
    ashs_world w;
    alloc_count count;
    double *times;
    int k;
    if (!sc) return;
    if (!build(sc, &count, &w, r->error, sizeof r->error)) { ashs_free(sc); return; }
    {
        ash_desc d = ash_get_desc(w.sheet);
        r->rule = d.rule;
        r->integrator = d.integrator;
        r->substeps = d.substeps;
    }
    r->steps = sc->run.steps;
    r->bodies = ash_body_count(w.sheet);
    times = (double *)malloc(sizeof(double) * (size_t)(r->steps + 1));
    for (k = 0; k < r->steps; k++) {
        double c0 = thread_cpu(NULL);
        ash_result res = ash_step(w.sheet);
        ash_stats st;
        times[k] = thread_cpu(NULL) - c0;
        if (res != ASH_OK) { snprintf(r->error, sizeof r->error, "step %d: %s", k + 1, ash_last_error(w.sheet)); break; }
        st = ash_get_stats(w.sheet);
        r->total_cpu += times[k];
        r->point_substeps += (long long)st.active_points * st.substeps;
        r->collision_tests += st.collision_tests;
        if (st.active_points > r->points_peak) r->points_peak = st.active_points;
        if (st.finest_level > r->finest_max) r->finest_max = st.finest_level;
        r->steps_done = k + 1;
    }
    {
        ash_stats st = ash_get_stats(w.sheet);
        r->dynamics = st.sum.dynamics;
        r->collision = st.sum.collision;
        r->self_collision = st.sum.self_collision;
        r->phases_total = st.sum.total;
        r->spring_evals = (long long)st.spring_evals_sum;
        r->points_end = st.active_points;
        r->finest_end = st.finest_level;
        r->room = st.room;
        r->grid_nodes = st.grid_nodes;
    }
    qsort(times, (size_t)r->steps_done, sizeof times[0], cmp_double);
    r->median_step = r->steps_done == 0 ? 0 : r->steps_done % 2 ? times[r->steps_done / 2]
                                                              : 0.5 * (times[r->steps_done / 2 - 1] + times[r->steps_done / 2]);
    r->bytes_end = count.now;
    r->bytes_peak = count.peak;
    free(times);
    ashs_world_free(&w);
    ashs_free(sc);
    printf("  %-22s %-10s %-10s %4d sub-steps %4d steps: median %.3f ms/step, %.1f ns/spring, %.1f ns/point-sub-step collision, "
           "%.0f bytes/point\n",
           r->spec.label, rule_name(r->rule), integrator_name(r->integrator), r->substeps, r->steps_done, 1e3 * r->median_step,
           r->spring_evals ? 1e9 * r->dynamics / (double)r->spring_evals : 0.0,
           r->point_substeps ? 1e9 * r->collision / (double)r->point_substeps : 0.0,
           r->points_end ? (double)r->bytes_end / r->points_end : 0.0);
    fflush(stdout);
}

static void write_costs(const char *out, const machine *m, const cost_row *rows, int n)
{
    FILE *f = open_out(out, "costs.csv");
    int k;
    if (f) {
        fprintf(f, "scene,rule,integrator,substeps,steps,bodies,median_step_ms,total_cpu_s,steps_per_cpu_s,ns_per_spring,"
                   "ns_per_point_substep_collision,ns_per_collision_test,bytes_end,bytes_peak,points_end,points_peak,"
                   "bytes_per_point_end,bytes_per_point_peak,finest_end,finest_max,room,grid_nodes,spring_evals,point_substeps,"
                   "collision_tests,self_collision_share,error\n");
        for (k = 0; k < n; k++) {
            const cost_row *r = &rows[k];
            fprintf(f, "%s,%s,%s,%d,%d,%d,%.4f,%.4f,%.2f,%.3f,%.3f,%.3f,%zu,%zu,%d,%d,%.1f,%.1f,%d,%d,%d,%d,%lld,%lld,%lld,%.4f,\"%s\"\n",
                    r->spec.label, rule_name(r->rule), integrator_name(r->integrator), r->substeps, r->steps_done, r->bodies,
                    1e3 * r->median_step, r->total_cpu, r->total_cpu > 0 ? r->steps_done / r->total_cpu : 0.0,
                    r->spring_evals ? 1e9 * r->dynamics / (double)r->spring_evals : 0.0,
                    r->point_substeps ? 1e9 * r->collision / (double)r->point_substeps : 0.0,
                    r->collision_tests ? 1e9 * r->collision / (double)r->collision_tests : 0.0, r->bytes_end, r->bytes_peak,
                    r->points_end, r->points_peak, r->points_end ? (double)r->bytes_end / r->points_end : 0.0,
                    r->points_peak ? (double)r->bytes_peak / r->points_peak : 0.0, r->finest_end, r->finest_max, r->room,
                    r->grid_nodes, r->spring_evals, r->point_substeps, r->collision_tests,
                    r->phases_total > 0 ? r->self_collision / r->phases_total : 0.0, r->error);
        }
        fclose(f);
    }
    f = open_report(out, "costs.md", "Per-scene costs", m);
    if (!f) return;
    fprintf(f, "Every example scene as its file says (rule, integrator, sub-steps: the automatic count where the file\n"
               "says 0), for its run.steps steps, one run each. Step CPU: thread CPU time of one `ash_step`, median\n"
               "over the steps; steps per CPU s: steps / total thread CPU of the steps. The sheet's phase times use\n"
               "the same clock (`ashs_build_opts.clock`; each sub-step reads it twice around collision, and that\n"
               "cost is inside the times). ns per spring: `stats.sum.dynamics / stats.spring_evals_sum` (the\n"
               "library's count: under the paper rule a spring is evaluated once from each mass that feels it;\n"
               "under the consistent rule once per leaf-cell spring). Collision ns per point-sub-step:\n"
               "`stats.sum.collision` / the sum over steps of active points x `stats.substeps` (finest-level\n"
               "sub-steps run, re-runs included); per test: over `stats.collision_tests` (point-shape distance\n"
               "queries). Bytes: what the library holds through `desc.allocator` (a counting hook), at the end\n"
               "and at its peak, over the active points at the end and at their peak (the flattened grid is\n"
               "allocated for the whole sheet at the grid's room, so a sheet refined in a few places holds many\n"
               "bytes per active point). Finest level and active points: at the end (largest over the run).\n"
               "Self-collision: `stats.sum.self_collision` (a part of collision) over `stats.sum.total`, for the\n"
               "scenes whose file turns desc.self_collision on.\n\n");
    fprintf(f, "| scene | rule | integrator | sub-steps | steps | bodies | step CPU ms (median) | steps per CPU s | "
               "ns per spring | collision ns per point-sub-step | collision ns per test | bytes per active point, end (peak) | "
               "library bytes, end (peak) | finest level, end (max) | active points, end (max) | room, grid nodes | "
               "self-collision, %% of the step |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < n; k++) {
        const cost_row *r = &rows[k];
        char coll[32], test[32], self[32];
        if (r->self_collision > 0 && r->phases_total > 0) snprintf(self, sizeof self, "%.1f", 100 * r->self_collision / r->phases_total);
        else snprintf(self, sizeof self, "-");
        if (r->steps_done == 0) { fprintf(f, "| %s | %s | | | | | | | | | | | | | | | |\n", r->spec.label, r->error); continue; }
        if (r->point_substeps && r->bodies) snprintf(coll, sizeof coll, "%.2f", 1e9 * r->collision / (double)r->point_substeps);
        else snprintf(coll, sizeof coll, "- (%.2f)", r->point_substeps ? 1e9 * r->collision / (double)r->point_substeps : 0.0);
        if (r->collision_tests) snprintf(test, sizeof test, "%.1f", 1e9 * r->collision / (double)r->collision_tests);
        else snprintf(test, sizeof test, "-");
        fprintf(f, "| %s%s | %s | %s | %d | %d | %d | %.3f | %.1f | %.2f | %s | %s | %.0f (%.0f) | %zu (%zu) | %d (%d) | %d (%d) | %d, %d | %s |\n",
                r->spec.label, r->error[0] ? " (failed)" : "", rule_name(r->rule), integrator_name(r->integrator), r->substeps,
                r->steps_done, r->bodies, 1e3 * r->median_step, r->total_cpu > 0 ? r->steps_done / r->total_cpu : 0.0,
                r->spring_evals ? 1e9 * r->dynamics / (double)r->spring_evals : 0.0, coll, test,
                r->points_end ? (double)r->bytes_end / r->points_end : 0.0,
                r->points_peak ? (double)r->bytes_peak / r->points_peak : 0.0, r->bytes_end, r->bytes_peak, r->finest_end,
                r->finest_max, r->points_end, r->points_peak, r->room, r->grid_nodes, self);
    }
    fprintf(f, "\nA collision entry `- (x)` is a scene without bodies: x is the cost of the collision phase's clock\n"
               "reads and its empty loop alone.\n");
    for (k = 0; k < n; k++)
        if (rows[k].error[0]) fprintf(f, "\n%s: %s\n", rows[k].spec.label, rows[k].error);
    fclose(f);
    printf("wrote %s/costs.md and %s/costs.csv\n", out, out);
}

/* ---- main ------------------------------------------------------------------------------------ */


static int parse(int argc, char **argv, opts *o)
{
    int a;
    o->examples = "examples"; o->out = "bench-out"; o->only = NULL; o->cap_seconds = 2.0; o->long_seconds = 10.0;
    o->long_budget = 10.0;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--examples") && a + 1 < argc) o->examples = argv[++a];
        else if (!strcmp(argv[a], "--out") && a + 1 < argc) o->out = argv[++a];
        else if (!strcmp(argv[a], "--only") && a + 1 < argc) o->only = argv[++a];
        else if (!strcmp(argv[a], "--cap-seconds") && a + 1 < argc) o->cap_seconds = atof(argv[++a]);
        else if (!strcmp(argv[a], "--long-seconds") && a + 1 < argc) o->long_seconds = atof(argv[++a]);
        else if (!strcmp(argv[a], "--long-budget") && a + 1 < argc) o->long_budget = atof(argv[++a]);
        else {
            fprintf(stderr, "usage: bench_limits [--examples DIR] [--out DIR] [--only substeps|costs] [--cap-seconds S]\n"
                            "                    [--long-seconds S] [--long-budget CPU_S]\n");
            return 0;
        }
    }
    if (o->only && strcmp(o->only, "substeps") && strcmp(o->only, "costs")) { fprintf(stderr, "--only substeps or costs\n"); return 0; }
    return o->cap_seconds > 0 && o->long_seconds >= 0 && o->long_budget >= 0;
}

/* The example files, and the peer hang at N = 37 (symplectic) under each rule. */
static int substeps_cases(const opts *o, sub_case *cases, int cap)
{
    static const char *const rules[2] = {"adaptivity.rule=consistent", "adaptivity.rule=paper"};
    scene_spec specs[MAX_CASES];
    int n = list_examples(o->examples, specs, MAX_CASES - 2), k;
    for (k = 0; k < 2 && n < cap; k++) {
        scene_spec *s = &specs[n++];
        memset(s, 0, sizeof *s);
        snprintf(s->file, sizeof s->file, "%s/peer_hang.ini", o->examples);
        snprintf(s->label, sizeof s->label, "peer_hang.ini N=37 %s", rules[k] + strlen("adaptivity.rule="));
        s->over[0] = "sheet.nx=37"; s->over[1] = "sheet.ny=37"; s->over[2] = rules[k];
        s->over[3] = "solver.integrator=symplectic";
        s->nover = 4;
    }
    for (k = 0; k < n; k++) { memset(&cases[k], 0, sizeof cases[k]); cases[k].spec = specs[k]; }
    return n;
}

int main(int argc, char **argv)
{
    static sub_case cases[MAX_CASES];
    static cost_row rows[MAX_CASES];
    opts o;
    machine m;
    double t0 = wall_now();
    int k, n, bad = 0;
    if (!parse(argc, argv, &o)) return 2;
    mkdir(o.out, 0777);
    read_machine(&m);
    printf("bench_limits: %s, load %s, commit %s\n", m.cpu, m.load_start, m.commit);
    if (!o.only || !strcmp(o.only, "substeps")) {
        char skipped[4096] = "";
        n = substeps_cases(&o, cases, MAX_CASES);
        for (k = 0; k < n; k++) {
            printf("[%6.1f s] sub-steps: %s\n", wall_now() - t0, cases[k].spec.label);
            substeps_case(&cases[k], o.cap_seconds, o.long_seconds, o.long_budget);
            if (cases[k].error[0]) {
                size_t len = strlen(skipped);
                printf("  skipped: %s\n", cases[k].error);
                snprintf(skipped + len, sizeof skipped - len, "- %s: %s\n", cases[k].spec.label, cases[k].error);
            } else {
                const horizon *hs = &cases[k].h[SHORT], *hl = &cases[k].h[LONG];
                printf("  automatic %d; smallest stable over %d steps %d, over %d steps %d%s\n", cases[k].auto_n, hs->steps,
                       hs->smallest, hl->steps, hl->smallest, hl->full ? "" : " (walked, not searched)");
                bad |= hs->smallest == 0;
            }
        }
        bench_load_average(m.load_end, sizeof m.load_end);
        write_substeps(o.out, &m, cases, n, &o, skipped);
    }
    if (!o.only || !strcmp(o.only, "costs")) {
        scene_spec specs[MAX_CASES];
        n = list_examples(o.examples, specs, MAX_CASES);
        for (k = 0; k < n; k++) {
            memset(&rows[k], 0, sizeof rows[k]);
            rows[k].spec = specs[k];
            printf("[%6.1f s] costs: %s\n", wall_now() - t0, specs[k].label);
            cost_case(&rows[k]);
            if (rows[k].error[0]) printf("  %s\n", rows[k].error);
        }
        bench_load_average(m.load_end, sizeof m.load_end);
        write_costs(o.out, &m, rows, n);
    }
    printf("bench_limits: %.0f s wall\n", wall_now() - t0);
    return bad;
}
