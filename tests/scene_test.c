/* Tests of the scene files (tools/ash_scene.h) and the runner library (tools/ash_scene_run.h):
   the example scenes parse and run, malformed files are refused with the right message at the
   right line, overrides change the run, and only what a scene uses is built.
   Registered with tests/test.h and run by tests/runner.c (ends with "N passed, N failed";
   scene_test [filter]). Run from the repository root: the examples are read from examples/ and
   each test that writes files gets its own emptied directory build/scene_test_tmp/TEST.
   Build: make build/scene_test (tools/tools.mk). */
#define _POSIX_C_SOURCE 200809L /* opendir, readdir: emptying a test's directory */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASH_RENDER_IMPLEMENTATION
#include "render/ash_render.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#define ASHS_RUN_IMPLEMENTATION
#include "tools/ash_scene_run.h"
#include "test.h"
#include "tests/crossings.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TMP_ROOT "build/scene_test_tmp"

/* The running test's own directory, TMP_ROOT/NAME, created and emptied of files on every call
   (so that a file a test checks for cannot be left over from an earlier run); NULL if it
   cannot be made. Valid until the next call. */
static const char *test_dir(void)
{
    static char dir[ASHS_MAX_PATH];
    char file[ASHS_MAX_PATH + 256];
    DIR *d;
    struct dirent *e;
    snprintf(dir, sizeof dir, "%s/%s", TMP_ROOT, test_current_name());
    if (ashs_make_dirs(dir) != ASHS_OK || !(d = opendir(dir))) return NULL;
    while ((e = readdir(d)) != NULL) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        snprintf(file, sizeof file, "%s/%s", dir, e->d_name);
        remove(file);
    }
    closedir(d);
    return dir;
}

static void example_path(const char *name, char *out, size_t cap)
{
    snprintf(out, cap, "examples/%s", name);
}

/* An example scene; NULL (and the running test failed with the loader's message) if it does
   not load. */
static ashs_scene *load_example(const char *name)
{
    char path[ASHS_MAX_PATH];
    ashs_scene *sc = NULL;
    ashs_error err;
    example_path(name, path, sizeof path);
    if (ashs_load(path, &sc, &err) != ASHS_OK) {
        test_failed(__FILE__, __LINE__, err.text);
        return NULL;
    }
    return sc;
}

/* Steps a built world n times; 0 on a failed step. */
static int step_n(ashs_world *w, int n)
{
    int k;
    for (k = 0; k < n; k++)
        if (ash_step(w->sheet) != ASH_OK) { test_note("step %d: %s", k + 1, ash_last_error(w->sheet)); return 0; }
    return 1;
}

/* ---- the example scenes ---- */

static void examples_parse_and_run(void)
{
    static const char *const files[] = {"fig5_hanging.ini", "fig6_cup.ini", "fig7_poles.ini", "peer_hang.ini", "peer_poles.ini"};
    int k;
    for (k = 0; k < 5; k++) {
        ashs_scene *sc = load_example(files[k]);
        ashs_world w;
        ENSURE_MSG(sc != NULL, "%s does not load", files[k]);
        ENSURE_MSG(ashs_build(sc, NULL, &w) == ASHS_OK, "%s: %s", files[k], w.error);
        ENSURE_MSG(step_n(&w, 3), "%s does not step", files[k]);
        ENSURE(ash_get_stats(w.sheet).active_points >= sc->desc.nx * sc->desc.ny);
        ashs_world_free(&w);
        ashs_free(sc);
    }
}

static void peer_scenes_have_the_peers_parameters(void)
{
    ashs_scene *h = load_example("peer_hang.ini"), *p = load_example("peer_poles.ini");
    const ashs_object *o;
    ENSURE(h && p);
    ENSURE(h->desc.nx == 10 && h->desc.ny == 10 && h->desc.size_x == 1 && h->desc.size_y == 1);
    ENSURE(h->desc.mass == 1 && h->desc.stiffness == 1000 && h->desc.damping == 0.1 && h->desc.gravity[2] == -9.81);
    ENSURE(h->desc.origin[0] == 0 && h->desc.origin[1] == -0.5 && h->desc.origin[2] == 0);
    ENSURE(fabs(h->run.steps * h->desc.time_step - 2.0) < 1e-12 && fabs(p->run.steps * p->desc.time_step - 2.0) < 1e-12);
    ENSURE(h->clamp_count == 1 && h->clamps[0].i[0] == 0 && h->clamps[0].i[1] == 0 && h->clamps[0].j[0] == 0 && h->clamps[0].j[1] == ASHS_LAST);
    ENSURE(h->object_count == 0 && p->clamp_count == 0);
    ENSURE(p->desc.origin[2] == 1.5 && p->desc.thickness == 0.01 && p->desc.mass == 1 && p->desc.stiffness == 1000);
    ENSURE(p->object_count == 1 && p->objects[0].type == ASHS_POLES);
    o = &p->objects[0];
    ENSURE(o->list_count == 8 && o->radius == 0.02 && o->z0 == 0 && o->z1 == 1);
    ENSURE(o->list[0] == 0.25 && o->list[1] == -0.25 && o->list[2] == 0.75 && o->list[3] == -0.25);
    ENSURE(o->list[4] == 0.25 && o->list[5] == 0.25 && o->list[6] == 0.75 && o->list[7] == 0.25);
    ashs_free(h);
    ashs_free(p);
}

