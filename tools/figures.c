/* figures - renders the paper's Figures 5-8 and the two animations from the scenes in examples/,
   and Figures 6-8 again with the recommended cloth.

       figures [--out figures] [--only fig5,fig6,fig7,fig8,anim,cloth] [--width W --height H]
               [--frames N] [--examples DIR]

   fig5_hanging.png        Figure 5: the clamped sheet unrefined (left) and with two bands
                           refined by hand (right), after hanging (examples/fig5_hanging.ini)
   fig6a_cup.png, fig6b_cup_map.png     Figure 6: the sheet over the cup after 100 steps and
                           its refinement map (examples/fig6_cup.ini)
   fig7a_poles.png, fig7b_poles_map.png Figure 7: the sheet over four poles after 170 steps
                           and its map (examples/fig7_poles.ini)
   fig8_poles_sequence.png Figure 8: six frames of the pole animation in one contact sheet
   cup.mp4, poles.mp4      the animations (PNG sequences in cup_video/, poles_video/ without
                           ffmpeg), plus cup_stats.csv and poles_stats.csv (Table 1 per step)
   fig6a_cup_cloth.png, fig6b_cup_cloth_map.png, fig7a_poles_cloth.png, fig7b_poles_cloth_map.png,
   fig8_poles_cloth_sequence.png   the same figures with the recommended cloth
                           (examples/cup_cloth.ini, poles_cloth.ini; --only cloth), plus
                           cup_cloth_stats.csv and poles_cloth_stats.csv; no animations
   flag.png, flag_map.png  beyond the paper: a flag on its pole in gusty wind (examples/flag.ini,
                           with --only cloth), plus flag_stats.csv
   README.md               what each file shows, the model it was made with (read from the
                           scene's desc) and the measured times

   --frames N runs at most N steps of each scene (a quick look; the figures are then not the
   paper's). Scenes are run through tools/ash_scene.h exactly as ash_run runs them. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, mkdir, popen: before any system header */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASH_RENDER_IMPLEMENTATION
#include "render/ash_render.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#define ASHS_RUN_IMPLEMENTATION
#include "tools/ash_scene_run.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>

enum { FIG5 = 1, FIG6 = 2, FIG7 = 4, FIG8 = 8, ANIM = 16, CLOTH = 32, ALL = 63, SEQ_FRAMES = 6 };

/* The --only tokens, bit k for names[k]. */
static const char *const only_names[] = {"fig5", "fig6", "fig7", "fig8", "anim", "cloth"};
enum { ONLY_COUNT = sizeof only_names / sizeof only_names[0] };
typedef char only_names_cover_all[(1 << ONLY_COUNT) - 1 == ALL ? 1 : -1];

/* A scene whose single run makes a still and its map, optionally Figure 8's contact sheet and
   a video. *_bit: the --only bits that ask for that output (0: never). */
typedef struct figure_scene {
    const char *file, *name;        /* scene file in examples/; the run's name (NAME_stats.csv, NAME.mp4) */
    int still_bit, sequence_bit, video_bit;
    const char *still, *map, *sequence; /* image names (sequence NULL: none) */
    int figure;                     /* README: the paper's figure of the still (a sequence is Figure 8); 0: none */
    const char *shows;              /* README: what the still shows */
} figure_scene;

