/* bench_peers - the library's side of `make bench-peers`: one run of a PEER_SCENES.md scene
   ("hang" or "poles", examples/peer_hang.ini and peer_poles.ini) at N x N, printed as one
   JSON line with the same keys as the peer scripts in tools/bench/peers/ (Taichi, MuJoCo).

   usage: bench_peers --scene hang|poles --n N [--rule paper|consistent] [--accum 0|1]
                      [--integrator symplectic|explicit] [--examples DIR] [--seconds S]
                      [--substeps K]

   The scene file is used as written (uniform grid, 1/60 s steps, sub-steps chosen by the
   library as the smallest stable count, or K per step with --substeps: peers/same_model.py
   runs it at Taichi's step) with --set overrides for sheet.nx/ny, the rule, the integrator,
   solver.substeps and run.steps. Only ash_step is timed, with CLOCK_THREAD_CPUTIME_ID (and
   CLOCK_MONOTONIC for wall time); the measures are taken between steps, at every 1/60 s, the
   same as the peer scripts do (tools/bench/peers/scene.py defines them; bp_measure below is
   the same arithmetic):
     edge_low   lowest mean height of the free edge's N particles (x = 1) for t <= 0.6 s
     edge_end   its mean height at the end (2 s)
     stretch    largest |x_a - x_b| / rest - 1 over every structural and shear spring, over
                t = 0 and every sample; stretch_swing the same for t <= 0.6 s only
     centre_z, mean_z, min_z   the sheet's centre (the particle at it, or the mean of the 4
                around it for even N), its mean and lowest height at the end
     pierced    poles whose axis crosses the sheet (a triangle of the grid whose xy projection
                holds the axis) between the pole's bottom and a thickness below its tip
   --accum picks the accumulation type: this file is compiled three times, twice with
   BENCH_PEERS_SIM (the library and the scene reader each a static copy, ASH_ACCUM = 0 and 1)
   and once as the main program that calls either copy (tools/bench/peers.mk). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BP_MAX_POLES 16

/* What a run takes and what it gives, shared by the main program and the static copies. */
typedef struct bp_in {
    const char *scene, *examples, *rule, *integrator;
    int n, substeps;
    double seconds;
} bp_in;

typedef struct bp_out {
    int ok;
    char error[512];
    double cpu, wall, sim_time, frame_dt;
    int frames, substeps; /* level-0 sub-steps per 1/60 s step */
    long long spring_evals, substeps_sum;
    double edge_low, edge_end, stretch, stretch_swing, centre_z, mean_z, min_z;
    int poles, pierced;
} bp_out;

typedef int (*bp_run_fn)(const bp_in *in, bp_out *out);

#ifdef BENCH_PEERS_SIM
/* ---- one static copy of the library per ASH_ACCUM ---- */
#define BENCH_LIBRARY_COPY
#include "tools/bench/bench.h"

#define BP_CAT2(a, b) a##b
#define BP_CAT(a, b) BP_CAT2(a, b)

typedef struct bp_poles {
    int count;
    double xy[BP_MAX_POLES][2], z0[BP_MAX_POLES], z1[BP_MAX_POLES];
} bp_poles;

