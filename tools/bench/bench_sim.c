/* One scene run for the benchmark: load a scene file, apply overrides, build, step, time the
   steps and measure the result. Compiled once per ASH_ACCUM value with ASH_STATIC and
   ASHS_STATIC (see tools/bench/bench.h), so one binary holds the library four times. Only
   ash_step is timed: sampling for errors and measures happens between steps. */
#define _POSIX_C_SOURCE 200809L
#define BENCH_LIBRARY_COPY
#include "tools/bench/bench.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define NAME(x) CAT(x, ASH_ACCUM)

static double bs_clock(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double bs_wall(void *u)
{
    (void)u;
    return bs_clock(CLOCK_MONOTONIC);
}

static double bs_cpu(void *u)
{
    (void)u;
    return bs_clock(CLOCK_THREAD_CPUTIME_ID);
}

static double bs_dist(const double a[3], const double b[3])
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static void bs_fail(bench_sim_out *o, int status, const char *what, const char *detail)
{
    o->status = status;
    snprintf(o->message, sizeof o->message, "%s%s%.250s", what, detail ? ": " : "", detail ? detail : "");
}

/* The lattice position of the surface at step k into the trajectory. */
static void bs_record(ash_sheet *s, bench_traj *t, int k)
{
    int i, j;
    for (j = 0; j < t->nv; j++)
        for (i = 0; i < t->nu; i++)
            ash_sample(s, (double)i / (t->nu - 1), (double)j / (t->nv - 1), t->p + (((size_t)k * t->nv + j) * t->nu + i) * 3, NULL);
}

/* Distance from the reference at its lattice, step k. */
static void bs_compare(ash_sheet *s, const bench_traj *r, int k, double side, bench_err *e)
{
    double sum = 0, worst = 0, p[3], rms;
    int i, j;
    if (!r || k > r->steps) return;
    for (j = 0; j < r->nv; j++)
        for (i = 0; i < r->nu; i++) {
            double d;
            ash_sample(s, (double)i / (r->nu - 1), (double)j / (r->nv - 1), p, NULL);
            d = bs_dist(p, r->p + (((size_t)k * r->nv + j) * r->nu + i) * 3);
            sum += d * d;
            if (d > worst) worst = d;
        }
    rms = sqrt(sum / (r->nu * r->nv)) / side;
    worst /= side;
    e->steps = k;
    e->rms_last = rms;
    e->max_last = worst;
    if (rms > e->rms_worst) e->rms_worst = rms;
    if (worst > e->max_worst) e->max_worst = worst;
}

/* Copies the sheet's crack-free mesh into the frame slot. */
static int bs_keep_frame(ash_sheet *s, bench_frames *f, int step)
{
    ash_mesh m;
    bench_mesh *dst = &f->mesh[f->count];
    if (ash_get_mesh(s, &m) != ASH_OK) return 0;
    dst->vertex_count = m.vertex_count;
    dst->triangle_count = m.triangle_count;
    dst->positions = (float *)malloc(sizeof(float) * 3 * (size_t)m.vertex_count);
    dst->indices = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)m.triangle_count);
    if (!dst->positions || !dst->indices) {
        free(dst->positions); free(dst->indices);
        memset(dst, 0, sizeof *dst);
        ash_mesh_free(s, &m);
        return 0;
    }
    memcpy(dst->positions, m.positions, sizeof(float) * 3 * (size_t)m.vertex_count);
    memcpy(dst->indices, m.indices, sizeof(uint32_t) * 3 * (size_t)m.triangle_count);
    ash_mesh_free(s, &m);
    f->step[f->count++] = step;
    return 1;
}