static const figure_scene figure_scenes[] = {
    {"fig6_cup.ini", "cup", FIG6, 0, ANIM, "fig6a_cup.png", "fig6b_cup_map.png", NULL, 6,
     "the sheet dropped on the coffee cup (a ring of box slabs, a base and a square-section handle, on a table)"},
    {"fig7_poles.ini", "poles", FIG7, FIG8, ANIM, "fig7a_poles.png", "fig7b_poles_map.png", "fig8_poles_sequence.png", 7,
     "the sheet dropped over four poles"},
    {"cup_cloth.ini", "cup_cloth", CLOTH, 0, 0, "fig6a_cup_cloth.png", "fig6b_cup_cloth_map.png", NULL, 6,
     "the sheet dropped on the coffee cup (a ring of box slabs, a base and a square-section handle, on a table)"},
    {"poles_cloth.ini", "poles_cloth", CLOTH, CLOTH, 0, "fig7a_poles_cloth.png", "fig7b_poles_cloth_map.png",
     "fig8_poles_cloth_sequence.png", 7, "the sheet dropped over four poles"},
    {"flag.ini", "flag", CLOTH, 0, 0, "flag.png", "flag_map.png", NULL, 0,
     "a flag on its pole in gusty wind (aerodynamics, a budget of 1,500 points)"},
};
enum { FIGURE_SCENES = sizeof figure_scenes / sizeof figure_scenes[0], LOGS = 1 + FIGURE_SCENES };

typedef struct options {
    const char *out, *examples;
    int only, width, height, frames;
} options;

/* What one scene run produced, for the README. */
typedef struct scene_log {
    char name[64], file[ASHS_MAX_PATH], model[64], values[320]; /* model: its name; values: its settings */
    int ran, steps, points, level;
    double seconds, cpu, sim_total, collision, dynamics, backup, refinement;
    int video_mp4, video_frames;
    char video[ASHS_MAX_PATH + 128];
} scene_log;

/* State of the cup or pole run seen by the per-step hook. */
typedef struct figure_run {
    const options *opt;
    ashr_renderer *r;
    int steps, stills, sequence; /* 1: write the final still and map; Figure 8's tiles */
    const figure_scene *fs;
    int seq_steps[SEQ_FRAMES], seq_n;
    uint8_t *seq[SEQ_FRAMES];    /* half-size tiles for Figure 8 */
    double last_print, t0;
} figure_run;

static void usage(FILE *f)
{
    fprintf(f, "usage: figures [--out figures] [--only fig5,fig6,fig7,fig8,anim,cloth] [--width W --height H]\n"
               "               [--frames N] [--examples DIR]\n");
}

static int parse_only(const char *s)
{
    int bits = 0, k;
    while (*s) {
        size_t n = strcspn(s, ",");
        for (k = 0; k < ONLY_COUNT; k++)
            if (strlen(only_names[k]) == n && strncmp(only_names[k], s, n) == 0) { bits |= 1 << k; break; }
        if (k == ONLY_COUNT) { fprintf(stderr, "figures: --only takes fig5, fig6, fig7, fig8, anim and cloth, not '%.*s'\n", (int)n, s); return -1; }
        s += n + (s[n] == ',');
    }
    return bits;
}

static int positive(const char *s)
{
    char *end;
    long x = strtol(s, &end, 10);
    return (*s && !*end && x > 0 && x <= 100000) ? (int)x : -1;
}

/* 1 ok, 0 bad, -1 help. */
static int parse_args(int argc, char **argv, options *o)
{
    int k;
    o->out = "figures"; o->examples = "examples"; o->only = ALL;
    o->width = 800; o->height = 600; o->frames = -1;
    for (k = 1; k < argc; k++) {
        const char *a = argv[k], *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) return -1;
        if (!v) { fprintf(stderr, "figures: %s needs a value\n", a); return 0; }
        if (!strcmp(a, "--out")) o->out = v;
        else if (!strcmp(a, "--examples")) o->examples = v;
        else if (!strcmp(a, "--only")) { if ((o->only = parse_only(v)) < 0) return 0; }
        else if (!strcmp(a, "--width")) { if ((o->width = positive(v)) < 16) return 0; }
        else if (!strcmp(a, "--height")) { if ((o->height = positive(v)) < 16) return 0; }
        else if (!strcmp(a, "--frames")) { if ((o->frames = positive(v)) < 0) return 0; }
        else { fprintf(stderr, "figures: unknown option '%s'\n", a); return 0; }
        k++;
    }
    o->width += o->width & 1; /* even sizes: the video and the half-size tiles need them */
    o->height += o->height & 1;
    return 1;
}

