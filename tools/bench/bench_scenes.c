/* tools/bench: the paper's two scenes. Table 1 (uniform 73 x 73 against adaptive from 10 x 10,
   the paper's figures beside ours), the error of every run against the uniform reference, the
   sweep of speed against error with its Pareto plot, and the headline budgets. */
#define _POSIX_C_SOURCE 200809L
#include "tools/bench/bench_run.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct scene_def {
    const char *file, *name;
    const char *cloth_file, *cloth_name; /* the same scene with the recommended cloth */
    double paper[2][5]; /* uniform, adaptive: collision, dynamics, backing up, refinement, total (s) */
    int paper_steps;
} scene_def;

/* Table 1 of the paper (seconds; its 73 x 73 poles total is printed as 4598 although the rows
   sum to 4249.8). */
static const scene_def scenes[2] = {
    {"fig6_cup.ini", "cup", "cup_cloth.ini", "cup_cloth", {{64319, 474, 0.0, 0.0, 64793}, {3929.2, 16.3, 0.78, 0.71, 3947.0}}, 100},
    {"fig7_poles.ini", "poles", "poles_cloth.ini", "poles_cloth", {{3580, 669.8, 0.0, 0.0, 4598}, {687.0, 76.3, 0.29, 1.2, 764.79}}, 170},
};

#define MAX_SCENE_RECS 64

/* The runs of one scene and rule, for the sweep table, the plot and the headline. */
typedef struct rec_list {
    bench_rec *r[MAX_SCENE_RECS];
    int pareto[MAX_SCENE_RECS];
    int reference[MAX_SCENE_RECS]; /* 1: the reference itself (error 0 by definition) */
    int n;
} rec_list;

static void add(rec_list *l, bench_rec *r, int is_reference)
{
    int k;
    for (k = 0; k < l->n; k++) if (l->r[k] == r) return;
    if (l->n == MAX_SCENE_RECS) return;
    l->reference[l->n] = is_reference;
    l->r[l->n++] = r;
}

static int usable(const bench_rec *r) { return r->o.status == BENCH_OK; }
static double err_of(const bench_rec *r) { return r->o.err[0].rms_worst; }

static bench_cfg base_cfg(const scene_def *sd, int rule)
{
    bench_cfg c;
    memset(&c, 0, sizeof c);
    c.scene = sd->file; c.rule = rule; c.integ = BENCH_EXPLICIT; c.accum = 0;
    c.level = -1; c.S = 25; c.dS = 15; c.max_level = 3; c.steps = -1;
    return c;
}

static bench_cfg uniform_cfg(const scene_def *sd, int rule, int level, int steps)
{
    bench_cfg c = base_cfg(sd, rule);
    c.level = level; c.steps = steps;
    return c;
}

static bench_cfg adaptive_cfg(const scene_def *sd, int rule, double S, double dS, int max_level, int steps)
{
    bench_cfg c = base_cfg(sd, rule);
    c.S = S; c.dS = dS; c.max_level = max_level; c.steps = steps;
    return c;
}

static void free_traj(bench_traj *t)
{
    free(t->p);
    memset(t, 0, sizeof *t);
}

/* --- Table 1 ---------------------------------------------------------------------------- */

/* Table 1's time rows: the paper's four and its total, and the coarsening the paper has not. */
static const char *const t1_rows[6] = {"Collision detection", "Dynamic simulation", "Backing up", "Refinement", "Coarsening", "Total"};

static double t1_time(const bench_sim_out *o, int row)
{
    switch (row) {
    case 0: return o->collision;
    case 1: return o->dynamics;
    case 2: return o->backup;
    case 3: return o->refinement;
    case 4: return o->coarsening;
    default: return o->total;
    }
}

/* The paper's figure for a row (-1: the paper has no coarsening row) and its ratio, as cells. */
static void t1_paper_cells(const scene_def *sd, int row, char pu[32], char pa[32], char pratio[32])
{
    int pk = row < 4 ? row : row == 5 ? 4 : -1;
    strcpy(pu, "-"); strcpy(pa, "-"); strcpy(pratio, "-");
    if (pk < 0) return;
    snprintf(pu, 32, "%g", sd->paper[0][pk]);
    snprintf(pa, 32, "%g", sd->paper[1][pk]);
    if (sd->paper[1][pk] > 0) snprintf(pratio, 32, "%.1f", sd->paper[0][pk] / sd->paper[1][pk]);
}

