/* tools/bench: output files, progress, the machine's name and the run cache. */
#define _POSIX_C_SOURCE 200809L
#include "tools/bench/bench_run.h"
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void bench_progress(bench *b, const char *fmt, ...)
{
    va_list ap;
    printf("[%7.1f s] ", bench_now() - b->t0);
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    fflush(stdout);
}

/* Appends one formatted line to a fixed text buffer (cut short when it is full). */
static void append_line(char *buf, size_t cap, size_t *len, const char *fmt, va_list ap)
{
    int n;
    if (*len + 2 >= cap) return;
    n = vsnprintf(buf + *len, cap - *len - 1, fmt, ap);
    if (n > 0) *len += (size_t)n < cap - *len - 1 ? (size_t)n : cap - *len - 2;
    buf[(*len)++] = '\n';
    buf[*len] = 0;
}

void bench_note(bench *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    append_line(b->notes, sizeof b->notes, &b->notes_len, fmt, ap);
    va_end(ap);
}

void bench_summary(bench *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    append_line(b->summary, sizeof b->summary, &b->summary_len, fmt, ap);
    va_end(ap);
}

static void cpu_name(char *out, size_t n, int *count)
{
    FILE *f = fopen("/proc/cpuinfo", "r");
    char line[512];
    snprintf(out, n, "unknown CPU");
    *count = 0;
    if (!f) return;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "model name", 10)) {
            char *c = strchr(line, ':');
            if (c && *count == 0) { snprintf(out, n, "%s", c + 2); out[strcspn(out, "\n")] = 0; }
            (*count)++;
        }
    fclose(f);
}

/* The commit the benchmark was built from, and whether tracked files differ from it. */
static void git_commit(char *out, size_t n)
{
    FILE *p = popen("git rev-parse --short=12 HEAD 2>/dev/null", "r");
    char line[128] = "";
    int dirty = 0;
    if (p) { if (!fgets(line, sizeof line, p)) line[0] = 0; pclose(p); }
    line[strcspn(line, "\n")] = 0;
    p = popen("git status --porcelain --untracked-files=no 2>/dev/null", "r");
    if (p) { char l2[512]; while (fgets(l2, sizeof l2, p)) dirty = 1; pclose(p); }
    snprintf(out, n, "%s%s", line[0] ? line : "unknown", dirty ? " (with uncommitted changes)" : "");
}

int bench_open(bench *b)
{
    char path[1100];
    mkdir(b->out, 0755);
    snprintf(path, sizeof path, "%s/results.csv", b->out);
    b->csv = fopen(path, "w");
    snprintf(path, sizeof path, "%s/runs.csv", b->out);
    b->runs_csv = fopen(path, "w");
    snprintf(path, sizeof path, "%s/report.md", b->out);
    b->md = fopen(path, "w");
    if (!b->csv || !b->md || !b->runs_csv) { fprintf(stderr, "bench: cannot write into %s\n", b->out); return 1; }
    b->t0 = bench_now();
    cpu_name(b->cpu, sizeof b->cpu, &b->ncpu);
    git_commit(b->commit, sizeof b->commit);
    bench_load_average(b->load_start, sizeof b->load_start);
    b->gnuplot = system("command -v gnuplot >/dev/null 2>&1") == 0;
    fprintf(b->csv, "section,variant,case,metric,value\n");
    fprintf(b->runs_csv, "label,scene,kind,level,rule,integrator,accumulation,S,dS,max_level,steps,status,runs,wall_s,cpu_s,"
                         "collision_s,dynamics_s,backup_s,refinement_s,total_s,active_last,active_max,rms_last,max_last,rms_worst,"
                         "max_worst,fine_steps,fine_rms_worst,fine_max_worst,crease_last_deg,edge_low_m,edge_width_m,min_z_m,"
                         "extent_x_m,energy_pot_J,mass_kg,stretch,substeps,spring_evals,refined_area,finest_area,frames,message\n");
    printf("bench: %s, commit %s, writing into %s%s\n", b->cpu, b->commit, b->out, b->tiny ? " (tiny)" : "");
    return 0;
}

void bench_close(bench *b)
{
    int k;
    fclose(b->csv);
    fclose(b->runs_csv);
    fclose(b->md);
    for (k = 0; k < b->nrecs; k++) { bench_frames_free(&b->recs[k]->frames); free(b->recs[k]); }
    free(b->recs);
}