static ashs_scene *load(const options *o, const char *file)
{
    char path[ASHS_MAX_PATH];
    ashs_scene *sc;
    ashs_error err;
    snprintf(path, sizeof path, "%s/%s", o->examples, file);
    if (ashs_load(path, &sc, &err) != ASHS_OK) { fprintf(stderr, "figures: %s\n", err.text); return NULL; }
    return sc;
}

static int write_png(const options *o, const char *name, const uint8_t *px, int w, int h)
{
    char path[ASHS_MAX_PATH + 64];
    snprintf(path, sizeof path, "%s/%s", o->out, name);
    if (ashr_png_write(path, px, w, h, 4 * w) != ASHR_OK) { fprintf(stderr, "figures: cannot write %s\n", path); return 0; }
    printf("  wrote %s\n", path);
    return 1;
}

/* Box-filters an image to half size: the contact sheet's tiles stay smooth. */
static uint8_t *half_size(const uint8_t *px, int w, int h)
{
    int x, y, c, hw = w / 2, hh = h / 2;
    uint8_t *out = (uint8_t *)malloc((size_t)hw * (size_t)hh * 4);
    if (!out) return NULL;
    for (y = 0; y < hh; y++)
        for (x = 0; x < hw; x++)
            for (c = 0; c < 4; c++) {
                const uint8_t *p = px + ((size_t)(2 * y) * (size_t)w + (size_t)(2 * x)) * 4 + c;
                out[((size_t)y * (size_t)hw + (size_t)x) * 4 + c] = (uint8_t)((p[0] + p[4] + p[4 * w] + p[4 * w + 4] + 2) / 4);
            }
    return out;
}

/* CPU seconds of this process: on a shared machine the wall clock also counts other jobs. */
static double cpu_seconds(void) { return (double)clock() / CLOCKS_PER_SEC; }

/* The name of value v of the desc's enum field (its scene-file word). */
static const char *enum_name(const char *field, int v)
{
    const ash_desc_field *f = ash_desc_field_named(field);
    int k;
    for (k = 0; f && f->names && f->names[k]; k++)
        if (k == v) return f->names[k];
    return "?";
}

/* The model a scene's desc sets up, and its values: the paper's model when the rule, the
   integrator, bending and coarsening are ash_desc_paper()'s; the recommended cloth when the
   rule, the integrator and coarsening are ash_desc_default()'s and the cloth has a bending
   rigidity (each scene picks its own B for its fabric). */
static void describe_model(const ash_desc *d, scene_log *lg)
{
    ash_desc paper = ash_desc_paper(), cloth = ash_desc_default();
    int is_paper = d->rule == paper.rule && d->integrator == paper.integrator && d->bending == paper.bending &&
                   d->coarsen == paper.coarsen;
    int is_cloth = d->rule == cloth.rule && d->integrator == cloth.integrator && d->bending > 0 && d->coarsen == cloth.coarsen &&
                   d->coarsen_in_contact == cloth.coarsen_in_contact;
    int multirate = d->rule == ASH_RULE_CONSISTENT && d->integrator == ASH_SYMPLECTIC_EULER; /* THE MODEL, Multirate */
    char bending[48];
    if (d->bending > 0) snprintf(bending, sizeof bending, "bending B = %.3g N m", d->bending);
    else snprintf(bending, sizeof bending, "bending = 0");
    snprintf(lg->model, sizeof lg->model, "%s",
             is_paper ? "the paper's model" : is_cloth ? "the recommended cloth" : "neither the paper's model nor the recommended cloth");
    char extra[96] = "";
    if (d->wind_drag > 0 || d->wind_lift > 0)
        snprintf(extra, sizeof extra, ", wind %.3g m/s with C_d = %.3g, C_l = %.3g", sqrt(d->wind[0] * d->wind[0] + d->wind[1] * d->wind[1] + d->wind[2] * d->wind[2]),
                 d->wind_drag, d->wind_lift);
    if (d->max_points > 0) snprintf(extra + strlen(extra), sizeof extra - strlen(extra), ", at most %d points", d->max_points);
    snprintf(lg->values, sizeof lg->values, "rule = %s, %s, %s%s Euler, %s%s", enum_name("rule", (int)d->rule), bending, enum_name("integrator", (int)d->integrator), multirate ? " multirate" : "",
             !d->coarsen ? "no coarsening" : d->coarsen_in_contact ? "coarsening, in contact too" : "coarsening away from contact", extra);
}

