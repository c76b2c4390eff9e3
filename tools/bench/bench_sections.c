/* tools/bench: throughput, resolution consistency and the peer scenes. */
#define _POSIX_C_SOURCE 200809L
#include "tools/bench/bench_run.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* --- throughput ------------------------------------------------------------------------ */

static const char *accum_long_name(int a)
{
    static const char *names[4] = {"long double", "double", "float", "compensated double"};
    return names[a];
}

/* Differences between the accumulation types on one trajectory: Figure 5's sheet, uniform
   37 x 37, against long double. */
static void accumulation_accuracy(bench *b, double err[4])
{
    bench_traj ref;
    int a;
    memset(&ref, 0, sizeof ref);
    ref.level = 2;
    for (a = 0; a < 4; a++) {
        bench_cfg c;
        bench_rec *r;
        memset(&c, 0, sizeof c);
        c.scene = "fig5_hanging.ini"; c.level = 2; c.accum = a; c.steps = b->tiny ? 3 : 30;
        c.drop = "refine";
        r = bench_run(b, &c, NULL, a ? &ref : NULL, NULL, a ? NULL : &ref);
        err[a] = r->o.status == BENCH_OK ? r->o.err[0].max_worst : -1;
    }
    free(ref.p);
}

void bench_throughput(bench *b)
{
    double (*fn[4])(int, int, int, double, double *) = {bench_uniform_ns_0, bench_uniform_ns_1, bench_uniform_ns_2, bench_uniform_ns_3};
    int steps = b->tiny ? 1 : 3, reps = b->tiny ? 1 : 3, a, room, n = 73;
    double ns[4], eps[4], err[4], springs = 2.0 * n * (n - 1) + 2.0 * (n - 1) * (n - 1), per_spring[4];
    bench_progress(b, "throughput: uniform 73 x 73, paper rule, per accumulation type");
    for (a = 0; a < 4; a++) ns[a] = fn[a](0, steps, reps, b->tiny ? 1.0 / 1200 : 0, &eps[a]);
    for (a = 0; a < 4; a++) per_spring[a] = ns[a] * eps[a] / springs;
    accumulation_accuracy(b, err);
    fprintf(b->md, "## Throughput\n\nUniform 73 x 73 sheet (level 3 everywhere; %.0f structural and shear springs), paper rule, "
                   "explicit Euler, one edge clamped, default cloth; thread CPU time, median of %d runs of %d steps. The gather kernel evaluates "
                   "each spring from both of its masses: %.0f evaluations per sub-step, so a spring per sub-step costs %.2f "
                   "evaluations. *Accuracy*: largest distance from the long-double trajectory (Figure 5's sheet, uniform 37 x 37, "
                   "%d steps), divided by the side.\n\n| accumulation | ns / evaluation | ns / spring / sub-step | vs double | "
                   "accuracy vs long double |\n|---|---|---|---|---|\n",
            springs, reps, steps, eps[1], eps[1] / springs, b->tiny ? 3 : 30);
    for (a = 0; a < 4; a++) {
        char acc[48];
        if (a == 0) snprintf(acc, sizeof acc, "(reference)");
        else if (err[a] < 0) snprintf(acc, sizeof acc, "run failed");
        else snprintf(acc, sizeof acc, "%.2e", err[a]);
        fprintf(b->md, "| %s | %.2f | %.2f | %.2fx | %s |\n", accum_long_name(a), ns[a], per_spring[a], ns[a] / ns[1], acc);
        bench_csv(b, "throughput", bench_accum_name(a), "uniform73", "ns_per_spring_eval", ns[a]);
        bench_csv(b, "throughput", bench_accum_name(a), "uniform73", "ns_per_spring_substep", per_spring[a]);
        if (a) bench_csv(b, "throughput", bench_accum_name(a), "fig5_L2", "max_dist_vs_long_double", err[a]);
    }
    bench_summary(b, "- Throughput, uniform 73 x 73: %.2f ns per spring per sub-step in double (target 3), long double %.2fx "
                     "double, compensated %.2fx.", per_spring[1], ns[0] / ns[1], ns[3] / ns[1]);
    printf("  ns per spring per sub-step: long double %.2f, double %.2f, float %.2f, compensated %.2f\n", per_spring[0],
           per_spring[1], per_spring[2], per_spring[3]);
    fprintf(b->md, "\nTargets: double under 3 ns per spring per sub-step: %s (%.2f ns%s). Long double at most 2x double: %s "
                   "(%.2fx). Compensated double %.2fx double, %s long double by %.1e of the side.\n\n",
            per_spring[1] < 3 ? "met" : "missed", per_spring[1], per_spring[1] < 3 ? "" : ", see the closing section",
            ns[0] <= 2 * ns[1] ? "met" : "missed", ns[0] / ns[1], ns[3] / ns[1], "away from", err[3]);
    if (per_spring[1] >= 3)
        bench_note(b, "- **Throughput**: %.2f ns per spring per sub-step in double against the 3 ns target, %.1fx over. The "
                      "counter counts each spring from both of its masses (%.2f evaluations per spring per sub-step), but the "
                      "kernel now evaluates each same-level spring once (an SSE2 pass over rows, bit-identical to the "
                      "general gather) and gathers the stored forces per mass. Callgrind counted 58.6 instructions per "
                      "evaluation (was 88.8): about 15 in the spring pass, 27 in the per-mass gather and 16 in the "
                      "integration; 3 ns (6-9 cycles) would need about 20. What is left is per mass: vectorising the "
                      "gather and the integration over interior rows is the next step.",
                   per_spring[1], per_spring[1] / 3, eps[1] / springs);
    if (ns[0] > 2 * ns[1]) bench_note(b, "- **Long double**: %.2fx double, above the 2x target.", ns[0] / ns[1]);
    bench_progress(b, "throughput: one refined patch in grids with room 2..5");
    fprintf(b->md, "One refined patch (to level 2) in a 10 x 10 sheet, in a grid with room for 2..5 levels (double accumulation): "
                   "the sub-step walks the active points only, so the cost should stay flat as the grid grows.\n\n"
                   "| room | grid nodes | ns / evaluation |\n|---|---|---|\n");
    {
        double first = 0, worst = 0;
        for (room = 2; room <= 5; room++) {
            double v = bench_room_ns_1(room, b->tiny ? 1 : 3, b->tiny ? 1 : 3);
            int w = 9 * (1 << room) + 1;
            if (room == 2) first = v;
            if (v / first > worst) worst = v / first;
            fprintf(b->md, "| %d | %d | %.2f |\n", room, w * w, v);
            bench_csv(b, "room", "double", room == 2 ? "2" : room == 3 ? "3" : room == 4 ? "4" : "5", "ns_per_spring_eval", v);
            printf("  room %d (%d nodes): %.2f ns per evaluation\n", room, w * w, v);
        }
        fprintf(b->md, "\nLargest cost relative to room 2: %.2fx %s.\n\n", worst, worst < 1.3 ? "(flat)" : "(not flat)");
        if (worst >= 1.3) bench_note(b, "- **Room**: the sub-step cost grows %.2fx from room 2 to room 5.", worst);
    }
}

