/* tools/bench: speed-up at equal error. For every scene of one table: the uniform grids at
   levels 0..max (the last is the reference), the reference again under three tiny
   perturbations (the chaos floor) and the adaptive run; the error of each is the two-sided
   distance between its surface and the reference's, triangles against triangles
   (surface_distance.h), at the frames of the scene file; the speed-up is the uniform grids'
   time at the adaptive run's error, interpolated, over the adaptive run's time. */
#define _POSIX_C_SOURCE 200809L
#include "tools/bench/bench_run.h"
#include "tools/bench/surface_distance.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* What a scene is for: the paper's two scenes keep Table 1; the cloth scenes make the headline. */
enum { EQ_PAPER_MODEL = 0, EQ_CLOTH = 1 };

typedef struct eq_scene {
    const char *file;          /* under examples/ */
    const char *name;          /* short name for the report */
    int steps;                 /* -1: the file's run.steps */
    int rule;                  /* BENCH_PAPER or BENCH_CONSISTENT, for every run of the scene */
    int integ;                 /* BENCH_FILE_INTEG: the file's integrator */
    int kind;                  /* EQ_PAPER_MODEL or EQ_CLOTH */
    int top, top_more;         /* the maximum level (the reference is uniform at it); with --more */
} eq_scene;

/* The scenes, one line each. The paper-model scenes say explicit Euler (their files do too) so
   that their runs are Table 1's and the sweep's, run once. The cloth scenes are the files' own
   cloth (consistent rule, symplectic Euler, coarsening in contact) and make the headline. Each
   scene costs its reference four times (with the three perturbations), and under the
   consistent rule a level costs 8-10x the one below it (4x the points, 2x the sub-steps), so
   the cloth runs to level 2 and --more runs it to the files' level 3: one uniform level-3 run
   took 36 s (cup), 62 s (poles), 29 s (edge drape), 19 s (rod drape) and 174 s (curtain, 81 x 113
   points) of CPU (ash_run, user time), so the four of each scene alone are 21 minutes; level 2
   took 2-6 s a run (the curtain 18 s); results/equal_error_notes.md has the measurements. */
static const eq_scene eq_scenes[] = {
    /* file                 name           steps  rule              integrator        kind            max level, --more */
    {"fig6_cup.ini",         "cup",         -1,    BENCH_PAPER,      BENCH_EXPLICIT,   EQ_PAPER_MODEL, 3, 3},
    {"fig7_poles.ini",       "poles",       -1,    BENCH_PAPER,      BENCH_EXPLICIT,   EQ_PAPER_MODEL, 3, 3},
    {"cup_cloth.ini",        "cup_cloth",   -1,    BENCH_CONSISTENT, BENCH_FILE_INTEG, EQ_CLOTH,       2, 3},
    {"poles_cloth.ini",      "poles_cloth", -1,    BENCH_CONSISTENT, BENCH_FILE_INTEG, EQ_CLOTH,       2, 3},
    {"edge_drape_cloth.ini", "edge_drape",  -1,    BENCH_CONSISTENT, BENCH_FILE_INTEG, EQ_CLOTH,       2, 3},
    {"rod_drape_cloth.ini",  "rod_drape",   -1,    BENCH_CONSISTENT, BENCH_FILE_INTEG, EQ_CLOTH,       2, 3},
    {"curtain_cloth.ini",    "curtain",     -1,    BENCH_CONSISTENT, BENCH_FILE_INTEG, EQ_CLOTH,       2, 3},
};
#define EQ_NSCENES ((int)(sizeof eq_scenes / sizeof eq_scenes[0]))
#define EQ_MAX_TOP 6

/* --- the two pure pieces: the speed-up and the distance over frames ----------------------- */

bench_speedup bench_equal_error_speedup(int levels, const double *time, const double *err, double floor_err,
                                        double adaptive_time, double adaptive_err)
{
    bench_speedup s;
    int l, m;
    memset(&s, 0, sizeof s);
    s.bracket = -1;
    s.equal_time = s.speedup = NAN;
    if (levels < 1 || !(adaptive_time > 0)) return s;
    for (l = 0; l + 2 < levels; l++) if (err[l + 1] > err[l]) s.non_monotone = 1;
    if (levels >= 2 && floor_err > err[levels - 2]) s.non_monotone = 1;
    if (adaptive_err <= floor_err) {
        s.within_floor = 1;
        s.equal_time = time[levels - 1];
    } else if (levels == 1 || adaptive_err > err[0]) {
        s.worse_than_coarsest = 1;
        s.equal_time = time[0];  /* an upper bound: a coarser grid would reach this error sooner */
    } else {
        /* the curve through (time[l], err[l]), the reference's error taken as the floor: the
           first level more accurate than the adaptive run, m, and the one before it bracket
           the error (every level before m is at most as accurate) */
        double e0, e1, f;
        for (m = 1; m < levels; m++) {
            double em = m == levels - 1 ? floor_err : err[m];
            if (em < adaptive_err) break;
        }
        l = m - 1;
        e0 = err[l];
        e1 = m == levels - 1 ? floor_err : err[m];
        /* log-log interpolation; an exactly zero error at the finer end is log 0 = -inf: f = 0 */
        f = e1 > 0 ? (log(e0) - log(adaptive_err)) / (log(e0) - log(e1)) : 0;
        s.bracket = l;
        s.equal_time = exp(log(time[l]) + f * (log(time[m]) - log(time[l])));
    }
    s.speedup = s.equal_time / adaptive_time;
    return s;
}