/* What the README says of a scene this run did not make: its file, model and step count. */
static void note_scene(const options *o, const char *file, scene_log *lg)
{
    ashs_scene *sc = load(o, file);
    if (!sc) return;
    snprintf(lg->name, sizeof lg->name, "%s", sc->name);
    snprintf(lg->file, sizeof lg->file, "%s", sc->file);
    describe_model(&sc->desc, lg);
    lg->steps = o->frames > 0 && o->frames < sc->run.steps ? o->frames : sc->run.steps;
    ashs_free(sc);
}

static void record(scene_log *lg, const ashs_scene *sc, const ashs_run_report *rep, double seconds, double cpu)
{
    snprintf(lg->name, sizeof lg->name, "%s", sc->name);
    snprintf(lg->file, sizeof lg->file, "%s", sc->file);
    describe_model(&sc->desc, lg);
    lg->ran = 1;
    lg->steps = rep->steps_done;
    lg->points = rep->stats.active_points;
    lg->level = rep->stats.finest_level;
    lg->seconds = seconds;
    lg->cpu = cpu;
    lg->sim_total = rep->stats.sum.total;
    lg->collision = rep->stats.sum.collision;
    lg->dynamics = rep->stats.sum.dynamics;
    lg->backup = rep->stats.sum.backup;
    lg->refinement = rep->stats.sum.refinement;
    lg->video_mp4 = rep->video_mp4;
    lg->video_frames = rep->video_frames;
    snprintf(lg->video, sizeof lg->video, "%s", rep->video_path);
}

/* The per-step hook of the figure scenes' runs: Figure 8's tiles and the final stills. */
static ashs_result on_step(void *user, const ashs_world *w, int step)
{
    figure_run *fr = (figure_run *)user;
    const options *o = fr->opt;
    int k, is_seq = 0;
    double now = ashs_monotonic(NULL) - fr->t0;
    for (k = 0; k < SEQ_FRAMES; k++) is_seq |= fr->sequence && fr->seq_steps[k] == step;
    if (now - fr->last_print > 2.0 || step == fr->steps) {
        ash_stats st = ash_get_stats(w->sheet);
        printf("  frame %d of %d  %d points, level %d  elapsed %.1f s\n", step, fr->steps, st.active_points, st.finest_level, now);
        fflush(stdout);
        fr->last_print = now;
    }
    if (is_seq || (step == fr->steps && fr->stills)) {
        if (ashs_draw(fr->r, w, NULL, NULL, NULL, 0) != ASHR_OK) return ASHS_ERR_BUILD;
        if (is_seq && fr->seq_n < SEQ_FRAMES && !(fr->seq[fr->seq_n++] = half_size(ashr_pixels(fr->r), o->width, o->height))) return ASHS_ERR_NOMEM;
        if (step == fr->steps && fr->stills && !write_png(o, fr->fs->still, ashr_pixels(fr->r), o->width, o->height)) return ASHS_ERR_IO;
    }
    if (step == fr->steps && fr->stills) {
        uint8_t *map = (uint8_t *)malloc((size_t)o->width * (size_t)o->height * 4);
        int ok = map && ashs_map_image(w, o->width, o->height, map) == ASHS_OK && write_png(o, fr->fs->map, map, o->width, o->height);
        free(map);
        if (!ok) return ASHS_ERR_IO;
    }
    return ASHS_OK;
}