/* --- resolution consistency ------------------------------------------------------------- */

/* 0.6 s: the fall and the bottom of the first swing (level 3 under the consistent rule takes
   736 sub-steps a step: the whole 3 s of the file would be minutes) */
#define FIG5_STEPS(b) ((b)->tiny ? 3 : 36)

static void consistency_hanging(bench *b)
{
    int rule, level, top = b->tiny ? 1 : 3;
    fprintf(b->md, "### Figure 5's hanging sheet\n\nexamples/fig5_hanging.ini without its two [refine] bands, uniform at level L "
                   "(start_level = max_level = L, not adaptive), %d steps (%.2f s: the fall and the first swing). *Sag*: the "
                   "free edge's lowest mean height during the run (it starts at 1.1 m); *width*: the free edge's length between its corners at the "
                   "end; *energy*: gravity + elastic at the end.\n\n| rule | level | grid | sag (m) | width (m) | energy (J) | "
                   "mass (kg) | %s s |\n|---|---|---|---|---|---|---|---|\n", FIG5_STEPS(b), FIG5_STEPS(b) / 60.0, b->use_wall ? "wall" : "CPU");
    for (rule = 0; rule < 2; rule++)
        for (level = 0; level <= top; level++) {
            bench_cfg c;
            bench_sim_in m;
            bench_rec *r;
            char st[400], cs[32];
            int n = 9 * (1 << level) + 1;
            memset(&c, 0, sizeof c);
            memset(&m, 0, sizeof m);
            c.scene = "fig5_hanging.ini"; c.level = level; c.rule = rule; c.steps = FIG5_STEPS(b);
            c.drop = "refine";
            m.free_edge = 2; m.edge_until = 1e9;
            r = bench_run(b, &c, &m, NULL, NULL, NULL);
            if (r->o.status != BENCH_OK) {
                fprintf(b->md, "| %s | %d | %d x %d | %s |||||\n", bench_rule_name(rule), level, n, n, bench_status_text(r, st, sizeof st));
                continue;
            }
            fprintf(b->md, "| %s | %d | %d x %d | %.4f | %.4f | %.4f | %.3f | %.2f |\n", bench_rule_name(rule), level, n, n,
                    r->o.edge_low, r->o.edge_width, r->o.energy_pot, r->o.mass, r->t);
            snprintf(cs, sizeof cs, "fig5_L%d", level);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "sag_m", r->o.edge_low);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "width_m", r->o.edge_width);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "energy_J", r->o.energy_pot);
        }
}

