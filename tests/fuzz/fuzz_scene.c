/* libFuzzer harness for scene files (tools/ash_scene.h): the input is a scene file's text.
   It is parsed and validated; comment lines "#set section.key=value" are then applied as
   command-line overrides (at most four); a scene small enough is built, and stepped twice
   when its step is cheap. Invariants, each an abort() when broken:
     - a refused file returns a known code, no scene, and an error whose code is that code,
       whose text starts with the file name and whose line lies inside the file;
     - a refused override leaves the scene exactly as it was (bytes of the compiled scene);
     - a scene that validates builds: whatever the library would refuse, the scene
       validator refused first ("values out of range are refused before anything runs");
     - a step either succeeds with every active point finite, or fails and leaves the state
       hash unchanged.
   Built without libFuzzer (ASH_FUZZ_MAIN), a main replays files or directories of inputs
   (tests/fuzz/fuzz_main.h). */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include "tests/fuzz/fuzz_check.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Larger scenes are only parsed: one input must run in well under a second. */
enum { FZ_MAX_N = 12, FZ_MAX_LEVEL = 2, FZ_MAX_ROOM = 3, FZ_MAX_SUBSTEPS = 40, FZ_MAX_SHAPES = 32,
       FZ_MAX_CLAMPED = 200, FZ_MAX_SETS = 4, FZ_STEPS = 2, FZ_MAX_WORK = 8000 };


static int fz_lines(const uint8_t *data, size_t size)
{
    int n = 1;
    size_t k;
    for (k = 0; k < size; k++) n += data[k] == '\n';
    return n;
}

static void fz_check_refusal(ashs_result r, const ashs_scene *sc, const ashs_error *err, int lines)
{
    fz_check((int)r > 0 && (int)r < ASHS_RESULT_COUNT);
    fz_check(sc == NULL);
    fz_check(err->code == r);
    fz_check(err->text[0] != '\0');
    /* a line may be one past the last (a file that ends inside a section), or 0 (whole file) */
    fz_check(err->line >= 0 && err->line <= lines + 1);
    fz_check(err->column >= 0);
}

/* The bytes of the compiled scene that a failed override must not touch (error excluded). */
static size_t fz_snapshot(const ashs_scene *sc, unsigned char *out)
{
    size_t head = offsetof(ashs_scene, error), tail = offsetof(ashs_scene, doc);
    memcpy(out, sc, head);
    memcpy(out + head, (const unsigned char *)sc + tail, sizeof *sc - tail);
    return head + sizeof *sc - tail;
}

/* Applies the "#set key=value" comment lines (each one line, cut at 300 bytes): first all
   together (ashs_set_args), then, if that is refused, one by one. A refused call leaves the
   scene as it was. */
static ashs_result fz_try_sets(ashs_scene *sc, const char *const *args, int n)
{
    static unsigned char before[sizeof(ashs_scene)], after[sizeof(ashs_scene)];
    size_t snap = fz_snapshot(sc, before);
    ashs_result r = ashs_set_args(sc, args, n);
    fz_check((int)r >= 0 && (int)r < ASHS_RESULT_COUNT);
    if (r != ASHS_OK) {
        fz_check(fz_snapshot(sc, after) == snap && memcmp(before, after, snap) == 0);
        fz_check(ashs_last_error(sc)[0] != '\0');
    }
    return r;
}

static void fz_apply_overrides(ashs_scene *sc, const uint8_t *data, size_t size)
{
    static char arg[FZ_MAX_SETS][300];
    const char *args[FZ_MAX_SETS];
    size_t at = 0;
    int sets = 0, k;
    while (at < size && sets < FZ_MAX_SETS) {
        const uint8_t *nl = (const uint8_t *)memchr(data + at, '\n', size - at);
        size_t end = nl ? (size_t)(nl - data) : size, n = end - at;
        if (n > 5 && memcmp(data + at, "#set ", 5) == 0) {
            size_t len = n - 5 < sizeof arg[0] - 1 ? n - 5 : sizeof arg[0] - 1;
            memcpy(arg[sets], data + at + 5, len);
            arg[sets][len] = '\0';
            args[sets] = arg[sets];
            sets++;
        }
        at = end + 1;
    }
    if (sets == 0 || fz_try_sets(sc, args, sets) == ASHS_OK) return;
    for (k = 0; k < sets; k++) fz_try_sets(sc, &args[k], 1);
}

/* Level-0 sub-steps of one step, as ash_create will choose them. */
static double fz_substeps(const ash_desc *d)
{
    double h;
    if (d->substeps > 0) return d->substeps;
    h = ash_stable_substep(d);
    return h > 0 ? d->time_step / h : 1e9;
}