int bench_frames_distance(const bench_frames *ref, const bench_frames *run, double side, bench_surf_err *out)
{
    int k;
    struct timespec t0, t1;
    memset(out, 0, sizeof *out);
    if (!ref || !run || ref->count == 0 || ref->count != run->count || !(side > 0)) return -1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    for (k = 0; k < ref->count; k++) {
        const bench_mesh *a = &run->mesh[k], *r = &ref->mesh[k];
        sd_result d;
        double rms, haus;
        if (ref->step[k] != run->step[k]) return -1;
        if (sd_distance_f(a->positions, a->vertex_count, a->indices, a->triangle_count, r->positions, r->vertex_count,
                          r->indices, r->triangle_count, NULL, &d) != SD_OK)
            return -1;
        rms = d.rms / side;
        haus = d.hausdorff / side;
        if (rms > out->rms_worst) { out->rms_worst = rms; out->worst_step = ref->step[k]; }
        if (haus > out->haus_worst) out->haus_worst = haus;
        out->rms_last = rms;
        out->haus_last = haus;
        out->frames = k + 1;
    }
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    out->seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    return 0;
}

/* --- self-checks: known answers for both, run by every invocation (make test runs --tiny) --- */

typedef struct eq_checks {
    int passed, failed;
    char text[2048];
    size_t len;
} eq_checks;

static void check(eq_checks *c, int ok, const char *what)
{
    if (ok) { c->passed++; return; }
    c->failed++;
    if (c->len + strlen(what) + 8 < sizeof c->text) c->len += (size_t)snprintf(c->text + c->len, sizeof c->text - c->len, "%s%s", c->len ? "; " : "", what);
}

static int near(double a, double b, double rel) { return fabs(a - b) <= rel * fabs(b); }

static void check_speedup(eq_checks *c)
{
    /* e = t^(-2/3): log-log straight, so the interpolation is exact anywhere on it */
    static const double t[3] = {1, 8, 64}, e[3] = {0.04, 0.01, -1}, e_nm[4] = {0.04, 0.01, 0.02, -1}, t4[4] = {1, 8, 64, 512};
    bench_speedup s;
    s = bench_equal_error_speedup(3, t, e, 0.0025, 2, 0.02);
    check(c, s.bracket == 0 && near(s.equal_time, sqrt(8.0), 1e-12) && near(s.speedup, sqrt(8.0) / 2, 1e-12) && !s.within_floor &&
             !s.worse_than_coarsest && !s.non_monotone, "speed-up: between levels 0 and 1 on a power law");
    s = bench_equal_error_speedup(3, t, e, 0.0025, 4, 0.005);
    check(c, s.bracket == 1 && near(s.equal_time, sqrt(8.0 * 64.0), 1e-12) && near(s.speedup, sqrt(8.0 * 64.0) / 4, 1e-12),
          "speed-up: between the finest uniform level and the reference at the floor");
    s = bench_equal_error_speedup(3, t, e, 0.0025, 16, 0.0025);
    check(c, s.within_floor && s.equal_time == 64 && s.speedup == 4, "speed-up: within the floor takes the reference's time");
    s = bench_equal_error_speedup(3, t, e, 0.0025, 0.5, 0.05);
    check(c, s.worse_than_coarsest && s.equal_time == 1 && s.speedup == 2 && s.bracket == -1,
          "speed-up: worse than the coarsest level is flagged, the ratio to its time");
    s = bench_equal_error_speedup(3, t, e, 0.0025, 1, 0.04);
    check(c, !s.worse_than_coarsest && s.bracket == 0 && near(s.equal_time, 1, 1e-12), "speed-up: exactly the coarsest error");
    s = bench_equal_error_speedup(4, t4, e_nm, 0.001, 1, 0.015);
    check(c, s.non_monotone && s.bracket == 0 && near(s.equal_time, exp(log(8.0) * log(0.04 / 0.015) / log(4.0)), 1e-12),
          "speed-up: non-monotone errors take the first crossing");
    s = bench_equal_error_speedup(1, t, e, 0.0025, 2, 0.001);
    check(c, s.within_floor && s.equal_time == 1, "speed-up: the reference alone");
    {
        /* seeded power laws t = a e^-p: the interpolated time is a e_a^-p at every error */
        unsigned x = 12345u;
        int k, ok = 1;
        for (k = 0; k < 200; k++) {
            double p, a, tt[4], ee[4], fl, ea, want;
            int l;
            x = x * 1103515245u + 12345u; p = 0.3 + 2.0 * ((x >> 8) & 0xffff) / 65536.0;
            x = x * 1103515245u + 12345u; a = 0.01 + ((x >> 8) & 0xffff) / 6553.6;
            for (l = 0; l < 4; l++) { ee[l] = 0.1 * pow(0.35, l); tt[l] = a * pow(ee[l], -p); }
            fl = ee[3];
            x = x * 1103515245u + 12345u; ea = fl * pow(ee[0] / fl, ((x >> 8) & 0xffff) / 65536.0);
            want = a * pow(ea, -p);
            s = bench_equal_error_speedup(4, tt, ee, fl, 1, ea);
            if (!near(s.equal_time, want, 1e-9)) ok = 0;
        }
        check(c, ok, "speed-up: 200 seeded power laws recovered exactly");
    }
}