/* Table 1's rows of one scene: uniform, adaptive and adaptive with coarsening, c. */
static void table1_rows(bench *b, const scene_def *sd, const bench_rec *u, const bench_rec *a, const bench_rec *c)
{
    const char *const *rows = t1_rows;
    int k;
    fprintf(b->md, "\n**%s** (%d steps; uniform %d x %d, %d active at the end; adaptive from %d x %d: %d active at the end, "
                   "at most %d; with coarsening: %d at the end, at most %d)\n\n"
                   "| row | uniform (s) | adaptive (s) | ratio | adaptive + coarsening (s) | ratio | paper uniform (s) | "
                   "paper adaptive (s) | paper ratio |\n|---|---|---|---|---|---|---|---|---|\n",
            sd->name, u->o.steps, (u->o.nx - 1) * 8 + 1, (u->o.ny - 1) * 8 + 1, u->o.active_last, a->o.nx, a->o.ny,
            a->o.active_last, a->o.active_max, c->o.active_last, c->o.active_max);
    for (k = 0; k < 6; k++) {
        double t[3];
        int m;
        char ratio[2][32], pu[32], pa[32], pratio[32];
        t[0] = t1_time(&u->o, k); t[1] = t1_time(&a->o, k); t[2] = t1_time(&c->o, k);
        for (m = 0; m < 2; m++) {
            strcpy(ratio[m], "-");
            if (t[0] > 0 && t[m + 1] > 0) snprintf(ratio[m], sizeof ratio[m], "%.2f", t[0] / t[m + 1]);
        }
        t1_paper_cells(sd, k, pu, pa, pratio);
        fprintf(b->md, "| %s | %.3f | %.3f | %s | %.3f | %s | %s | %s | %s |\n", rows[k], t[0], t[1], ratio[0], t[2], ratio[1], pu, pa,
                pratio);
        bench_csv(b, "table1", sd->name, rows[k], "uniform_s", t[0]);
        bench_csv(b, "table1", sd->name, rows[k], "adaptive_s", t[1]);
        bench_csv(b, "table1", sd->name, rows[k], "adaptive_coarsen_s", t[2]);
    }
    {
        /* the surface error (the equal-error section's measure) against the uniform run */
        bench_surf_err e[2];
        const bench_rec *runs[2];
        int m;
        char cell[2][2][48];
        runs[0] = a; runs[1] = c;
        for (m = 0; m < 2; m++) {
            if (bench_frames_distance(&u->frames, &runs[m]->frames, u->o.side, &e[m]) != 0) {
                strcpy(cell[m][0], "not compared");
                strcpy(cell[m][1], "not compared");
                continue;
            }
            snprintf(cell[m][0], sizeof cell[m][0], "%.3f %% (last %.3f %%)", 100 * e[m].rms_worst, 100 * e[m].rms_last);
            snprintf(cell[m][1], sizeof cell[m][1], "%.3f %% (last %.3f %%)", 100 * e[m].haus_worst, 100 * e[m].haus_last);
            bench_csv(b, "table1", sd->name, m ? "adaptive_coarsen" : "adaptive", "surface_rms_worst", e[m].rms_worst);
            bench_csv(b, "table1", sd->name, m ? "adaptive_coarsen" : "adaptive", "surface_hausdorff_worst", e[m].haus_worst);
        }
        fprintf(b->md, "| Surface error, RMS (worst frame) | reference | %s | | %s | | - | - | |\n"
                       "| Surface error, Hausdorff (worst frame) | reference | %s | | %s | | - | - | |\n",
                cell[0][0], cell[1][0], cell[0][1], cell[1][1]);
    }
    fprintf(b->md, "\nSurface error: the two-sided distance between the run's triangles and the uniform run's, in %% of the "
                   "sheet's side, worst over the frames (after every `run.frame_every` steps and the last), as defined in "
                   "*Speed-up at equal error*; that section also gives the chaos floor and the speed-up at equal error.\n");
    fprintf(b->md, "\nError at material points (the sweep's older measure) of the adaptive run against the uniform one (the reference, same rule and integrator): RMS "
                   "%.2f %% of the side at the last step, %.2f %% at worst over the steps; largest distance %.2f %% at the last "
                   "step, %.2f %% at worst. Largest crease angle left: %.1f deg adaptive, %.1f deg uniform.\n",
            100 * a->o.err[0].rms_last, 100 * a->o.err[0].rms_worst, 100 * a->o.err[0].max_last, 100 * a->o.err[0].max_worst,
            a->o.crease_last, u->o.crease_last);
    fprintf(b->md, "\nWith coarsening (`adaptivity.coarsen=true`, the defaults: U = 10 deg, 30 calm steps, look-ahead 10): "
                   "%lld patches removed, %lld thrash cycles; error RMS %.2f %% of the side at the last step, %.2f %% at worst.\n",
            c->o.coarsenings, c->o.thrash_cycles, 100 * c->o.err[0].rms_last, 100 * c->o.err[0].rms_worst);
    bench_csv(b, "table1", sd->name, "adaptive", "rms_worst", a->o.err[0].rms_worst);
    bench_csv(b, "table1", sd->name, "adaptive_coarsen", "rms_worst", c->o.err[0].rms_worst);
    bench_csv(b, "table1", sd->name, "adaptive_coarsen", "coarsenings", (double)c->o.coarsenings);
    bench_csv(b, "table1", sd->name, "adaptive_coarsen", "thrash_cycles", (double)c->o.thrash_cycles);
    bench_csv(b, "table1", sd->name, "ratio", "total", a->o.total > 0 ? u->o.total / a->o.total : 0);
    printf("  Table 1 %s: uniform %.2f s, adaptive %.2f s: %.2fx (paper %.1fx); adaptive error RMS %.2f %% (worst step); "
           "with coarsening %.2f s, %lld removals, %lld thrash cycles\n", sd->name, u->o.total, a->o.total,
           a->o.total > 0 ? u->o.total / a->o.total : 0, sd->paper[0][4] / sd->paper[1][4], 100 * a->o.err[0].rms_worst,
           c->o.total, c->o.coarsenings, c->o.thrash_cycles);
}

/* Table 1's configurations for the recommended cloth: the scene's cloth file as it says
   (consistent rule, symplectic Euler, bending, coarsening in contact), uniform at level 3
   (never coarsened) or adaptive from level 0 to 3 at the file's S and dS. They are the
   equal-error section's configurations with --more, so the run cache shares them. */
static bench_cfg cloth_cfg(const scene_def *sd, int level, int steps)
{
    bench_cfg c;
    memset(&c, 0, sizeof c);
    c.scene = sd->cloth_file; c.rule = BENCH_CONSISTENT; c.integ = BENCH_FILE_INTEG;
    c.level = level; c.max_level = 3; c.steps = steps;
    return c;
}

/* Table 1's rows for the recommended cloth, u uniform and a adaptive, beside the paper's figures
   (for the paper's model: compare the ratios). */
