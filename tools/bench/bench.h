/* tools/bench: what the benchmark's translation units share.
   bench_sim.c is compiled once per accumulation type (ASH_ACCUM = 0..3, with ASH_STATIC and
   ASHS_STATIC), so each copy of the library is private to its file and only these plain-C
   types cross between them. bench_kernel.c does the same for the throughput kernels.
   A file that defines BENCH_LIBRARY_COPY before including this header gets its own static
   copy of the library and the scene reader (the section at the end). */
#ifndef ASH_BENCH_H
#define ASH_BENCH_H

#include <stdint.h>
#include <stdio.h>

#define BENCH_MAX_SETS 24
#define BENCH_MAX_FRAMES 24  /* surface frames kept per run (see bench_frames) */
#define BENCH_MAX_LEVELS 8   /* points per level are counted up to this level */

/* Positions of the sheet at a lattice of material points u = i / (nu - 1), v = j / (nv - 1),
   after every step 0..steps: p[((step * nv + j) * nu + i) * 3 + axis]. */
typedef struct bench_traj {
    int level;                 /* recording: nu = (nx - 1) 2^level + 1 (and nv) when nu is 0 */
    int nu, nv, steps;
    double *p;
} bench_traj;

/* Distance of a run's surface from a reference at the reference's lattice points, divided by
   the sheet's side: RMS and largest, at the last compared step and the worst over steps. */
typedef struct bench_err {
    int steps;                 /* steps compared (0: none) */
    double rms_last, max_last, rms_worst, max_worst;
} bench_err;

/* One triangle mesh of the sheet (ash_get_mesh's positions and indices, copied). */
typedef struct bench_mesh {
    int vertex_count, triangle_count;
    float *positions;          /* 3 per vertex */
    uint32_t *indices;         /* 3 per triangle */
} bench_mesh;

/* The sheet's surface at the frames of a run: after every run.frame_every steps of the scene
   file and after the last step (the last frame is always the last step). */
typedef struct bench_frames {
    int count;
    int step[BENCH_MAX_FRAMES];
    bench_mesh mesh[BENCH_MAX_FRAMES];
} bench_frames;

/* The steps at which a run of `steps` steps keeps frames: every frame_every steps and the
   last; when that would be more than BENCH_MAX_FRAMES, BENCH_MAX_FRAMES - 1 evenly spaced
   steps and the last. Returns the count. */
int bench_frame_steps(int steps, int frame_every, int out[BENCH_MAX_FRAMES]);
void bench_frames_free(bench_frames *f);

/* One run of a scene file with overrides. */
typedef struct bench_sim_in {
    const char *scene_path;
    const char *sets[BENCH_MAX_SETS]; /* "section.key=value", applied together (ashs_set_args) */
    int nsets;
    const char *drop_section;  /* not NULL: the file is read without its [drop_section] sections
                                  (all of them, however many the file has) */
    int implicit;              /* 1: the implicit integrator (probed first: skipped if unavailable) */
    int sample;                /* 1: errors and the per-step measures; 0: timing only */
    int cpu_clock;             /* 1: the library's phase clocks (Table 1) read thread CPU time */
    bench_traj *record;        /* not NULL: filled with this run's trajectory (lattice nu, nv set) */
    const bench_traj *ref[2];  /* compared with, when sample (NULL: not) */
    int free_edge;             /* 0 none, 1 the edge u = 1, 2 the edge v = 0: lowest mean height */
    double edge_until;         /* s: the lowest mean height of the free edge only until then */
    int stretch_n;             /* > 0: largest stretch along u on an n x n lattice, every 10 steps */
    bench_frames *frames;      /* not NULL: the surface at the frames (bench_frame_steps) */
    double shift[3];           /* m, added to sheet.origin (the chaos floor's perturbations) */
    double dt_scale;           /* not 0: solver.time_step multiplied by it */
} bench_sim_in;

enum { BENCH_OK = 0, BENCH_SKIPPED = 1, BENCH_FAILED = 2 };

typedef struct bench_sim_out {
    int status;                /* BENCH_OK, BENCH_SKIPPED (not compiled in), BENCH_FAILED */
    char message[320];
    int steps, steps_done;
    double sim_time;           /* s simulated */
    double wall, cpu;          /* s spent inside ash_step (wall clock, thread CPU) */
    double collision, dynamics, backup, refinement, total; /* Table 1 rows, stats.sum, s */
    double coarsening;         /* s, stats.sum.coarsening (desc.coarsen) */
    long long coarsenings, thrash_cycles; /* totals (desc.coarsen) */
    double side;               /* the sheet's longer side, m */
    int active_last, active_max, finest_level, nx, ny;
    long long substeps, spring_evals;
    double crease_last;        /* largest crease angle left at the end, degrees */
    bench_err err[2];
    double edge_low;           /* lowest mean height of the free edge, m */
    double edge_width;         /* distance between the free edge's ends at the end, m */
    double min_z, extent_x, extent_y; /* at the end, over a 37 x 37 sample */
    double mean_z;             /* at the end */
    double energy_kin, energy_pot; /* at the end: kinetic; gravity + elastic, J */
    double mass;               /* of the active masses, kg */
    double stretch;            /* largest stretch along u (fraction), see stretch_n */
    int level_points[BENCH_MAX_LEVELS]; /* active points by level at the end */
    double refined_area;       /* fraction of the sheet's area in leaf cells above level 0, at the end */
    double finest_area;        /* fraction in leaf cells at the finest level the grid allows (max_level) */
} bench_sim_out;

/* Runs one scene; accum picks the copy of the library (ASH_ACCUM value). Returns out->status. */
int bench_sim_run(int accum, const bench_sim_in *in, bench_sim_out *out);
int bench_sim_run_0(const bench_sim_in *in, bench_sim_out *out);
int bench_sim_run_1(const bench_sim_in *in, bench_sim_out *out);
int bench_sim_run_2(const bench_sim_in *in, bench_sim_out *out);
int bench_sim_run_3(const bench_sim_in *in, bench_sim_out *out);

/* Throughput kernels (bench_kernel.c): ns per spring evaluation per sub-step. */
double bench_uniform_ns_0(int rule, int steps, int reps, double time_step, double *evals_per_substep);
double bench_uniform_ns_1(int rule, int steps, int reps, double time_step, double *evals_per_substep);
double bench_uniform_ns_2(int rule, int steps, int reps, double time_step, double *evals_per_substep);
double bench_uniform_ns_3(int rule, int steps, int reps, double time_step, double *evals_per_substep);
double bench_room_ns_1(int room, int steps, int reps);

/* The load average (1, 5, 15 min) as "a b c", or "unknown": the reports give it because the
   machine is shared. Static inline so that bench_limits.c, which links nothing else of the
   benchmark, can use it too. */
static inline void bench_load_average(char *out, size_t n)
{
    FILE *f = fopen("/proc/loadavg", "r");
    double a = 0, b = 0, c = 0;
    snprintf(out, n, "unknown");
    if (f && fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3) snprintf(out, n, "%.2f %.2f %.2f", a, b, c);
    if (f) fclose(f);
}

/* One static copy of the library and the scene reader for this translation unit, at its
   ASH_ACCUM (bench_sim.c, and bench_peers.c's BENCH_PEERS_SIM objects): ASH_STATIC and
   ASHS_STATIC keep each copy private, so one binary can link several. The copy leaves some
   functions unused, hence the pragma. */
#ifdef BENCH_LIBRARY_COPY
#define ASH_STATIC
#define ASHS_STATIC
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#endif

#endif