/* Figure 8: the six tiles, three across. */
static int write_sequence(const options *o, figure_run *fr)
{
    int tw = o->width / 2, th = o->height / 2, ok;
    uint8_t *sheet = (uint8_t *)malloc((size_t)tw * 3 * (size_t)th * 2 * 4);
    if (!sheet || fr->seq_n == 0) { free(sheet); return fr->seq_n == 0; }
    ok = ashr_compose_grid((const uint8_t *const *)fr->seq, fr->seq_n, tw, th, 3, sheet) == ASHR_OK &&
         write_png(o, fr->fs->sequence, sheet, 3 * tw, th * ((fr->seq_n + 2) / 3));
    free(sheet);
    return ok;
}

/* Figure 8's steps, as fractions of the run: early while the sheet falls and catches, then
   sparser as it settles. */
static const double sequence_at[SEQ_FRAMES] = {0.06, 0.12, 0.2, 0.32, 0.55, 1.0};

static void sequence_steps(int steps, int *out)
{
    int k;
    for (k = 0; k < SEQ_FRAMES; k++) {
        out[k] = (int)(sequence_at[k] * steps + 0.5);
        if (k > 0 && out[k] <= out[k - 1] && out[k - 1] < steps) out[k] = out[k - 1] + 1; /* short runs: six distinct steps */
        if (out[k] < 1) out[k] = 1;
    }
}

/* One figure scene: a single run gives the stills, the tiles, the video and the statistics. */
static int run_figure_scene(const options *o, ashr_renderer *r, const figure_scene *fs, scene_log *lg)
{
    ashs_scene *sc = load(o, fs->file);
    int video = (o->only & fs->video_bit) != 0;
    ashs_run_opts ro;
    ashs_run_report rep;
    figure_run fr;
    double t0 = ashs_monotonic(NULL), c0 = cpu_seconds();
    int ok, k;
    if (!sc) return 0;
    memset(&fr, 0, sizeof fr);
    fr.opt = o; fr.r = r; fr.fs = fs; fr.t0 = t0;
    fr.stills = (o->only & fs->still_bit) != 0;
    fr.sequence = fs->sequence && (o->only & fs->sequence_bit);
    fr.steps = o->frames > 0 && o->frames < sc->run.steps ? o->frames : sc->run.steps;
    sequence_steps(fr.steps, fr.seq_steps);
    ok = ashs_set(sc, "scene.name", fs->name) == ASHS_OK && ashs_set(sc, "run.outputs", video ? "csv video" : "csv") == ASHS_OK;
    if (!ok) { fprintf(stderr, "figures: %s\n", ashs_last_error(sc)); ashs_free(sc); return 0; }
    printf("%s (%s): %d steps\n", sc->file, sc->description, fr.steps);
    memset(&ro, 0, sizeof ro);
    ro.out_dir = o->out; ro.steps = fr.steps; ro.steps_set = 1; ro.width = o->width; ro.height = o->height;
    ro.on_step = on_step; ro.user = &fr; ro.renderer = r;
    ok = ashs_run(sc, &ro, &rep) == ASHS_OK;
    if (!ok) fprintf(stderr, "figures: %s: %s\n", sc->file, rep.error);
    if (ok && fr.sequence) ok = write_sequence(o, &fr);
    if (ok && video) printf("  wrote %s (%s)\n", rep.video_path, rep.video_mp4 ? "MP4 through ffmpeg" : "ffmpeg not found: a PNG sequence");
    record(lg, sc, &rep, ashs_monotonic(NULL) - t0, cpu_seconds() - c0);
    printf("  %s: %.1f s wall, %.1f s CPU (simulation %.1f s: collision %.1f, dynamics %.1f, backing up %.2f, refinement %.2f)\n",
           fs->name, lg->seconds, lg->cpu, lg->sim_total, lg->collision, lg->dynamics, lg->backup, lg->refinement);
    for (k = 0; k < fr.seq_n; k++) free(fr.seq[k]);
    ashs_free(sc);
    return ok;
}