static void table1_cloth_rows(bench *b, const scene_def *sd, const bench_rec *u, const bench_rec *a)
{
    bench_surf_err e;
    char st[400], cell[2][64];
    int k;
    fprintf(b->md, "\n**%s, recommended cloth** (examples/%s: consistent rule, symplectic Euler, bending, coarsening in "
                   "contact; %d steps; uniform %d x %d against adaptive from %d x %d to level 3)\n\n",
            sd->name, sd->cloth_file, u->o.steps, (u->o.nx - 1) * 8 + 1, (u->o.ny - 1) * 8 + 1, a->o.nx, a->o.ny);
    if (u->o.status != BENCH_OK || a->o.status != BENCH_OK) {
        fprintf(b->md, "A run did not finish: uniform %s; adaptive %s.\n", u->o.status == BENCH_OK ? "ok" : bench_status_text(u, st, sizeof st),
                a->o.status == BENCH_OK ? "ok" : bench_status_text(a, cell[0], sizeof cell[0]));
        bench_note(b, "- **Table 1, %s with the recommended cloth**: a run did not finish (see the table).", sd->name);
        return;
    }
    fprintf(b->md, "| row | uniform (s) | adaptive (s) | ratio | paper uniform (s) | paper adaptive (s) | paper ratio |\n"
                   "|---|---|---|---|---|---|---|\n");
    for (k = 0; k < 6; k++) {
        double tu = t1_time(&u->o, k), ta = t1_time(&a->o, k);
        char ratio[32] = "-", pu[32], pa[32], pratio[32];
        if (tu > 0 && ta > 0) snprintf(ratio, sizeof ratio, "%.2f", tu / ta);
        t1_paper_cells(sd, k, pu, pa, pratio);
        fprintf(b->md, "| %s | %.3f | %.3f | %s | %s | %s | %s |\n", t1_rows[k], tu, ta, ratio, pu, pa, pratio);
        bench_csv(b, "table1", sd->cloth_name, t1_rows[k], "uniform_s", tu);
        bench_csv(b, "table1", sd->cloth_name, t1_rows[k], "adaptive_s", ta);
    }
    fprintf(b->md, "| Active points at the end (at most) | %d | %d (%d) | %.2f | %d | - | - |\n", u->o.active_last, a->o.active_last,
            a->o.active_max, a->o.active_last > 0 ? (double)u->o.active_last / a->o.active_last : 0, u->o.active_last);
    fprintf(b->md, "| Points per level at the end (L0 / L1 / L2 / L3) | %d / %d / %d / %d | %d / %d / %d / %d | | | | |\n",
            u->o.level_points[0], u->o.level_points[1], u->o.level_points[2], u->o.level_points[3], a->o.level_points[0],
            a->o.level_points[1], a->o.level_points[2], a->o.level_points[3]);
    fprintf(b->md, "| Sub-steps per step (of the finest level present) | %.0f | %.0f | | | | |\n", bench_substeps_per_step(&u->o),
            bench_substeps_per_step(&a->o));
    bench_csv(b, "table1", sd->cloth_name, "adaptive", "active_last", a->o.active_last);
    bench_csv(b, "table1", sd->cloth_name, "adaptive", "active_max", a->o.active_max);
    bench_csv(b, "table1", sd->cloth_name, "ratio", "total", a->o.total > 0 ? u->o.total / a->o.total : 0);
    if (bench_frames_distance(&u->frames, &a->frames, u->o.side, &e) == 0) {
        snprintf(cell[0], sizeof cell[0], "%.3f %% (last %.3f %%)", 100 * e.rms_worst, 100 * e.rms_last);
        snprintf(cell[1], sizeof cell[1], "%.3f %% (last %.3f %%)", 100 * e.haus_worst, 100 * e.haus_last);
        bench_csv(b, "table1", sd->cloth_name, "adaptive", "surface_rms_worst", e.rms_worst);
        bench_csv(b, "table1", sd->cloth_name, "adaptive", "surface_hausdorff_worst", e.haus_worst);
    } else {
        strcpy(cell[0], "not compared");
        strcpy(cell[1], "not compared");
    }
    fprintf(b->md, "| Surface error, RMS (worst frame) | reference | %s | | - | - | |\n"
                   "| Surface error, Hausdorff (worst frame) | reference | %s | | - | - | |\n", cell[0], cell[1]);
    fprintf(b->md, "\nThe paper's figures are for its own model (the rows above this table); the cloth is another sheet (mass "
                   "per area and stiffness kept at every level, bending, so the stable sub-step shrinks 2x a level), so only "
                   "the ratios compare. Coarsening is on in the adaptive run (the library's default), off in the uniform one.\n");
    printf("  Table 1 %s, recommended cloth: uniform %.2f s, adaptive %.2f s: %.2fx (paper %.1fx); %d of %d points\n", sd->name,
           u->o.total, a->o.total, a->o.total > 0 ? u->o.total / a->o.total : 0, sd->paper[0][4] / sd->paper[1][4],
           a->o.active_last, u->o.active_last);
}

/* --- the sweep ------------------------------------------------------------------------- */

static void mark_pareto(rec_list *l)
{
    int k, j;
    for (k = 0; k < l->n; k++) {
        l->pareto[k] = usable(l->r[k]);
        for (j = 0; j < l->n && l->pareto[k]; j++) {
            const bench_rec *a = l->r[j], *c = l->r[k];
            if (j == k || !usable(a)) continue;
            if (a->t <= c->t && err_of(a) <= err_of(c) && (a->t < c->t || err_of(a) < err_of(c))) l->pareto[k] = 0;
        }
    }
}

