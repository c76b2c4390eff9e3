/* bench_contacts - how often a sheet passes through itself and through thin obstacles.

   Every count comes from tests/crossings.h (orientation determinants on a uniform grid), run
   on the triangles of ash_get_mesh: nothing here asks the library what it thinks it did.
   Three parts:

   a. Self-crossings: the sheet's edges that pass through a triangle of the sheet with which
      they share no vertex (cx_count_self: crossing_edges), on every frame of
        - each example scene (examples/NAME.ini as the file says, through tools/ash_scene.h's
          ashs_load / ashs_build, stepped run.steps times), and of
        - random crumpling sheets: a 1 m sheet dropped upright (tilted, perturbed) onto a floor
          so that it folds onto itself in a pile, and a 1 m sheet lying on a floor squeezed
          between two walls (kinematic boxes) that approach each other; seeded layouts, both
          rules, adaptive (10 x 10, max_level 2) and uniform (37 x 37, no refinement).
   b. Pole pierces: seeded random layouts of four vertical poles (cylinders of radius 0 to
      2 cm, bases at z = 0 on a floor, tips at z = 1) under a 1 m sheet of 10 x 10 to 37 x 37
      masses dropped from 2, 10 or 30 cm above the tips; both rules, adaptive (max_level 2, or
      1 above 19 x 19) and uniform (the same grid, no refinement). Per frame: how many pole
      axes (base to tip) pass through the sheet's triangles. At the end: is the sheet still up
      (its highest vertex above z = 0.9), and how many tips it covers (the segment from a tip
      0.5 m straight up passes through the sheet).
   c. A box edge swept across a coarse sheet: a long kinematic box turned 45 degrees about its
      length (an edge leading) moves sideways through a 10 x 10 sheet that hangs from its top
      edge or lies held at its four corners; per frame, how many of the box's 12 edges pass
      through the sheet. Two cross-sections (2 and 6 cm), both rules, adaptive and uniform.

   A frame is taken every `every` steps (5; --every N, or --every file for each example
   scene's own run.frame_every; part c takes every step, since its box crosses the sheet in a
   few) and after the last step. Tables: frames, frames with any crossing, the largest count in
   a frame, and the sum over frames. A step that fails (ASH_ERR_DIVERGED, ...) ends its run;
   the tables count such runs.

   The crumpling, pole and box sheets share one material: fig7_poles.ini's cloth scaled to
   1 m (0.2 kg, k = 30 N/m, c = 0.09 N s/m, drag 0.5 1/s, thickness 4 mm), explicit Euler with
   the automatic sub-step count (times 1.5 under the paper's rule: the margin fig7_poles.ini
   takes over that rule's level borders). The dashpots bound the sub-step: it shrinks as
   1 / n^2 on an n x n sheet, so a 37 x 37 sheet takes 80 (paper) to 309 (consistent rule)
   sub-steps a step, and part b costs most of the run.

   usage: bench_contacts [--out DIR] [--examples DIR] [--every N|file] [--seeds N]
                         [--layouts N] [--only a|b|c] [--quick] [--self 0|1]
   --self: desc.self_collision for every sheet (default: the example scenes as their files
   say, off elsewhere). --seeds: crumpling layouts per scenario (3); --layouts: pole layouts (20); --quick: 1 seed,
   4 layouts, example scenes cut to 40 steps (a smoke run). Writes DIR/contacts.md
   (bench-out). CPU seconds are clock()'s. */
#define _POSIX_C_SOURCE 200809L
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include "tests/crossings.h"
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define BC_PI 3.14159265358979323846
enum { BC_MAX_SCENES = 64, BC_POLES = 4, BC_BOX_EDGES = 12 };

typedef struct bc_opts {
    const char *out, *examples, *only;
    int every, every_file, seeds, layouts, quick;
    int self; /* desc.self_collision for every sheet; -1: the example scenes as their files say, off elsewhere */
} bc_opts;

/* ---- tallies ---- */

/* Counts over the frames of one run or of many. */
typedef struct bc_tally {
    long frames, frames_any, max, total;
    long runs, runs_any, runs_failed;
    double cpu;
} bc_tally;

static void bc_tally_frame(bc_tally *t, long n)
{
    t->frames++;
    t->total += n;
    if (n > 0) t->frames_any++;
    if (n > t->max) t->max = n;
}

/* Adds one run's tally into an aggregate. */
static void bc_tally_add(bc_tally *sum, const bc_tally *run)
{
    sum->frames += run->frames;
    sum->frames_any += run->frames_any;
    sum->total += run->total;
    if (run->max > sum->max) sum->max = run->max;
    sum->runs += 1;
    sum->runs_any += run->frames_any > 0;
    sum->runs_failed += run->runs_failed;
    sum->cpu += run->cpu;
}

static double bc_cpu(void) { return (double)clock() / CLOCKS_PER_SEC; }

/* ---- counting on the mesh ---- */

/* Edges of the sheet through its own triangles (no shared vertex); -1 on an error. */
static long bc_self_crossings(const ash_sheet *s, long *pairs)
{
    ash_mesh m;
    cx_self_result r;
    int e;
    if (ash_get_mesh(s, &m) != ASH_OK) return -1;
    e = cx_count_self(m.positions, m.vertex_count, m.indices, m.triangle_count, &r, NULL, 0);
    ash_mesh_free(s, &m);
    if (e != CX_OK) return -1;
    if (pairs) *pairs = r.pairs;
    return r.crossing_edges;
}

/* Segments (6 doubles each) through the sheet's triangles; -1 on an error. per may be NULL. */
static long bc_segment_crossings(const ash_sheet *s, const double *seg, int n, int *per)
{
    ash_mesh m;
    cx_segment_result r;
    int e;
    if (ash_get_mesh(s, &m) != ASH_OK) return -1;
    e = cx_count_segments(m.positions, m.vertex_count, m.indices, m.triangle_count, seg, n, &r, per);
    ash_mesh_free(s, &m);
    return e == CX_OK ? r.crossing_segments : -1;
}