static double bp_clock(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void bp_fail(bp_out *o, const char *what, const char *detail)
{
    o->ok = 0;
    snprintf(o->error, sizeof o->error, "%s%s%.400s", what, detail && *detail ? ": " : "", detail ? detail : "");
}

/* The N x N particle positions, p[(j * n + i) * 3], from the view of a uniform sheet. */
static int bp_positions(const ash_sheet *s, int n, double *p)
{
    ash_view v = ash_get_view(s);
    int k;
    if (v.count != n * n) return 0;
    for (k = 0; k < v.count; k++) {
        double u, w;
        int i, j, g = v.index[k];
        ash_view_uv(&v, k, &u, &w);
        i = (int)floor(u * (n - 1) + 0.5);
        j = (int)floor(w * (n - 1) + 0.5);
        p[(j * n + i) * 3 + 0] = v.x[g];
        p[(j * n + i) * 3 + 1] = v.y[g];
        p[(j * n + i) * 3 + 2] = v.z[g];
    }
    return 1;
}

static double bp_dist(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Largest stretch over the structural and both shear springs of the grid. */
static double bp_stretch(const double *p, int n, double h)
{
    static const int off[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    double worst = -1;
    int i, j, k;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            for (k = 0; k < 4; k++) {
                int a = i + off[k][0], b = j + off[k][1];
                double rest = (off[k][0] && off[k][1]) ? h * sqrt(2.0) : h, e;
                if (a >= n || b < 0 || b >= n) continue;
                e = bp_dist(p + (j * n + i) * 3, p + (b * n + a) * 3) / rest - 1;
                if (e > worst) worst = e;
            }
    return worst;
}

static double bp_edge_mean_z(const double *p, int n)
{
    double z = 0;
    int j;
    for (j = 0; j < n; j++) z += p[(j * n + n - 1) * 3 + 2];
    return z / n;
}

/* Height of the sheet at its material centre: the middle particle or the mean of four. */
static double bp_centre_z(const double *p, int n)
{
    int a = (n - 1) / 2, b = n / 2;
    return 0.25 * (p[(a * n + a) * 3 + 2] + p[(a * n + b) * 3 + 2] + p[(b * n + a) * 3 + 2] + p[(b * n + b) * 3 + 2]);
}

/* Does the vertical line through xy cross triangle (a, b, c) between z0 and zmax? */
static int bp_line_crosses(const double *a, const double *b, const double *c, const double xy[2], double z0, double zmax)
{
    double d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]), l1, l2, l3, z;
    if (fabs(d) < 1e-300) return 0;
    l1 = ((b[1] - c[1]) * (xy[0] - c[0]) + (c[0] - b[0]) * (xy[1] - c[1])) / d;
    l2 = ((c[1] - a[1]) * (xy[0] - c[0]) + (a[0] - c[0]) * (xy[1] - c[1])) / d;
    l3 = 1 - l1 - l2;
    if (l1 < 0 || l2 < 0 || l3 < 0) return 0;
    z = l1 * a[2] + l2 * b[2] + l3 * c[2];
    return z >= z0 && z <= zmax;
}

/* Poles whose axis passes through the sheet below its tip (a thickness below, for contact
   softness): the sheet has been pierced there rather than caught on top. */
static int bp_pierced(const double *p, int n, const bp_poles *poles, double thickness)
{
    int k, i, j, count = 0;
    for (k = 0; k < poles->count; k++) {
        int hit = 0;
        for (j = 0; j + 1 < n && !hit; j++)
            for (i = 0; i + 1 < n && !hit; i++) {
                const double *q00 = p + (j * n + i) * 3, *q10 = q00 + 3, *q01 = q00 + 3 * n, *q11 = q01 + 3;
                double top = poles->z1[k] - thickness;
                hit = bp_line_crosses(q00, q10, q11, poles->xy[k], poles->z0[k], top) ||
                      bp_line_crosses(q00, q11, q01, poles->xy[k], poles->z0[k], top);
            }
        count += hit;
    }
    return count;
}

static void bp_collect_poles(const ashs_scene *sc, bp_poles *poles)
{
    int k, m;
    poles->count = 0;
    for (k = 0; k < sc->object_count; k++) {
        const ashs_object *o = &sc->objects[k];
        if (o->type != ASHS_POLES || !o->enabled) continue;
        for (m = 0; m + 1 < o->list_count && poles->count < BP_MAX_POLES; m += 2, poles->count++) {
            poles->xy[poles->count][0] = o->list[m] + o->position[0];
            poles->xy[poles->count][1] = o->list[m + 1] + o->position[1];
            poles->z0[poles->count] = o->z0 + o->position[2];
            poles->z1[poles->count] = o->z1 + o->position[2];
        }
    }
}

static ashs_scene *bp_load(const bp_in *in, bp_out *o)
{
    char path[1024], nx[32], ny[32], rule[64], integ[64], steps[32], subs[32];
    const char *sets[6];
    ashs_scene *sc = NULL;
    ashs_error err;
    snprintf(path, sizeof path, "%s/peer_%s.ini", in->examples, in->scene);
    if (ashs_load(path, &sc, &err) != ASHS_OK) { bp_fail(o, "scene", err.text); return NULL; }
    snprintf(nx, sizeof nx, "sheet.nx=%d", in->n);
    snprintf(ny, sizeof ny, "sheet.ny=%d", in->n);
    snprintf(rule, sizeof rule, "adaptivity.rule=%s", in->rule);
    snprintf(integ, sizeof integ, "solver.integrator=%s", in->integrator);
    snprintf(steps, sizeof steps, "run.steps=%d", (int)floor(in->seconds / sc->desc.time_step + 0.5));
    snprintf(subs, sizeof subs, "solver.substeps=%d", in->substeps);
    sets[0] = nx; sets[1] = ny; sets[2] = rule; sets[3] = integ; sets[4] = steps; sets[5] = subs;
    if (ashs_set_args(sc, sets, 6) != ASHS_OK) { bp_fail(o, "--set", ashs_last_error(sc)); ashs_free(sc); return NULL; }
    if (sc->desc.adaptive) { bp_fail(o, "scene", "not a uniform grid (adaptivity.adaptive is on)"); ashs_free(sc); return NULL; }
    return sc;
}

/* The measures of one sample at time t (see the file's comment). */
static void bp_measure(const double *p, int n, double h, double t, int last, const bp_poles *poles, double thickness, bp_out *o)
{
    double s = bp_stretch(p, n, h);
    if (s > o->stretch) o->stretch = s;
    if (t <= 0.6 + 1e-9) {
        double z = bp_edge_mean_z(p, n);
        if (z < o->edge_low) o->edge_low = z;
        if (s > o->stretch_swing) o->stretch_swing = s;
    }
    if (last) {
        double sum = 0, lo = 1e300;
        int k;
        for (k = 0; k < n * n; k++) {
            sum += p[k * 3 + 2];
            if (p[k * 3 + 2] < lo) lo = p[k * 3 + 2];
        }
        o->edge_end = bp_edge_mean_z(p, n);
        o->centre_z = bp_centre_z(p, n);
        o->mean_z = sum / (n * n);
        o->min_z = lo;
        o->pierced = bp_pierced(p, n, poles, thickness);
    }
}

static int bp_steps(ashs_scene *sc, ashs_world *w, const bp_poles *poles, double *p, bp_out *o)
{
    const int n = sc->desc.nx;
    const double h = sc->desc.size_x / (n - 1);
    int k;
    if (!bp_positions(w->sheet, n, p)) { bp_fail(o, "view", "the sheet is not a uniform N x N grid"); return 0; }
    bp_measure(p, n, h, 0, sc->run.steps == 0, poles, sc->desc.thickness, o);
    for (k = 1; k <= sc->run.steps; k++) {
        double c0 = bp_clock(CLOCK_THREAD_CPUTIME_ID), t0 = bp_clock(CLOCK_MONOTONIC);
        ash_result r = ash_step(w->sheet);
        o->cpu += bp_clock(CLOCK_THREAD_CPUTIME_ID) - c0;
        o->wall += bp_clock(CLOCK_MONOTONIC) - t0;
        if (r != ASH_OK) {
            char what[96];
            snprintf(what, sizeof what, "step %d: %s", k, ash_result_string(r));
            bp_fail(o, what, ash_last_error(w->sheet));
            return 0;
        }
        if (!bp_positions(w->sheet, n, p)) { bp_fail(o, "view", "the sheet refined: not a uniform grid any more"); return 0; }
        bp_measure(p, n, h, ash_time(w->sheet), k == sc->run.steps, poles, sc->desc.thickness, o);
        o->frames = k;
    }
    return 1;
}

static int bp_run(const bp_in *in, bp_out *o)
{
    ashs_scene *sc;
    ashs_world w;
    bp_poles poles;
    ash_stats st;
    double *p;
    memset(o, 0, sizeof *o);
    o->ok = 1;
    o->edge_low = 1e300;
    o->stretch = o->stretch_swing = -1;
    if (!(sc = bp_load(in, o))) return 0;
    bp_collect_poles(sc, &poles);
    o->poles = poles.count;
    if (ashs_build(sc, NULL, &w) != ASHS_OK) { bp_fail(o, "build", w.error); ashs_free(sc); return 0; }
    p = (double *)malloc(sizeof(double) * 3 * (size_t)in->n * (size_t)in->n);
    if (!p) bp_fail(o, "out of memory", NULL);
    else bp_steps(sc, &w, &poles, p, o);
    st = ash_get_stats(w.sheet);
    o->substeps = ash_get_desc(w.sheet).substeps;
    o->frame_dt = sc->desc.time_step;
    o->spring_evals = (long long)st.spring_evals_sum;
    o->substeps_sum = (long long)st.substeps_sum;
    o->sim_time = ash_time(w.sheet);
    free(p);
    ashs_world_free(&w);
    ashs_free(sc);
    return o->ok;
}

int BP_CAT(bench_peers_run_, ASH_ACCUM)(const bp_in *in, bp_out *out);
int BP_CAT(bench_peers_run_, ASH_ACCUM)(const bp_in *in, bp_out *out) { return bp_run(in, out); }

#else
/* ---- the main program ---- */
int bench_peers_run_0(const bp_in *in, bp_out *out);
int bench_peers_run_1(const bp_in *in, bp_out *out);

static const struct { int accum; const char *name; bp_run_fn run; } bp_accums[] = {
    {0, "long double", bench_peers_run_0},
    {1, "double", bench_peers_run_1},
};

static void bp_usage(FILE *f)
{
    fprintf(f, "usage: bench_peers --scene hang|poles --n N [--rule paper|consistent] [--accum 0|1]\n"
               "                   [--integrator symplectic|explicit] [--examples DIR] [--seconds S]\n"
               "                   [--substeps K]   (sub-steps per 1/60 s step; 0: the smallest stable count)\n"
               "prints one JSON line: the run's thread CPU and wall seconds in ash_step and its measures\n");
}

/* A string as a JSON string body (the messages hold no control characters but may hold quotes). */
static void bp_json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') putchar('\\');
        putchar((unsigned char)*s < 0x20 ? ' ' : *s);
    }
    putchar('"');
}