static void sweep_table(bench *b, const scene_def *sd, int rule, rec_list *l, int fine_steps)
{
    int k;
    char st[400];
    fprintf(b->md, "\n**%s, %s rule** (reference: uniform L%d, %s rule, explicit)%s\n\n"
                   "| configuration | %s s | %s s | runs | active at end | RMS last | max last | RMS worst | max worst | surface RMS worst | crease left (deg) |%s Pareto |\n"
                   "|---|---|---|---|---|---|---|---|---|---|---|%s---|\n",
            sd->name, bench_rule_name(rule), b->tiny ? 1 : 3, bench_rule_name(rule),
            fine_steps ? "; last columns: against the uniform grid one level finer over its first steps" : "",
            b->use_wall ? "wall" : "CPU", b->use_wall ? "CPU" : "wall", fine_steps ? " RMS worst vs finer |" : "",
            fine_steps ? "---|" : "");
    for (k = 0; k < l->n; k++) {
        const bench_rec *r = l->r[k];
        char fine[64] = "";
        if (fine_steps) snprintf(fine, sizeof fine, " %.3f %% (%d steps) |", 100 * r->o.err[1].rms_worst, r->o.err[1].steps);
        bench_surf_err se;
        char surf[48] = "-";
        if (!usable(r)) { fprintf(b->md, "| %s | %s |||||||||%s|\n", r->label, bench_status_text(r, st, sizeof st), fine_steps ? "|" : ""); continue; }
        if (!l->reference[k] && bench_frames_distance(&l->r[0]->frames, &r->frames, l->r[0]->o.side, &se) == 0) {
            snprintf(surf, sizeof surf, "%.3f %%", 100 * se.rms_worst);
            bench_csv(b, "sweep", sd->name, r->label, "surface_rms_worst", se.rms_worst);
        }
        if (l->reference[k])
            fprintf(b->md, "| %s | %.3f | %.3f | %d | %d | reference | | | | | %.1f |%s %s |\n", r->label, r->t, r->t == r->cpu ? r->wall : r->cpu, r->runs, r->o.active_last,
                    r->o.crease_last, fine, l->pareto[k] ? "yes" : "");
        else
            fprintf(b->md, "| %s | %.3f | %.3f | %d | %d | %.3f %% | %.3f %% | %.3f %% | %.3f %% | %s | %.1f |%s %s |\n", r->label, r->t,
                    r->t == r->cpu ? r->wall : r->cpu, r->runs,
                    r->o.active_last, 100 * r->o.err[0].rms_last, 100 * r->o.err[0].max_last, 100 * r->o.err[0].rms_worst,
                    100 * r->o.err[0].max_worst, surf, r->o.crease_last, fine, l->pareto[k] ? "yes" : "");
        bench_csv(b, "sweep", sd->name, r->label, "wall_s", r->wall);
        bench_csv(b, "sweep", sd->name, r->label, "cpu_s", r->cpu);
        bench_csv(b, "sweep", sd->name, r->label, "rms_worst", r->o.err[0].rms_worst);
        bench_csv(b, "sweep", sd->name, r->label, "max_worst", r->o.err[0].max_worst);
    }
}

/* Errors of 0 (the reference) are drawn at this floor on the log axis (percent). */
#define ERR_FLOOR_PCT 0.01

static int write_series(bench *b, const char *file, rec_list *l, int uniform, int front_only)
{
    char path[1200];
    FILE *f;
    int k, n = 0;
    snprintf(path, sizeof path, "%s/%s", b->out, file);
    f = fopen(path, "w");
    if (!f) return 0;
    fprintf(f, "# error_pct %s_s label\n", b->use_wall ? "wall" : "cpu");
    if (front_only) {
        /* the front in order of time, as a staircase */
        int used[MAX_SCENE_RECS] = {0};
        for (;;) {
            int best = -1;
            for (k = 0; k < l->n; k++)
                if (l->pareto[k] && !used[k] && (best < 0 || l->r[k]->t < l->r[best]->t)) best = k;
            if (best < 0) break;
            used[best] = 1;
            fprintf(f, "%g %g \"%s\"\n", fmax(100 * err_of(l->r[best]), ERR_FLOOR_PCT), l->r[best]->t, l->r[best]->label);
            n++;
        }
    } else
        for (k = 0; k < l->n; k++) {
            const bench_rec *r = l->r[k];
            if (!usable(r) || (r->cfg.level >= 0) != uniform) continue;
            fprintf(f, "%g %g \"%s\"\n", fmax(100 * err_of(r), ERR_FLOOR_PCT), r->t, r->label);
            n++;
        }
    fclose(f);
    return n;
}

static void plot(bench *b, const scene_def *sd, rec_list lists[2])
{
    static const char *style[2][3] = {{"pt 5 ps 1.3 lc rgb '#1f4e9c'", "pt 7 ps 1.3 lc rgb '#d0452a'", "lw 2 lc rgb '#d0452a'"},
                                      {"pt 4 ps 1.3 lc rgb '#1f4e9c'", "pt 6 ps 1.3 lc rgb '#2a9d4a'", "lw 2 dt 2 lc rgb '#2a9d4a'"}};
    char path[1200], file[3][96], cmd[1400];
    FILE *gp;
    int rule, s, k, first = 1;
    double emax = 3; /* percent: the 1 % and 2 % budget lines always show */
    for (rule = 0; rule < 2; rule++)
        for (k = 0; k < lists[rule].n; k++)
            if (usable(lists[rule].r[k]) && 150 * err_of(lists[rule].r[k]) > emax) emax = 150 * err_of(lists[rule].r[k]);
    snprintf(path, sizeof path, "%s/sweep_%s.gp", b->out, sd->name);
    gp = fopen(path, "w");
    if (!gp) return;
    fprintf(gp, "set terminal pngcairo size 960,640 font ',10' noenhanced\nset output 'sweep_%s.png'\nset logscale xy\nset grid\n"
                "set xrange [%g:%g]\n"
                "set title \"%s: %s time in ash_step against error\\n(RMS distance / side, worst step; "
                "the reference, error 0, drawn at %g %%)\"\n"
                "set xlabel 'error (%% of the sheet side)'\nset ylabel '%s s in ash_step (median)'\nset key outside right top\n"
                "set arrow 1 from 1, graph 0 to 1, graph 1 nohead dt 3 lc rgb '#777777'\n"
                "set arrow 2 from 2, graph 0 to 2, graph 1 nohead dt 3 lc rgb '#777777'\nplot ",
            sd->name, ERR_FLOOR_PCT / 2, emax, sd->name, b->use_wall ? "wall" : "CPU", ERR_FLOOR_PCT,
            b->use_wall ? "wall" : "thread CPU");
    for (rule = 0; rule < 2; rule++) {
        static const char *what[3] = {"uniform", "adaptive", "Pareto front"};
        int n[3];
        snprintf(file[0], sizeof file[0], "sweep_%s_%s_uniform.dat", sd->name, bench_rule_name(rule));
        snprintf(file[1], sizeof file[1], "sweep_%s_%s_adaptive.dat", sd->name, bench_rule_name(rule));
        snprintf(file[2], sizeof file[2], "sweep_%s_%s_pareto.dat", sd->name, bench_rule_name(rule));
        n[0] = write_series(b, file[0], &lists[rule], 1, 0);
        n[1] = write_series(b, file[1], &lists[rule], 0, 0);
        n[2] = write_series(b, file[2], &lists[rule], 0, 1);
        for (s = 0; s < 3; s++) {
            if (!n[s]) continue;
            fprintf(gp, "%s'%s' u 1:2 w %s %s t '%s, %s rule'", first ? "" : ", \\\n     ", file[s], s == 2 ? "steps" : "p",
                    style[rule][s], what[s], bench_rule_name(rule));
            first = 0;
        }
    }
    fprintf(gp, "\n");
    fclose(gp);
    if (first || !b->gnuplot) {
        fprintf(b->md, "\n(no plot: %s)\n", first ? "no finished runs" : "gnuplot is not installed");
        if (b->gnuplot) b->plots_missing++;
        return;
    }
    snprintf(cmd, sizeof cmd, "cd '%s' && gnuplot sweep_%s.gp 2>gnuplot_%s.log", b->out, sd->name, sd->name);
    if (system(cmd) == 0) {
        fprintf(b->md, "\n![%s: time against error](sweep_%s.png)\n\nPoints: every finished run (squares uniform, circles "
                       "adaptive; filled: paper rule, open: consistent rule); lines: the Pareto front of each rule (no run "
                       "both faster and more accurate). Data: sweep_%s_*.dat, script sweep_%s.gp.\n",
                sd->name, sd->name, sd->name, sd->name);
        bench_progress(b, "plot %s/sweep_%s.png", b->out, sd->name);
    } else {
        fprintf(b->md, "\n(gnuplot failed: see gnuplot_%s.log)\n", sd->name);
        b->plots_missing++;
    }
}

