/* ash_scene_run.h - v0.1 - runs a scene of ash_scene.h and writes what its [run] asks for

   The library part of tools/ash_run.c and tools/figures.c: steps a built scene, draws it with
   render/ash_render.h (sheet and obstacles), writes PNG frames (shaded and refinement map),
   OBJ and PLY meshes, an MP4 through ffmpeg (or a numbered PNG sequence without it) and a
   statistics CSV with the rows of the paper's Table 1 for every step.

   Do this:
       #define _POSIX_C_SOURCE 200809L     (first line of the file: mkdir, clock_gettime, popen)
       #define ASHS_RUN_IMPLEMENTATION
   before you include this file in *one* C file, with the implementations of adaptive_sheet.h,
   render/ash_render.h and tools/ash_scene.h in the same program. Link with
   $(pkg-config --libs osmesa libpng inih) -lccd -lm.

   ONLY WHAT IS USED IS MADE  A renderer (an OSMesa GL context) is created only when the scene
     asks for shaded frames or a video; report.renderers_created counts them, so a test can
     check that a CSV-only run never touches GL. Refinement maps and meshes need no GL.

   FILES (in opts.out_dir, created if missing; NAME is the scene's name, SSSS the step)
       NAME_shaded_SSSS.png   NAME_map_SSSS.png   NAME_SSSS.obj   NAME_SSSS.ply
       NAME_stats.csv         NAME.mp4, or NAME_video/frame_NNNNN.png without ffmpeg
     Frame outputs are written at step 0, every run.frame_every steps and after the last step;
     the video gets a frame every step at 1 / time_step frames per second (at most 60: then
     every k-th step, so it plays in real time), or every step at run.fps if that is set.

   CSV COLUMNS  step, time_s, active_points, finest_level, springs_evaluated, substeps,
     refinements, backups, collision_s, dynamics_s, backup_s, refinement_s, total_s, contacts,
     collision_tests, max_penetration_m, kinetic_energy_J (the phase times are Table 1's rows)

   LICENSE  MIT, see the end of tools/ash_scene.h.
*/
#ifndef ASH_SCENE_RUN_H
#define ASH_SCENE_RUN_H

#include "tools/ash_scene.h"
#include "render/ash_render.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Where a run is, for progress output. */
typedef struct ashs_progress {
    int step, steps;           /* steps done, steps in all */
    double sim_time, elapsed;  /* s simulated, s of wall clock since the run began */
    int active_points, finest_level;
} ashs_progress;

/* How to run. Zero it and set what you need. */
typedef struct ashs_run_opts {
    const char *out_dir;       /* NULL: "." */
    int steps;                 /* >= 0 replaces run.steps; -1 (or leave steps_set 0): the scene's */
    int steps_set;
    int width, height;         /* > 0: instead of [render] width and height */
    void (*progress)(void *user, const ashs_progress *p); /* after every step (may be NULL) */
    void (*message)(void *user, const char *text);       /* what was written and how */
    /* after the outputs of every step, step 0 (the initial state) included; a result other
       than ASHS_OK stops the run with it (may be NULL) */
    ashs_result (*on_step)(void *user, const ashs_world *w, int step);
    void *user;
    ashr_renderer *renderer;   /* borrowed instead of creating one (its size must be the run's
                                  width x height); never destroyed by the run */
} ashs_run_opts;

/* What a run did. */
typedef struct ashs_run_report {
    int steps_done;
    int renderers_created;     /* 0 unless shaded frames or a video were asked for */
    int frames;                /* frame outputs written (a shaded PNG and a map count as one) */
    int video_frames, video_mp4; /* video_mp4 1: NAME.mp4 through ffmpeg; 0: a PNG sequence */
    double elapsed;            /* wall clock, s */
    ash_stats stats;           /* after the last step (sum: Table 1 over the run) */
    int64_t collision_tests, contacts; /* summed over the run */
    char video_path[ASHS_MAX_PATH + 128];
    char error[600];
} ashs_run_report;

/* Builds the scene, steps it, writes its outputs. Errors: NULL, IO (a file or directory
   could not be written), NOMEM, BUILD (the library refused a step or the scene; report.error
   says which). */