void bench_csv(bench *b, const char *section, const char *variant, const char *cs, const char *metric, double value)
{
    fprintf(b->csv, "%s,%s,%s,%s,%.6g\n", section, variant, cs, metric, value);
}

const bench_perturb bench_perturbations[BENCH_PERTURBATIONS + 1] = {
    {"none", {0, 0, 0}, 0},
    {"sheet moved 1 um along x", {1e-6, 0, 0}, 0},
    {"sheet moved 1 um along z", {0, 0, 1e-6}, 0},
    {"time step x (1 + 1e-9)", {0, 0, 0}, 1 + 1e-9},
};

int bench_frame_steps(int steps, int frame_every, int out[BENCH_MAX_FRAMES])
{
    int n = 0, k;
    if (steps <= 0) return 0;
    if (frame_every > 0 && steps / frame_every + 1 <= BENCH_MAX_FRAMES) {
        for (k = frame_every; k < steps; k += frame_every) out[n++] = k;
    } else
        for (k = 1; k < BENCH_MAX_FRAMES; k++) {
            int s = (int)((long long)steps * k / BENCH_MAX_FRAMES);
            if (s > 0 && (n == 0 || s > out[n - 1]) && s < steps) out[n++] = s;
        }
    out[n++] = steps;
    return n;
}

void bench_frames_free(bench_frames *f)
{
    int k;
    for (k = 0; k < f->count; k++) { free(f->mesh[k].positions); free(f->mesh[k].indices); }
    memset(f, 0, sizeof *f);
}

const char *bench_rule_name(int rule) { return rule == BENCH_CONSISTENT ? "consistent" : "paper"; }
const char *bench_integ_name(int integ)
{
    return integ == BENCH_IMPLICIT ? "implicit" : integ == BENCH_SYMPLECTIC ? "symplectic" : integ == BENCH_FILE_INTEG ? "file-integrator" : "explicit";
}
const char *bench_accum_name(int accum)
{
    static const char *names[4] = {"long-double", "double", "float", "compensated"};
    return accum >= 0 && accum < 4 ? names[accum] : "?";
}

void bench_label(const bench_cfg *c, char *out, size_t cap)
{
    char what[64], name[64];
    size_t n;
    snprintf(name, sizeof name, "%s", c->scene);
    n = strcspn(name, ".");
    name[n] = 0;
    if (c->level >= 0) snprintf(what, sizeof what, "uniform L%d", c->level);
    else if (c->S > 0) snprintf(what, sizeof what, "adaptive S%g dS%g L%d", c->S, c->dS, c->max_level);
    else snprintf(what, sizeof what, "adaptive (file's S dS) L%d", c->max_level);
    snprintf(out, cap, "%s%s%.0d %s %s %s %s%s%s", name, c->n > 0 ? " N" : "", c->n, what, bench_rule_name(c->rule),
             bench_integ_name(c->integ), bench_accum_name(c->accum), c->perturb > 0 ? " + " : "",
             c->perturb > 0 && c->perturb <= BENCH_PERTURBATIONS ? bench_perturbations[c->perturb].name : "");
}

static void cache_key(const bench_cfg *c, const bench_sim_in *m, char *out, size_t cap)
{
    char label[160];
    int k, n;
    bench_label(c, label, sizeof label);
    n = snprintf(out, cap, "%s steps %d edge %d stretch %d", label, c->steps, m ? m->free_edge : 0, m ? m->stretch_n : 0);
    if (c->drop && n > 0 && (size_t)n < cap) n += snprintf(out + n, cap - (size_t)n, " without [%s]", c->drop);
    for (k = 0; k < 4 && c->extra[k] && n > 0 && (size_t)n < cap; k++) n += snprintf(out + n, cap - (size_t)n, " %s", c->extra[k]);
}

int bench_sim_run(int accum, const bench_sim_in *in, bench_sim_out *out)
{
    switch (accum) {
    case 0: return bench_sim_run_0(in, out);
    case 1: return bench_sim_run_1(in, out);
    case 2: return bench_sim_run_2(in, out);
    default: return bench_sim_run_3(in, out);
    }
}