/* An n x n grid over [0, w]^2 at height z, two triangles a cell. */
static void flat_grid(bench_mesh *m, int n, double w, double z)
{
    int i, j, t = 0;
    m->vertex_count = n * n;
    m->triangle_count = 2 * (n - 1) * (n - 1);
    m->positions = (float *)malloc(sizeof(float) * 3 * (size_t)m->vertex_count);
    m->indices = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)m->triangle_count);
    if (!m->positions || !m->indices) { m->vertex_count = m->triangle_count = 0; return; }
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            float *p = m->positions + 3 * (j * n + i);
            p[0] = (float)(w * i / (n - 1)); p[1] = (float)(w * j / (n - 1)); p[2] = (float)z;
        }
    for (j = 0; j + 1 < n; j++)
        for (i = 0; i + 1 < n; i++) {
            uint32_t a = (uint32_t)(j * n + i), b = a + 1, c2 = a + (uint32_t)n, d = c2 + 1;
            uint32_t *ix = m->indices + 3 * t;
            ix[0] = a; ix[1] = b; ix[2] = d; ix[3] = a; ix[4] = d; ix[5] = c2;
            t += 2;
        }
}

static void check_frames(eq_checks *c)
{
    /* three frames of a 0.5 m square: the run's copy is lifted 2, 5 and 1 mm (z = 0.25 m, in
       float: offsets exact to about 1e-8 m) and triangulated 7 x 7 against the reference's 4 x 4 */
    static const double lift[3] = {0.002, 0.005, 0.001};
    bench_frames ref, run, other;
    bench_surf_err e;
    int k, r;
    memset(&ref, 0, sizeof ref); memset(&run, 0, sizeof run); memset(&other, 0, sizeof other);
    for (k = 0; k < 3; k++) {
        flat_grid(&ref.mesh[k], 4, 0.5, 0.25);
        flat_grid(&run.mesh[k], 7, 0.5, 0.25 + lift[k]);
        flat_grid(&other.mesh[k], 7, 0.5, 0.25);
        ref.step[k] = run.step[k] = other.step[k] = 10 * (k + 1);
    }
    ref.count = run.count = other.count = 3;
    r = bench_frames_distance(&ref, &run, 0.5, &e);
    check(c, r == 0 && e.frames == 3 && near(e.rms_last, 0.001 / 0.5, 1e-4) && near(e.rms_worst, 0.005 / 0.5, 1e-4) &&
             near(e.haus_last, 0.001 / 0.5, 1e-4) && near(e.haus_worst, 0.005 / 0.5, 1e-4) && e.worst_step == 20,
          "frames: lifted squares give the lift over the side, last and worst");
    r = bench_frames_distance(&ref, &other, 0.5, &e);
    check(c, r == 0 && e.rms_worst < 1e-9 && e.haus_worst < 1e-9, "frames: the same square triangulated differently is at 0");
    other.step[1] = 21;
    check(c, bench_frames_distance(&ref, &other, 0.5, &e) != 0, "frames: different frame steps are refused");
    other.count = 2;
    check(c, bench_frames_distance(&ref, &other, 0.5, &e) != 0, "frames: different frame counts are refused");
    other.count = 3;
    bench_frames_free(&ref); bench_frames_free(&run); bench_frames_free(&other);
    {
        int st[BENCH_MAX_FRAMES], n = bench_frame_steps(100, 25, st), ok = n == 4 && st[0] == 25 && st[3] == 100;
        n = bench_frame_steps(170, 34, st);
        ok = ok && n == 5 && st[4] == 170;
        n = bench_frame_steps(7, 3, st);
        ok = ok && n == 3 && st[0] == 3 && st[1] == 6 && st[2] == 7;
        n = bench_frame_steps(10000, 1, st);
        ok = ok && n == BENCH_MAX_FRAMES && st[n - 1] == 10000 && st[n - 2] < 10000 && st[0] > 0;
        check(c, ok, "frames: the frame steps");
    }
}

/* --- one scene ------------------------------------------------------------------------- */

typedef struct eq_result {
    const eq_scene *sc;
    int top, ok;
    bench_rec *uni[EQ_MAX_TOP + 1], *pert[BENCH_PERTURBATIONS + 1], *ada;
    bench_surf_err e_uni[EQ_MAX_TOP + 1], e_pert[BENCH_PERTURBATIONS + 1], e_ada;
    double floor_rms[2], floor_haus[2]; /* min, max over the perturbations */
    bench_speedup s_rms, s_haus;
    double compare_s;          /* CPU s spent on the distances */
} eq_result;