static double bc_max_vertex_z(const ash_sheet *s)
{
    ash_mesh m;
    double z = -1e300;
    int k;
    if (ash_get_mesh(s, &m) != ASH_OK) return z;
    for (k = 0; k < m.vertex_count; k++)
        if (m.positions[3 * k + 2] > z) z = m.positions[3 * k + 2];
    ash_mesh_free(s, &m);
    return z;
}

/* ---- seeded randomness (splitmix64) ---- */

static double bc_random(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}
static double bc_uniform(uint64_t *st, double lo, double hi) { return lo + (hi - lo) * bc_random(st); }

/* ---- the shared sheet and bodies ---- */

/* How a generated sheet is refined: adaptive with a max_level, or a uniform grid. */
typedef struct bc_mode { const char *name; int adaptive; } bc_mode;
static const bc_mode bc_modes[2] = {{"adaptive", 1}, {"uniform", 0}};
static const char *bc_rule_name(ash_rule r) { return r == ASH_RULE_CONSISTENT ? "consistent" : "paper"; }

/* fig7_poles.ini's cloth scaled to a 1 m square of n x n masses, lying in the xy plane from
   origin, refined adaptively up to max_level (0: a uniform grid). */
static ash_desc bc_cloth(const bc_opts *o, int n, ash_rule rule, int max_level)
{
    ash_desc d = ash_desc_paper();
    d.self_collision = o->self == 1;
    d.nx = d.ny = n;
    d.size_x = d.size_y = 1.0;
    d.mass = 0.2;
    d.stiffness = 30;
    d.damping = 0.09;
    d.drag = 0.5;
    d.thickness = 0.004;
    d.rule = rule;
    d.max_level = max_level;
    d.adaptive = max_level > 0;
    d.initial_room = max_level < 2 ? max_level : 2;
    return d;
}

/* Creates the sheet with the automatic sub-step count, times 1.5 under the paper's rule: the
   bound covers each level alone, not the paper rule's one-sided level borders (the margin
   fig7_poles.ini takes); the consistent rule's forces are reciprocal and single-rate. */
static ash_result bc_create(ash_desc *d, ash_sheet **s)
{
    double h = ash_stable_substep(d), n;
    if (!(h > 0)) return ASH_ERR_UNSTABLE;
    n = ceil(d->time_step / h - 1e-9);
    d->substeps = (int)(d->rule == ASH_RULE_PAPER ? ceil(1.5 * n) : n);
    return ash_create(d, s);
}

static ash_result bc_add_shape(ash_sheet *s, const ash_shape *sh, const double pos[3], const double quat[4], double mus,
                               double muk, ash_body_path_fn path, void *user)
{
    ash_body_desc b = ash_body_desc_default();
    b.shapes = sh;
    b.shape_count = 1;
    memcpy(b.position, pos, sizeof b.position);
    if (quat) memcpy(b.orientation, quat, sizeof b.orientation);
    b.friction_static = mus;
    b.friction_kinetic = muk;
    b.path = path;
    b.path_user = user;
    return ash_add_body(s, &b, NULL);
}

static ash_result bc_add_floor(ash_sheet *s)
{
    ash_shape sh;
    double o[3] = {0, 0, 0};
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_PLANE;
    return bc_add_shape(s, &sh, o, NULL, 0.5, 0.4, NULL, NULL);
}

/* A box moving in a straight line from `start` at `vel` between t0 and t1, turned by quat. */
typedef struct bc_mover { double start[3], vel[3], quat[4], t0, t1; } bc_mover;
static void bc_mover_path(void *user, double t, double pos[3], double quat[4])
{
    const bc_mover *m = (const bc_mover *)user;
    double tt = t < m->t0 ? m->t0 : t > m->t1 ? m->t1 : t;
    int k;
    for (k = 0; k < 3; k++) pos[k] = m->start[k] + m->vel[k] * (tt - m->t0);
    memcpy(quat, m->quat, 4 * sizeof(double));
}