/* Structural plus shear springs of an n x n grid (counted here, not taken from the library). */
static double bp_spring_count(int n) { return 2.0 * n * (n - 1) + 2.0 * (n - 1) * (n - 1); }

static void bp_print(const bp_in *in, int accum, const char *accum_name, const bp_out *o)
{
    double evals = (double)o->spring_evals, spring_steps = bp_spring_count(in->n) * (double)o->substeps_sum;
    printf("{\"sim\": \"library\", \"model\": \"springs, uniform grid, %s Euler, %s rule, %s accumulation\", ", in->integrator,
           in->rule, accum_name);
    printf("\"scene\": \"%s\", \"n\": %d, \"rule\": \"%s\", \"accum\": %d, \"precision\": \"float64 storage, %s accumulation\", ",
           in->scene, in->n, in->rule, accum, accum_name);
    printf("\"threads\": 1, \"ok\": %s, \"error\": ", o->ok ? "true" : "false");
    bp_json_string(o->error);
    printf(", \"sim_s\": %.9g, \"cpu_s\": %.9g, \"thread_cpu_s\": %.9g, \"wall_s\": %.9g, \"jit_s\": 0, ", o->sim_time, o->cpu,
           o->cpu, o->wall);
    printf("\"dt\": %.9g, \"substeps_per_frame\": %d, \"steps\": %lld, \"spring_evals\": %lld, \"ns_per_eval\": %.6g, "
           "\"ns_per_spring_step\": %.6g, ",
           o->substeps > 0 ? o->frame_dt / o->substeps : 0.0, o->substeps, o->substeps_sum, o->spring_evals,
           evals > 0 ? 1e9 * o->cpu / evals : 0.0, spring_steps > 0 ? 1e9 * o->cpu / spring_steps : 0.0);
    printf("\"frames\": %d, \"edge_low\": %.9g, \"edge_end\": %.9g, \"stretch\": %.9g, \"stretch_swing\": %.9g, \"centre_z\": %.9g, \"mean_z\": %.9g, "
           "\"min_z\": %.9g, \"poles\": %d, \"pierced\": %d}\n",
           o->frames, o->edge_low, o->edge_end, o->stretch, o->stretch_swing, o->centre_z, o->mean_z, o->min_z, o->poles, o->pierced);
}