static void consistency_draped(bench *b, const char *file, const char *name)
{
    int rule, level, top = b->tiny ? 1 : 3;
    fprintf(b->md, "\n### Draped: the %s scene (examples/%s), uniform levels\n\nThe same runs as the sweep's uniform grids, "
                   "after the last step: *sag*: the lowest point of the sheet; *width*: its extent along x; *energy*: gravity + "
                   "elastic.\n\n| rule | level | grid | lowest z (m) | width (m) | energy (J) | mass (kg) |\n|---|---|---|---|---|---|---|\n",
            name, file);
    for (rule = 0; rule < 2; rule++)
        for (level = 0; level <= top; level++) {
            bench_cfg c;
            bench_rec *r;
            char st[400], cs[48];
            int n = 9 * (1 << level) + 1;
            memset(&c, 0, sizeof c);
            c.scene = file; c.level = level; c.rule = rule; c.steps = b->tiny ? 3 : -1;
            c.S = 25; c.dS = 15; c.max_level = 3;
            r = bench_run(b, &c, NULL, NULL, NULL, NULL);
            if (r->o.status != BENCH_OK) {
                fprintf(b->md, "| %s | %d | %d x %d | %s ||||\n", bench_rule_name(rule), level, n, n, bench_status_text(r, st, sizeof st));
                continue;
            }
            fprintf(b->md, "| %s | %d | %d x %d | %.4f | %.4f | %.4f | %.3f |\n", bench_rule_name(rule), level, n, n, r->o.min_z,
                    r->o.extent_x, r->o.energy_pot, r->o.mass);
            snprintf(cs, sizeof cs, "%s_L%d", name, level);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "sag_m", r->o.min_z);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "width_m", r->o.extent_x);
            bench_csv(b, "consistency", bench_rule_name(rule), cs, "energy_J", r->o.energy_pot);
        }
}

void bench_consistency(bench *b)
{
    bench_progress(b, "resolution consistency: Figure 5 hanging and the draped scenes, uniform levels, both rules");
    fprintf(b->md, "## Resolution consistency\n\nThe same sheet at uniform levels 0 to 3: a rule that converges as it refines "
                   "shows nearly the same sag, width and energy at every level. Under the paper's rule every level-l particle "
                   "keeps the level-0 mass, so the sheet's mass (last column) grows about 4x per level; the consistent rule "
                   "keeps mass per area.\n\n");
    consistency_hanging(b);
    consistency_draped(b, "fig6_cup.ini", "cup");
    if (b->more || b->tiny) consistency_draped(b, "fig7_poles.ini", "poles"); /* its consistent level 3: minutes, --more */
    fprintf(b->md, "\n");
}

/* --- peer scenes ------------------------------------------------------------------------ */

static const int peer_n[4] = {10, 19, 37, 73};
static const double taichi[4] = {0.046, 0.15, 0.62, 3.8};

static bench_rec *peer_run(bench *b, const char *file, int n, int integ, int hang)
{
    bench_cfg c;
    bench_sim_in m;
    memset(&c, 0, sizeof c);
    memset(&m, 0, sizeof m);
    c.scene = file; c.integ = integ; c.steps = b->tiny ? 6 : -1;
    if (n > 0) { c.level = 0; c.n = n; }
    else { c.level = -1; c.S = 25; c.dS = 15; c.max_level = b->tiny ? 1 : 3; }
    m.free_edge = hang ? 1 : 0;
    m.edge_until = 0.6;
    m.stretch_n = n > 0 ? n : (b->tiny ? 19 : 73);
    return bench_run(b, &c, &m, NULL, NULL, NULL);
}