/* Points per level and the refined share of the area, from the leaf cells at full room. */
static void bs_level_measures(ash_sheet *s, bench_sim_out *o)
{
    ash_view v = ash_get_view(s);
    int k, w = 0, h = 0, max_level = ash_get_desc(s).max_level;
    uint8_t *cells;
    for (k = 0; k < v.count; k++) {
        int lev = v.level[v.index[k]]; /* the view's arrays are indexed by grid index */
        o->level_points[lev < BENCH_MAX_LEVELS ? lev : BENCH_MAX_LEVELS - 1]++;
    }
    if (ash_get_cell_levels(s, NULL, 0, &w, &h) != ASH_OK || w <= 0 || h <= 0) return;
    cells = (uint8_t *)malloc((size_t)w * (size_t)h);
    if (!cells) return;
    if (ash_get_cell_levels(s, cells, (size_t)w * (size_t)h, &w, &h) == ASH_OK) {
        size_t n = (size_t)w * (size_t)h, i, above = 0, finest = 0;
        for (i = 0; i < n; i++) { above += cells[i] > 0; finest += cells[i] >= max_level; }
        o->refined_area = (double)above / (double)n;
        o->finest_area = (double)finest / (double)n;
    }
    free(cells);
}

static double bs_edge_mean_z(ash_sheet *s, int edge)
{
    double z = 0, p[3];
    int i;
    for (i = 0; i <= 36; i++) {
        if (edge == 1) ash_sample(s, 1.0, i / 36.0, p, NULL);
        else ash_sample(s, i / 36.0, 0.0, p, NULL);
        z += p[2];
    }
    return z / 37;
}

/* Largest stretch of the segments along u between lattice neighbours of an n x n lattice. */
static double bs_stretch(ash_sheet *s, const ash_desc *d, int n)
{
    double worst = 0, a[3], c[3], h = d->size_x / (n - 1);
    int i, j;
    for (j = 0; j < n; j++)
        for (i = 0; i + 1 < n; i++) {
            ash_sample(s, (double)i / (n - 1), (double)j / (n - 1), a, NULL);
            ash_sample(s, (double)(i + 1) / (n - 1), (double)j / (n - 1), c, NULL);
            if (bs_dist(a, c) / h - 1 > worst) worst = bs_dist(a, c) / h - 1;
        }
    return worst;
}

static void bs_final_measures(ash_sheet *s, const bench_sim_in *in, bench_sim_out *o)
{
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, p[3], q[3], zs = 0, ke, ge, ee;
    int i, j, k;
    for (j = 0; j <= 36; j++)
        for (i = 0; i <= 36; i++) {
            ash_sample(s, i / 36.0, j / 36.0, p, NULL);
            for (k = 0; k < 3; k++) { if (p[k] < lo[k]) lo[k] = p[k]; if (p[k] > hi[k]) hi[k] = p[k]; }
            zs += p[2];
        }
    o->min_z = lo[2]; o->extent_x = hi[0] - lo[0]; o->extent_y = hi[1] - lo[1]; o->mean_z = zs / (37 * 37);
    if (in->free_edge == 1) { ash_sample(s, 1, 0, p, NULL); ash_sample(s, 1, 1, q, NULL); o->edge_width = bs_dist(p, q); }
    if (in->free_edge == 2) { ash_sample(s, 0, 0, p, NULL); ash_sample(s, 1, 0, q, NULL); o->edge_width = bs_dist(p, q); }
    ash_energy(s, &ke, &ge, &ee);
    o->energy_kin = ke;
    o->energy_pot = ge + ee;
    o->mass = ash_total_mass(s);
    o->crease_last = ash_max_crease_angle(s);
}

/* The implicit integrator is refused by the scene layer and by ash_create when it is not
   compiled in: ask ash_create itself, so the entry is skipped for exactly that reason. */
static int bs_implicit_available(const ashs_scene *sc, bench_sim_out *o)
{
    ash_desc d = sc->desc;
    ash_sheet *probe = NULL;
    ash_result r;
    d.integrator = ASH_IMPLICIT_EULER;
    r = ash_create(&d, &probe);
    ash_destroy(probe);
    if (r == ASH_ERR_UNAVAILABLE) { bs_fail(o, BENCH_SKIPPED, "ash_create returned ASH_ERR_UNAVAILABLE", NULL); return 0; }
    return 1;
}