static void paper_scenes_have_the_papers_settings(void)
{
    ashs_scene *c = load_example("fig6_cup.ini"), *p = load_example("fig7_poles.ini");
    ENSURE(c && p);
    ENSURE(c->desc.nx == 10 && c->desc.ny == 10 && p->desc.nx == 10 && p->desc.ny == 10);
    ENSURE(c->desc.max_level == 3 && p->desc.max_level == 3); /* (10 - 1) 2^3 + 1 = 73 */
    ENSURE(c->desc.split_angle == 25 && c->desc.split_angle_step == 15);
    ENSURE(p->desc.split_angle == 25 && p->desc.split_angle_step == 15);
    ENSURE(c->run.steps == 100 && p->run.steps == 170);
    ENSURE(c->desc.rule == ASH_RULE_PAPER && p->desc.rule == ASH_RULE_PAPER);
    ashs_free(c);
    ashs_free(p);
}

/* ---- malformed files ---- */

#define VALID_HEAD "[sheet]\nnx = 10\n[run]\nsteps = 3\n"

typedef struct bad_case {
    const char *what, *text;
    size_t size;               /* 0: strlen(text) */
    ashs_result code;
    int line, column;          /* column -1: not checked */
    const char *needle, *needle2;
} bad_case;

static void check_bad(const bad_case *b)
{
    ashs_scene *sc = NULL;
    ashs_error err;
    ashs_result r = ashs_load_memory(b->text, b->size ? b->size : strlen(b->text), "bad.ini", NULL, &sc, &err);
    if (r == ASHS_OK) ashs_free(sc);
    ENSURE_MSG(r == b->code, "%s: code %s, expected %s (%s)", b->what, ashs_result_string(r), ashs_result_string(b->code), err.text);
    ENSURE_MSG(sc == NULL, "%s: a scene was returned", b->what);
    ENSURE_MSG(err.line == b->line, "%s: line %d, expected %d (%s)", b->what, err.line, b->line, err.text);
    ENSURE_MSG(b->column < 0 || err.column == b->column, "%s: column %d, expected %d (%s)", b->what, err.column, b->column, err.text);
    ENSURE_MSG(strstr(err.text, b->needle) != NULL, "%s: '%s' not in '%s'", b->what, b->needle, err.text);
    ENSURE_MSG(!b->needle2 || strstr(err.text, b->needle2) != NULL, "%s: '%s' not in '%s'", b->what, b->needle2, err.text);
    ENSURE_MSG(strncmp(err.text, "bad.ini", 7) == 0, "%s: the message does not start with the file name: %s", b->what, err.text);
}

static const bad_case syntax_cases[] = {
    {"truncated section header", VALID_HEAD "[sph", 0, ASHS_ERR_SYNTAX, 5, 5, "expected ']'", "truncated"},
    {"truncated key", VALID_HEAD "[sphere]\nradi", 0, ASHS_ERR_SYNTAX, 6, 1, "expected 'key = value'", "truncated"},
    {"truncated value", VALID_HEAD "[sphere]\nradius = 0.1\nposition = 0 0", 0, ASHS_ERR_TYPE, 7, 12, "expected 3 numbers", "truncated"},
    {"key outside a section", "nx = 10\n[sheet]\n[run]\nsteps = 1\n", 0, ASHS_ERR_SYNTAX, 1, 1, "outside any section", NULL},
    {"junk after a section", VALID_HEAD "[box] x\n", 0, ASHS_ERR_SYNTAX, 5, 7, "end of the line after ']'", NULL},
    {"empty section name", VALID_HEAD "[]\n", 0, ASHS_ERR_SYNTAX, 5, 2, "section name", NULL},
    {"indented key continues another", "[sheet]\nnx = 10\n  ny = 10\n[run]\nsteps = 1\n", 0, ASHS_ERR_SYNTAX, 3, 3, "continues 'nx'", NULL},
    {"NUL byte", "[sheet]\nnx = 1\0000\n[run]\nsteps = 1\n", 27, ASHS_ERR_LIMIT, 2, 7, "NUL byte", NULL},
    {"duplicate key", "[sheet]\nnx = 10\nmass = 1\nnx = 12\n[run]\nsteps = 1\n", 0, ASHS_ERR_DUPLICATE, 4, 1, "given twice", "first at line 2"},
    {"duplicate section", VALID_HEAD "[sheet]\nny = 3\n", 0, ASHS_ERR_DUPLICATE, 5, 2, "[sheet] appears again", "first at line 1"},
    {"missing [run]", "[sheet]\nnx = 10\n", 0, ASHS_ERR_MISSING, 0, 0, "no [run] section", NULL},
    {"missing [sheet]", "[run]\nsteps = 10\n", 0, ASHS_ERR_MISSING, 0, 0, "no [sheet] section", NULL},
    {"missing required key", "[sheet]\n[run]\nframe_every = 2\n", 0, ASHS_ERR_MISSING, 2, 2, "needs the key 'steps'", NULL},
    {"box without size", VALID_HEAD "[box]\nposition = 0 0 1\n", 0, ASHS_ERR_MISSING, 5, 2, "needs the key 'half_extents'", NULL},
    {"empty file", "", 0, ASHS_ERR_MISSING, 0, 0, "no [sheet] section", NULL},
};