static void bc_quat_axis_angle(const double axis[3], double deg, double q[4])
{
    double h = 0.5 * deg * BC_PI / 180, n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    q[0] = cos(h);
    q[1] = sin(h) * axis[0] / n; q[2] = sin(h) * axis[1] / n; q[3] = sin(h) * axis[2] / n;
}
static void bc_quat_rotate(const double q[4], const double v[3], double o[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double R[9];
    R[0] = 1 - 2 * (y * y + z * z); R[1] = 2 * (x * y - w * z);     R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);     R[4] = 1 - 2 * (x * x + z * z); R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);     R[7] = 2 * (y * z + w * x);     R[8] = 1 - 2 * (x * x + y * y);
    o[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    o[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    o[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

/* Moves every active point by a seeded random offset along `normal` (+-amp m) and gives it a
   random velocity (+-vamp m/s per axis), so that a buckling sheet picks its own folds. */
static void bc_perturb(ash_sheet *s, uint64_t *st, const double normal[3], double amp, double vamp)
{
    ash_view v = ash_get_view(s);
    int k, q;
    for (k = 0; k < v.count; k++) {
        int i = v.index[k];
        double a = bc_uniform(st, -amp, amp), p[3], vel[3];
        p[0] = v.x[i] + a * normal[0]; p[1] = v.y[i] + a * normal[1]; p[2] = v.z[i] + a * normal[2];
        for (q = 0; q < 3; q++) vel[q] = bc_uniform(st, -vamp, vamp);
        ash_set_point(s, k, p, vel);
    }
}

/* Copies a, then b (may be NULL), into dst of cap bytes, cut to fit (names and messages). */
static void bc_copy(char *dst, size_t cap, const char *a, const char *b)
{
    size_t n = 0;
    const char *src[2];
    int k;
    src[0] = a; src[1] = b;
    for (k = 0; k < 2; k++)
        for (; src[k] && *src[k] && n + 1 < cap; src[k]++) dst[n++] = *src[k];
    dst[n] = 0;
}

/* ---- part a: self-crossings ---- */

typedef struct bc_scene_row {
    char name[ASHS_MAX_NAME];
    const char *rule;
    int steps, every, failed_at, first_step;
    long max_pairs;
    bc_tally t;
    char error[160];
} bc_scene_row;

static int bc_name_cmp(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* The example scene files, sorted; returns the count. */
static int bc_list_scenes(const char *dir, char names[][ASHS_MAX_PATH], int cap)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char *ptr[BC_MAX_SCENES];
    char tmp[BC_MAX_SCENES][ASHS_MAX_PATH];
    int n = 0, k;
    if (!d) return 0;
    while ((e = readdir(d)) != NULL && n < cap && n < BC_MAX_SCENES) {
        size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
        if (strlen(dir) + len + 2 > ASHS_MAX_PATH) continue;
        bc_copy(tmp[n], ASHS_MAX_PATH, dir, "/");
        bc_copy(tmp[n] + strlen(tmp[n]), ASHS_MAX_PATH - strlen(tmp[n]), e->d_name, NULL);
        ptr[n] = tmp[n];
        n++;
    }
    closedir(d);
    qsort(ptr, (size_t)n, sizeof ptr[0], bc_name_cmp);
    for (k = 0; k < n; k++) bc_copy(names[k], ASHS_MAX_PATH, ptr[k], NULL);
    return n;
}

static void bc_run_scene(const bc_opts *o, const char *path, bc_scene_row *row)
{
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    int k, steps;
    double c0 = bc_cpu();
    memset(row, 0, sizeof *row);
    row->failed_at = -1;
    row->first_step = -1;
    if (ashs_load(path, &sc, &err) != ASHS_OK) {
        bc_copy(row->name, sizeof row->name, path, NULL);
        bc_copy(row->error, sizeof row->error, "load: ", err.text);
        row->t.runs_failed = 1;
        return;
    }
    bc_copy(row->name, sizeof row->name, sc->name, NULL);
    row->rule = bc_rule_name(sc->desc.rule);
    if (o->self >= 0) sc->desc.self_collision = o->self;
    if (ashs_build(sc, NULL, &w) != ASHS_OK) {
        bc_copy(row->error, sizeof row->error, "build: ", w.error);
        row->t.runs_failed = 1;
        ashs_free(sc);
        return;
    }
    steps = sc->run.steps;
    if (o->quick && steps > 40) steps = 40;
    row->steps = steps;
    row->every = o->every_file ? sc->run.frame_every : o->every;
    for (k = 1; k <= steps; k++) {
        if (ash_step(w.sheet) != ASH_OK) {
            row->failed_at = k;
            row->t.runs_failed = 1;
            char at[32];
            snprintf(at, sizeof at, "step %d: ", k);
            bc_copy(row->error, sizeof row->error, at, ash_last_error(w.sheet));
            break;
        }
        if (k % row->every == 0 || k == steps) {
            long pairs = 0, n = bc_self_crossings(w.sheet, &pairs);
            if (n < 0) continue;
            bc_tally_frame(&row->t, n);
            if (n > 0 && row->first_step < 0) row->first_step = k;
            if (pairs > row->max_pairs) row->max_pairs = pairs;
        }
    }
    row->t.runs = 1;
    row->t.runs_any = row->t.frames_any > 0;
    row->t.cpu = bc_cpu() - c0;
    ashs_world_free(&w);
    ashs_free(sc);
}

/* Crumpling scenarios. */
typedef enum bc_crumple { BC_PILE = 0, BC_SQUEEZE = 1 } bc_crumple;
static const char *bc_crumple_name[2] = {"pile (dropped upright)", "squeezed between walls"};

/* A 1 m sheet dropped upright from 0 to 30 cm onto the floor, tilted 0 to 15 degrees from the
   vertical in a random direction, its points pushed +-1 cm off its plane and moving at
   +-0.2 m/s: its lower part stops on the floor and the rest folds down onto it. 150 steps. */
static ash_result bc_build_pile(ash_desc *d, uint64_t *st, ash_sheet **out)
{
    double yaw = bc_uniform(st, 0, 360) * BC_PI / 180, tilt = bc_uniform(st, 0, 15) * BC_PI / 180;
    double drop = bc_uniform(st, 0, 0.3), nrm[3];
    ash_result r;
    int k;
    /* u horizontal at angle yaw; v up, leaning by tilt across u */
    d->axis_u[0] = cos(yaw); d->axis_u[1] = sin(yaw); d->axis_u[2] = 0;
    d->axis_v[0] = -sin(yaw) * sin(tilt); d->axis_v[1] = cos(yaw) * sin(tilt); d->axis_v[2] = cos(tilt);
    for (k = 0; k < 3; k++) d->origin[k] = -0.5 * d->axis_u[k];
    d->origin[2] = d->thickness + 0.011 + drop;
    if ((r = bc_create(d, out)) != ASH_OK) return r;
    if ((r = bc_add_floor(*out)) != ASH_OK) return r;
    nrm[0] = d->axis_u[1] * d->axis_v[2] - d->axis_u[2] * d->axis_v[1];
    nrm[1] = d->axis_u[2] * d->axis_v[0] - d->axis_u[0] * d->axis_v[2];
    nrm[2] = d->axis_u[0] * d->axis_v[1] - d->axis_u[1] * d->axis_v[0];
    bc_perturb(*out, st, nrm, 0.01, 0.2);
    return ASH_OK;
}

/* A 1 m sheet lying on the floor, its points lifted 0 to 1 cm at random, between two walls
   (boxes 10 cm thick, 1.4 m long, 30 cm high, turned up to 10 degrees about z) that start
   2 cm from its edges and close in at 0.2 to 0.4 m/s each until 25 cm apart. 150 steps. */
typedef struct bc_squeeze { bc_mover wall[2]; } bc_squeeze;
static ash_result bc_build_squeeze(ash_desc *d, uint64_t *st, bc_squeeze *sq, ash_sheet **out)
{
    ash_shape sh;
    ash_result r;
    double up[3] = {0, 0, 1};
    int w;
    d->origin[0] = d->origin[1] = -0.5;
    d->origin[2] = d->thickness;
    if ((r = bc_create(d, out)) != ASH_OK) return r;
    if ((r = bc_add_floor(*out)) != ASH_OK) return r;
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_BOX;
    sh.half_extents[0] = 0.05; sh.half_extents[1] = 0.7; sh.half_extents[2] = 0.15;
    for (w = 0; w < 2; w++) {
        bc_mover *m = &sq->wall[w];
        double side = w ? 1.0 : -1.0, speed = bc_uniform(st, 0.2, 0.4), travel = 0.5 + 0.02 - 0.125;
        bc_quat_axis_angle(up, bc_uniform(st, -10, 10), m->quat);
        m->start[0] = side * (0.5 + 0.02 + 0.05); m->start[1] = 0; m->start[2] = 0.15 + 0.001;
        m->vel[0] = -side * speed; m->vel[1] = m->vel[2] = 0;
        m->t0 = 0;
        m->t1 = travel / speed;
        if ((r = bc_add_shape(*out, &sh, m->start, m->quat, 0.5, 0.4, bc_mover_path, m)) != ASH_OK) return r;
    }
    {
        ash_view v = ash_get_view(*out);
        int k;
        for (k = 0; k < v.count; k++) {
            int i = v.index[k];
            double p[3];
            p[0] = v.x[i]; p[1] = v.y[i]; p[2] = v.z[i] + bc_uniform(st, 0, 0.01);
            ash_set_point(*out, k, p, NULL);
        }
    }
    return ASH_OK;
}

enum { BC_CRUMPLE_STEPS = 150 };

/* One crumpling run; its tally. */
static void bc_run_crumple(const bc_opts *o, bc_crumple kind, ash_rule rule, const bc_mode *mode, uint64_t seed,
                           bc_tally *t, long *active_end)
{
    ash_desc d = bc_cloth(o, mode->adaptive ? 10 : 37, rule, mode->adaptive ? 2 : 0);
    ash_sheet *s = NULL;
    bc_squeeze sq;
    uint64_t st = seed;
    ash_result r;
    double c0 = bc_cpu();
    int k;
    memset(t, 0, sizeof *t);
    r = kind == BC_PILE ? bc_build_pile(&d, &st, &s) : bc_build_squeeze(&d, &st, &sq, &s);
    *active_end = 0;
    if (r != ASH_OK) {
        fprintf(stderr, "crumple: %s\n", s ? ash_last_error(s) : ash_result_string(r));
        t->runs_failed = 1;
        ash_destroy(s);
        return;
    }
    for (k = 1; k <= BC_CRUMPLE_STEPS; k++) {
        if (ash_step(s) != ASH_OK) {
            fprintf(stderr, "%s, %s, %s, seed %llu: step %d: %s\n", bc_crumple_name[kind], bc_rule_name(rule), mode->name,
                    (unsigned long long)seed, k, ash_last_error(s));
            t->runs_failed = 1;
            break;
        }
        if (k % o->every == 0 || k == BC_CRUMPLE_STEPS) {
            long n = bc_self_crossings(s, NULL);
            if (n >= 0) bc_tally_frame(t, n);
        }
    }
    *active_end = ash_get_stats(s).active_points;
    t->cpu = bc_cpu() - c0;
    ash_destroy(s);
}

/* ---- part b: poles ---- */

typedef struct bc_layout {
    double x[BC_POLES], y[BC_POLES], r[BC_POLES], drop;
    int n;
} bc_layout;

static void bc_make_layout(uint64_t seed, bc_layout *L)
{
    static const double drops[3] = {0.02, 0.10, 0.30};
    uint64_t st = seed;
    int q;
    for (q = 0; q < BC_POLES; q++) {
        L->x[q] = bc_uniform(&st, -0.38, 0.38);
        L->y[q] = bc_uniform(&st, -0.38, 0.38);
        L->r[q] = bc_uniform(&st, 0.0, 0.02);
    }
    L->n = 10 + (int)(bc_random(&st) * 28); /* 10..37 */
    if (L->n > 37) L->n = 37;
    L->drop = drops[(int)(bc_random(&st) * 3) % 3];
}

typedef struct bc_pole_run {
    bc_tally t;
    int up, tips, failed, active_end;
} bc_pole_run;

enum { BC_POLE_STEPS = 150 };

static void bc_run_poles(const bc_opts *o, const bc_layout *L, ash_rule rule, const bc_mode *mode, bc_pole_run *out)
{
    int level = mode->adaptive ? (L->n <= 19 ? 2 : 1) : 0, k, q;
    ash_desc d = bc_cloth(o, L->n, rule, level);
    ash_sheet *s;
    double axes[6 * BC_POLES], above[6 * BC_POLES], c0 = bc_cpu();
    memset(out, 0, sizeof *out);
    d.origin[0] = d.origin[1] = -0.5;
    d.origin[2] = 1.0 + d.thickness + L->drop;
    if (bc_create(&d, &s) != ASH_OK || bc_add_floor(s) != ASH_OK) {
        out->failed = 1;
        ash_destroy(s);
        return;
    }
    for (q = 0; q < BC_POLES; q++) {
        ash_shape sh;
        double pos[3];
        memset(&sh, 0, sizeof sh);
        sh.type = ASH_SHAPE_CYLINDER;
        sh.radius = L->r[q];
        sh.half_height = 0.5;
        pos[0] = L->x[q]; pos[1] = L->y[q]; pos[2] = 0.5;
        if (bc_add_shape(s, &sh, pos, NULL, 0.9, 0.7, NULL, NULL) != ASH_OK) { out->failed = 1; ash_destroy(s); return; }
        axes[6 * q] = above[6 * q] = L->x[q];
        axes[6 * q + 1] = above[6 * q + 1] = L->y[q];
        axes[6 * q + 2] = 0; axes[6 * q + 3] = L->x[q]; axes[6 * q + 4] = L->y[q]; axes[6 * q + 5] = 1.0;
        above[6 * q + 2] = 1.0; above[6 * q + 3] = L->x[q]; above[6 * q + 4] = L->y[q]; above[6 * q + 5] = 1.5;
    }
    for (k = 1; k <= BC_POLE_STEPS; k++) {
        if (ash_step(s) != ASH_OK) {
            fprintf(stderr, "poles n=%d %s %s: step %d: %s\n", L->n, bc_rule_name(rule), mode->name, k, ash_last_error(s));
            out->failed = 1;
            break;
        }
        if (k % o->every == 0 || k == BC_POLE_STEPS) {
            long n = bc_segment_crossings(s, axes, BC_POLES, NULL);
            if (n >= 0) bc_tally_frame(&out->t, n);
        }
    }
    out->up = bc_max_vertex_z(s) > 0.9;
    out->tips = (int)bc_segment_crossings(s, above, BC_POLES, NULL);
    out->active_end = ash_get_stats(s).active_points;
    out->t.cpu = bc_cpu() - c0;
    out->t.runs_failed = out->failed;
    ash_destroy(s);
}

/* ---- part c: a box edge swept across a coarse sheet ---- */

typedef enum bc_sweep { BC_HANGING = 0, BC_LYING = 1 } bc_sweep;
static const char *bc_sweep_name[2] = {"hanging", "lying (held at two edges)"};

/* The 12 edges of a box (half extents he) at pose (pos, quat), 6 doubles each. */
static void bc_box_edges(const double he[3], const double pos[3], const double quat[4], double *seg)
{
    int ax, m, n = 0;
    for (ax = 0; ax < 3; ax++)
        for (m = 0; m < 4; m++) {
            int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3, end, k;
            for (end = 0; end < 2; end++) {
                double p[3], w[3];
                p[ax] = end ? he[ax] : -he[ax];
                p[a1] = m & 1 ? he[a1] : -he[a1];
                p[a2] = m & 2 ? he[a2] : -he[a2];
                bc_quat_rotate(quat, p, w);
                for (k = 0; k < 3; k++) seg[6 * n + 3 * end + k] = pos[k] + w[k];
            }
            n++;
        }
}

/* The box's 8 corners at its pose and its 12 faces as triangles (outward order not needed). */
static void bc_box_mesh(const double he[3], const double pos[3], const double quat[4], double corners[24], uint32_t tri[36])
{
    static const uint32_t faces[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                                          {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
    int c, k;
    for (c = 0; c < 8; c++) {
        double p[3], w[3];
        p[0] = c & 1 ? he[0] : -he[0]; p[1] = c & 2 ? he[1] : -he[1]; p[2] = c & 4 ? he[2] : -he[2];
        bc_quat_rotate(quat, p, w);
        for (k = 0; k < 3; k++) corners[3 * c + k] = pos[k] + w[k];
    }
    for (c = 0; c < 12; c++)
        for (k = 0; k < 3; k++) tri[3 * c + k] = faces[c][k];
}

static int bc_u64_cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* The sheet's edges (each once) that pass through a face of the box: the sheet through the
   box. -1 on an error. */
static long bc_sheet_through_box(const ash_sheet *s, const double he[3], const double pos[3], const double quat[4])
{
    ash_mesh m;
    double corners[24], *seg;
    uint32_t tri[36];
    uint64_t *keys;
    cx_segment_result r;
    long ne = 0, u = 0, i;
    int e = CX_ERR_MEMORY, t, j;
    if (ash_get_mesh(s, &m) != ASH_OK) return -1;
    keys = (uint64_t *)malloc(sizeof(uint64_t) * 3 * (size_t)(m.triangle_count > 0 ? m.triangle_count : 1));
    seg = (double *)malloc(sizeof(double) * 18 * (size_t)(m.triangle_count > 0 ? m.triangle_count : 1));
    if (keys && seg) {
        for (t = 0; t < m.triangle_count; t++)
            for (j = 0; j < 3; j++) {
                uint32_t a = m.indices[3 * t + j], b = m.indices[3 * t + (j + 1) % 3];
                keys[ne++] = a < b ? ((uint64_t)a << 32) | b : ((uint64_t)b << 32) | a;
            }
        qsort(keys, (size_t)ne, sizeof *keys, bc_u64_cmp);
        for (i = 0; i < ne; i++) {
            uint32_t a, b;
            if (i > 0 && keys[i] == keys[i - 1]) continue;
            a = (uint32_t)(keys[i] >> 32); b = (uint32_t)(keys[i] & 0xffffffffu);
            for (j = 0; j < 3; j++) {
                seg[6 * u + j] = m.positions[3 * a + j];
                seg[6 * u + 3 + j] = m.positions[3 * b + j];
            }
            u++;
        }
        bc_box_mesh(he, pos, quat, corners, tri);
        e = cx_count_segments_d(corners, 8, tri, 12, seg, (int)u, &r, NULL);
    }
    free(keys);
    free(seg);
    ash_mesh_free(s, &m);
    return e == CX_OK ? r.crossing_segments : -1;
}

enum { BC_SWEEP_STEPS = 120, BC_SETTLE_STEPS = 60, BC_LYING_STEPS = 180 };

/* A 1.4 m box of square cross-section `side`, along x and turned 45 degrees about x so that an
   edge leads, moves along +y at 0.5 m/s through a 10 x 10 sheet:
   - hanging: the sheet hangs in the plane y = 0 from its clamped top edge (z = 1.2); the box,
     its centre at z = 0.7, goes from y = -0.3 to y = +0.5 (1.6 s, 120 steps);
   - lying: the sheet, held along its edges x = -0.5 and x = +0.5 at z = 0.5, first settles
     for 60 steps (not counted); then the box, its centre at the height the sheet's centre has
     settled to (so its leading edge meets the sheet edge-on there, and passes under the
     higher parts near the held edges), goes from y = -0.7 to y = +0.7 (2.8 s, 180 steps). */
static void bc_run_sweep(const bc_opts *o, bc_sweep kind, double side, ash_rule rule, const bc_mode *mode, int control, bc_tally *t,
                         bc_tally *through, int *contact_steps)
{
    ash_desc d = bc_cloth(o, 10, rule, mode->adaptive ? 2 : 0);
    ash_sheet *s;
    ash_shape sh;
    bc_mover m;
    double xaxis[3] = {1, 0, 0}, he[3], seg[6 * BC_BOX_EDGES], c0 = bc_cpu(), c[3] = {0, 0, 0};
    int k, i, steps = kind == BC_HANGING ? BC_SWEEP_STEPS : BC_LYING_STEPS;
    memset(t, 0, sizeof *t);
    memset(through, 0, sizeof *through);
    *contact_steps = 0;
    if (kind == BC_HANGING) {
        d.origin[0] = -0.5; d.origin[1] = 0; d.origin[2] = 0.2;
        d.axis_v[0] = 0; d.axis_v[1] = 0; d.axis_v[2] = 1;
    } else {
        d.origin[0] = d.origin[1] = -0.5; d.origin[2] = 0.5;
    }
    if (bc_create(&d, &s) != ASH_OK) { t->runs_failed = 1; return; }
    for (i = 0; i < (kind == BC_HANGING ? d.nx : d.ny); i++) {
        if (kind == BC_HANGING) ash_clamp(s, i, d.ny - 1, NULL, NULL);
        else { ash_clamp(s, 0, i, NULL, NULL); ash_clamp(s, d.nx - 1, i, NULL, NULL); }
    }
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_BOX;
    he[0] = 0.7; he[1] = he[2] = 0.5 * side;
    memcpy(sh.half_extents, he, sizeof he);
    bc_quat_axis_angle(xaxis, 45, m.quat);
    m.vel[0] = 0; m.vel[1] = 0.5; m.vel[2] = 0;
    m.start[0] = 0;
    if (kind == BC_HANGING) {
        m.start[1] = -0.3; m.start[2] = 0.7;
        m.t0 = 0; m.t1 = 1.6;
    } else {
        for (k = 0; k < BC_SETTLE_STEPS; k++)
            if (ash_step(s) != ASH_OK) { t->runs_failed = 1; ash_destroy(s); return; }
        ash_sample(s, 0.5, 0.5, c, NULL);
        m.start[1] = -0.7; m.start[2] = c[2];
        m.t0 = ash_time(s); m.t1 = m.t0 + 2.8;
    }
    /* the control run moves the box without telling the sheet: the counter must see it pass */
    if (!control && bc_add_shape(s, &sh, m.start, m.quat, 0.5, 0.4, bc_mover_path, &m) != ASH_OK) {
        t->runs_failed = 1;
        ash_destroy(s);
        return;
    }
    for (k = 1; k <= steps; k++) {
        double pos[3], q[4];
        long n;
        if (ash_step(s) != ASH_OK) {
            fprintf(stderr, "sweep %s %.2f %s %s: step %d: %s\n", bc_sweep_name[kind], side, bc_rule_name(rule), mode->name, k,
                    ash_last_error(s));
            t->runs_failed = 1;
            break;
        }
        if (control) bc_mover_path(&m, ash_time(s), pos, q);
        else ash_get_body(s, 0, pos, q, NULL, NULL);
        *contact_steps += ash_get_stats(s).contacts > 0;
        bc_box_edges(he, pos, q, seg);
        n = bc_segment_crossings(s, seg, BC_BOX_EDGES, NULL);
        if (n >= 0) bc_tally_frame(t, n);
        n = bc_sheet_through_box(s, he, pos, q);
        if (n >= 0) bc_tally_frame(through, n);
    }
    t->cpu = bc_cpu() - c0;
    ash_destroy(s);
}

/* ---- output ---- */

static void bc_tally_cells(FILE *f, const bc_tally *t)
{
    fprintf(f, "| %ld | %ld | %ld | %ld |", t->frames, t->frames_any, t->max, t->total);
}

static void bc_part_a(const bc_opts *o, FILE *f)
{
    static char names[BC_MAX_SCENES][ASHS_MAX_PATH];
    int n = bc_list_scenes(o->examples, names, BC_MAX_SCENES), k, kind, r, m, seed;
    fprintf(f, "## a. Self-crossings\n\n");
    fprintf(f, "Sheet edges through a sheet triangle with which they share no vertex (`cx_count_self`: crossing "
               "edges), per frame.\n\n");
    fprintf(f, "### Example scenes (as their files say)\n\n");
    fprintf(f, "| scene | rule | steps | frame every | frames | frames with a crossing | max crossing edges in a frame | "
               "total | max (edge, triangle) pairs in a frame | first step with a crossing | CPU s | note |\n");
    fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < n; k++) {
        bc_scene_row row;
        bc_run_scene(o, names[k], &row);
        fprintf(f, "| %s | %s | %d | %d ", row.name, row.rule ? row.rule : "-", row.steps, row.every);
        bc_tally_cells(f, &row.t);
        fprintf(f, " %ld | %d | %.1f | %s |\n", row.max_pairs, row.first_step, row.t.cpu, row.error[0] ? row.error : "");
        fflush(f);
        fprintf(stderr, "a: %s done (%.1f s)\n", row.name, row.t.cpu);
    }
    fprintf(f, "\n### Random crumpling sheets (%d seeds each, %d steps, a frame every %d steps)\n\n", o->seeds,
            BC_CRUMPLE_STEPS, o->every);
    fprintf(f, "Adaptive: 10 x 10, max_level 2 (up to 37 x 37); uniform: 37 x 37, no refinement.\n\n");
    fprintf(f, "| scenario | rule | sheet | runs | runs with a crossing | failed runs | frames | frames with a crossing | "
               "max crossing edges in a frame | total | active points at the end (mean) | CPU s |\n");
    fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (kind = 0; kind < 2; kind++)
        for (r = 0; r < 2; r++)
            for (m = 0; m < 2; m++) {
                bc_tally sum;
                long active = 0;
                memset(&sum, 0, sizeof sum);
                for (seed = 1; seed <= o->seeds; seed++) {
                    bc_tally t;
                    long a;
                    bc_run_crumple(o, (bc_crumple)kind, (ash_rule)r, &bc_modes[m], (uint64_t)(1000 * (kind + 1) + seed), &t, &a);
                    bc_tally_add(&sum, &t);
                    active += a;
                }
                fprintf(f, "| %s | %s | %s | %ld | %ld | %ld ", bc_crumple_name[kind], bc_rule_name((ash_rule)r),
                        bc_modes[m].name, sum.runs, sum.runs_any, sum.runs_failed);
                bc_tally_cells(f, &sum);
                fprintf(f, " %.0f | %.1f |\n", (double)active / (sum.runs ? sum.runs : 1), sum.cpu);
                fflush(f);
                fprintf(stderr, "a: %s %s %s done (%.1f s)\n", bc_crumple_name[kind], bc_rule_name((ash_rule)r),
                        bc_modes[m].name, sum.cpu);
            }
    fprintf(f, "\n");
}

static void bc_part_b(const bc_opts *o, FILE *f)
{
    bc_layout *L = (bc_layout *)malloc(sizeof(bc_layout) * (size_t)o->layouts);
    bc_pole_run *runs = (bc_pole_run *)malloc(sizeof(bc_pole_run) * (size_t)o->layouts * 4);
    int l, r, m, q;
    if (!L || !runs) { free(L); free(runs); return; }
    for (l = 0; l < o->layouts; l++) bc_make_layout((uint64_t)(7000 + l), &L[l]);
    for (l = 0; l < o->layouts; l++)
        for (r = 0; r < 2; r++)
            for (m = 0; m < 2; m++) {
                bc_run_poles(o, &L[l], (ash_rule)r, &bc_modes[m], &runs[4 * l + 2 * r + m]);
                fprintf(stderr, "b: layout %d (%d x %d) %s %s: %ld/%ld frames pierced (%.1f s)\n", l, L[l].n, L[l].n,
                        bc_rule_name((ash_rule)r), bc_modes[m].name, runs[4 * l + 2 * r + m].t.frames_any,
                        runs[4 * l + 2 * r + m].t.frames, runs[4 * l + 2 * r + m].t.cpu);
            }
    fprintf(f, "## b. Pole pierces\n\n");
    fprintf(f, "%d seeded layouts of four vertical poles (radius 0 to 2 cm, base z = 0 on a floor, tip z = 1) under a "
               "1 m sheet of 10 x 10 to 37 x 37 masses dropped 2, 10 or 30 cm above the tips; %d steps, a frame every %d "
               "steps. Per frame: pole axes (base to tip) that pass through the sheet's triangles (0 to 4). Adaptive: "
               "max_level 2 (1 above 19 x 19); uniform: the same grid, no refinement. Up at the end: the sheet's highest "
               "vertex above z = 0.9; tips covered: the segment from a tip 0.5 m up passes through the sheet.\n\n",
            o->layouts, BC_POLE_STEPS, o->every);
    fprintf(f, "| rule | sheet | runs | runs with a pierce | failed runs | frames | frames with a pierced axis | max pierced "
               "axes in a frame | total pierced axis-frames | up at the end | all 4 tips covered at the end | CPU s |\n");
    fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (r = 0; r < 2; r++)
        for (m = 0; m < 2; m++) {
            bc_tally sum;
            int up = 0, all = 0;
            memset(&sum, 0, sizeof sum);
            for (l = 0; l < o->layouts; l++) {
                const bc_pole_run *p = &runs[4 * l + 2 * r + m];
                bc_tally_add(&sum, &p->t);
                up += p->up;
                all += p->tips == BC_POLES;
            }
            fprintf(f, "| %s | %s | %ld | %ld | %ld ", bc_rule_name((ash_rule)r), bc_modes[m].name, sum.runs, sum.runs_any,
                    sum.runs_failed);
            bc_tally_cells(f, &sum);
            fprintf(f, " %d / %ld | %d / %ld | %.1f |\n", up, sum.runs, all, sum.runs, sum.cpu);
        }
    fprintf(f, "\nPer layout: frames with a pierced axis / frames, then up (U) or down (-) and tips covered at the end.\n\n");
    fprintf(f, "| layout | sheet | drop (m) | poles (x, y, radius mm) | paper adaptive | paper uniform | consistent adaptive "
               "| consistent uniform |\n|---|---|---|---|---|---|---|---|\n");
    for (l = 0; l < o->layouts; l++) {
        fprintf(f, "| %d | %d x %d | %.2f | ", l, L[l].n, L[l].n, L[l].drop);
        for (q = 0; q < BC_POLES; q++) fprintf(f, "%s(%.2f, %.2f, %.0f)", q ? " " : "", L[l].x[q], L[l].y[q], 1000 * L[l].r[q]);
        fprintf(f, " |");
        for (r = 0; r < 4; r++) {
            const bc_pole_run *p = &runs[4 * l + r];
            fprintf(f, " %ld / %ld %s %d%s |", p->t.frames_any, p->t.frames, p->up ? "U" : "-", p->tips, p->failed ? " (failed)" : "");
        }
        fprintf(f, "\n");
    }
    fprintf(f, "\n");
    free(L);
    free(runs);
}

static void bc_sweep_row(const bc_opts *o, FILE *f, bc_sweep kind, double side, ash_rule rule, const bc_mode *mode, int control)
{
    bc_tally t, through;
    int contact_steps;
    bc_run_sweep(o, kind, side, rule, mode, control, &t, &through, &contact_steps);
    fprintf(f, "| %s%s | %.2f | %s | %s | %ld | %d ", bc_sweep_name[kind], control ? " (control: box not simulated)" : "",
            side, bc_rule_name(rule), mode->name, t.runs_failed, contact_steps);
    bc_tally_cells(f, &t);
    fprintf(f, " %ld | %ld | %ld |", through.frames_any, through.max, through.total);
    fprintf(f, " %.1f |\n", t.cpu);
    fflush(f);
    fprintf(stderr, "c: %s %.2f %s %s%s done\n", bc_sweep_name[kind], side, bc_rule_name(rule), mode->name,
            control ? " (control)" : "");
}

static void bc_part_c(const bc_opts *o, FILE *f)
{
    const double sides[2] = {0.02, 0.06};
    int kind, si, r, m;
    fprintf(f, "## c. A box edge swept across a coarse sheet\n\n");
    fprintf(f, "A 1.4 m box of square cross-section, turned 45 degrees about its length (an edge leading), moves "
               "sideways at 0.5 m/s through a 10 x 10, 1 m sheet: hanging from its top edge (the box at mid-height, "
               "%d steps), or held along two opposite edges and settled for %d steps first (the box at the height of "
               "the sheet's centre, %d steps); a frame every step. Per frame: box edges (of 12) that pass through the "
               "sheet's triangles; and sheet edges (of about 300 to 4,000) that pass through one of the box's 12 face "
               "triangles, that is the sheet through the box (a box edge parallel to a flat sheet can slice it without "
               "any box edge piercing a triangle; this count sees that). Adaptive: max_level 2; uniform: no refinement. "
               "Contact steps: steps in which the library reported a contact. The control rows move the box without "
               "adding it to the simulation, so the sheet does not notice it: the counters must see it pass "
               "through.\n\n",
            BC_SWEEP_STEPS, BC_SETTLE_STEPS, BC_LYING_STEPS);
    fprintf(f, "| sheet | box side (m) | rule | refinement | failed | contact steps | frames | frames with a box edge "
               "through the sheet | max box edges through the sheet in a frame | total | frames with a sheet edge through "
               "the box | max sheet edges through the box in a frame | total | CPU s |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (kind = 0; kind < 2; kind++) {
        for (si = 0; si < 2; si++)
            for (r = 0; r < 2; r++)
                for (m = 0; m < 2; m++) bc_sweep_row(o, f, (bc_sweep)kind, sides[si], (ash_rule)r, &bc_modes[m], 0);
        bc_sweep_row(o, f, (bc_sweep)kind, sides[1], ASH_RULE_PAPER, &bc_modes[1], 1);
    }
    fprintf(f, "\n");
}

static int bc_parse(int argc, char **argv, bc_opts *o)
{
    int k;
    o->out = "bench-out"; o->examples = "examples"; o->only = NULL;
    o->every = 5; o->every_file = 0; o->seeds = 3; o->layouts = 20; o->quick = 0; o->self = -1;
    for (k = 1; k < argc; k++) {
        const char *a = argv[k], *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (!strcmp(a, "--quick")) { o->quick = 1; continue; }
        if (!v) { fprintf(stderr, "%s needs a value\n", a); return 0; }
        k++;
        if (!strcmp(a, "--out")) o->out = v;
        else if (!strcmp(a, "--examples")) o->examples = v;
        else if (!strcmp(a, "--only")) o->only = v;
        else if (!strcmp(a, "--every")) { if (!strcmp(v, "file")) o->every_file = 1; else o->every = atoi(v); }
        else if (!strcmp(a, "--seeds")) o->seeds = atoi(v);
        else if (!strcmp(a, "--layouts")) o->layouts = atoi(v);
        else if (!strcmp(a, "--self")) o->self = atoi(v);
        else { fprintf(stderr, "unknown option %s\n", a); return 0; }
    }
    if (o->quick) { o->seeds = 1; o->layouts = 4; }
    if (o->every < 1 || o->seeds < 1 || o->layouts < 1) { fprintf(stderr, "--every, --seeds, --layouts must be >= 1\n"); return 0; }
    return 1;
}

int main(int argc, char **argv)
{
    bc_opts o;
    char path[ASHS_MAX_PATH + 32];
    FILE *f;
    double c0 = bc_cpu();
    if (!bc_parse(argc, argv, &o)) return 2;
    mkdir(o.out, 0777);
    snprintf(path, sizeof path, "%s/contacts.md", o.out);
    if (!(f = fopen(path, "w"))) { fprintf(stderr, "cannot write %s\n", path); return 1; }
    fprintf(f, "# Contacts: self-crossings and pierces (tools/bench/bench_contacts.c)\n\n");
    fprintf(f, "Counts by tests/crossings.h on ash_get_mesh's triangles. Frames every %s steps%s. Run: `bench_contacts",
            o.every_file ? "run.frame_every" : "few", o.quick ? " (--quick: a smoke run)" : "");
    {
        int k;
        for (k = 1; k < argc; k++) fprintf(f, " %s", argv[k]);
    }
    fprintf(f, "`.\n\n");
    if (!o.only || strchr(o.only, 'a')) bc_part_a(&o, f);
    if (!o.only || strchr(o.only, 'b')) bc_part_b(&o, f);
    if (!o.only || strchr(o.only, 'c')) bc_part_c(&o, f);
    fprintf(f, "Total CPU %.0f s.\n", bc_cpu() - c0);
    fclose(f);
    printf("wrote %s (%.0f s CPU)\n", path, bc_cpu() - c0);
    return 0;
}