static int bs_steps(const bench_sim_in *in, ashs_world *w, int frame_every, bench_sim_out *o)
{
    const ash_desc d = ash_get_desc(w->sheet);
    int k, frame_step[BENCH_MAX_FRAMES], frames = 0, next = 0;
    o->side = d.size_x > d.size_y ? d.size_x : d.size_y;
    if (in->record) bs_record(w->sheet, in->record, 0);
    if (in->frames) frames = bench_frame_steps(o->steps, frame_every, frame_step);
    for (k = 1; k <= o->steps; k++) {
        double t0 = bs_wall(NULL), c0 = bs_clock(CLOCK_THREAD_CPUTIME_ID);
        ash_result r = ash_step(w->sheet);
        ash_stats st;
        o->wall += bs_wall(NULL) - t0;
        o->cpu += bs_clock(CLOCK_THREAD_CPUTIME_ID) - c0;
        if (r != ASH_OK) {
            char what[64];
            snprintf(what, sizeof what, "step %d: %s", k, ash_result_string(r));
            bs_fail(o, BENCH_FAILED, what, ash_last_error(w->sheet));
            return o->status;
        }
        o->steps_done = k;
        st = ash_get_stats(w->sheet);
        if (st.active_points > o->active_max) o->active_max = st.active_points;
        if (in->record && k <= in->record->steps) bs_record(w->sheet, in->record, k);
        if (next < frames && k == frame_step[next]) {
            next++;
            if (!bs_keep_frame(w->sheet, in->frames, k)) { bs_fail(o, BENCH_FAILED, "ash_get_mesh failed or out of memory", NULL); return o->status; }
        }
        if (!in->sample) continue;
        bs_compare(w->sheet, in->ref[0], k, o->side, &o->err[0]);
        bs_compare(w->sheet, in->ref[1], k, o->side, &o->err[1]);
        if (in->free_edge && ash_time(w->sheet) <= in->edge_until + 1e-9) {
            double z = bs_edge_mean_z(w->sheet, in->free_edge);
            if (k == 1 || z < o->edge_low) o->edge_low = z;
        }
        if (in->stretch_n > 1 && (k % 10 == 0 || k == o->steps)) {
            double sv = bs_stretch(w->sheet, &d, in->stretch_n);
            if (sv > o->stretch) o->stretch = sv;
        }
    }
    return BENCH_OK;
}

/* Loads the scene, leaving out every [drop] section when drop is given. */
static ashs_result bs_load(const char *path, const char *drop, ashs_scene **sc, ashs_error *err)
{
    char dir[ASHS_MAX_PATH], line[512], head[80];
    FILE *f;
    char *text;
    size_t n = 0, cap = 1 << 16, len;
    int skipping = 0;
    ashs_result r;
    const char *slash;
    if (!drop) return ashs_load(path, sc, err);
    f = fopen(path, "r");
    text = (char *)malloc(cap);
    if (!f || !text) { if (f) fclose(f); free(text); return ashs_load(path, sc, err); }
    snprintf(head, sizeof head, "[%s]", drop);
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '[') skipping = !strncmp(line, head, strlen(head));
        if (skipping) continue;
        len = strlen(line);
        if (n + len + 1 > cap) {
            char *g = (char *)realloc(text, cap * 2);
            if (!g) break;
            text = g;
            cap *= 2;
        }
        memcpy(text + n, line, len);
        n += len;
    }
    fclose(f);
    slash = strrchr(path, '/');
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) : 1, slash ? path : ".");
    r = ashs_load_memory(text, n, path, dir, sc, err);
    free(text);
    return r;
}

/* ash_step reports DIVERGED only for non-finite values: a sheet whose explicit integration has
   gone unstable can grow without bound and stay finite. Such a run is a failure too. */
static void bs_check_blow_up(bench_sim_out *o)
{
    double limit = 1000 * o->side, far = o->err[0].max_worst > o->err[1].max_worst ? o->err[0].max_worst : o->err[1].max_worst;
    char what[160];
    if (o->status != BENCH_OK) return;
    if (fabs(o->min_z) < limit && o->extent_x < limit && o->extent_y < limit && fabs(o->mean_z) < limit && far < 1000) return;
    snprintf(what, sizeof what, "the sheet blew up, still finite so ash_step reported no DIVERGED (extent %.3g m, lowest z %.3g m)",
             o->extent_x > o->extent_y ? o->extent_x : o->extent_y, o->min_z);
    bs_fail(o, BENCH_FAILED, what, NULL);
}