static bench_cfg eq_cfg(const bench *b, const eq_scene *sc, int level, int top)
{
    bench_cfg c;
    memset(&c, 0, sizeof c);
    c.scene = sc->file;
    c.rule = sc->rule;
    c.integ = sc->integ;
    c.level = level;
    c.max_level = top;
    c.steps = b->tiny ? 4 : sc->steps;
    if (b->tiny) c.extra[0] = "run.frame_every=2";
    return c;
}

static int ran(const bench_rec *r) { return r && r->o.status == BENCH_OK && r->frames.count > 0; }

static void compare(eq_result *q, const bench_rec *ref, const bench_rec *r, bench_surf_err *e)
{
    memset(e, 0, sizeof *e);
    if (!ran(ref) || !ran(r)) return;
    if (bench_frames_distance(&ref->frames, &r->frames, ref->o.side, e) != 0) e->frames = -1;
    q->compare_s += e->seconds;
}

static void eq_scene_run(bench *b, const eq_scene *sc, eq_result *q)
{
    int L, p;
    bench_cfg c;
    double t[EQ_MAX_TOP + 1], er[EQ_MAX_TOP + 1], eh[EQ_MAX_TOP + 1];
    memset(q, 0, sizeof *q);
    q->sc = sc;
    q->top = b->tiny ? 1 : b->more ? sc->top_more : sc->top;
    if (q->top > EQ_MAX_TOP) q->top = EQ_MAX_TOP;
    bench_progress(b, "equal error, %s: uniform levels 0..%d, the reference perturbed %d ways, adaptive", sc->name, q->top,
                   BENCH_PERTURBATIONS);
    c = eq_cfg(b, sc, q->top, q->top);
    q->uni[q->top] = bench_run(b, &c, NULL, NULL, NULL, NULL);
    for (p = 1; p <= BENCH_PERTURBATIONS; p++) {
        c.perturb = p;
        q->pert[p] = bench_run(b, &c, NULL, NULL, NULL, NULL);
        compare(q, q->uni[q->top], q->pert[p], &q->e_pert[p]);
    }
    for (L = 0; L < q->top; L++) {
        c = eq_cfg(b, sc, L, q->top);
        q->uni[L] = bench_run(b, &c, NULL, NULL, NULL, NULL);
        compare(q, q->uni[q->top], q->uni[L], &q->e_uni[L]);
    }
    c = eq_cfg(b, sc, -1, q->top);
    q->ada = bench_run(b, &c, NULL, NULL, NULL, NULL);
    compare(q, q->uni[q->top], q->ada, &q->e_ada);
    q->ok = ran(q->ada) && q->e_ada.frames > 0;
    for (L = 0; L <= q->top; L++) if (!ran(q->uni[L]) || (L < q->top && q->e_uni[L].frames <= 0)) q->ok = 0;
    q->floor_rms[0] = q->floor_haus[0] = INFINITY;
    for (p = 1; p <= BENCH_PERTURBATIONS; p++) {
        if (q->e_pert[p].frames <= 0) { q->ok = 0; continue; }
        q->floor_rms[0] = fmin(q->floor_rms[0], q->e_pert[p].rms_worst);
        q->floor_rms[1] = fmax(q->floor_rms[1], q->e_pert[p].rms_worst);
        q->floor_haus[0] = fmin(q->floor_haus[0], q->e_pert[p].haus_worst);
        q->floor_haus[1] = fmax(q->floor_haus[1], q->e_pert[p].haus_worst);
    }
    if (!q->ok) return;
    for (L = 0; L <= q->top; L++) { t[L] = q->uni[L]->t; er[L] = q->e_uni[L].rms_worst; eh[L] = q->e_uni[L].haus_worst; }
    q->s_rms = bench_equal_error_speedup(q->top + 1, t, er, q->floor_rms[1], q->ada->t, q->e_ada.rms_worst);
    q->s_haus = bench_equal_error_speedup(q->top + 1, t, eh, q->floor_haus[1], q->ada->t, q->e_ada.haus_worst);
}

/* --- the report ------------------------------------------------------------------------ */

static void level_points(const bench_rec *r, char *out, size_t cap)
{
    int L, n = 0, last = 0;
    out[0] = 0;
    for (L = 0; L < BENCH_MAX_LEVELS; L++) if (r->o.level_points[L]) last = L;
    for (L = 0; L <= last && n >= 0 && (size_t)n < cap; L++) n += snprintf(out + n, cap - (size_t)n, "%s%d", L ? " / " : "", r->o.level_points[L]);
}

static const char *speedup_text(const bench_speedup *s, const eq_result *q, char *out, size_t cap)
{
    if (s->worse_than_coarsest)
        snprintf(out, cap, "none claimed: less accurate than uniform L0 (L0 / adaptive time: %.2fx)", s->speedup);
    else if (s->within_floor) snprintf(out, cap, "%.2fx (within the floor: the reference's time)", s->speedup);
    else if (s->bracket == q->top - 1) snprintf(out, cap, "%.2fx (between L%d and the reference at the floor)", s->speedup, s->bracket);
    else snprintf(out, cap, "%.2fx (between L%d and L%d)", s->speedup, s->bracket, s->bracket + 1);
    return out;
}