static const bad_case value_cases[] = {
    {"integer as words", "[sheet]\nnx = ten\n[run]\nsteps = 1\n", 0, ASHS_ERR_TYPE, 2, 6, "expected an integer", NULL},
    {"integer with a fraction", "[sheet]\nnx = 10.5\n[run]\nsteps = 1\n", 0, ASHS_ERR_TYPE, 2, 6, "expected an integer", NULL},
    {"two numbers for one", "[sheet]\nmass = 1 2\n[run]\nsteps = 1\n", 0, ASHS_ERR_TYPE, 2, 10, "expected 1 number", NULL},
    {"boolean", VALID_HEAD "[adaptivity]\nadaptive = maybe\n", 0, ASHS_ERR_TYPE, 6, 12, "true or false", NULL},
    {"enum near miss", VALID_HEAD "[solver]\nintegrator = explict\n", 0, ASHS_ERR_TYPE, 6, 14, "did you mean 'explicit'", NULL},
    {"vector too short", "[sheet]\norigin = 0 0\n[run]\nsteps = 1\n", 0, ASHS_ERR_TYPE, 2, 10, "expected 3 numbers", NULL},
    {"unknown key", "[sheet]\nstifness = 3\n[run]\nsteps = 1\n", 0, ASHS_ERR_UNKNOWN, 2, 1, "did you mean 'stiffness'", NULL},
    {"unknown section", VALID_HEAD "[sphear]\nradius = 1\n", 0, ASHS_ERR_UNKNOWN, 5, 2, "did you mean [sphere]", NULL},
    {"unknown output", "[sheet]\n[run]\nsteps = 1\noutputs = csv shadd\n", 0, ASHS_ERR_TYPE, 4, 15, "did you mean 'shaded'", NULL},
    {"negative mass", "[sheet]\nmass = -1\n[run]\nsteps = 1\n", 0, ASHS_ERR_RANGE, 2, 8, "must be > 0 kg", NULL},
    {"nx too small", "[sheet]\nnx = 1\n[run]\nsteps = 1\n", 0, ASHS_ERR_RANGE, 2, 6, "in 2..4096", NULL},
    {"max_level too deep", VALID_HEAD "[adaptivity]\nmax_level = 11\n", 0, ASHS_ERR_RANGE, 6, 13, "in 0..10", NULL},
    {"negative steps", "[sheet]\n[run]\nsteps = -5\n", 0, ASHS_ERR_RANGE, 3, 9, "in 0..", NULL},
    {"nan literal", "[sheet]\nmass = nan\n[run]\nsteps = 1\n", 0, ASHS_ERR_NOT_FINITE, 2, 8, "NaN and infinity are refused", NULL},
    {"inf in a vector", "[sheet]\ngravity = 0 0 -inf\n[run]\nsteps = 1\n", 0, ASHS_ERR_NOT_FINITE, 2, 15, "'-inf'", NULL},
    {"infinity spelled out", "[sheet]\ndamping = Infinity\n[run]\nsteps = 1\n", 0, ASHS_ERR_NOT_FINITE, 2, 11, "refused", NULL},
    {"overflow", "[sheet]\nstiffness = 1e999\n[run]\nsteps = 1\n", 0, ASHS_ERR_NOT_FINITE, 2, 13, "too large", NULL},
    {"hex float", "[sheet]\nmass = 0x1p3\n[run]\nsteps = 1\n", 0, ASHS_ERR_TYPE, 2, 8, "expected a number", NULL},
    {"division by zero", VALID_HEAD "[solver]\ntime_step = 1/0\n", 0, ASHS_ERR_RANGE, 6, 13, "divides by zero", NULL},
    {"refine deeper than max_level", VALID_HEAD "[refine]\nu0 = 0\nv0 = 0\nu1 = 1\nv1 = 0.5\nlevel = 4\n", 0, ASHS_ERR_RANGE, 10, 9,
     "max_level (3)", NULL},
    {"refine rectangle upside down", VALID_HEAD "[refine]\nu0 = 0.5\nv0 = 0\nu1 = 0.2\nv1 = 0.5\nlevel = 1\n", 0, ASHS_ERR_RANGE, 8, 6,
     "must be >= u0", NULL},
    {"clamp outside the sheet", VALID_HEAD "[clamp]\ni = 12\nj = 0\n", 0, ASHS_ERR_RANGE, 6, 5, "outside 0..9", NULL},
    {"clamp range empty", VALID_HEAD "[clamp]\ni = 5..2\nj = 0\n", 0, ASHS_ERR_RANGE, 6, 5, "is empty", NULL},
    {"circle without radius", VALID_HEAD "[clamp]\ni = 0\nj = 0\npath = circle\n", 0, ASHS_ERR_MISSING, 8, 8, "path_radius", NULL},
    {"unstable explicit step", VALID_HEAD "[solver]\nsubsteps = 1\n", 0, ASHS_ERR_RANGE, 6, 12, "stability bound", NULL},
    {"no damping, explicit", "[sheet]\ndamping = 0\nbending = 0\n[solver]\nintegrator = explicit\n[run]\nsteps = 1\n", 0, ASHS_ERR_RANGE, 2, 11, "without damping", NULL},
    {"bending without drag, explicit", "[sheet]\nnx = 5\n[solver]\nintegrator = explicit\n[run]\nsteps = 1\n", 0, ASHS_ERR_RANGE, 1, 2, "without drag", "sheet.drag > 0"},
    {"parallel axes", "[sheet]\naxis_u = 1 0 0\naxis_v = 2 0 0\n[run]\nsteps = 1\n", 0, ASHS_ERR_RANGE, 3, 10, "parallel", NULL},
    {"camera at its target", VALID_HEAD "[camera]\neye = 1 1 1\ntarget = 1 1 1\n", 0, ASHS_ERR_RANGE, 7, 10, "must differ from eye", NULL},
    {"coplanar hull", VALID_HEAD "[hull]\npoints = 0 0 0  1 0 0  0 1 0  1 1 0\n", 0, ASHS_ERR_RANGE, 6, 10, "coplanar", NULL},
    {"hull points not triples", VALID_HEAD "[hull]\npoints = 0 0 0  1 0 0  0 1\n", 0, ASHS_ERR_TYPE, 6, 10, "triples", NULL},
    {"dynamic without mass", VALID_HEAD "[sphere]\nradius = 0.1\nmotion = dynamic\n", 0, ASHS_ERR_MISSING, 7, 10, "needs mass", NULL},
    {"kinematic without path", VALID_HEAD "[box]\nhalf_extents = 1 1 1\nmotion = kinematic\n", 0, ASHS_ERR_MISSING, 7, 10, "needs a path", NULL},
    {"obj from memory", VALID_HEAD "[obj]\nfile = x.obj\n", 0, ASHS_ERR_IO, 6, 8, "no [obj] files", NULL},
    {"samples", VALID_HEAD "[render]\nsamples = 3\n", 0, ASHS_ERR_RANGE, 6, 11, "0, 1, 2, 4 or 8", NULL},
};