ASHSDEF ashs_result ashs_run(const ashs_scene *scene, const ashs_run_opts *opts, ashs_run_report *report);

/* A monotonic clock in seconds for ashs_build_opts.clock (clock_gettime). */
ASHSDEF double ashs_monotonic(void *user);

/* The camera of the scene's [camera], or, without one, a view from the front and above that
   frames the sheet and the obstacles of the world as built. */
ASHSDEF void ashs_camera_for(const ashs_world *w, float eye[3], float target[3], float up[3], float *fov,
                             float *near_z, float *far_z);

/* A renderer of the scene's [render] settings; width/height > 0 replace its size. */
ASHSDEF ashr_result ashs_renderer_create(const ashs_scene *scene, int width, int height, ashr_renderer **out);

/* Draws one frame of the world (camera from ashs_camera_for unless eye is given): the sheet
   in the scene's colours and every enabled obstacle. Then ashr_pixels has it. */
ASHSDEF ashr_result ashs_draw(ashr_renderer *r, const ashs_world *w, const float *eye, const float *target,
                              const float *up, float fov);

/* The refinement map of the world (the paper's Figures 6b and 7b): width x height RGBA8
   with a legend for levels 0..max_level. Errors: NULL, NOMEM, RANGE (too small). */
ASHSDEF ashs_result ashs_map_image(const ashs_world *w, int width, int height, uint8_t *rgba);

/* Writes the sheet's mesh as OBJ (ply 0) or as PLY with levels (ply 1). */
ASHSDEF ashs_result ashs_write_mesh(const ashs_world *w, const char *path, int ply);

/* Creates a directory and its parents (like mkdir -p). Errors: IO. */
ASHSDEF ashs_result ashs_make_dirs(const char *path);

#ifdef __cplusplus
}
#endif
#endif /* ASH_SCENE_RUN_H */

/* ======================================================================================== */
#ifdef ASHS_RUN_IMPLEMENTATION
#ifndef ASHS_RUN__IMPLEMENTED
#define ASHS_RUN__IMPLEMENTED

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

ASHSDEF double ashs_monotonic(void *user)
{
    struct timespec ts;
    (void)user;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

ASHSDEF ashs_result ashs_make_dirs(const char *path)
{
    char buf[ASHS_MAX_PATH];
    size_t k, n = strlen(path);
    if (n == 0 || n >= sizeof buf) return ASHS_ERR_IO;
    memcpy(buf, path, n + 1);
    for (k = 1; k <= n; k++) {
        if (buf[k] != '/' && buf[k] != '\0') continue;
        buf[k] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) return ASHS_ERR_IO;
        buf[k] = path[k];
    }
    return ASHS_OK;
}

/* >>camera ----------------------------------------------------------------------------- */

static void ashs__grow_box(double box[6], const double p[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        if (p[k] < box[k]) box[k] = p[k];
        if (p[k] > box[3 + k]) box[3 + k] = p[k];
    }
}

/* Bounds of the flat sheet and of the obstacles' drawn triangles (planes are unbounded). */
static void ashs__scene_bounds(const ashs_world *w, double box[6])
{
    const ashs_scene *sc = w->scene;
    int k, c, b;
    for (k = 0; k < 3; k++) { box[k] = 1e300; box[3 + k] = -1e300; }
    for (c = 0; c < 4; c++) {
        double p[3];
        ashs_rest_position(sc, (c & 1) ? sc->desc.nx - 1 : 0, (c & 2) ? sc->desc.ny - 1 : 0, p);
        ashs__grow_box(box, p);
    }
    for (k = 0; k < sc->object_count; k++) {
        int n;
        float *t;
        if ((b = w->body_of_object[k]) < 0 || sc->objects[k].type == ASHS_PLANE) continue;
        n = ash_body_triangles(w->sheet, b, 12, NULL, 0);
        t = (float *)malloc(sizeof(float) * 9 * (size_t)(n + 1));
        if (!t) continue;
        ash_body_triangles(w->sheet, b, 12, t, n);
        for (c = 0; c < 3 * n; c++) {
            double p[3];
            p[0] = t[3 * c]; p[1] = t[3 * c + 1]; p[2] = t[3 * c + 2];
            ashs__grow_box(box, p);
        }
        free(t);
    }
}