/* Figure 5: the same clamped sheet twice, without and with its hand-refined bands, side by
   side in half-width tiles. */
static int step_pair(ashs_world w[2], int steps)
{
    int k, m;
    double t0 = ashs_monotonic(NULL), last = 0;
    for (k = 1; k <= steps; k++) {
        for (m = 0; m < 2; m++)
            if (ash_step(w[m].sheet) != ASH_OK) { fprintf(stderr, "figures: fig5 step %d: %s\n", k, ash_last_error(w[m].sheet)); return 0; }
        if (ashs_monotonic(NULL) - t0 - last > 2.0 || k == steps) {
            last = ashs_monotonic(NULL) - t0;
            printf("  frame %d of %d  elapsed %.1f s\n", k, steps, last);
            fflush(stdout);
        }
    }
    return 1;
}

static int draw_pair(const options *o, ashs_world w[2])
{
    ashr_renderer *r = NULL;
    uint8_t *tiles[2] = {NULL, NULL}, *out = (uint8_t *)malloc((size_t)o->width * (size_t)o->height * 4);
    int m, ok = out && ashs_renderer_create(w[0].scene, o->width / 2, o->height, &r) == ASHR_OK;
    for (m = 0; m < 2 && ok; m++) {
        ok = ashs_draw(r, &w[m], NULL, NULL, NULL, 0) == ASHR_OK;
        tiles[m] = ok ? (uint8_t *)malloc((size_t)(o->width / 2) * (size_t)o->height * 4) : NULL;
        if (tiles[m]) memcpy(tiles[m], ashr_pixels(r), (size_t)(o->width / 2) * (size_t)o->height * 4);
        ok = ok && tiles[m];
    }
    ashr_destroy(r);
    ok = ok && ashr_compose_grid((const uint8_t *const *)tiles, 2, o->width / 2, o->height, 2, out) == ASHR_OK &&
         write_png(o, "fig5_hanging.png", out, o->width, o->height);
    free(tiles[0]); free(tiles[1]); free(out);
    return ok;
}

static int figure5(const options *o, scene_log *lg)
{
    ashs_scene *sc[2] = {load(o, "fig5_hanging.ini"), load(o, "fig5_hanging.ini")};
    ashs_world w[2];
    double t0 = ashs_monotonic(NULL), c0 = cpu_seconds();
    ashs_build_opts bo;
    int k, ok = sc[0] && sc[1], steps = 0;
    char key[64];
    memset(w, 0, sizeof w);
    memset(&bo, 0, sizeof bo);
    bo.clock = ashs_monotonic;
    for (k = 1; ok && k <= sc[0]->refine_count; k++) { /* the left sheet: the bands switched off */
        snprintf(key, sizeof key, "refine.%d.enabled", k);
        ok = ashs_set(sc[0], key, "false") == ASHS_OK;
    }
    if (ok) {
        steps = o->frames > 0 && o->frames < sc[0]->run.steps ? o->frames : sc[0]->run.steps;
        printf("%s (%s): %d steps, two sheets\n", sc[0]->file, sc[0]->description, steps);
        ok = ashs_build(sc[0], &bo, &w[0]) == ASHS_OK && ashs_build(sc[1], &bo, &w[1]) == ASHS_OK;
    }
    ok = ok && step_pair(w, steps) && draw_pair(o, w);
    if (ok) {
        ashs_run_report rep;
        memset(&rep, 0, sizeof rep);
        rep.steps_done = steps;
        rep.stats = ash_get_stats(w[1].sheet);
        record(lg, sc[1], &rep, ashs_monotonic(NULL) - t0, cpu_seconds() - c0);
        printf("  fig5: %.1f s wall, %.1f s CPU\n", lg->seconds, lg->cpu);
    }
    ashs_world_free(&w[0]); ashs_world_free(&w[1]);
    ashs_free(sc[0]); ashs_free(sc[1]);
    return ok;
}