static const bench_rec *fastest(const rec_list *l, int uniform, double budget)
{
    const bench_rec *best = NULL;
    int k;
    for (k = 0; k < l->n; k++) {
        const bench_rec *r = l->r[k];
        if (!usable(r) || (r->cfg.level >= 0) != uniform || err_of(r) > budget) continue;
        if (!best || r->t < best->t) best = r;
    }
    return best;
}

static const bench_rec *most_accurate_adaptive(const rec_list *l)
{
    const bench_rec *best = NULL;
    int k;
    for (k = 0; k < l->n; k++)
        if (usable(l->r[k]) && l->r[k]->cfg.level < 0 && (!best || err_of(l->r[k]) < err_of(best))) best = l->r[k];
    return best;
}

/* CPU (or wall) time of the adaptive run at the paper's settings with the file's integrator. */
static double default_adaptive_time(const rec_list *l)
{
    int k;
    for (k = 0; k < l->n; k++) {
        const bench_cfg *c = &l->r[k]->cfg;
        if (usable(l->r[k]) && c->level < 0 && c->S <= 0 && c->integ == BENCH_EXPLICIT && c->accum == 0) return l->r[k]->t;
    }
    return 0;
}

/* The reference run again with double instead of long-double accumulation: how far round-off
   alone, amplified by the scene, moves the sheet. Budgets below it cannot be told apart. */
static void noise_floor(bench *b, const scene_def *sd, const rec_list *l)
{
    int k;
    for (k = 0; k < l->n; k++) {
        const bench_rec *r = l->r[k];
        if (!usable(r) || r->cfg.level < 0 || r->cfg.accum != 1 || l->reference[k] || r->cfg.level != l->r[0]->cfg.level) continue;
        fprintf(b->md, "Noise floor, %s: the reference itself with double instead of long-double accumulation is %.2f %% RMS "
                       "(worst step; max %.2f %%) away from it. Round-off alone, amplified by the scene's contacts and folds, "
                       "moves the sheet that far, so errors below it measure chaos, not resolution.\n\n",
                sd->name, 100 * err_of(r), 100 * r->o.err[0].max_worst);
        bench_summary(b, "- Noise floor, %s: double instead of long-double accumulation on the reference moves it %.2f %% RMS "
                         "(worst step).", sd->name, 100 * err_of(r));
    }
}

static void headline(bench *b, const scene_def *sd, rec_list lists[2])
{
    static const double budgets[2] = {0.01, 0.02};
    int rule, k;
    for (rule = 0; rule < 2; rule++)
        for (k = 0; k < 2; k++) {
            const bench_rec *a = fastest(&lists[rule], 0, budgets[k]), *u = fastest(&lists[rule], 1, budgets[k]);
            char line[600];
            if (lists[rule].n == 0) {
                fprintf(b->md, "| %s | %s | %.0f %% | not run (`--more`) | | |\n", sd->name, bench_rule_name(rule), 100 * budgets[k]);
                continue;
            }
            if (a && u)
                snprintf(line, sizeof line, "| %s | %s | %.0f %% | %s: %.3f s | %s: %.3f s | %.2fx |", sd->name, bench_rule_name(rule),
                         100 * budgets[k], a->label, a->t, u->label, u->t, u->t / a->t);
            else
                snprintf(line, sizeof line, "| %s | %s | %.0f %% | %s | %s | - |", sd->name, bench_rule_name(rule), 100 * budgets[k],
                         a ? a->label : "none meets it", u ? u->label : "none meets it");
            fprintf(b->md, "%s\n", line);
            printf("  headline %s\n", line);
            if (a && u)
                bench_summary(b, "- %s, %s rule, %.0f %% budget: fastest adaptive %.3f s (%s), fastest uniform %.3f s (%s): %.2fx.",
                              sd->name, bench_rule_name(rule), 100 * budgets[k], a->t, a->label, u->t, u->label, u->t / a->t);
            else
                bench_summary(b, "- %s, %s rule, %.0f %% budget: %s.", sd->name, bench_rule_name(rule), 100 * budgets[k],
                              !a ? "no adaptive run meets it" : "no uniform grid meets it");
            if (k == 0 && (!a || !u || u->t / a->t < 5)) {
                const bench_rec *best = most_accurate_adaptive(&lists[rule]);
                char verdict[64];
                if (a && u) snprintf(verdict, sizeof verdict, "adaptive %.2fx the best uniform grid, short of 5x", u->t / a->t);
                else snprintf(verdict, sizeof verdict, "%s", !a ? "no adaptive run meets it" : "no uniform grid meets it");
                if (best)
                    bench_note(b, "- **1 %% budget, %s, %s rule**: %s. The most accurate adaptive run, %s, has %.2f %% RMS (worst "
                                  "step) and ends with %d of the reference's %d points active (%.0f %%); the fastest uniform grid "
                                  "within 1 %% is %s (%.2f s against the adaptive default's %.2f s).",
                               sd->name, bench_rule_name(rule), verdict, best->label, 100 * err_of(best), best->o.active_last,
                               lists[rule].r[0]->o.active_last, 100.0 * best->o.active_last / lists[rule].r[0]->o.active_last,
                               u ? u->label : "none", u ? u->t : 0, default_adaptive_time(&lists[rule]));
            }
            if (a && u) {
                char cs[32];
                snprintf(cs, sizeof cs, "%s_budget_%.0fpct", bench_rule_name(rule), 100 * budgets[k]);
                bench_csv(b, "headline", sd->name, cs, "speedup", u->t / a->t);
            }
        }
}