static void malformed_syntax(void)
{
    size_t k;
    for (k = 0; k < sizeof syntax_cases / sizeof syntax_cases[0]; k++) check_bad(&syntax_cases[k]);
}

static void malformed_values(void)
{
    size_t k;
    for (k = 0; k < sizeof value_cases / sizeof value_cases[0]; k++) check_bad(&value_cases[k]);
}

/* A 300-character line is refused by its number, before inih could cut it. */
static void long_line(void)
{
    char buf[600];
    bad_case b;
    snprintf(buf, sizeof buf, "[sheet]\nnx = 10\n; %0298d\n[run]\nsteps = 1\n", 0);
    b.what = "long line"; b.text = buf; b.size = 0; b.code = ASHS_ERR_LIMIT; b.line = 3; b.column = 197;
    b.needle = "300 characters"; b.needle2 = "continue a long list";
    check_bad(&b);
}

/* A list may go on over indented lines; the limit is per line, not per list. */
static void continuation_lines(void)
{
    const char *text = VALID_HEAD "[hull]\npoints = 0 0 0   1 0 0\n  0 1 0   0 0 1\n    1 1 1\n";
    ashs_scene *sc;
    ashs_error err;
    ENSURE_MSG(ashs_load_memory(text, strlen(text), "cont.ini", NULL, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(sc->object_count == 1 && sc->objects[0].list_count == 15);
    ENSURE(sc->objects[0].part_count == 1 && sc->objects[0].parts[0].face_count >= 6);
    ashs_free(sc);
}

/* Reading a real file: a missing one, and one that ends without a newline. */
static void file_errors(void)
{
    char path[ASHS_MAX_PATH + 32];
    ashs_scene *sc;
    ashs_error err;
    FILE *f;
    const char *dir = test_dir();
    ENSURE(dir != NULL);
    ENSURE(ashs_load("/nonexistent/x.ini", &sc, &err) == ASHS_ERR_IO && sc == NULL);
    ENSURE(strstr(err.text, "/nonexistent/x.ini") != NULL);
    snprintf(path, sizeof path, "%s/trunc.ini", dir);
    f = fopen(path, "w");
    ENSURE(f != NULL);
    fputs("[sheet]\nnx = 10\n[run]\nsteps = 2\n[box]\nhalf_extents = 0.1 0.1", f);
    fclose(f);
    ENSURE(ashs_load(path, &sc, &err) == ASHS_ERR_TYPE);
    ENSURE_MSG(err.line == 6 && strstr(err.text, "truncated") != NULL && strstr(err.text, "expected 3 numbers"), "%s", err.text);
    ENSURE_MSG(strstr(err.text, "trunc.ini:6:16:") != NULL, "%s", err.text);
}

/* ---- overrides ---- */

static void override_changes_the_run(void)
{
    ashs_scene *sc = load_example("peer_hang.ini");
    ashs_world w;
    int clamped = 0, k;
    ash_view v;
    ENSURE(sc != NULL);
    ENSURE_MSG(ashs_set_arg(sc, "sheet.nx=5") == ASHS_OK, "%s", ashs_last_error(sc));
    ENSURE_MSG(ashs_set_arg(sc, "sheet.ny = 5") == ASHS_OK, "%s", ashs_last_error(sc));
    ENSURE(sc->desc.nx == 5 && sc->desc.ny == 5 && sc->cfg.nx == 5);
    ENSURE_MSG(ashs_build(sc, NULL, &w) == ASHS_OK, "%s", w.error);
    ENSURE(step_n(&w, 5));
    ENSURE(ash_get_stats(w.sheet).active_points == 25);
    v = ash_get_view(w.sheet);
    for (k = 0; k < v.count; k++) { /* the pinned edge (j = all) follows the new ny */
        double u, vv;
        ash_view_uv(&v, k, &u, &vv);
        if (u == 0 && fabs(v.z[v.index[k]]) < 1e-12) clamped++;
    }
    ENSURE_MSG(clamped == 5, "%d points of the pinned edge stayed at z = 0", clamped);
    ashs_world_free(&w);
    ashs_free(sc);
}

static void override_errors_leave_the_scene_alone(void)
{
    ashs_scene *sc = load_example("peer_poles.ini");
    ENSURE(sc != NULL);
    ENSURE(ashs_set(sc, "sheet.stifness", "3") == ASHS_ERR_UNKNOWN);
    ENSURE_MSG(strstr(ashs_last_error(sc), "did you mean 'stiffness'") && strstr(ashs_last_error(sc), "--set"), "%s", ashs_last_error(sc));
    ENSURE(ashs_set(sc, "sheet.mass", "-2") == ASHS_ERR_RANGE);
    ENSURE_MSG(strstr(ashs_last_error(sc), "sheet.mass=-2") && strstr(ashs_last_error(sc), "> 0 kg"), "%s", ashs_last_error(sc));
    ENSURE(sc->desc.mass == 1 && sc->object_count == 1);
    ENSURE(ashs_set(sc, "sheet.mass", "nan") == ASHS_ERR_NOT_FINITE && sc->desc.mass == 1);
    ENSURE(ashs_set(sc, "shet.mass", "1") == ASHS_ERR_UNKNOWN && strstr(ashs_last_error(sc), "did you mean [sheet]"));
    ENSURE(ashs_set(sc, "cylinder.2.radius", "0.1") == ASHS_ERR_RANGE);
    ENSURE(ashs_set_arg(sc, "sheet.mass") == ASHS_ERR_SYNTAX);
    ENSURE(ashs_set(sc, "mass", "1") == ASHS_ERR_SYNTAX);
    /* what works: an obstacle's value, a unique section the file lacks, a list */
    ENSURE_MSG(ashs_set(sc, "poles.radius", "0.03") == ASHS_OK && sc->objects[0].radius == 0.03, "%s", ashs_last_error(sc));
    ENSURE_MSG(ashs_set(sc, "poles.1.centres", "0.5 0") == ASHS_OK && sc->objects[0].list_count == 2, "%s", ashs_last_error(sc));
    ENSURE(ashs_set(sc, "render.wireframe", "true") == ASHS_OK && sc->render.wireframe == 1);
    ENSURE(ashs_set(sc, "scene.name", "renamed") == ASHS_OK && strcmp(sc->name, "renamed") == 0);
    ENSURE(ashs_set(sc, "poles.enabled", "false") == ASHS_OK && sc->objects[0].enabled == 0);
    ashs_free(sc);
}

/* Overrides given together are validated once: their order does not matter, and a set with
   one bad member changes nothing (fig7_poles under the consistent rule needs the automatic
   sub-step count: "rule" alone is refused at the file's 10 sub-steps). */
static void overrides_together_in_any_order_all_or_nothing(void)
{
    ashs_scene *sc = load_example("fig7_poles.ini");
    const char *good[2] = {"adaptivity.rule=consistent", "solver.substeps=0"};
    const char *bad[3] = {"sheet.nx=12", "adaptivity.coarsen=true", "adaptivity.coarsen_lookahead=-1"};
    const char *twice[2] = {"sheet.nx=7", "sheet.nx = 9"};
    ENSURE(sc != NULL);
    ENSURE(ashs_set_arg(sc, good[0]) == ASHS_ERR_RANGE && sc->desc.rule == ASH_RULE_PAPER); /* alone: refused */
    ENSURE(ashs_set_args(sc, bad, 3) == ASHS_ERR_RANGE);
    ENSURE_MSG(strstr(ashs_last_error(sc), "coarsen_lookahead") != NULL, "%s", ashs_last_error(sc));
    ENSURE(sc->desc.nx == 10 && sc->desc.coarsen == 0 && sc->desc.coarsen_lookahead == 10); /* nothing kept */
    ENSURE_MSG(ashs_set_args(sc, good, 2) == ASHS_OK, "%s", ashs_last_error(sc));
    ENSURE(sc->desc.rule == ASH_RULE_CONSISTENT && sc->desc.substeps == 0);
    ENSURE_MSG(ashs_set_args(sc, twice, 2) == ASHS_OK && sc->desc.nx == 9, "%s", ashs_last_error(sc)); /* the last wins */
    ENSURE(ashs_set_args(sc, bad + 2, 1) == ASHS_ERR_RANGE && sc->desc.nx == 9);
    ENSURE(ashs_set_args(sc, NULL, 0) == ASHS_OK && ashs_set_args(sc, NULL, 1) == ASHS_ERR_NULL);
    ashs_free(sc);
}

/* A disabled [refine] is not checked against max_level: Figure 5's level-2 bands can be switched
   off for a level-1 run, and switching one back on is refused. */
static void disabled_refine_waits_for_its_level(void)
{
    ashs_scene *sc = load_example("fig5_hanging.ini");
    const char *off[3] = {"adaptivity.max_level=1", "refine.1.enabled=false", "refine.2.enabled=false"};
    ashs_world w;
    ENSURE(sc != NULL);
    ENSURE(ashs_set_arg(sc, off[0]) == ASHS_ERR_RANGE); /* the bands are level 2 */
    ENSURE_MSG(ashs_set_args(sc, off, 3) == ASHS_OK, "%s", ashs_last_error(sc));
    ENSURE(sc->cfg.max_level == 1);
    ENSURE_MSG(ashs_build(sc, NULL, &w) == ASHS_OK, "%s", w.error);
    ENSURE(ash_get_stats(w.sheet).active_points == 100); /* nothing refined by hand */
    ashs_world_free(&w);
    ENSURE(ashs_set(sc, "refine.1.enabled", "true") == ASHS_ERR_RANGE);
    ENSURE_MSG(strstr(ashs_last_error(sc), "max_level") != NULL, "%s", ashs_last_error(sc));
    ashs_free(sc);
}

/* The example scene with coarsening on, as its file has it (issue 9): its crease comes and goes,
   the sheet ends at (close to) its 100 unrefined points, and no patch thrashes. */
static void crease_lift_example_coarsens_without_thrash(void)
{
    ashs_scene *sc = load_example("crease_lift.ini");
    ashs_world w;
    ash_stats st;
    int k, peak = 0;
    ENSURE(sc != NULL && sc->desc.coarsen == 1 && sc->desc.coarsen_lookahead == 10);
    ENSURE_MSG(ashs_build(sc, NULL, &w) == ASHS_OK, "%s", w.error);
    for (k = 0; k < sc->run.steps; k++) {
        ENSURE(step_n(&w, 1));
        if (ash_get_stats(w.sheet).active_points > peak) peak = ash_get_stats(w.sheet).active_points;
    }
    st = ash_get_stats(w.sheet);
    test_note("%d steps: peak %d points, %d at the end, %lld coarsenings, %lld thrash cycles", sc->run.steps, peak,
           st.active_points, (long long)st.coarsenings_sum, (long long)st.thrash_cycles_sum);
    ENSURE(peak >= 150 && st.active_points <= 110 && st.coarsenings_sum > 0);
    ENSURE(st.thrash_cycles_sum == 0);
    ashs_world_free(&w);
    ashs_free(sc);
}

/* ---- only what is used is built ---- */

static void no_obstacles_no_collision_tests(void)
{
    ashs_scene *h = load_example("peer_hang.ini"), *p = load_example("peer_poles.ini");
    ashs_world w;
    int64_t tests = 0;
    int k;
    ENSURE(h && p);
    ENSURE(ashs_build(h, NULL, &w) == ASHS_OK);
    ENSURE(ash_body_count(w.sheet) == 0);
    for (k = 0; k < 10; k++) { ENSURE(ash_step(w.sheet) == ASH_OK); tests += ash_get_stats(w.sheet).collision_tests; }
    ENSURE_MSG(tests == 0, "%lld collision tests without obstacles", (long long)tests);
    ENSURE(ash_get_stats(w.sheet).solver_analyses == 0 && ash_get_stats(w.sheet).solver_factorizations == 0); /* no CHOLMOD */
    ashs_world_free(&w);
    ENSURE(ashs_build(p, NULL, &w) == ASHS_OK && ash_body_count(w.sheet) == 1);
    for (k = 0; k < 25; k++) { ENSURE(ash_step(w.sheet) == ASH_OK); tests += ash_get_stats(w.sheet).collision_tests; }
    ENSURE(tests > 0); /* the counter counts once the falling sheet nears the poles */
    ashs_world_free(&w);
    ashs_free(h);
    ashs_free(p);
}

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f) fclose(f);
    return f != NULL;
}