static void run_row(bench *b, const eq_result *q, const bench_rec *r, const char *what, const bench_surf_err *e, int is_ref)
{
    char lp[96], st[400], err[160];
    const bench_sim_out *o;
    if (!r || r->o.status != BENCH_OK) {
        fprintf(b->md, "| %s | %s |||||||||||||||||\n", what, r ? bench_status_text(r, st, sizeof st) : "not run");
        return;
    }
    o = &r->o;
    level_points(r, lp, sizeof lp);
    if (is_ref) snprintf(err, sizeof err, "reference | | | ");
    else if (e->frames <= 0) snprintf(err, sizeof err, "not compared | | | ");
    else snprintf(err, sizeof err, "%.3f %% | %.3f %% (%d) | %.3f %% | %.3f %%", 100 * e->rms_last, 100 * e->rms_worst, e->worst_step,
                  100 * e->haus_last, 100 * e->haus_worst);
    fprintf(b->md, "| %s | %.3f | %d | %s | %s | %d | %.0f %% | %.0f %% | %.0f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", what, r->t,
            r->runs, err, lp, o->active_max, 100 * o->refined_area, 100 * o->finest_area, bench_substeps_per_step(o), o->collision,
            o->dynamics, o->backup, o->refinement, o->coarsening, o->total);
    bench_csv(b, "equal", q->sc->name, what, b->use_wall ? "wall_s" : "cpu_s", r->t);
    if (!is_ref && e->frames > 0) {
        bench_csv(b, "equal", q->sc->name, what, "rms_last", e->rms_last);
        bench_csv(b, "equal", q->sc->name, what, "rms_worst", e->rms_worst);
        bench_csv(b, "equal", q->sc->name, what, "hausdorff_last", e->haus_last);
        bench_csv(b, "equal", q->sc->name, what, "hausdorff_worst", e->haus_worst);
    }
    bench_csv(b, "equal", q->sc->name, what, "refined_area", o->refined_area);
    bench_csv(b, "equal", q->sc->name, what, "finest_area", o->finest_area);
    bench_csv(b, "equal", q->sc->name, what, "active_last", o->active_last);
    bench_csv(b, "equal", q->sc->name, what, "active_max", o->active_max);
    bench_csv(b, "equal", q->sc->name, what, "substeps_per_step", bench_substeps_per_step(o));
}

static void frame_list(const bench_rec *r, char *out, size_t cap)
{
    int k, n = 0;
    out[0] = 0;
    for (k = 0; k < r->frames.count && n >= 0 && (size_t)n < cap; k++)
        n += snprintf(out + n, cap - (size_t)n, "%s%d", k ? ", " : "", r->frames.step[k]);
}

static void scene_table(bench *b, const eq_result *q)
{
    const eq_scene *sc = q->sc;
    const bench_rec *ref = q->uni[q->top];
    char frames[256], what[96], s1[160], s2[160];
    int L, p;
    frame_list(ref, frames, sizeof frames);
    fprintf(b->md, "\n**%s** (examples/%s, %s rule, %s; %d steps, frames at steps %s; longer side %.3g m; %s)\n\n"
                   "| run | %s s | runs | RMS last | RMS worst (step) | Hausdorff last | Hausdorff worst | points per level | "
                   "peak points | refined area | at max level | sub-steps / step | collision | dynamics | backing up | refinement | "
                   "coarsening | total |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            sc->name, sc->file, bench_rule_name(sc->rule), sc->integ == BENCH_FILE_INTEG ? "the file's integrator" : bench_integ_name(sc->integ),
            ref->o.steps, frames, ref->o.side, sc->kind == EQ_CLOTH ? "cloth: in the headline" : "paper model: Table 1's scene",
            b->use_wall ? "wall" : "CPU");
    for (L = 0; L <= q->top; L++) {
        snprintf(what, sizeof what, L == q->top ? "uniform L%d (reference)" : "uniform L%d", L);
        run_row(b, q, q->uni[L], what, &q->e_uni[L], L == q->top);
    }
    for (p = 1; p <= BENCH_PERTURBATIONS; p++) {
        snprintf(what, sizeof what, "reference, %s", bench_perturbations[p].name);
        run_row(b, q, q->pert[p], what, &q->e_pert[p], 0);
    }
    snprintf(what, sizeof what, "adaptive from level 0 (file's S, dS)");
    run_row(b, q, q->ada, what, &q->e_ada, 0);
    if (!q->ok) {
        fprintf(b->md, "\nNo speed-up: a run failed or was not compared (see the rows).\n");
        return;
    }
    fprintf(b->md, "\nChaos floor (worst frame, the three perturbations): RMS %.3g %% to %.3g %%, Hausdorff %.3g %% to %.3g %%. "
                   "Speed-up at equal RMS error: the uniform grids reach the adaptive run's %.3f %% in %.3f s against its %.3f s: "
                   "**%s**. At equal Hausdorff error (%.3f %%): %s.%s Distances: %.1f s CPU.\n",
            100 * q->floor_rms[0], 100 * q->floor_rms[1], 100 * q->floor_haus[0], 100 * q->floor_haus[1], 100 * q->e_ada.rms_worst,
            q->s_rms.equal_time, q->ada->t, speedup_text(&q->s_rms, q, s1, sizeof s1), 100 * q->e_ada.haus_worst,
            speedup_text(&q->s_haus, q, s2, sizeof s2),
            q->s_rms.non_monotone ? " The uniform levels' RMS errors do not fall with every level (the first crossing is taken)." : "",
            q->compare_s);
    bench_csv(b, "equal", sc->name, "floor", "rms_min", q->floor_rms[0]);
    bench_csv(b, "equal", sc->name, "floor", "rms_max", q->floor_rms[1]);
    bench_csv(b, "equal", sc->name, "floor", "hausdorff_min", q->floor_haus[0]);
    bench_csv(b, "equal", sc->name, "floor", "hausdorff_max", q->floor_haus[1]);
    bench_csv(b, "equal", sc->name, "speedup", "rms", q->s_rms.speedup);
    bench_csv(b, "equal", sc->name, "speedup", "rms_equal_time_s", q->s_rms.equal_time);
    bench_csv(b, "equal", sc->name, "speedup", "rms_within_floor", q->s_rms.within_floor);
    bench_csv(b, "equal", sc->name, "speedup", "rms_worse_than_coarsest", q->s_rms.worse_than_coarsest);
    bench_csv(b, "equal", sc->name, "speedup", "hausdorff", q->s_haus.speedup);
}