/* --- one scene: Table 1, then (full_sweep) the sweep of both rules ----------------------- */

typedef struct scene_runs {
    rec_list lists[2];
    bench_rec *t1u, *t1a, *t1c, *fine[2];
    bench_rec *cloth_u, *cloth_a;  /* Table 1's runs of the recommended cloth */
    int fine_steps;
} scene_runs;

/* The sweep of one rule, at material points. The speed-up at equal error (bench_equal.c)
   supersedes it, so a full run keeps only its cheap part: the paper rule's uniform levels, the
   adaptive default (both shared with Table 1 and the equal-error section), symplectic Euler,
   S / dS one at a time (the poles fewer) and max level 2. --more (and the tiny run, which
   checks every code path) adds implicit Euler, the accumulation types, uniform L3 in double
   and the consistent rule's sweep: the consistent rule costs about 3x the paper's (its refined
   masses are lighter, so the explicit sub-step is shorter), so it gets the uniform levels and
   the adaptive default only, and the finer reference only on the cup. */
static void sweep_rule(bench *b, const scene_def *sd, int rule, scene_runs *sr, bench_traj *ref, int top, int steps)
{
    rec_list *l = &sr->lists[rule];
    bench_traj fine;
    const bench_traj *f;
    int L, k, cup = !strcmp(sd->name, "cup") || b->more, extra = b->more || b->tiny;
    static const double vary[4][2] = {{45, 15}, {25, 30}, {10, 15}, {25, 5}};
    memset(&fine, 0, sizeof fine);
    if (rule == BENCH_CONSISTENT && (!strcmp(sd->name, "cup") || b->tiny)) {
        /* the finer reference: one level deeper, over the first steps only (each level costs ~8x) */
        bench_cfg c = uniform_cfg(sd, rule, top + 1, b->tiny ? 2 : 12);
        fine.level = top;
        sr->fine[rule] = bench_run(b, &c, NULL, NULL, NULL, &fine);
        sr->fine_steps = fine.steps;
    }
    f = fine.p ? &fine : NULL;
    if (!ref->p) {
        bench_cfg c = uniform_cfg(sd, rule, top, steps);
        ref->level = top;
        add(l, bench_run(b, &c, NULL, NULL, f, ref), 1);
    } else add(l, sr->t1u, 1);
    for (L = 0; L < top; L++) {
        bench_cfg c = uniform_cfg(sd, rule, L, steps);
        add(l, bench_run(b, &c, NULL, ref, f, NULL), 0);
    }
    {
        bench_cfg c = adaptive_cfg(sd, rule, 0, 0, top, steps);
        add(l, bench_run(b, &c, NULL, ref, f, NULL), 0);
        /* implicit on a refined paper-rule sheet is GMRES on a non-symmetric matrix: about 5 s per
           step on the poles (4000 points), so the poles run it only with --more */
        c.integ = BENCH_IMPLICIT;
        if (extra && (cup || rule == BENCH_CONSISTENT)) add(l, bench_run(b, &c, NULL, ref, f, NULL), 0);
        if (rule == BENCH_PAPER) {
            c.integ = BENCH_SYMPLECTIC;
            add(l, bench_run(b, &c, NULL, ref, f, NULL), 0);
        }
    }
    if (rule == BENCH_CONSISTENT) { free_traj(&fine); return; }
    {
        bench_cfg c = uniform_cfg(sd, rule, top, steps);
        c.integ = BENCH_IMPLICIT;
        if (extra) add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
        c.integ = BENCH_SYMPLECTIC; c.level = top - 1;
        add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
    }
    /* S, dS and the deepest level, one at a time around the paper's 25 / 15 / 3 */
    for (k = 0; k < (b->tiny ? 1 : cup ? 4 : 2); k++) {
        bench_cfg c = adaptive_cfg(sd, rule, vary[k][0], vary[k][1], top, steps);
        add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
    }
    if (top > 1) {
        bench_cfg c = adaptive_cfg(sd, rule, 0, 0, top - 1, steps);
        add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
    }
    for (k = 1; k < 4; k++) {
        bench_cfg c = adaptive_cfg(sd, rule, 0, 0, top, steps);
        if (!extra || (!cup && k != 1)) continue;
        c.accum = k;
        add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
    }
    if (cup && extra) {
        bench_cfg c = uniform_cfg(sd, rule, top, steps);
        c.accum = 1;
        add(l, bench_run(b, &c, NULL, ref, NULL, NULL), 0);
    }
}