int main(int argc, char **argv)
{
    bp_in in;
    bp_out out;
    int k, accum = 0, a;
    memset(&in, 0, sizeof in);
    in.scene = "hang"; in.examples = "examples"; in.rule = "paper"; in.integrator = "symplectic";
    in.n = 10; in.seconds = 2.0;
    for (k = 1; k < argc; k += 2) {
        const char *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h")) { bp_usage(stdout); return 0; }
        if (!v) { bp_usage(stderr); return 2; }
        if (!strcmp(argv[k], "--scene")) in.scene = v;
        else if (!strcmp(argv[k], "--n")) in.n = atoi(v);
        else if (!strcmp(argv[k], "--rule")) in.rule = v;
        else if (!strcmp(argv[k], "--accum")) accum = atoi(v);
        else if (!strcmp(argv[k], "--integrator")) in.integrator = v;
        else if (!strcmp(argv[k], "--examples")) in.examples = v;
        else if (!strcmp(argv[k], "--seconds")) in.seconds = atof(v);
        else if (!strcmp(argv[k], "--substeps")) in.substeps = atoi(v);
        else { bp_usage(stderr); return 2; }
    }
    if ((strcmp(in.scene, "hang") && strcmp(in.scene, "poles")) || in.n < 2 || !(in.seconds >= 0)) { bp_usage(stderr); return 2; }
    for (a = 0; a < (int)(sizeof bp_accums / sizeof bp_accums[0]); a++)
        if (bp_accums[a].accum == accum) break;
    if (a == (int)(sizeof bp_accums / sizeof bp_accums[0])) { fprintf(stderr, "bench_peers: --accum must be 0 or 1\n"); return 2; }
    bp_accums[a].run(&in, &out);
    bp_print(&in, accum, bp_accums[a].name, &out);
    return out.ok ? 0 : 1;
}
#endif