static void definition(bench *b)
{
    fprintf(b->md,
            "## Speed-up at equal error\n\n"
            "**Error.** For each scene the **reference** is the same scene file run on the uniform grid at the maximum level "
            "(`adaptivity.adaptive=false`, start level = max level). Every run keeps the sheet's surface, the crack-free "
            "triangle mesh of `ash_get_mesh` (hanging nodes included), after every `run.frame_every` steps of the file and "
            "after the last step. The error of a run at a frame is the two-sided distance between its triangles and the "
            "reference's at the same step (tools/bench/surface_distance.h: both surfaces are sampled, 15 points a triangle, "
            "each sample's exact distance to the nearest triangle of the other surface is taken, area-weighted): **RMS** "
            "is the root mean square of those distances over both surfaces, **Hausdorff** the largest of them; both are "
            "divided by the sheet's longer side and given in %%, at the last step and as the worst frame. Material points "
            "play no part: a run that puts the same surface in the same place has error 0, however its masses slid.\n\n"
            "**Chaos floor.** The reference run again with the sheet's origin moved 1 micrometre along x, then along z, "
            "then with the time step changed by one part in 1e9; each perturbed run's error against the reference (worst "
            "frame). These are equally good answers, so their spread is how well the scene's outcome is defined at all: "
            "errors below the largest of them cannot be told from chaos. (Mesh positions are floats, so distances are "
            "resolved to about 6e-8 of the coordinates' size: 3e-8 m for a sheet within 0.5 m of the origin.)\n\n"
            "**Speed-up at equal error.** The uniform levels' (time, error) points, the reference's error taken as the "
            "floor's largest value, joined by straight lines in log-log; the **equivalent uniform time** is where that "
            "curve first reaches the adaptive run's error (going from level 0 up). If the adaptive error is within the "
            "floor it is the reference's own time; if the adaptive run is less accurate than level 0 no speed-up can be "
            "claimed and the ratio to level 0's time is shown instead, marked. **Speed-up** = equivalent uniform time / "
            "adaptive time; times are %s seconds inside `ash_step` only (median of the runs counted in *runs*; the "
            "distances are computed between runs). The headline uses the RMS error, worst frame; the Hausdorff version is "
            "beside it. *RMS worst (step)*: the worst frame's RMS and its step. Columns *refined area* and *at max "
            "level*: the share of the sheet's area in leaf cells above level 0, and at the maximum level, after the last "
            "step; *points per level*: active masses by level (L0 / L1 / ...) after the last step, *peak points* the most "
            "active at any step; *sub-steps / step*: the library's sub-step count (one per sub-step of the finest level "
            "present) over the run divided by the steps (under symplectic Euler and the consistent rule a level-l spring "
            "fires every 2^(finest - l) of them); the last six columns are Table 1's rows (the library's phase clocks, "
            "s).\n",
            b->use_wall ? "wall-clock" : "thread CPU");
    fprintf(b->md, "\n**Scenes.** The paper's two scenes with its model (paper rule, explicit Euler; Table 1's) and, for the "
                   "headline, five scenes with the recommended cloth as their files say (consistent rule, symplectic Euler, "
                   "bending; the adaptive run coarsens as the library's default does, the uniform runs never): the paper's cup "
                   "and poles (cup_cloth, poles_cloth), a tablecloth over a table edge, a shirting over a rod and a curtain "
                   "drawn along its rail. %s\n",
            b->tiny ? "The tiny run takes every scene to level 1 over 4 steps." :
            b->more ? "Every scene runs to its file's maximum level, 3 (`--more`)." :
            "The cloth scenes run to level 2 here (reference uniform L2, the adaptive run's maximum level 2), not their "
            "files' 3: a uniform level-3 run took 19-62 s of CPU on four of them and 174 s on the curtain (81 x 113 points), "
            "so the reference and its three perturbations would be 21 CPU minutes before any other run; `--more` runs them "
            "to level 3.");
}