ASHSDEF void ashs_camera_for(const ashs_world *w, float eye[3], float target[3], float up[3], float *fov, float *near_z,
                             float *far_z)
{
    const ashs_camera *cam = &w->scene->camera;
    double box[6], c[3], r = 0, dir[3] = {0.55, -0.95, 0.62}, len = sqrt(0.55 * 0.55 + 0.95 * 0.95 + 0.62 * 0.62), dist;
    int k;
    if (cam->given) {
        for (k = 0; k < 3; k++) { eye[k] = (float)cam->eye[k]; target[k] = (float)cam->target[k]; up[k] = (float)cam->up[k]; }
        *fov = (float)cam->fov; *near_z = (float)cam->near_z; *far_z = (float)cam->far_z;
        return;
    }
    ashs__scene_bounds(w, box);
    for (k = 0; k < 3; k++) { c[k] = 0.5 * (box[k] + box[3 + k]); r += 0.25 * (box[3 + k] - box[k]) * (box[3 + k] - box[k]); }
    r = sqrt(r);
    if (!(r > 0)) r = 1;
    *fov = 35;
    dist = 1.15 * r / sin(0.5 * 35 * ASHS__PI / 180);
    for (k = 0; k < 3; k++) { target[k] = (float)c[k]; eye[k] = (float)(c[k] + dist * dir[k] / len); up[k] = k == 2 ? 1.0f : 0.0f; }
    *near_z = (float)(0.02 * dist);
    *far_z = (float)(dist + 20 * r);
}

/* >>draw ------------------------------------------------------------------------------- */

ASHSDEF ashr_result ashs_renderer_create(const ashs_scene *sc, int width, int height, ashr_renderer **out)
{
    ashr_desc d = ashr_desc_default();
    int k;
    d.width = width > 0 ? width : sc->render.width;
    d.height = height > 0 ? height : sc->render.height;
    d.samples = sc->render.samples;
    for (k = 0; k < 3; k++) d.background[k] = sc->render.background[k];
    d.background[3] = 1;
    return ashr_create(&d, out);
}

/* A plane is drawn as a square of draw_size around its position. */
static ashr_result ashs__draw_plane(ashr_renderer *r, const ashs_object *o)
{
    double e1[3], e2[3], h = 0.5 * o->draw_size;
    float corners[12];
    int c, k;
    static const int su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
    ashs__plane_basis(o->normal, e1, e2);
    for (c = 0; c < 4; c++)
        for (k = 0; k < 3; k++) corners[3 * c + k] = (float)(o->position[k] + h * (su[c] * e1[k] + sv[c] * e2[k]));
    return ashr_draw_plane(r, corners, o->colour);
}

/* Every other obstacle through the library's own world triangles, flat shaded. */
static ashr_result ashs__draw_body(ashr_renderer *r, const ashs_world *w, const ashs_object *o, int body)
{
    int n = ash_body_triangles(w->sheet, body, o->segments, NULL, 0), k;
    float *t;
    uint32_t *idx;
    ashr_result res;
    if (n <= 0) return ASHR_OK;
    t = (float *)malloc(sizeof(float) * 9 * (size_t)n);
    idx = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)n);
    if (!t || !idx) { free(t); free(idx); return ASHR_ERR_NOMEM; }
    ash_body_triangles(w->sheet, body, o->segments, t, n);
    for (k = 0; k < 3 * n; k++) idx[k] = (uint32_t)k;
    res = ashr_draw_triangles(r, t, 3 * n, idx, n, o->colour);
    free(t);
    free(idx);
    return res;
}

static ashr_result ashs__draw_sheet(ashr_renderer *r, const ashs_world *w)
{
    const ashs_render_cfg *rc = &w->scene->render;
    ashr_material m = ashr_material_default();
    ash_mesh mesh;
    ashr_result res;
    memcpy(m.front_rgb, rc->sheet_front, sizeof m.front_rgb);
    memcpy(m.back_rgb, rc->sheet_back, sizeof m.back_rgb);
    m.wireframe = rc->wireframe;
    if (ash_get_mesh(w->sheet, &mesh) != ASH_OK) return ASHR_ERR_NOMEM;
    res = ashr_draw_sheet(r, &mesh, &m);
    ash_mesh_free(w->sheet, &mesh);
    return res;
}