static void peer_hang(bench *b)
{
    int k, integ, last = b->tiny ? 1 : 4;
    double best73 = 0, adapt = 0, stretch73 = 0, adapt_stretch = 0;
    fprintf(b->md, "### \"hang\"\n\nexamples/peer_hang.ini: exactly PEER_SCENES.md's scene 1 (1 m, N x N, 1 kg, k = 1000 N/m, "
                   "c = 0.1 N s/m, both shear diagonals, edge x = 0 pinned, 2 s; 1/60 s steps, each split into the smallest "
                   "stable number of sub-steps). *Time / sim s*: seconds in ash_step per simulated second, thread CPU (wall in brackets). *Free edge "
                   "low*: its lowest mean height until 0.6 s (peers: -0.91 to -1.01 m). *Stretch*: the largest stretch of a "
                   "segment along x between neighbours of the N x N lattice, every 10 steps (peers: 0.6-3 %%).\n\n"
                   "| N | integrator | time / sim s | Taichi | Taichi / ours | free edge low (m) | stretch |\n|---|---|---|---|---|---|---|\n");
    for (k = 0; k < last; k++)
        for (integ = 0; integ < 2; integ++) {
            bench_rec *r;
            double w;
            char st[400], cs[16];
            if (integ == BENCH_EXPLICIT && peer_n[k] == 73 && !b->more) continue; /* minutes of forward Euler: see N = 37 */
            r = peer_run(b, "peer_hang.ini", peer_n[k], integ, 1);
            w = r->o.sim_time > 0 ? r->t / r->o.sim_time : 0;
            if (r->o.status != BENCH_OK) {
                fprintf(b->md, "| %d | %s | %s | %.3f | | | |\n", peer_n[k], bench_integ_name(integ), bench_status_text(r, st, sizeof st), taichi[k]);
                continue;
            }
            if (k == 3 && (best73 == 0 || w < best73)) { best73 = w; stretch73 = r->o.stretch; }
            fprintf(b->md, "| %d | %s | %.3f (%.3f) | %.3f | %.2fx | %.3f | %.2f %% |\n", peer_n[k], bench_integ_name(integ), w,
                    r->wall / r->o.sim_time, taichi[k], taichi[k] / w, r->o.edge_low, 100 * r->o.stretch);
            snprintf(cs, sizeof cs, "N%d", peer_n[k]);
            bench_csv(b, "peer_hang", bench_integ_name(integ), cs, "time_per_sim_s", w);
            bench_csv(b, "peer_hang", bench_integ_name(integ), cs, "free_edge_low_m", r->o.edge_low);
            bench_csv(b, "peer_hang", bench_integ_name(integ), cs, "stretch", r->o.stretch);
        }
    for (integ = b->more || b->tiny ? 0 : 1; integ < 2; integ++) { /* forward Euler adaptive: a minute of CPU, --more */
        bench_rec *r = peer_run(b, "peer_hang.ini", 0, integ, 1);
        double w = r->o.sim_time > 0 ? r->t / r->o.sim_time : 0;
        char st[400];
        if (r->o.status != BENCH_OK) { fprintf(b->md, "| adaptive from 10 | %s | %s |||||\n", bench_integ_name(integ), bench_status_text(r, st, sizeof st)); continue; }
        if (adapt == 0 || w < adapt) { adapt = w; adapt_stretch = r->o.stretch; }
        fprintf(b->md, "| adaptive from 10 (S 25, dS 15, L%d; %d active at the end) | %s | %.3f (%.3f) | | | %.3f | %.2f %% |\n",
                r->cfg.max_level, r->o.active_last, bench_integ_name(integ), w, r->wall / r->o.sim_time, r->o.edge_low, 100 * r->o.stretch);
        bench_csv(b, "peer_hang", bench_integ_name(integ), "adaptive10", "time_per_sim_s", w);
    }
    bench_summary(b, "- Peer hang: N = 73 best %.3f s per simulated second (Taichi 3.8 s: %.2fx), adaptive from 10 best %.3f s.",
                  best73, best73 > 0 ? 3.8 / best73 : 0, adapt);
    if (!b->tiny) {
        fprintf(b->md, "\nTarget: N = 73 at least 5x faster than Taichi's 3.8 s (0.76 s per simulated second or less): %s "
                       "(best %.3f s, %.2fx Taichi). Adaptive faster still: %s (%.3f s)%s.\n",
                best73 > 0 && best73 <= 0.76 ? "met" : "missed", best73, best73 > 0 ? 3.8 / best73 : 0,
                adapt > 0 && best73 > 0 && adapt < best73 ? "met on time" : "missed", adapt,
                adapt_stretch > 2 * stretch73 + 0.01 ? ", but it is not the same sheet: see the closing section" : "");
        if (adapt > 0 && adapt_stretch > 2 * stretch73 + 0.01)
            bench_note(b, "- **Peer hang, adaptive**: %.3f s per simulated second, but its largest stretch is %.0f %% against %.1f %% "
                          "at uniform N = 73: under the paper's rule a refined particle keeps the level-0 mass (1/100 kg, not "
                          "1/5329 kg), so the refined sheet is far heavier than the peers' 1 kg sheet and its springs (2^l k) "
                          "cannot carry it. The consistent rule keeps mass per area.", adapt, 100 * adapt_stretch, 100 * stretch73);
        if (!(best73 > 0 && best73 <= 0.76))
            bench_note(b, "- **Peer hang, N = 73**: %.3f s (thread CPU) per simulated second at best against the 0.76 s target (%.1fx "
                          "over; Taichi 3.8 s). With k = 1000 N/m on 1/73^2 kg particles the stable sub-step is tiny (the "
                          "substep count is in runs.csv), and each sub-step costs the throughput above.",
                       best73, best73 / 0.76);
        if (!(adapt > 0 && best73 > 0 && adapt < best73))
            bench_note(b, "- **Peer hang, adaptive**: %.3f s per simulated second, not below the best uniform N = 73 (%.3f s): "
                          "the swinging sheet bends everywhere, so it refines nearly everywhere (active points in the table), "
                          "and the paper's rule makes refined particles heavier and the sheet stretch.", adapt, best73);
    }
}