/* A run of 3 steps of peer_hang with the given outputs into dir. */
static int small_run(const char *dir, const char *outputs, ashs_run_report *rep)
{
    ashs_scene *sc = load_example("peer_hang.ini");
    ashs_run_opts o;
    int ok;
    if (!sc) return 0;
    memset(&o, 0, sizeof o);
    o.out_dir = dir; o.steps = 3; o.steps_set = 1; o.width = 240; o.height = 160;
    ok = ashs_set(sc, "run.outputs", outputs) == ASHS_OK && ashs_set(sc, "run.frame_every", "2") == ASHS_OK &&
         ashs_run(sc, &o, rep) == ASHS_OK;
    if (!ok) test_note("%s %s", ashs_last_error(sc), rep->error);
    ashs_free(sc);
    return ok;
}

static void no_rendering_no_renderer(void)
{
    ashs_run_report rep;
    char path[ASHS_MAX_PATH + 64];
    const char *dir = test_dir();
    ENSURE(dir != NULL);
    ENSURE(small_run(dir, "csv", &rep));
    ENSURE_MSG(rep.renderers_created == 0, "%d renderers for a CSV-only run", rep.renderers_created);
    ENSURE(rep.steps_done == 3 && rep.collision_tests == 0);
    snprintf(path, sizeof path, "%s/peer_hang_stats.csv", dir);
    ENSURE(file_exists(path));
    ENSURE(small_run(dir, "map obj ply", &rep)); /* maps and meshes need no GL either */
    ENSURE(rep.renderers_created == 0 && rep.frames == 3); /* steps 0, 2 and the last */
    snprintf(path, sizeof path, "%s/peer_hang_map_0002.png", dir);
    ENSURE(file_exists(path));
    snprintf(path, sizeof path, "%s/peer_hang_0003.ply", dir);
    ENSURE(file_exists(path));
    ENSURE(small_run(dir, "shaded", &rep));
    ENSURE(rep.renderers_created == 1);
    snprintf(path, sizeof path, "%s/peer_hang_shaded_0003.png", dir);
    ENSURE(file_exists(path));
}