static int fz_clamped(const ashs_scene *sc)
{
    int k, n = 0;
    for (k = 0; k < sc->clamp_count; k++) {
        const ashs_clamp *c = &sc->clamps[k];
        int i1 = c->i[1] == ASHS_LAST ? sc->desc.nx - 1 : c->i[1], i0 = c->i[0] == ASHS_LAST ? sc->desc.nx - 1 : c->i[0];
        int j1 = c->j[1] == ASHS_LAST ? sc->desc.ny - 1 : c->j[1], j0 = c->j[0] == ASHS_LAST ? sc->desc.ny - 1 : c->j[0];
        if (c->enabled) n += (i1 - i0 + 1) * (j1 - j0 + 1);
    }
    return n;
}

/* Small enough to step in a fraction of a second. Besides the sizes, the reach of contacts:
   a collision radius or a feature-refinement distance near the sheet's size puts every point
   in reach of every shape at every sub-step (thickness 1.01 m on a 1 m sheet: 36 million
   collision tests in one step, 7 s optimised, over 30 s under libFuzzer). The library
   accepts such scenes; the harness builds them but does not step them. */
static int fz_cheap(const ashs_scene *sc)
{
    const ash_desc *d = &sc->desc;
    double side = d->size_x < d->size_y ? d->size_x : d->size_y;
    int k, shapes = 0;
    if (d->nx > FZ_MAX_N || d->ny > FZ_MAX_N || d->max_level > FZ_MAX_LEVEL || d->initial_room > FZ_MAX_ROOM) return 0;
    if (!(d->thickness <= 0.1 * side) || !(sc->cfg.feature_refinement <= 0.5 * side)) return 0;
    if (d->integrator != ASH_IMPLICIT_EULER && fz_substeps(d) > FZ_MAX_SUBSTEPS) return 0;
    for (k = 0; k < sc->object_count; k++) {
        const ashs_object *o = &sc->objects[k];
        shapes += o->type == ASHS_CUP ? o->slabs + 4 : o->type == ASHS_POLES ? o->list_count / 2 : o->type == ASHS_OBJ ? o->part_count : 1;
    }
    return shapes <= FZ_MAX_SHAPES && fz_clamped(sc) <= FZ_MAX_CLAMPED;
}

/* Point sub-steps of one step, roughly: active points x level-0 sub-steps x 2^finest level
   (finer levels take more sub-steps). Figure 5's scene is 23000: 0.4 s a run under ASan. */
static long fz_work(const ash_sheet *s)
{
    ash_view v = ash_get_view(s);
    int k, finest = 0;
    for (k = 0; k < v.count; k++) if (v.level[v.index[k]] > finest) finest = v.level[v.index[k]];
    return (long)v.count * ash_get_desc(s).substeps << finest;
}

static void fz_build_and_step(const ashs_scene *sc)
{
    ashs_world w;
    ashs_result r = ashs_build(sc, NULL, &w);
    int k;
    if (r != ASHS_OK) {
        /* the validator must have refused what the library refuses */
        fprintf(stderr, "fuzz_scene: a validated scene does not build: %s\n", w.error);
        fz_check(0);
    }
    fz_check_finite(w.sheet);
    for (k = 0; k < FZ_STEPS && fz_work(w.sheet) <= FZ_MAX_WORK; k++) {
        uint64_t h = ash_state_hash(w.sheet);
        ash_result sr = ash_step(w.sheet);
        if (sr == ASH_OK) fz_check_finite(w.sheet);
        else fz_check(ash_state_hash(w.sheet) == h && ash_last_error(w.sheet)[0] != '\0');
        if (sr != ASH_OK) break;
    }
    ashs_world_free(&w);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ashs_scene *sc = (ashs_scene *)1;
    ashs_error err;
    ashs_result r = ashs_load_memory(data, size, "fuzz.ini", NULL, &sc, &err);
    if (r != ASHS_OK) {
        fz_check_refusal(r, sc, &err, fz_lines(data, size));
        fz_check(strncmp(err.text, "fuzz.ini", 8) == 0 || err.code == ASHS_ERR_NULL);
        return 0;
    }
    fz_check(sc != NULL);
    fz_apply_overrides(sc, data, size);
    if (fz_cheap(sc)) fz_build_and_step(sc);
    ashs_free(sc);
    return 0;
}

#ifdef ASH_FUZZ_MAIN
#include "tests/fuzz/fuzz_main.h"
#endif