/* The overrides that make a configuration out of its scene file. */
static void make_sets(const bench_cfg *c, bench_sim_in *in, char buf[][64])
{
    int n = 0, k;
#define SET(...) (snprintf(buf[n], 64, __VA_ARGS__), in->sets[n] = buf[n], n++)
    SET("run.outputs=none");
    for (k = 0; k < 4 && c->extra[k]; k++) SET("%s", c->extra[k]); /* first: they may disable what a level refuses */
    /* a scene's fixed sub-step count is chosen for its own rule (fig7_poles: 10, a margin over
       the paper rule's bound); the consistent rule's lumped masses need their own bound (the
       overrides are validated together, so the order does not matter) */
    if (c->rule == BENCH_CONSISTENT) SET("solver.substeps=0");
    SET("adaptivity.rule=%s", bench_rule_name(c->rule));
    if (c->integ == BENCH_EXPLICIT || c->integ == BENCH_SYMPLECTIC) SET("solver.integrator=%s", bench_integ_name(c->integ));
    if (c->n > 0) { SET("sheet.nx=%d", c->n); SET("sheet.ny=%d", c->n); }
    if (c->level >= 0) {
        SET("adaptivity.adaptive=false");
        SET("adaptivity.coarsen=false"); /* a file's coarsening would thin a uniform grid too */
        SET("adaptivity.max_level=%d", c->level);
        SET("adaptivity.initial_room=%d", c->level);
        SET("adaptivity.start_level=%d", c->level);
    } else {
        SET("adaptivity.adaptive=true");
        SET("adaptivity.start_level=0");
        SET("adaptivity.max_level=%d", c->max_level);
        if (c->S > 0) {
            SET("adaptivity.split_angle=%g", c->S);
            SET("adaptivity.split_angle_step=%g", c->dS);
        }
    }
    if (c->steps >= 0) SET("run.steps=%d", c->steps);
#undef SET
    in->nsets = n;
    in->implicit = c->integ == BENCH_IMPLICIT;
    in->drop_section = c->drop;
    if (c->perturb > 0 && c->perturb <= BENCH_PERTURBATIONS) {
        const bench_perturb *p = &bench_perturbations[c->perturb];
        for (k = 0; k < 3; k++) in->shift[k] = p->shift[k];
        in->dt_scale = p->dt_scale;
    }
}

static void sort(double *v, int n)
{
    int i, k;
    for (i = 1; i < n; i++) { double x = v[i]; for (k = i; k > 0 && v[k - 1] > x; k--) v[k] = v[k - 1]; v[k] = x; }
}

static void runs_row(bench *b, const bench_rec *r)
{
    const bench_sim_out *o = &r->o;
    const bench_cfg *c = &r->cfg;
    char msg[340];
    size_t k;
    snprintf(msg, sizeof msg, "%s", o->message);
    for (k = 0; msg[k]; k++) if (msg[k] == ',' || msg[k] == '"' || msg[k] == '\n') msg[k] = ';';
    fprintf(b->runs_csv, "%s,%s,%s,%d,%s,%s,%s,%g,%g,%d,%d,%s,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d,%.6g,%.6g,%.6g,%.6g,%d,"
                         "%.6g,%.6g,%.4g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%lld,%lld,%.6g,%.6g,%d,%s\n",
            r->label, c->scene, c->level >= 0 ? "uniform" : "adaptive", c->level >= 0 ? c->level : c->max_level,
            bench_rule_name(c->rule), bench_integ_name(c->integ), bench_accum_name(c->accum), c->level >= 0 ? 0 : c->S,
            c->level >= 0 ? 0 : c->dS, c->level >= 0 ? c->level : c->max_level, o->steps,
            o->status == BENCH_OK ? "ok" : o->status == BENCH_SKIPPED ? "skipped" : "failed", r->runs, r->wall, r->cpu,
            o->collision, o->dynamics, o->backup, o->refinement, o->total, o->active_last, o->active_max, o->err[0].rms_last,
            o->err[0].max_last, o->err[0].rms_worst, o->err[0].max_worst, o->err[1].steps, o->err[1].rms_worst,
            o->err[1].max_worst, o->crease_last, o->edge_low, o->edge_width, o->min_z, o->extent_x, o->energy_pot, o->mass,
            o->stretch, o->substeps, o->spring_evals, o->refined_area, o->finest_area, r->frames.count, msg);
    fflush(b->runs_csv);
}

double bench_substeps_per_step(const bench_sim_out *o) { return o->steps > 0 ? (double)o->substeps / o->steps : 0; }

const char *bench_status_text(const bench_rec *r, char *buf, size_t cap)
{
    if (r->o.status == BENCH_OK) snprintf(buf, cap, "%s", "");
    else if (r->o.status == BENCH_SKIPPED) snprintf(buf, cap, "skipped: %s", r->o.message);
    else snprintf(buf, cap, "failed after %d steps: %.200s", r->o.steps_done, r->o.message);
    return buf;
}