static void readme_row(FILE *f, const scene_log *lg)
{
    if (!lg->ran) return;
    fprintf(f, "| %s | %s | %d | %d | %d | %.1f | %.1f | %.2f | %.2f | %.3f | %.3f | %.2f |\n", lg->name, lg->file, lg->steps,
            lg->points, lg->level, lg->seconds, lg->cpu, lg->collision, lg->dynamics, lg->backup, lg->refinement, lg->sim_total);
}

/* A scene's model and what its run measured, under its heading. */
static void readme_model(FILE *f, const scene_log *lg)
{
    if (lg->model[0]) fprintf(f, "`%s`: %s (%s).\n", lg->file, lg->model, lg->values);
    else fprintf(f, "The scene file did not load.\n");
    if (lg->ran)
        fprintf(f, "Measured: %d steps; at the end %d active points, finest level %d; %.1f s CPU, %.1f s wall (rendering included).\n\n",
                lg->steps, lg->points, lg->level, lg->cpu, lg->seconds);
    else
        fprintf(f, "Not made by this run (--only); the files here, if any, are from an earlier one.\n\n");
}

static void readme_figure5(FILE *f, const scene_log *lg)
{
    fprintf(f, "### Figure 5: %s\n\n", lg->model);
    readme_model(f, lg);
    fprintf(f, "- `fig5_hanging.png` - Figure 5: a 10 x 10 sheet clamped along one edge below a rod, hanging; left unrefined,\n"
               "  right with two bands refined by hand to level 2 (wireframe on, so the bands show). Both keep the same shape.\n\n");
}

static void readme_figure_scene(FILE *f, const figure_scene *fs, const scene_log *lg)
{
    int at[SEQ_FRAMES], k;
    if (!fs->figure) {
        fprintf(f, "### Beyond the paper: %s\n\n", lg->model);
        readme_model(f, lg);
        fprintf(f, "- `%s` - %s, after %d steps.\n", fs->still, fs->shows, lg->steps);
        fprintf(f, "- `%s` - its refinement map: the parameter square coloured by level, springs drawn.\n", fs->map);
    } else {
        if (fs->sequence) fprintf(f, "### Figures %d and 8: %s\n\n", fs->figure, lg->model);
        else fprintf(f, "### Figure %d: %s\n\n", fs->figure, lg->model);
        readme_model(f, lg);
        fprintf(f, "- `%s` - Figure %da: %s, after %d steps.\n", fs->still, fs->figure, fs->shows, lg->steps);
        fprintf(f, "- `%s` - Figure %db: its refinement map: the parameter square coloured by level, springs drawn.\n", fs->map, fs->figure);
    }
    if (fs->sequence) {
        sequence_steps(lg->steps, at);
        fprintf(f, "- `%s` - Figure 8: six frames of this run, at", fs->sequence);
        for (k = 0; k < SEQ_FRAMES; k++) fprintf(f, "%s %g", k == 0 ? "" : k + 1 < SEQ_FRAMES ? "," : " and", 100 * sequence_at[k]);
        fprintf(f, " %% of it (steps");
        for (k = 0; k < SEQ_FRAMES; k++) fprintf(f, "%s %d", k == 0 ? "" : k + 1 < SEQ_FRAMES ? "," : " and", at[k]);
        fprintf(f, "), left to right, top to bottom.\n");
    }
    if (fs->video_bit)
        fprintf(f, "- `%s.mp4` - the animation, one frame per step at 60 frames per second (a PNG sequence in `%s_video/`\n"
                   "  when ffmpeg is missing).\n", fs->name, fs->name);
    fprintf(f, "- `%s_stats.csv` - Table 1's rows for every step (columns: tools/ash_scene_run.h).\n\n", fs->name);
}

/* figures/README.md: what each file shows, the model it was made with and what it took.
   lg[0] is Figure 5, lg[1 + k] figure_scenes[k]. */