static int bs_run(const bench_sim_in *in, bench_sim_out *o)
{
    ashs_scene *sc = NULL;
    ashs_error err;
    ashs_world w;
    ashs_build_opts bo;
    ash_stats st;
    memset(o, 0, sizeof *o);
    if (bs_load(in->scene_path, in->drop_section, &sc, &err) != ASHS_OK) { bs_fail(o, BENCH_FAILED, "scene", err.text); return o->status; }
    if (in->implicit && !bs_implicit_available(sc, o)) { ashs_free(sc); return o->status; }
    if (ashs_set_args(sc, in->sets, in->nsets) != ASHS_OK) {
        bs_fail(o, BENCH_FAILED, "--set", ashs_last_error(sc));
        ashs_free(sc);
        return o->status;
    }
    if (in->shift[0] != 0 || in->shift[1] != 0 || in->shift[2] != 0 || in->dt_scale != 0) {
        /* the chaos floor's perturbations: through ashs_set, so the scene checks them as any override */
        char v[128];
        int ok = 1;
        snprintf(v, sizeof v, "%.17g %.17g %.17g", sc->desc.origin[0] + in->shift[0], sc->desc.origin[1] + in->shift[1],
                 sc->desc.origin[2] + in->shift[2]);
        ok = ashs_set(sc, "sheet.origin", v) == ASHS_OK;
        if (ok && in->dt_scale != 0) {
            snprintf(v, sizeof v, "%.17g", sc->desc.time_step * in->dt_scale);
            ok = ashs_set(sc, "solver.time_step", v) == ASHS_OK;
        }
        if (!ok) { bs_fail(o, BENCH_FAILED, "perturbation", ashs_last_error(sc)); ashs_free(sc); return o->status; }
    }
    if (in->implicit && ashs_set(sc, "solver.integrator", "implicit") != ASHS_OK) {
        bs_fail(o, BENCH_FAILED, "solver.integrator=implicit", ashs_last_error(sc));
        ashs_free(sc);
        return o->status;
    }
    memset(&bo, 0, sizeof bo);
    bo.clock = in->cpu_clock ? bs_cpu : bs_wall;
    if (ashs_build(sc, &bo, &w) != ASHS_OK) { bs_fail(o, BENCH_FAILED, "build", w.error); ashs_free(sc); return o->status; }
    o->steps = sc->run.steps;
    o->nx = sc->desc.nx; o->ny = sc->desc.ny;
    if (in->record) {
        if (in->record->nu == 0) {
            in->record->nu = (sc->desc.nx - 1) * (1 << in->record->level) + 1;
            in->record->nv = (sc->desc.ny - 1) * (1 << in->record->level) + 1;
        }
        in->record->steps = o->steps;
        in->record->p = (double *)calloc((size_t)(o->steps + 1) * in->record->nu * in->record->nv * 3, sizeof(double));
        if (!in->record->p) { bs_fail(o, BENCH_FAILED, "out of memory for the reference", NULL); ashs_world_free(&w); ashs_free(sc); return o->status; }
    }
    if (in->frames) memset(in->frames, 0, sizeof *in->frames);
    bs_steps(in, &w, sc->run.frame_every, o);
    if (in->record && o->steps_done < in->record->steps) in->record->steps = o->steps_done;
    st = ash_get_stats(w.sheet);
    o->collision = st.sum.collision; o->dynamics = st.sum.dynamics; o->backup = st.sum.backup;
    o->refinement = st.sum.refinement; o->total = st.sum.total;
    o->coarsening = st.sum.coarsening;
    o->coarsenings = (long long)st.coarsenings_sum; o->thrash_cycles = (long long)st.thrash_cycles_sum;
    o->active_last = st.active_points; o->finest_level = st.finest_level;
    o->substeps = st.substeps_sum; o->spring_evals = st.spring_evals_sum;
    o->sim_time = ash_time(w.sheet);
    bs_final_measures(w.sheet, in, o);
    bs_level_measures(w.sheet, o);
    bs_check_blow_up(o);
    ashs_world_free(&w);
    ashs_free(sc);
    return o->status;
}

int NAME(bench_sim_run_)(const bench_sim_in *in, bench_sim_out *out)
{
    return bs_run(in, out);
}