/* The targets: the geometric mean of the speed-ups over the cloth scenes, and each of them. */
#define EQ_TARGET_MEAN 5.0
#define EQ_TARGET_EACH 2.5

/* "met (3.10x against 2.5x)" or "missed: 0.40x against 2.5x, 6.3x short"; a ratio bounded by
   level 0 (no speed-up claimed) is "at most" and missed. */
static const char *target_text(double v, int bounded, double target, char *out, size_t cap)
{
    if (!bounded && v >= target) snprintf(out, cap, "met (%.2fx against %.1fx)", v, target);
    else snprintf(out, cap, "missed: %s%.2fx against %.1fx, %s%.1fx short", bounded ? "at most " : "", v, target,
                  bounded ? "at least " : "", target / v);
    return out;
}

/* Why a scene pays or not, in the numbers the tables hold: how much refines and how deep, the
   points and sub-steps against the reference's. */
static void why_note(bench *b, const eq_result *r, const char *verdict)
{
    const bench_sim_out *a = &r->ada->o, *u = &r->uni[r->top]->o;
    bench_note(b, "- **Equal error, %s**: %s. The adaptive run (to level %d) ends with %.0f %% of the area refined (%.0f %% at "
                  "level %d), %d active points (at most %d) against the reference's %d, and takes %.0f sub-steps a step against "
                  "its %.0f; it costs %.3f s against uniform L0's %.3f s and the reference's %.3f s (RMS %.3f %% against L0's "
                  "%.3f %%).",
               r->sc->name, verdict, r->top, 100 * a->refined_area, 100 * a->finest_area, r->top, a->active_last, a->active_max,
               u->active_last, bench_substeps_per_step(a), bench_substeps_per_step(u), r->ada->t, r->uni[0]->t, r->uni[r->top]->t,
               100 * r->e_ada.rms_worst, 100 * r->e_uni[0].rms_worst);
}

static void headline(bench *b, const eq_result *q, int n)
{
    double logsum = 0, mean;
    int k, count = 0, bounded = 0, claimed = 0, each_met = 0;
    char s1[160], s2[160], t1[160];
    fprintf(b->md, "\n| scene | kind | rule | max level | adaptive RMS (worst frame) | floor RMS (min to max) | uniform time at that "
                   "error (s) | adaptive time (s) | speed-up (RMS) | speed-up (Hausdorff) | refined area | target %.1fx |\n"
                   "|---|---|---|---|---|---|---|---|---|---|---|---|\n", EQ_TARGET_EACH);
    for (k = 0; k < n; k++) {
        const eq_result *r = &q[k];
        int cloth = r->sc->kind == EQ_CLOTH;
        if (!r->ok) {
            fprintf(b->md, "| %s | %s | %s | %d | failed | | | | | | | %s |\n", r->sc->name, cloth ? "cloth" : "paper model",
                    bench_rule_name(r->sc->rule), r->top, cloth ? "missed: a run failed" : "");
            if (cloth)
                bench_note(b, "- **Equal error, %s**: a run failed or was not compared (see its table); it is left out of the "
                              "mean.", r->sc->name);
            continue;
        }
        speedup_text(&r->s_rms, r, s1, sizeof s1);
        target_text(r->s_rms.speedup, r->s_rms.worse_than_coarsest, EQ_TARGET_EACH, t1, sizeof t1);
        fprintf(b->md, "| %s | %s | %s | %d | %.3f %% | %.3g %% to %.3g %% | %.3f | %.3f | %s | %s | %.0f %% | %s |\n", r->sc->name,
                cloth ? "cloth" : "paper model", bench_rule_name(r->sc->rule), r->top, 100 * r->e_ada.rms_worst,
                100 * r->floor_rms[0], 100 * r->floor_rms[1], r->s_rms.equal_time, r->ada->t, s1,
                speedup_text(&r->s_haus, r, s2, sizeof s2), 100 * r->ada->o.refined_area, cloth ? t1 : "(not a target)");
        bench_summary(b, "- Equal error, %s (to level %d): adaptive RMS %.3f %% of the side (worst frame; floor %.3g to %.3g %%), "
                         "speed-up %s%s%s.", r->sc->name, r->top, 100 * r->e_ada.rms_worst, 100 * r->floor_rms[0],
                      100 * r->floor_rms[1], s1, cloth ? "; target each " : "", cloth ? t1 : "");
        if (cloth) {
            if (!r->s_rms.worse_than_coarsest && r->s_rms.speedup >= EQ_TARGET_EACH) each_met++;
            else why_note(b, r, t1);
            count++;
            logsum += log(r->s_rms.speedup);
            bounded += r->s_rms.worse_than_coarsest;
            claimed += !r->s_rms.worse_than_coarsest;
        } else if (r->s_rms.worse_than_coarsest || r->s_rms.speedup < 1)
            why_note(b, r, s1);
    }
    if (count == 0) {
        fprintf(b->md, "\n**Headline**: no cloth scene finished.\n");
        bench_summary(b, "- Equal error headline: no cloth scene finished.");
        bench_note(b, "- **Equal-error headline**: no cloth scene finished.");
        return;
    }
    mean = exp(logsum / count);
    target_text(mean, bounded > 0, EQ_TARGET_MEAN, t1, sizeof t1);
    fprintf(b->md, "\n**Headline: speed-up at equal error, geometric mean over the %d cloth scenes: %s%.2fx**", count,
            bounded ? "at most " : "", mean);
    if (bounded)
        fprintf(b->md, " (%d of them less accurate than uniform level 0: their ratio to level 0's time enters as an upper bound, "
                       "so the mean is one too)", bounded);
    fprintf(b->md, ". Each: ");
    for (k = 0; k < n; k++)
        if (q[k].ok && q[k].sc->kind == EQ_CLOTH) fprintf(b->md, "%s %s; ", q[k].sc->name, speedup_text(&q[k].s_rms, &q[k], s1, sizeof s1));
    fprintf(b->md, "the paper-model scenes (Table 1's) are not in the mean.\n\n**Targets**: the geometric mean at least %.1fx: "
                   "%s. Each cloth scene at least %.1fx: %d of %d met (the last column).\n", EQ_TARGET_MEAN, t1, EQ_TARGET_EACH,
            each_met, count);
    bench_summary(b, "- **Equal-error headline**: geometric mean speed-up over %d cloth scenes %s%.2fx (%d claimed, %d bounded by "
                     "level 0); target %.1fx %s; %d of %d scenes at least %.1fx.", count, bounded ? "at most " : "", mean, claimed,
                  bounded, EQ_TARGET_MEAN, t1, each_met, count, EQ_TARGET_EACH);
    if (bounded || mean < EQ_TARGET_MEAN)
        bench_note(b, "- **Equal-error headline**: geometric mean over the %d cloth scenes %s (the scenes' lines above say why).",
                   count, t1);
    bench_csv(b, "equal", "headline", "cloth", "geomean_speedup", mean);
    bench_csv(b, "equal", "headline", "cloth", "scenes_at_target", each_met);
    printf("  equal-error headline: geometric mean over %d cloth scenes %s%.2fx (target %.1fx), %d of %d at %.1fx\n", count,
           bounded ? "at most " : "", mean, EQ_TARGET_MEAN, each_met, count, EQ_TARGET_EACH);
}