static void peer_poles(bench *b)
{
    int k, integ, last = b->tiny ? 1 : 4;
    fprintf(b->md, "\n### \"poles\"\n\nexamples/peer_poles.ini: PEER_SCENES.md's scene 2 (the same sheet from z = 1.5 m onto four "
                   "poles of radius 0.02 m, z 0..1, at (0.5 +- 0.25, +-0.25); no floor; thickness 0.01 m; 2 s). The peers: "
                   "Taichi and Newton let the sheet fall through at N = 10 and 19; PyBullet and MuJoCo caught it at N = 10; "
                   "MuJoCo's pole tips pierced it from N = 19. *Caught*: the mean height at 2 s is above 0.5 m (a sheet that "
                   "falls through is 18 m below by then).\n\n| N | integrator | time / sim s | mean z at 2 s (m) | lowest z (m) | "
                   "caught | stretch |\n|---|---|---|---|---|---|---|\n");
    for (k = 0; k <= last; k++)
        for (integ = 0; integ < 2; integ++) {
            int n = k < last ? peer_n[k] : 0;
            bench_rec *r;
            double w;
            char st[400], cs[16];
            if (integ == BENCH_EXPLICIT && (n >= 37 || n == 0) && !b->more && !b->tiny) continue; /* forward Euler at N >= 37: minutes, and the hang table shows its cost */
            r = peer_run(b, "peer_poles.ini", n, integ, 0);
            w = r->o.sim_time > 0 ? r->t / r->o.sim_time : 0;
            snprintf(cs, sizeof cs, n ? "N%d" : "adaptive10", n);
            if (r->o.status != BENCH_OK) { fprintf(b->md, "| %s | %s | %s |||||\n", cs, bench_integ_name(integ), bench_status_text(r, st, sizeof st)); continue; }
            fprintf(b->md, "| %s | %s | %.3f (%.3f) | %.3f | %.3f | %s | %.2f %% |\n", n ? cs + 1 : "adaptive from 10", bench_integ_name(integ), w,
                    r->wall / r->o.sim_time,
                    r->o.mean_z, r->o.min_z, r->o.mean_z > 0.5 ? "yes" : "no", 100 * r->o.stretch);
            bench_csv(b, "peer_poles", bench_integ_name(integ), cs, "time_per_sim_s", w);
            bench_csv(b, "peer_poles", bench_integ_name(integ), cs, "mean_z_m", r->o.mean_z);
        }
}

void bench_peers(bench *b)
{
    bench_progress(b, "peer scenes: hang and poles, N = 10..73 and adaptive");
    fprintf(b->md, "## Peer scenes\n\nThe two scenes of ../shared/PEER_SCENES.md, whose peers ran single-threaded on a machine of "
                   "the same class (their times are theirs, ours are from this run: compare ratios loosely).\n\n");
    peer_hang(b);
    peer_poles(b);
    fprintf(b->md, "\n");
}