static void one_scene(bench *b, const scene_def *sd, int full_sweep, scene_runs *sr)
{
    bench_traj t1ref, ref;
    int t1_steps = b->tiny ? 2 : -1, top = b->tiny ? 1 : 3, steps = b->tiny ? 3 : -1, rule;
    memset(&t1ref, 0, sizeof t1ref);
    memset(&ref, 0, sizeof ref);
    memset(sr, 0, sizeof *sr);
    bench_progress(b, "scene %s: Table 1 (uniform L3 against adaptive, paper rule, explicit)", sd->name);
    {
        bench_cfg cu = uniform_cfg(sd, BENCH_PAPER, 3, t1_steps), ca = adaptive_cfg(sd, BENCH_PAPER, 0, 0, 3, t1_steps);
        t1ref.level = 3;
        sr->t1u = bench_run(b, &cu, NULL, NULL, NULL, &t1ref);
        sr->t1a = bench_run(b, &ca, NULL, &t1ref, NULL, NULL);
        ca.extra[0] = "adaptivity.coarsen=true";
        sr->t1c = bench_run(b, &ca, NULL, &t1ref, NULL, NULL);
    }
    bench_progress(b, "scene %s: Table 1 with the recommended cloth (%s)", sd->name, sd->cloth_file);
    {
        bench_cfg cu = cloth_cfg(sd, 3, t1_steps), ca = cloth_cfg(sd, -1, t1_steps);
        sr->cloth_u = bench_run(b, &cu, NULL, NULL, NULL, NULL);
        sr->cloth_a = bench_run(b, &ca, NULL, NULL, NULL, NULL);
    }
    if (full_sweep)
        for (rule = 0; rule < 2; rule++) {
            if (rule == BENCH_CONSISTENT && !b->tiny && !b->more) {
                bench_progress(b, "scene %s: no consistent-rule sweep (--more adds it)", sd->name);
                continue;
            }
            bench_progress(b, "scene %s: sweep, %s rule", sd->name, bench_rule_name(rule));
            if (rule == BENCH_PAPER && !b->tiny) { ref = t1ref; memset(&t1ref, 0, sizeof t1ref); } /* the same run */
            sweep_rule(b, sd, rule, sr, &ref, top, steps);
            free_traj(&ref);
        }
    free_traj(&t1ref);
}