/* The tiny run's check of the whole pipeline against a known answer: in 4 steps the cup's
   sheet falls freely (6 cm above the rim, it drops 2 cm), so the reference lifted 1 um along z
   stays 1 um from it everywhere. The meshes' positions are floats: at z = 0.24..0.26 m both
   heights round to multiples of 2^-25 m (3.0e-8 m), so the measured lift is 1e-6 m to within
   one such step (33 or 34 of them: 0.984e-6 or 1.013e-6 m). */
static void check_pipeline(eq_checks *c, const eq_result *q)
{
    const bench_surf_err *e = &q->e_pert[2];
    double side = q->uni[q->top] ? q->uni[q->top]->o.side : 0, ulp = ldexp(1.0, -25);
    char what[200];
    snprintf(what, sizeof what, "pipeline: the cup's 1 um lift in free fall measured %.4g m RMS, %.4g m Hausdorff (want 1e-6 "
             "within a float step, 3e-8)", e->rms_worst * side, e->haus_worst * side);
    check(c, q->ok && e->frames >= 2 && fabs(e->rms_worst * side - 1e-6) <= ulp && fabs(e->rms_last * side - 1e-6) <= ulp &&
             fabs(e->haus_worst * side - 1e-6) <= 2 * ulp, what);
}

void bench_equal_error(bench *b)
{
    eq_result q[EQ_NSCENES];
    eq_checks c;
    int k;
    double t0 = bench_now();
    memset(&c, 0, sizeof c);
    check_speedup(&c);
    check_frames(&c);
    for (k = 0; k < EQ_NSCENES; k++) eq_scene_run(b, &eq_scenes[k], &q[k]);
    if (b->tiny) check_pipeline(&c, &q[0]);
    definition(b);
    headline(b, q, EQ_NSCENES);
    for (k = 0; k < EQ_NSCENES; k++) scene_table(b, &q[k]);
    fprintf(b->md, "\nSelf-checks of this section (known answers for the speed-up function, the distance over frames%s): %d "
                   "passed, %d failed%s%s. Section time: %.0f s wall.\n\n",
            b->tiny ? " and, in the tiny run, the whole pipeline" : "", c.passed, c.failed, c.failed ? ": " : "", c.text, bench_now() - t0);
    printf("  equal error: %d self-checks passed, %d failed%s%s\n", c.passed, c.failed, c.failed ? ": " : "", c.text);
    b->check_failures += c.failed;
}