/* The CSV has a header and one row per step with Table 1's columns. */
static void stats_csv_rows(void)
{
    ashs_run_report rep;
    char path[ASHS_MAX_PATH + 64], line[1024];
    int rows = 0;
    FILE *f;
    const char *dir = test_dir();
    ENSURE(dir != NULL);
    ENSURE(small_run(dir, "csv", &rep));
    snprintf(path, sizeof path, "%s/peer_hang_stats.csv", dir);
    f = fopen(path, "r");
    ENSURE(f != NULL);
    if (fgets(line, sizeof line, f)) {
        ENSURE(strstr(line, "collision_s,dynamics_s,backup_s,refinement_s,total_s") != NULL);
        ENSURE(strstr(line, "max_penetration_m,kinetic_energy_J") != NULL);
        ENSURE(strstr(line, ",solver_analyses,solver_factorizations\n") != NULL);
    }
    while (fgets(line, sizeof line, f)) {
        size_t n = strlen(line);
        rows++;
        /* an explicit scene never reaches the implicit solver, and the statistics show it */
        ENSURE_MSG(n >= 5 && strcmp(line + n - 5, ",0,0\n") == 0, "row %d ends '%s'", rows, n >= 5 ? line + n - 5 : line);
    }
    fclose(f);
    ENSURE(rows == 3);
}

/* ---- paths, bodies, obstacles ---- */

