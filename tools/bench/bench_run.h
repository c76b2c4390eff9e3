/* tools/bench: the driver's shared state, the configuration of one scene run and the run
   cache (bench_common.c), and the sections (bench_scenes.c, bench_sections.c). */
#ifndef ASH_BENCH_RUN_H
#define ASH_BENCH_RUN_H

#include "tools/bench/bench.h"
#include <stdio.h>

/* A first run shorter than this (s on the ranking clock: thread CPU, or wall with --wall) is
   repeated for a median. */
#define BENCH_REPEAT_BELOW 4.0

enum { BENCH_EXPLICIT = 0, BENCH_SYMPLECTIC = 1, BENCH_IMPLICIT = 2, BENCH_FILE_INTEG = 3 /* the scene file's */ };
enum { BENCH_PAPER = 0, BENCH_CONSISTENT = 1 };

/* What one run varies of a scene file; everything else is the file's. */
typedef struct bench_cfg {
    const char *scene;         /* file under examples/ */
    int level;                 /* >= 0: uniform at this level (not adaptive); -1: adaptive */
    int rule, integ, accum;    /* BENCH_PAPER..., BENCH_EXPLICIT..., ASH_ACCUM value */
    double S, dS;              /* adaptive: split angle and its step, degrees (0: the file's) */
    int max_level;             /* adaptive: deepest level */
    int steps;                 /* -1: the file's */
    int n;                     /* > 0: sheet.nx = sheet.ny = n */
    const char *extra[4];      /* further "section.key=value" overrides (NULL-terminated) */
    const char *drop;          /* a section left out of the file ("refine"), or NULL */
    int perturb;               /* 0: none; 1..BENCH_PERTURBATIONS: bench_perturbations[perturb] */
} bench_cfg;

/* The chaos floor's perturbations of a reference: the sheet moved by a micrometre, the time
   step changed by one part in 1e9. Entry 0 is "none". */
#define BENCH_PERTURBATIONS 3
typedef struct bench_perturb {
    const char *name;
    double shift[3];           /* m, added to sheet.origin */
    double dt_scale;           /* 0: unchanged */
} bench_perturb;
extern const bench_perturb bench_perturbations[BENCH_PERTURBATIONS + 1];

/* A finished configuration: the first (measured) run and the median time of its repeats. */
typedef struct bench_rec {
    bench_cfg cfg;
    char key[256], label[160];
    bench_sim_out o;
    double wall, cpu;          /* median over runs, s */
    double t;                  /* the time that ranks it: cpu, or wall with --wall */
    int runs;
    bench_frames frames;       /* the surface at the frames of the first run */
} bench_rec;

typedef struct bench {
    FILE *csv, *runs_csv, *md;
    int tiny, repeats, ncpu, gnuplot;
    int use_wall;              /* rank by wall time (--wall) instead of thread CPU time */
    int more;                  /* --more: what the 25-minute budget leaves out */
    const char *out, *only;
    char cpu[256], commit[96], load_start[64];
    double t0;
    bench_rec **recs;          /* the run cache: every configuration run so far */
    int nrecs, caprecs;
    int failed_runs, plots_missing; /* --tiny exits 1 on either: make test catches a broken section */
    int check_failures;        /* self-checks with known answers that failed (--tiny exits 1 too) */
    char notes[16384];          /* "where the targets are missed", collected from the sections */
    size_t notes_len;
    char summary[8192];        /* the headline numbers, for the report's summary and stdout */
    size_t summary_len;
} bench;

int bench_open(bench *b);
void bench_close(bench *b);
double bench_now(void);
void bench_progress(bench *b, const char *fmt, ...);
/* Appends a line to the closing section on the targets. */
void bench_note(bench *b, const char *fmt, ...);
/* Appends a line to the summary (report and stdout). */
void bench_summary(bench *b, const char *fmt, ...);

/* The label of a configuration ("cup adaptive paper explicit long-double S25 dS15 L3"). */
void bench_label(const bench_cfg *c, char *out, size_t cap);
const char *bench_rule_name(int rule);
const char *bench_integ_name(int integ);
const char *bench_accum_name(int accum);

/* Runs a configuration (or returns the cached one): compared with ref[0], ref[1] when given,
   its trajectory recorded into record when given; measures in `in` (free edge, stretch). */
bench_rec *bench_run(bench *b, const bench_cfg *c, const bench_sim_in *measures, const bench_traj *ref0,
                     const bench_traj *ref1, bench_traj *record);

/* A CSV line of results.csv. */
void bench_csv(bench *b, const char *section, const char *variant, const char *cs, const char *metric, double value);

/* Sub-steps a step of a run: the library counts one per sub-step of the finest level present
   (under symplectic Euler and the consistent rule a level-l spring fires every 2^(finest - l)). */
double bench_substeps_per_step(const bench_sim_out *o);

/* A status cell for the report: "" when ok, else why. */
const char *bench_status_text(const bench_rec *r, char *buf, size_t cap);

/* Speed-up at equal error (bench_equal.c). The uniform levels 0..levels-1 took time[l] s and
   have error err[l] against the reference, which is level levels-1 (err[levels-1] is not read:
   the reference's error is taken as floor_err, the chaos floor). The equivalent uniform time
   is where the log-log polyline through (time[l], err[l]) first reaches adaptive_err, from
   level 0 up: the reference's time when adaptive_err <= floor_err (within_floor); level 0's,
   an upper bound, when adaptive_err > err[0] (worse_than_coarsest: no speed-up can be
   claimed, speedup is then level 0's time over the adaptive time). */
typedef struct bench_speedup {
    double equal_time;         /* s */
    double speedup;            /* equal_time / adaptive_time (NAN without a valid input) */
    int within_floor, worse_than_coarsest;
    int bracket;               /* interpolated between levels bracket and bracket + 1; -1: not */
    int non_monotone;          /* some level is less accurate than the one below it */
} bench_speedup;
bench_speedup bench_equal_error_speedup(int levels, const double *time, const double *err, double floor_err,
                                        double adaptive_time, double adaptive_err);

/* The distance of a run's surface from the reference's over their frames (the same steps):
   two-sided RMS and Hausdorff (surface_distance.h, default quadrature) divided by side, at the
   last frame and the worst frame. Returns 0, or -1 when the frames differ or a mesh is bad. */
typedef struct bench_surf_err {
    int frames;                /* compared; 0: none */
    double rms_last, haus_last, rms_worst, haus_worst;
    int worst_step;            /* the step of the worst RMS */
    double seconds;            /* thread CPU time of the comparison */
} bench_surf_err;
int bench_frames_distance(const bench_frames *ref, const bench_frames *run, double side, bench_surf_err *out);

void bench_equal_error(bench *b);
void bench_throughput(bench *b);
void bench_scenes(bench *b, int full_sweep);
void bench_consistency(bench *b);
void bench_peers(bench *b);

#endif