static void write_readme(const options *o, const scene_log lg[LOGS], double total, double cpu)
{
    char path[ASHS_MAX_PATH + 64];
    FILE *f;
    int k;
    snprintf(path, sizeof path, "%s/README.md", o->out);
    if (!(f = fopen(path, "w"))) { fprintf(stderr, "figures: cannot write %s\n", path); return; }
    fprintf(f, "# Figures of \"Adaptive Refinement of Mass/Spring Simulations\" (Hutchinson, Preston, Hewitt 1996)\n\n"
               "Made by `make figures` (tools/figures.c) from the scene files in examples/, where every parameter is\n"
               "written down: the paper's Figures 5-8 with the paper's model, and Figures 6-8 again with the recommended\n"
               "cloth. Each heading names the model its images show, and its first line the model's settings, read from\n"
               "the desc the scene file builds.\n"
               "Images are %d x %d.%s\n\n", o->width, o->height,
            o->frames > 0 ? " **Made with --frames: not the paper's step counts.**" : "");
    readme_figure5(f, &lg[0]);
    for (k = 0; k < FIGURE_SCENES; k++) readme_figure_scene(f, &figure_scenes[k], &lg[1 + k]);
    fprintf(f, "## What it took on this machine\n\nWall and CPU seconds of each scene (with rendering and video); the\n"
               "phases are Table 1's rows summed over the run (wall clock, measured inside ash_step).\n\n"
               "| scene | file | steps | points at end | finest level | wall s | CPU s | collision | dynamics | backing up | refinement | total |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < LOGS; k++) readme_row(f, &lg[k]);
    fprintf(f, "\nWhole run: %.1f s wall, %.1f s CPU.\n", total, cpu);
    fclose(f);
    printf("  wrote %s\n", path);
}

static int figure_scene_bits(const figure_scene *fs) { return fs->still_bit | fs->sequence_bit | fs->video_bit; }

int main(int argc, char **argv)
{
    options o;
    scene_log lg[LOGS];
    ashr_renderer *r = NULL;
    double t0 = ashs_monotonic(NULL);
    int ok = 1, k, p = parse_args(argc, argv, &o), any_scene = 0;
    if (p <= 0) { usage(p < 0 ? stdout : stderr); return p < 0 ? 0 : 2; }
    signal(SIGPIPE, SIG_IGN); /* a dying ffmpeg is reported, not fatal */
    memset(lg, 0, sizeof lg);
    if (ashs_make_dirs(o.out) != ASHS_OK) { fprintf(stderr, "figures: cannot create %s\n", o.out); return 1; }
    if (o.only & FIG5) ok = figure5(&o, &lg[0]) && ok;
    else note_scene(&o, "fig5_hanging.ini", &lg[0]);
    for (k = 0; k < FIGURE_SCENES; k++) any_scene |= (o.only & figure_scene_bits(&figure_scenes[k])) != 0;
    if (any_scene) { /* one renderer for every scene: they share fig6_cup.ini's [render] settings */
        ashs_scene *any = load(&o, "fig6_cup.ini");
        ok = any && ashs_renderer_create(any, o.width, o.height, &r) == ASHR_OK && ok;
        ashs_free(any);
    }
    for (k = 0; k < FIGURE_SCENES; k++) {
        if (r && (o.only & figure_scene_bits(&figure_scenes[k]))) ok = run_figure_scene(&o, r, &figure_scenes[k], &lg[1 + k]) && ok;
        else note_scene(&o, figure_scenes[k].file, &lg[1 + k]);
    }
    ashr_destroy(r);
    write_readme(&o, lg, ashs_monotonic(NULL) - t0, cpu_seconds());
    printf("figures: %s in %.1f s wall, %.1f s CPU\n", ok ? "done" : "FAILED", ashs_monotonic(NULL) - t0, cpu_seconds());
    return ok ? 0 : 1;
}