static void clamp_follows_a_circle(void)
{
    const char *text = "[sheet]\nnx = 5\nsize = 0.4\n[solver]\nintegrator = symplectic\n[adaptivity]\nadaptive = false\n"
                       "[clamp]\ni = 0\nj = 0\npath = circle\npath_radius = 0.1\npath_frequency = 1\n[run]\nsteps = 30\n";
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    double p[3];
    ENSURE_MSG(ashs_load_memory(text, strlen(text), "circle.ini", NULL, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(ashs_build(sc, NULL, &w) == ASHS_OK);
    ENSURE(step_n(&w, 30)); /* t = 0.5 s: half a turn, so 2 r back along -x */
    ENSURE(ash_sample(w.sheet, 0, 0, p, NULL) == ASH_OK);
    ENSURE_MSG(fabs(p[0] + 0.2) < 1e-9 && fabs(p[1]) < 1e-9 && fabs(p[2]) < 1e-9, "corner at %g %g %g", p[0], p[1], p[2]);
    ashs_world_free(&w);
    ashs_free(sc);
}

/* [solver] integrator = implicit builds and steps one solve per step at T = 1/60 s, far above
   the explicit bound; with CHOLMOD compiled in (tools.mk builds the tools with it) it
   factorises once a step and analyses once. */
static void implicit_scene_steps(void)
{
    const char *text = "[sheet]\nnx = 8\nstiffness = 10000\n[solver]\nintegrator = implicit\n"
                       "[clamp]\ni = 0\nj = 7\n[clamp]\ni = 7\nj = 7\n[run]\nsteps = 20\n";
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    ash_stats st;
    ENSURE_MSG(ashs_load_memory(text, strlen(text), "implicit.ini", NULL, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(ashs_build(sc, NULL, &w) == ASHS_OK);
    ENSURE(ash_get_desc(w.sheet).integrator == ASH_IMPLICIT_EULER && ash_get_desc(w.sheet).substeps == 1);
    ENSURE(step_n(&w, 20));
    st = ash_get_stats(w.sheet);
    ENSURE_MSG(st.solver_factorizations == 20 + st.backups_sum && st.solver_analyses >= 1,
              "%lld factorisations, %lld analyses", (long long)st.solver_factorizations, (long long)st.solver_analyses);
    ashs_world_free(&w);
    ashs_free(sc);
}

static void kinematic_body_moves(void)
{
    const char *text = VALID_HEAD "[adaptivity]\nadaptive = false\n[sphere]\nradius = 0.05\nposition = 0.5 0.5 2\n"
                       "motion = kinematic\npath = line\npath_velocity = 0 0 -1\npath_stop = 0.5\n";
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    double p[3];
    ENSURE_MSG(ashs_load_memory(text, strlen(text), "kin.ini", NULL, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(ashs_build(sc, NULL, &w) == ASHS_OK && w.body_of_object[0] == 0);
    ENSURE(step_n(&w, 60)); /* 1 s, but the path stops at 0.5 s */
    ENSURE(ash_get_body(w.sheet, 0, p, NULL, NULL, NULL) == ASH_OK);
    ENSURE_MSG(fabs(p[2] - 1.5) < 1e-9 && p[0] == 0.5, "body at %g %g %g", p[0], p[1], p[2]);
    ashs_world_free(&w);
    ashs_free(sc);
}

static void cup_is_slabs_base_and_handle(void)
{
    const char *text = VALID_HEAD "[cup]\nradius = 0.1\nheight = 0.2\nslabs = 16\n";
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    ENSURE_MSG(ashs_load_memory(text, strlen(text), "cup.ini", NULL, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(sc->objects[0].wall == 0.01 && sc->objects[0].handle_size > 0); /* derived defaults */
    ENSURE(ashs__shape_count(&sc->objects[0]) == 16 + 1 + 3);
    ENSURE(ashs_build(sc, NULL, &w) == ASHS_OK);
    ENSURE(ash_body_triangles(w.sheet, 0, 16, NULL, 0) >= 19 * 12);
    ashs_world_free(&w);
    ashs_free(sc);
}

static int write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) return 0;
    fputs(text, f);
    return fclose(f) == 0;
}

/* Two groups of an OBJ file are two convex parts; their faces are kept for drawing. */
static void obj_file_of_parts(void)
{
    static const char *const obj =
        "# two tetrahedra\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\no first\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"
        "v 2 0 0\nv 3 0 0\nv 2 1 0\nv 2 0 1\ng second\nf -4/1/1 -2/1/1 -3/1/1\nf 5 6 8\nf 6 7 8\nf 5 8 7 6\n";
    char path[ASHS_MAX_PATH + 32], scene[ASHS_MAX_PATH + 32];
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    const char *dir = test_dir();
    ENSURE(dir != NULL);
    snprintf(path, sizeof path, "%s/parts.obj", dir);
    snprintf(scene, sizeof scene, "%s/parts.ini", dir);
    ENSURE(write_text(path, obj) && write_text(scene, VALID_HEAD "[obj]\nfile = parts.obj\nscale = 0.1\nposition = 0 0 -1\n"));
    ENSURE_MSG(ashs_load(scene, &sc, &err) == ASHS_OK, "%s", err.text);
    ENSURE(sc->objects[0].part_count == 2);
    ENSURE(sc->objects[0].parts[0].point_count == 4 && sc->objects[0].parts[0].face_count == 4);
    ENSURE(sc->objects[0].parts[1].point_count == 4 && sc->objects[0].parts[1].face_count == 5); /* a quad fans into two */
    ENSURE(fabs(sc->objects[0].parts[1].points[0] - 0.2) < 1e-12);
    ENSURE(ashs_build(sc, NULL, &w) == ASHS_OK);
    ENSURE(ash_body_triangles(w.sheet, 0, 12, NULL, 0) == 9);
    ENSURE(step_n(&w, 2));
    ashs_world_free(&w);
    ashs_free(sc);
    ENSURE(write_text(path, "v 0 0 0\nv 1 0 0\nf 1 2 7\n"));
    ENSURE(ashs_load(scene, &sc, &err) == ASHS_ERR_RANGE);
    ENSURE_MSG(err.line == 3 && strstr(err.text, "parts.obj:3") && strstr(err.text, "[obj] at line 5"), "%s", err.text);
}

/* ---- the fuzz entry point ---- */

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* Mutates a buffer: flips, inserts, deletes and truncates bytes. */
static size_t mutate(uint8_t *buf, size_t n, size_t cap, uint32_t *seed)
{
    int k, edits = 1 + (int)(lcg(seed) % 8);
    static const char tokens[][8] = {"[", "]", "=", "\n", " ", "nan", "-inf", "..", "1e999", ";", "\t", "0x1", ",", "/", "\0"};
    for (k = 0; k < edits && n > 0; k++) {
        size_t at = lcg(seed) % n;
        switch (lcg(seed) % 5) {
        case 0: buf[at] = (uint8_t)lcg(seed); break;
        case 1: n = at; break;
        case 2: memmove(buf + at, buf + at + 1, n - at - 1); n--; break;
        default: {
            const char *tk = tokens[lcg(seed) % (sizeof tokens / sizeof tokens[0])];
            size_t tl = tk[0] ? strlen(tk) : 1;
            if (n + tl >= cap) break;
            memmove(buf + at + tl, buf + at, n - at);
            memcpy(buf + at, tk, tl);
            n += tl;
        }
        }
    }
    return n;
}

static void fuzz_entry_never_crashes(void)
{
    static const char *const files[] = {"fig5_hanging.ini", "fig6_cup.ini", "fig7_poles.ini", "peer_hang.ini", "peer_poles.ini"};
    uint8_t *seed_buf[5], *buf = (uint8_t *)malloc(1 << 16);
    size_t seed_n[5];
    uint32_t seed = 12345;
    int k, it;
    ENSURE(buf != NULL);
    for (k = 0; k < 5; k++) {
        char path[ASHS_MAX_PATH];
        FILE *f;
        example_path(files[k], path, sizeof path);
        f = fopen(path, "rb");
        seed_buf[k] = (uint8_t *)malloc(1 << 16);
        ENSURE(f && seed_buf[k]);
        seed_n[k] = fread(seed_buf[k], 1, (1 << 16) - 1, f);
        fclose(f);
        ENSURE(ashs_fuzz_one(seed_buf[k], seed_n[k]) == 0);
    }
    for (it = 0; it < 4000; it++) {
        int s = it % 5;
        size_t n = seed_n[s];
        memcpy(buf, seed_buf[s], n);
        n = mutate(buf, n, 1 << 16, &seed);
        ENSURE(ashs_fuzz_one(buf, n) == 0);
    }
    for (it = 0; it < 500; it++) { /* pure noise */
        size_t n = lcg(&seed) % 400, j;
        for (j = 0; j < n; j++) buf[j] = (uint8_t)lcg(&seed);
        ENSURE(ashs_fuzz_one(buf, n) == 0);
    }
    ENSURE(ashs_fuzz_one(NULL, 0) == 0);
    for (k = 0; k < 5; k++) free(seed_buf[k]);
    free(buf);
}

/* The example scenes that fold onto themselves turn self-collision on; on every frame of
   their first 40 steps no sheet edge passes through a sheet triangle it shares no vertex with
   (tests/crossings.h, not the library's own tests). fig7_poles without self-collision is the
   control: it does cross itself in those steps. bench_contacts counts their whole runs. */
static long self_crossing_frames(const char *name, int self, int steps, long *worst)
{
    ashs_scene *sc = load_example(name);
    ashs_world w;
    long frames = 0;
    int k;
    *worst = 0;
    if (!sc) return -1;
    sc->desc.self_collision = self;
    if (ashs_build(sc, NULL, &w) != ASHS_OK) { ashs_free(sc); return -1; }
    for (k = 0; k < steps; k++) {
        ash_mesh m;
        cx_self_result r;
        if (ash_step(w.sheet) != ASH_OK || ash_get_mesh(w.sheet, &m) != ASH_OK) { frames = -1; break; }
        if (cx_count_self(m.positions, m.vertex_count, m.indices, m.triangle_count, &r, NULL, 0) != CX_OK) r.crossing_edges = 1;
        ash_mesh_free(w.sheet, &m);
        frames += r.crossing_edges > 0;
        if (r.crossing_edges > *worst) *worst = r.crossing_edges;
    }
    ashs_world_free(&w);
    ashs_free(sc);
    return frames;
}

static void folding_examples_never_cross_themselves(void)
{
    static const char *const files[] = {"fig6_cup.ini", "fig7_poles.ini", "flag.ini", "cup_cloth.ini", "poles_cloth.ini"};
    long worst, control;
    int k;
    for (k = 0; k < 5; k++) {
        ashs_scene *sc = load_example(files[k]);
        long n;
        if (!sc) return;
        ENSURE_MSG(sc->desc.self_collision, "%s: the file should turn self_collision on", files[k]);
        ashs_free(sc);
        n = self_crossing_frames(files[k], 1, 40, &worst);
        ENSURE_MSG(n == 0, "%s: %ld of 40 frames with a self-crossing (up to %ld edges), or a failed step (-1)", files[k], n, worst);
    }
    control = self_crossing_frames("fig7_poles.ini", 0, 40, &worst);
    test_note("5 scenes x 40 frames: no self-crossing; fig7_poles without self-collision: %ld of 40 frames (up to %ld edges)", control, worst);
    ENSURE_MSG(control > 0, "the control (fig7_poles without self-collision) did not cross itself in 40 steps");
}

TEST_SUITE(scene)
{
    TEST(examples_parse_and_run);
    TEST(peer_scenes_have_the_peers_parameters);
    TEST(paper_scenes_have_the_papers_settings);
    TEST(malformed_syntax);
    TEST(malformed_values);
    TEST(long_line);
    TEST(continuation_lines);
    TEST(file_errors);
    TEST(override_changes_the_run);
    TEST(override_errors_leave_the_scene_alone);
    TEST(overrides_together_in_any_order_all_or_nothing);
    TEST(disabled_refine_waits_for_its_level);
    TEST(crease_lift_example_coarsens_without_thrash);
    TEST(no_obstacles_no_collision_tests);
    TEST(implicit_scene_steps);
    TEST(no_rendering_no_renderer);
    TEST(stats_csv_rows);
    TEST(clamp_follows_a_circle);
    TEST(kinematic_body_moves);
    TEST(cup_is_slabs_base_and_handle);
    TEST(obj_file_of_parts);
    TEST(fuzz_entry_never_crashes);
    TEST_SLOW(folding_examples_never_cross_themselves);
}