void bench_scenes(bench *b, int full_sweep)
{
    scene_runs sr[2];
    int s, rule;
    for (s = 0; s < 2; s++) one_scene(b, &scenes[s], full_sweep, &sr[s]);
    fprintf(b->md, "## Table 1, reproduced\n\nThe paper's two scenes from examples/fig6_cup.ini and examples/fig7_poles.ini, "
                   "as the files say (paper rule, explicit Euler, S = 25, dS = 15, up to level 3), against the same file with "
                   "`adaptivity.adaptive=false adaptivity.start_level=3` (uniform 73 x 73 from the start). Seconds are the "
                   "library's own phase clocks (ash_stats.sum), one run each%s. The paper's figures (1990s hardware) are beside "
                   "ours; compare the ratios. Each scene's paper-model table is followed by the same scene with the "
                   "recommended cloth (examples/cup_cloth.ini, examples/poles_cloth.ini: the same sheet, bodies, steps and "
                   "split test, the library's default cloth), uniform 73 x 73 against adaptive to level 3.\n",
            b->tiny ? "; **tiny run: 2 steps only**" : "");
    for (s = 0; s < 2; s++) {
        table1_rows(b, &scenes[s], sr[s].t1u, sr[s].t1a, sr[s].t1c);
        table1_cloth_rows(b, &scenes[s], sr[s].cloth_u, sr[s].cloth_a);
    }
    fprintf(b->md, "\nTarget: ratios at least the paper's (16x cup, 6x poles). ");
    for (s = 0; s < 2; s++) {
        double ours = sr[s].t1a->o.total > 0 ? sr[s].t1u->o.total / sr[s].t1a->o.total : 0;
        double paper = scenes[s].paper[0][4] / scenes[s].paper[1][4];
        if (ours >= paper) fprintf(b->md, "%s: %.2fx against %.1fx, met. ", scenes[s].name, ours, paper);
        else fprintf(b->md, "%s: %.2fx against %.1fx, missed (%.1fx short). ", scenes[s].name, ours, paper, ours > 0 ? paper / ours : 0);
        bench_summary(b, "- Table 1, %s: uniform 73 x 73 / adaptive = %.2fx (paper %.1fx); the adaptive run's error: RMS %.2f %% of "
                         "the side at worst (max %.2f %%), %.2f %% at the last step. With coarsening: %.2fx, %lld patches "
                         "removed, %lld thrash cycles, RMS %.2f %% at worst.", scenes[s].name, ours, paper,
                      100 * sr[s].t1a->o.err[0].rms_worst, 100 * sr[s].t1a->o.err[0].max_worst, 100 * sr[s].t1a->o.err[0].rms_last,
                      sr[s].t1c->o.total > 0 ? sr[s].t1u->o.total / sr[s].t1c->o.total : 0, sr[s].t1c->o.coarsenings,
                      sr[s].t1c->o.thrash_cycles, 100 * sr[s].t1c->o.err[0].rms_worst);
        if (ours < paper) {
            const bench_rec *u = sr[s].t1u, *a = sr[s].t1a;
            bench_note(b, "- **Table 1, %s**: uniform / adaptive %.2fx against the paper's %.1fx (%.1fx short). The adaptive run "
                          "ends with %d of the uniform grid's %d points active (%.0f %%, at most %d): at S = 25, dS = 15 the "
                          "falling, draping cloth creases nearly everywhere, so little is left unrefined. Collision detection is "
                          "%.0f %% of the uniform total here against %.0f %% in the paper, whose collision cost per polygon was "
                          "far higher (73 x 73: %g s for %d steps) and fell with the polygon count.",
                       scenes[s].name, ours, paper, ours > 0 ? paper / ours : 0, a->o.active_last, u->o.active_last,
                       u->o.active_last > 0 ? 100.0 * a->o.active_last / u->o.active_last : 0, a->o.active_max,
                       u->o.total > 0 ? 100 * u->o.collision / u->o.total : 0, 100 * scenes[s].paper[0][0] / scenes[s].paper[0][4],
                       scenes[s].paper[0][0], scenes[s].paper_steps);
        }
    }
    for (s = 0; s < 2; s++) {
        const bench_rec *u = sr[s].cloth_u, *a = sr[s].cloth_a;
        double ours = u->o.status == BENCH_OK && a->o.status == BENCH_OK && a->o.total > 0 ? u->o.total / a->o.total : 0;
        double paper = scenes[s].paper[0][4] / scenes[s].paper[1][4];
        fprintf(b->md, "%s, recommended cloth: %.2fx against %.1fx, %s", scenes[s].name, ours, paper, ours >= paper ? "met. " : "missed");
        if (ours < paper) fprintf(b->md, " (%.1fx short). ", ours > 0 ? paper / ours : 0);
        bench_summary(b, "- Table 1, %s with the recommended cloth: uniform 73 x 73 / adaptive = %.2fx (paper %.1fx); %d of %d "
                         "points active at the end.", scenes[s].name, ours, paper, a->o.active_last, u->o.active_last);
        if (ours < paper && ours > 0)
            bench_note(b, "- **Table 1, %s with the recommended cloth**: uniform / adaptive %.2fx against the paper's %.1fx (%.1fx "
                          "short). The adaptive run ends with %d of the uniform grid's %d points (%.0f %%, at most %d; %d at "
                          "level 3) and takes %.0f sub-steps a step against the uniform grid's %.0f; dynamics %.3f s against "
                          "%.3f s, collision %.3f s against %.3f s.",
                       scenes[s].name, ours, paper, paper / ours, a->o.active_last, u->o.active_last,
                       u->o.active_last > 0 ? 100.0 * a->o.active_last / u->o.active_last : 0, a->o.active_max,
                       a->o.level_points[3], bench_substeps_per_step(&a->o), bench_substeps_per_step(&u->o), a->o.dynamics,
                       u->o.dynamics, a->o.collision, u->o.collision);
    }
    fprintf(b->md, "Why: see *Where the targets are missed* at the end.\n\n");
    if (!full_sweep) return;
    fprintf(b->md, "## Speed against error, at material points\n\nThe older measure, which *Speed-up at equal error* "
                   "supersedes (its surface distance is the *surface RMS* column here). For a scene and a refinement rule the "
                   "**reference** is the same scene file run on the uniform grid at the maximum level (level 3: 73 x 73; "
                   "`adaptivity.adaptive=false`, start_level = max_level = 3) with the same rule and the file's integrator "
                   "(explicit Euler). For the consistent rule (with `--more`) it is also run one level finer (level 4, 145 x 145) "
                   "over its first %d steps. The reference's positions are recorded after every step at its material points, the "
                   "73 x 73 lattice u = i / 72, v = j / 72. Any other run is sampled at the same material points after the same "
                   "step with `ash_sample` (bilinear on the leaf cell). Per step: **RMS** and **max** of the distances over the "
                   "lattice, divided by the sheet's side (0.6 m); reported at the last step and as the worst over all steps. This "
                   "is not well posed: two runs with the same surface whose masses slid along it differ. **Crease left**: "
                   "`ash_max_crease_angle` after the last step, the largest opposite-spring angle at any active mass, which the "
                   "split condition (S + l dS at level l) is meant to bound. The Pareto front and the budgets below use the "
                   "material-point RMS, worst over steps.\n\nRead the paper rule's errors with care: under it every particle "
                   "keeps the level-0 mass, so the uniform 73 x 73 reference weighs 53x the 10 x 10 sheet (the mass column of "
                   "*Resolution consistency*) and an adaptive run lies in between; its error against the reference measures that "
                   "difference in the sheet as much as discretisation. The consistent rule keeps mass per area.\n\n"
                   "Runs, per scene: uniform grids at levels 0 to 3 (10, 19, 37, 73) and adaptive runs from 10 x 10 at the "
                   "files' S = 25, dS = 15, max level 3; symplectic Euler on the adaptive default and uniform level 2; S = 45 and "
                   "dS = 30 (cup also S = 10 and dS = 5) one at a time; max level 2. Paper rule only. `--more` adds implicit "
                   "Euler (skipped when `ash_create` returns ASH_ERR_UNAVAILABLE), accumulation in double (cup also float and "
                   "compensated double) besides the library's default long double, uniform 73 in double (cup) and the consistent "
                   "rule's sweep. Symplectic runs are compared with the explicit reference, so their error includes the "
                   "integrator's difference. Time: inside `ash_step`, median of the runs counted in *runs*.\n", sr[0].fine_steps);
    for (s = 0; s < 2; s++) {
        for (rule = 0; rule < 2; rule++) {
            if (sr[s].lists[rule].n == 0) continue; /* the consistent rule without --more */
            mark_pareto(&sr[s].lists[rule]);
            sweep_table(b, &scenes[s], rule, &sr[s].lists[rule], rule == BENCH_CONSISTENT ? sr[s].fine_steps : 0);
        }
        plot(b, &scenes[s], sr[s].lists);
    }
    fprintf(b->md, "\n### Headline: the fastest run within an error budget\n\nBudget on the RMS distance (worst step) in %% of "
                   "the side; the reference itself (error 0) counts as a uniform grid meeting every budget. Target: adaptive at "
                   "least 5x faster than the best uniform grid at 1 %%.\n\n| scene | rule | budget | fastest adaptive | fastest "
                   "uniform | uniform / adaptive |\n|---|---|---|---|---|---|\n");
    for (s = 0; s < 2; s++) headline(b, &scenes[s], sr[s].lists);
    fprintf(b->md, "\n");
    for (s = 0; s < 2; s++) noise_floor(b, &scenes[s], &sr[s].lists[BENCH_PAPER]);
}