ASHSDEF ashr_result ashs_draw(ashr_renderer *r, const ashs_world *w, const float *eye, const float *target, const float *up,
                              float fov)
{
    float e[3], t[3], u[3], f, n, fa;
    ashr_result res;
    int k;
    ashs_camera_for(w, e, t, u, &f, &n, &fa);
    if (eye) { memcpy(e, eye, sizeof e); memcpy(t, target, sizeof t); memcpy(u, up, sizeof u); f = fov; }
    res = ashr_set_camera(r, e, t, u, f, n, fa);
    if (res == ASHR_OK) {
        const double *l = w->scene->render.light;
        float dir[3], key[3] = {0.85f, 0.85f, 0.85f};
        for (k = 0; k < 3; k++) dir[k] = (float)l[k];
        res = ashr_set_light(r, ASHR_LIGHT_KEY, dir, key);
    }
    if (res == ASHR_OK) res = ashr_begin_frame(r);
    if (res == ASHR_OK) res = ashs__draw_sheet(r, w);
    for (k = 0; k < w->scene->object_count && res == ASHR_OK; k++) {
        const ashs_object *o = &w->scene->objects[k];
        if (w->body_of_object[k] < 0) continue;
        res = o->type == ASHS_PLANE ? ashs__draw_plane(r, o) : ashs__draw_body(r, w, o, w->body_of_object[k]);
    }
    if (res == ASHR_OK) res = ashr_end_frame(r);
    return res;
}

ASHSDEF ashs_result ashs_map_image(const ashs_world *w, int width, int height, uint8_t *rgba)
{
    int cw, ch;
    uint8_t *cells;
    ash_spring *springs;
    size_t ns;
    ashr_result res;
    if (!w || !w->sheet || !rgba) return ASHS_ERR_NULL;
    ash_get_cell_levels(w->sheet, NULL, 0, &cw, &ch);
    ns = ash_get_springs(w->sheet, NULL, 0);
    cells = (uint8_t *)malloc((size_t)cw * (size_t)ch);
    springs = (ash_spring *)malloc(sizeof(ash_spring) * (ns + 1));
    if (!cells || !springs) { free(cells); free(springs); return ASHS_ERR_NOMEM; }
    ash_get_cell_levels(w->sheet, cells, (size_t)cw * (size_t)ch, &cw, &ch);
    ns = ash_get_springs(w->sheet, springs, ns);
    res = ashr_refinement_map(cells, cw, ch, springs, ns, w->scene->desc.max_level, width, height, rgba, 1);
    free(cells);
    free(springs);
    return res == ASHR_OK ? ASHS_OK : (res == ASHR_ERR_NOMEM ? ASHS_ERR_NOMEM : ASHS_ERR_RANGE);
}

ASHSDEF ashs_result ashs_write_mesh(const ashs_world *w, const char *path, int ply)
{
    ash_mesh mesh;
    ashr_result res;
    if (ash_get_mesh(w->sheet, &mesh) != ASH_OK) return ASHS_ERR_NOMEM;
    res = ply ? ashr_write_ply(path, &mesh) : ashr_write_obj(path, &mesh);
    ash_mesh_free(w->sheet, &mesh);
    return res == ASHR_OK ? ASHS_OK : ASHS_ERR_IO;
}

/* >>run -------------------------------------------------------------------------------- */

typedef struct ashs__run {
    const ashs_scene *sc;
    const ashs_run_opts *o;
    ashs_run_report *rep;
    ashs_world w;
    ashr_renderer *r;
    ashr_video *video;
    FILE *csv;
    uint8_t *map;
    int width, height, steps, video_every, seq;
    float eye[3], target[3], up[3], fov;
    char dir[ASHS_MAX_PATH];
    double t0, last_report;
} ashs__run;

static void ashs__say(ashs__run *R, const char *fmt, const char *a, const char *b)
{
    char msg[2 * ASHS_MAX_PATH + 200];
    if (!R->o->message) return;
    snprintf(msg, sizeof msg, fmt, a, b);
    R->o->message(R->o->user, msg);
}