static bench_rec *cache_find(bench *b, const char *key)
{
    int k;
    for (k = 0; k < b->nrecs; k++) if (!strcmp(b->recs[k]->key, key)) return b->recs[k];
    return NULL;
}

static bench_rec *cache_add(bench *b, bench_rec *r)
{
    if (b->nrecs == b->caprecs) {
        int cap = b->caprecs ? 2 * b->caprecs : 64;
        bench_rec **g = (bench_rec **)realloc(b->recs, sizeof *g * (size_t)cap);
        if (!g) { fprintf(stderr, "bench: out of memory\n"); exit(1); }
        b->recs = g;
        b->caprecs = cap;
    }
    b->recs[b->nrecs++] = r;
    return r;
}

/* Timing-only repeats of a short configuration; the median replaces the first time. */
static void repeat_timing(bench *b, bench_rec *r, const bench_sim_in *first)
{
    double wall[16], cpu[16];
    int k, n = b->repeats < 16 ? b->repeats : 16;
    bench_sim_in in = *first;
    wall[0] = r->o.wall;
    cpu[0] = r->o.cpu;
    in.sample = 0; in.record = NULL; in.ref[0] = in.ref[1] = NULL; in.frames = NULL;
    for (k = 1; k < n; k++) {
        bench_sim_out o;
        if (bench_sim_run(r->cfg.accum, &in, &o) != BENCH_OK) break;
        wall[k] = o.wall;
        cpu[k] = o.cpu;
    }
    r->runs = k;
    sort(wall, k);
    sort(cpu, k);
    r->wall = wall[k / 2];
    r->cpu = cpu[k / 2];
}

bench_rec *bench_run(bench *b, const bench_cfg *c, const bench_sim_in *measures, const bench_traj *ref0, const bench_traj *ref1,
                     bench_traj *record)
{
    char sets[BENCH_MAX_SETS][64], path[600];
    bench_sim_in in;
    bench_rec *r;
    char key[256];
    cache_key(c, measures, key, sizeof key);
    if ((r = cache_find(b, key)) != NULL) return r; /* a reference is recorded on its first and only run */
    r = (bench_rec *)calloc(1, sizeof *r);
    if (!r) { fprintf(stderr, "bench: out of memory\n"); exit(1); }
    r->cfg = *c;
    snprintf(r->key, sizeof r->key, "%s", key);
    bench_label(c, r->label, sizeof r->label);
    if (measures) in = *measures;
    else memset(&in, 0, sizeof in);
    snprintf(path, sizeof path, "examples/%s", c->scene);
    in.scene_path = path;
    make_sets(c, &in, sets);
    in.sample = 1;
    in.cpu_clock = !b->use_wall;
    in.ref[0] = ref0;
    in.ref[1] = ref1;
    in.record = record;
    in.frames = &r->frames;
    bench_progress(b, "run  %s%s", r->label, record ? " (recording the reference)" : "");
    bench_sim_run(c->accum, &in, &r->o);
    r->runs = 1;
    r->wall = r->o.wall;
    r->cpu = r->o.cpu;
    if (r->o.status == BENCH_OK && (b->use_wall ? r->o.wall : r->o.cpu) < BENCH_REPEAT_BELOW && b->repeats > 1) repeat_timing(b, r, &in);
    r->t = b->use_wall ? r->wall : r->cpu;
    if (r->o.status == BENCH_OK && !ref0)
        printf("             %.3f s wall (%.3f s CPU, median of %d), %d active at the end, %d surface frames\n", r->wall, r->cpu,
               r->runs, r->o.active_last, r->frames.count);
    else if (r->o.status == BENCH_OK)
        printf("             %.3f s wall (%.3f s CPU, median of %d), %d active at the end, error RMS %.3g %% max %.3g %% (worst "
               "over steps)\n", r->wall, r->cpu, r->runs, r->o.active_last, 100 * r->o.err[0].rms_worst,
               100 * r->o.err[0].max_worst);
    else printf("             %s: %s\n", r->o.status == BENCH_SKIPPED ? "skipped" : "FAILED", r->o.message);
    if (r->o.status == BENCH_FAILED) b->failed_runs++;
    fflush(stdout);
    runs_row(b, r);
    return cache_add(b, r);
}
