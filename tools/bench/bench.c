/* make bench: speed against error for adaptive_sheet. Writes results.csv (every number),
   runs.csv (one row per scene run), report.md and PNG plots (gnuplot) into one folder and
   prints progress while it runs.

       bench [--out DIR] [--tiny] [--only SECTION] [--repeats N]

   Sections: equal (speed-up at equal error, the report's lead), throughput, table1, sweep
   (speed against error at material points), consistency, peers. --tiny is the seconds-long run of make test: every section's code path
   on cut-down scenes. The scenes are the files of examples/ (their parameters live there);
   the benchmark only overrides what it varies, through ashs_set. */
#define _POSIX_C_SOURCE 200809L
#include "tools/bench/bench_run.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fprintf(f, "usage: bench [--out DIR] [--tiny] [--only equal|throughput|table1|sweep|consistency|peers] [--repeats N] [--wall] [--more]\n"
               "  --tiny     a seconds-long run over every section (make test)\n"
               "  --only     one section (table1 is part of sweep)\n"
               "  --repeats  timing runs per configuration whose first run is short (default 3)\n"
               "  --wall     rank and plot by wall-clock time instead of thread CPU time\n"
               "  --more     also what the 25-minute budget leaves out: the equal-error cloth scenes to their level 3,\n"
               "             the sweep's implicit Euler, accumulation variants, uniform L3 in double and consistent rule,\n"
               "             the poles' S = 10 and dS = 5, the draped poles at uniform levels 0..3 for both rules,\n"
               "             forward Euler on the peer scenes at N = 73 and adaptive\n");
}

static int wants(const bench *b, const char *section) { return !b->only || !strcmp(b->only, section); }

static void header(bench *b)
{
    fprintf(b->md, "# adaptive_sheet benchmark\n\n");
    fprintf(b->md, "Machine: %s (%d logical CPUs, shared with other jobs). Commit %s. %s run",
            b->cpu, b->ncpu, b->commit, b->tiny ? "**Tiny** (make test: cut-down scenes, numbers meaningless)" : "Full");
    if (b->only) fprintf(b->md, ", section %s only", b->only);
    fprintf(b->md, "; produced by `build/bench%s%s%s%s%s` (`make bench`).\n\n", b->tiny ? " --tiny" : "", b->only ? " --only " : "",
            b->only ? b->only : "", b->more ? " --more" : "", b->use_wall ? " --wall" : "");
    fprintf(b->md, "Timings are seconds inside `ash_step` only (sampling for the error happens between steps). %s "
                   "Compare them as ratios within this one run, never across runs; runs.csv has wall and CPU seconds of every "
                   "run. A configuration whose first run took under %.0f s (on the ranking clock) is run %d times and the median is "
                   "reported; longer runs are timed once. The full run is sized (sweep, repeats, step counts: each section "
                   "says) to finish in about 25 minutes on 2 shared cores.\n\n",
            b->use_wall ? "Ranked by wall-clock time (--wall)." :
            "Ranked by the thread's CPU time, not wall-clock time: this machine's 2 cores are shared with other jobs "
            "(the load averages and the spread of wall/CPU ratios of this run are at the end), so wall time measures the "
            "queue as much as the code; the tables give both, and `--wall` ranks by wall time. Table 1's phase clocks "
            "read CPU time too.",
            BENCH_REPEAT_BELOW, b->repeats);
}

/* How loaded the machine was: why CPU time ranks the runs. */
static void machine_load(bench *b)
{
    double lo = 1e300, hi = 0;
    char now[64];
    int k;
    for (k = 0; k < b->nrecs; k++) {
        const bench_rec *r = b->recs[k];
        if (r->o.status != BENCH_OK || r->cpu < 0.5) continue;
        if (r->wall / r->cpu < lo) lo = r->wall / r->cpu;
        if (r->wall / r->cpu > hi) hi = r->wall / r->cpu;
    }
    bench_load_average(now, sizeof now);
    fprintf(b->md, "## The machine during this run\n\nLoad average (1, 5, 15 min) at the start %s, at the end %s. ", b->load_start, now);
    if (hi > 0) fprintf(b->md, "Wall / CPU time of the runs longer than 0.5 s CPU: %.2f to %.2f. ", lo, hi);
    fprintf(b->md, "Whole run: %.0f s wall.\n", bench_now() - b->t0);
}

static void copy_rest(FILE *from, FILE *to)
{
    char buf[8192];
    size_t n;
    rewind(from);
    while ((n = fread(buf, 1, sizeof buf, from)) > 0) fwrite(buf, 1, n, to);
}

int main(int argc, char **argv)
{
    bench b;
    char path[1100];
    int i;
    memset(&b, 0, sizeof b);
    b.out = "bench-out";
    b.repeats = 0;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--tiny")) b.tiny = 1;
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) b.out = argv[++i];
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) b.only = argv[++i];
        else if (!strcmp(argv[i], "--repeats") && i + 1 < argc) b.repeats = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--wall")) b.use_wall = 1;
        else if (!strcmp(argv[i], "--more")) b.more = 1;
        else if (!strcmp(argv[i], "--help")) { usage(stdout); return 0; }
        else { usage(stderr); return 2; }
    }
    if (b.only && strcmp(b.only, "equal") && strcmp(b.only, "throughput") && strcmp(b.only, "table1") && strcmp(b.only, "sweep") &&
        strcmp(b.only, "consistency") && strcmp(b.only, "peers")) { usage(stderr); return 2; }
    if (b.repeats == 0) b.repeats = b.tiny ? 1 : 3;
    if (b.repeats < 1 || b.repeats > 15) { fprintf(stderr, "bench: --repeats must be 1..15\n"); return 2; }
    if (bench_open(&b) != 0) return 1;
    header(&b);
    {
        /* the equal-error section leads the report but runs last, after the sections whose runs
           it shares (the run cache keeps a configuration's first run, with what that run was
           asked to measure): the others write into a temporary file, appended after it */
        FILE *report = b.md, *rest = tmpfile();
        if (!rest) { fprintf(stderr, "bench: no temporary file\n"); return 1; }
        b.md = rest;
        if (wants(&b, "throughput")) bench_throughput(&b);
        if (wants(&b, "table1") || wants(&b, "sweep")) bench_scenes(&b, wants(&b, "sweep"));
        if (wants(&b, "consistency")) bench_consistency(&b);
        if (wants(&b, "peers")) bench_peers(&b);
        b.md = report;
        if (wants(&b, "equal")) bench_equal_error(&b);
        copy_rest(rest, report);
        fclose(rest);
    }
    fprintf(b.md, "## Summary\n\n%s\n", b.summary_len ? b.summary : "(no section with headline numbers ran)\n");
    printf("\nsummary:\n%s", b.summary);
    fprintf(b.md, "## Where the targets are missed\n\n%s\n", b.notes_len ? b.notes : "Every target measured in this run was met.\n");
    machine_load(&b);
    bench_progress(&b, "done");
    bench_close(&b);
    snprintf(path, sizeof path, "%s/report.md", b.out);
    printf("wrote %s/results.csv, %s/runs.csv, %s and the plots\n", b.out, b.out, path);
    if (b.failed_runs || b.plots_missing || b.check_failures)
        printf("bench: %d runs failed, %d plots missing, %d self-checks failed%s\n", b.failed_runs, b.plots_missing,
               b.check_failures, b.tiny ? " (an error in the tiny run)" : " (reported in report.md)");
    return b.check_failures || (b.tiny && (b.failed_runs || b.plots_missing)) ? 1 : 0;
}