static ashs_result ashs__run_fail(ashs__run *R, ashs_result code, const char *what, const char *detail)
{
    if (!R->rep->error[0]) snprintf(R->rep->error, sizeof R->rep->error, "%.200s%s%.380s", what, detail ? ": " : "", detail ? detail : "");
    return code;
}

static void ashs__path(const ashs__run *R, char *out, size_t cap, const char *kind, int step, const char *ext)
{
    if (step >= 0) snprintf(out, cap, "%s/%s%s%s_%04d.%s", R->dir, R->sc->name, *kind ? "_" : "", kind, step, ext);
    else snprintf(out, cap, "%s/%s_%s.%s", R->dir, R->sc->name, kind, ext);
}

static ashs_result ashs__open_csv(ashs__run *R)
{
    char path[ASHS_MAX_PATH + 128];
    ashs__path(R, path, sizeof path, "stats", -1, "csv");
    R->csv = fopen(path, "w");
    if (!R->csv) return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    fprintf(R->csv, "step,time_s,active_points,finest_level,springs_evaluated,substeps,refinements,backups,collision_s,dynamics_s,"
                    "backup_s,refinement_s,total_s,contacts,collision_tests,max_penetration_m,kinetic_energy_J,"
                    "coarsenings,coarsening_s,solver_analyses,solver_factorizations\n");
    ashs__say(R, "statistics: %s%s", path, "");
    return ASHS_OK;
}

static void ashs__csv_row(ashs__run *R, int step)
{
    ash_stats s = ash_get_stats(R->w.sheet);
    double ke, ge, ee;
    ash_energy(R->w.sheet, &ke, &ge, &ee);
    fprintf(R->csv, "%d,%.6f,%d,%d,%lld,%lld,%lld,%lld,%.6f,%.6f,%.6f,%.6f,%.6f,%lld,%lld,%.6g,%.6g,%lld,%.6f,%lld,%lld\n", step,
            ash_time(R->w.sheet), s.active_points, s.finest_level, (long long)s.spring_evals, (long long)s.substeps,
            (long long)s.refinements, (long long)s.backups, s.step.collision, s.step.dynamics, s.step.backup, s.step.refinement,
            s.step.total, (long long)s.contacts, (long long)s.collision_tests, ash_max_penetration(R->w.sheet), ke,
            (long long)s.coarsenings, s.step.coarsening, (long long)s.solver_analyses, (long long)s.solver_factorizations);
}

/* The video: ffmpeg if it is there, else a PNG sequence in NAME_video/. */
static ashs_result ashs__open_video(ashs__run *R)
{
    double T = R->sc->desc.time_step;
    int fps = R->sc->run.fps;
    ashr_result res;
    R->video_every = 1;
    if (fps <= 0) {
        R->video_every = (int)floor(1.0 / (60.0 * T) + 0.5);
        if (R->video_every < 1) R->video_every = 1;
        fps = (int)floor(1.0 / (T * R->video_every) + 0.5);
        if (fps < 1) fps = 1;
        if (fps > 60) fps = 60;
    }
    snprintf(R->rep->video_path, sizeof R->rep->video_path, "%s/%s.mp4", R->dir, R->sc->name);
    res = ashr_video_open(R->rep->video_path, R->width, R->height, fps, NULL, &R->video);
    if (res == ASHR_OK) { R->rep->video_mp4 = 1; ashs__say(R, "video: %s (MP4 through ffmpeg)%s", R->rep->video_path, ""); return ASHS_OK; }
    if (res != ASHR_ERR_UNAVAILABLE) return ashs__run_fail(R, ASHS_ERR_IO, "cannot start the video", R->rep->video_path);
    snprintf(R->rep->video_path, sizeof R->rep->video_path, "%s/%s_video", R->dir, R->sc->name);
    if (ashs_make_dirs(R->rep->video_path) != ASHS_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot create", R->rep->video_path);
    ashs__say(R, "video: ffmpeg is not available, writing a PNG sequence in %s%s", R->rep->video_path, "");
    return ASHS_OK;
}

static ashs_result ashs__video_frame(ashs__run *R)
{
    const uint8_t *px = ashr_pixels(R->r);
    if (R->video) {
        if (ashr_video_write(R->video, px) != ASHR_OK) return ashs__run_fail(R, ASHS_ERR_IO, "ffmpeg stopped taking frames", NULL);
    } else {
        char path[ASHS_MAX_PATH + 256];
        snprintf(path, sizeof path, "%s/frame_%05d.png", R->rep->video_path, R->seq);
        if (ashr_png_write(path, px, R->width, R->height, 4 * R->width) != ASHR_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    }
    R->seq++;
    R->rep->video_frames++;
    return ASHS_OK;
}

/* Draws the frame once when a shaded PNG or a video frame needs it. */
static ashs_result ashs__render(ashs__run *R)
{
    ashr_result res = ashs_draw(R->r, &R->w, R->eye, R->target, R->up, R->fov);
    if (res != ASHR_OK) return ashs__run_fail(R, ASHS_ERR_BUILD, "drawing failed", ashr_last_error(R->r));
    return ASHS_OK;
}

static ashs_result ashs__frame_files(ashs__run *R, int step)
{
    int out = R->sc->run.outputs;
    char path[ASHS_MAX_PATH + 128];
    if (out & ASHS_OUT_SHADED) {
        ashs__path(R, path, sizeof path, "shaded", step, "png");
        if (ashr_write_png(R->r, path) != ASHR_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    }
    if (out & ASHS_OUT_MAP) {
        ashs__path(R, path, sizeof path, "map", step, "png");
        if (ashs_map_image(&R->w, R->width, R->height, R->map) != ASHS_OK)
            return ashs__run_fail(R, ASHS_ERR_RANGE, "no refinement map (is the image too small for it?)", path);
        if (ashr_png_write(path, R->map, R->width, R->height, 4 * R->width) != ASHR_OK)
            return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    }
    if (out & ASHS_OUT_OBJ) {
        ashs__path(R, path, sizeof path, "", step, "obj");
        if (ashs_write_mesh(&R->w, path, 0) != ASHS_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    }
    if (out & ASHS_OUT_PLY) {
        ashs__path(R, path, sizeof path, "", step, "ply");
        if (ashs_write_mesh(&R->w, path, 1) != ASHS_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot write", path);
    }
    if (out & (ASHS_OUT_SHADED | ASHS_OUT_MAP | ASHS_OUT_OBJ | ASHS_OUT_PLY)) R->rep->frames++;
    return ASHS_OK;
}

/* The outputs due after step (0: the initial state). */
static ashs_result ashs__due_outputs(ashs__run *R, int step)
{
    int out = R->sc->run.outputs, frame = step % R->sc->run.frame_every == 0 || step == R->steps;
    int video = (out & ASHS_OUT_VIDEO) && step % R->video_every == 0;
    ashs_result r = ASHS_OK;
    if (step > 0 && R->csv) ashs__csv_row(R, step);
    if (R->r && (video || (frame && (out & ASHS_OUT_SHADED)))) r = ashs__render(R);
    if (r == ASHS_OK && video) r = ashs__video_frame(R);
    if (r == ASHS_OK && frame) r = ashs__frame_files(R, step);
    if (r == ASHS_OK && R->o->on_step) r = R->o->on_step(R->o->user, &R->w, step);
    if (r != ASHS_OK) {
        char what[64];
        snprintf(what, sizeof what, "stopped at step %d (%s)", step, ashs_result_string(r));
        ashs__run_fail(R, r, what, NULL);
    }
    return r;
}

/* Everything the run needs before the first step; GL only if asked for. */
static ashs_result ashs__run_open(ashs__run *R)
{
    const ashs_scene *sc = R->sc;
    ashs_build_opts bo;
    float n, f;
    ashs_result r;
    memset(&bo, 0, sizeof bo);
    bo.clock = ashs_monotonic;
    r = ashs_build(sc, &bo, &R->w);
    if (r != ASHS_OK) return ashs__run_fail(R, r, "ashs_build", R->w.error);
    if (sc->run.outputs && ashs_make_dirs(R->dir) != ASHS_OK) return ashs__run_fail(R, ASHS_ERR_IO, "cannot create the directory", R->dir);
    ashs_camera_for(&R->w, R->eye, R->target, R->up, &R->fov, &n, &f);
    if ((sc->run.outputs & ASHS_OUT_NEEDS_GL) && R->o->renderer) R->r = R->o->renderer;
    else if (sc->run.outputs & ASHS_OUT_NEEDS_GL) {
        if (ashs_renderer_create(sc, R->width, R->height, &R->r) != ASHR_OK)
            return ashs__run_fail(R, ASHS_ERR_BUILD, "no renderer (OSMesa)", NULL);
        R->rep->renderers_created++;
    }
    if (sc->run.outputs & ASHS_OUT_MAP) {
        R->map = (uint8_t *)malloc((size_t)R->width * (size_t)R->height * 4);
        if (!R->map) return ashs__run_fail(R, ASHS_ERR_NOMEM, "out of memory", NULL);
    }
    if ((sc->run.outputs & ASHS_OUT_CSV) && (r = ashs__open_csv(R)) != ASHS_OK) return r;
    if (sc->run.outputs & ASHS_OUT_VIDEO) return ashs__open_video(R);
    return ASHS_OK;
}

static ashs_result ashs__run_close(ashs__run *R, ashs_result r)
{
    if (R->video && ashr_video_close(R->video) != ASHR_OK && r == ASHS_OK) r = ashs__run_fail(R, ASHS_ERR_IO, "ffmpeg failed", R->rep->video_path);
    if (R->csv && fclose(R->csv) != 0 && r == ASHS_OK) r = ashs__run_fail(R, ASHS_ERR_IO, "cannot finish the CSV", NULL);
    if (R->w.sheet) R->rep->stats = ash_get_stats(R->w.sheet);
    if (R->r != R->o->renderer) ashr_destroy(R->r);
    free(R->map);
    ashs_world_free(&R->w);
    R->rep->elapsed = ashs_monotonic(NULL) - R->t0;
    return r;
}

static ashs_result ashs__step(ashs__run *R, int k)
{
    ash_stats s;
    if (ash_step(R->w.sheet) != ASH_OK) {
        char what[64];
        snprintf(what, sizeof what, "step %d", k);
        return ashs__run_fail(R, ASHS_ERR_BUILD, what, ash_last_error(R->w.sheet));
    }
    s = ash_get_stats(R->w.sheet);
    R->rep->steps_done = k;
    R->rep->collision_tests += s.collision_tests;
    R->rep->contacts += s.contacts;
    if (R->o->progress) {
        ashs_progress p;
        p.step = k; p.steps = R->steps; p.sim_time = ash_time(R->w.sheet);
        p.elapsed = ashs_monotonic(NULL) - R->t0;
        p.active_points = s.active_points; p.finest_level = s.finest_level;
        R->o->progress(R->o->user, &p);
    }
    return ASHS_OK;
}

ASHSDEF ashs_result ashs_run(const ashs_scene *sc, const ashs_run_opts *o, ashs_run_report *rep)
{
    ashs__run R;
    ashs_run_opts none;
    ashs_result r;
    int k;
    if (!sc || !rep) return ASHS_ERR_NULL;
    memset(rep, 0, sizeof *rep);
    memset(&none, 0, sizeof none);
    memset(&R, 0, sizeof R);
    R.sc = sc; R.o = o ? o : &none; R.rep = rep;
    R.t0 = ashs_monotonic(NULL);
    R.width = R.o->width > 0 ? R.o->width : sc->render.width;
    R.height = R.o->height > 0 ? R.o->height : sc->render.height;
    R.steps = R.o->steps_set && R.o->steps >= 0 ? R.o->steps : sc->run.steps;
    R.video_every = 1;
    snprintf(R.dir, sizeof R.dir, "%s", R.o->out_dir ? R.o->out_dir : ".");
    r = ashs__run_open(&R);
    if (r == ASHS_OK) r = ashs__due_outputs(&R, 0);
    for (k = 1; k <= R.steps && r == ASHS_OK; k++) {
        r = ashs__step(&R, k);
        if (r == ASHS_OK) r = ashs__due_outputs(&R, k);
    }
    return ashs__run_close(&R, r);
}

#endif /* ASHS_RUN__IMPLEMENTED */
#endif /* ASHS_RUN_IMPLEMENTATION */
