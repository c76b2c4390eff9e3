/* libFuzzer harness for the Wavefront OBJ reader of [obj] obstacles (tools/ash_scene.h): the
   input is an OBJ file's text. The reader reads files only, so this harness, which holds the
   implementation in its own translation unit, feeds the reader's line and group functions
   (ashs__obj_line, ashs__obj_flush) exactly as ashs__load_obj does after reading a file.
   Invariants, each an abort() when broken:
     - a refusal returns a known code with a message naming the file;
     - every part the reader returns has points, finite coordinates and faces whose indices lie
       inside the part;
     - what the reader accepts the library accepts: the parts become one body's hull shapes on
       a small sheet that falls onto them, and two steps either succeed with every point
       finite or fail with the state hash unchanged.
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

/* Bodies with more are only read: one input must run in well under a second. */
enum { FZ_MAX_PARTS = 16, FZ_MAX_POINTS = 256, FZ_STEPS = 2 };


static void fz_free_parts(ashs_object *o)
{
    int p;
    for (p = 0; p < o->part_count; p++) {
        ASHS_FREE(o->parts[p].points);
        ASHS_FREE(o->parts[p].faces);
    }
    ASHS_FREE(o->parts);
    o->parts = NULL;
    o->part_count = 0;
}

/* The loop of ashs__load_obj over a NUL-terminated copy of the text. */
static ashs_result fz_read_obj(char *buf, ashs_object *o, ashs_error *err)
{
    ashs__objfile f;
    ashs_result r;
    memset(&f, 0, sizeof f);
    f.path = "fuzz.obj"; f.o = o; f.err = err;
    r = ashs__obj_text(&f, buf);
    ASHS_FREE(f.v); ASHS_FREE(f.tri); ASHS_FREE(f.map);
    return r;
}

static void fz_check_parts(const ashs_object *o)
{
    int p, k;
    for (p = 0; p < o->part_count; p++) {
        const ashs_part *part = &o->parts[p];
        fz_check(part->point_count >= 1 && part->face_count >= 1 && part->points && part->faces);
        fz_check(part->point_count <= 3 * part->face_count);
        for (k = 0; k < 3 * part->point_count; k++) fz_check(part->points[k] - part->points[k] == 0);
        for (k = 0; k < 3 * part->face_count; k++) fz_check(part->faces[k] < (uint32_t)part->point_count);
    }
}

/* A 4 x 4 sheet 2 cm above the origin falls onto the parts. */
static void fz_collide(const ashs_object *o)
{
    ash_desc d = ash_desc_paper();
    ash_body_desc b = ash_body_desc_default();
    ash_shape shapes[FZ_MAX_PARTS];
    ash_sheet *s;
    int p, k, points = 0;
    for (p = 0; p < o->part_count; p++) points += o->parts[p].point_count;
    if (o->part_count > FZ_MAX_PARTS || points > FZ_MAX_POINTS) return;
    for (p = 0; p < o->part_count; p++) {
        memset(&shapes[p], 0, sizeof shapes[p]);
        shapes[p].type = ASH_SHAPE_HULL;
        shapes[p].points = o->parts[p].points;
        shapes[p].point_count = o->parts[p].point_count;
        shapes[p].faces = o->parts[p].faces;
        shapes[p].face_count = o->parts[p].face_count;
    }
    d.nx = d.ny = 4;
    d.max_level = 1;
    d.origin[0] = d.origin[1] = -0.5;
    d.origin[2] = 0.02;
    fz_check(ash_create(&d, &s) == ASH_OK);
    b.shapes = shapes;
    b.shape_count = o->part_count;
    fz_check(ash_add_body(s, &b, NULL) == ASH_OK); /* what the reader accepts, the library takes */
    for (k = 0; k < FZ_STEPS; k++) {
        uint64_t h = ash_state_hash(s);
        ash_result r = ash_step(s);
        if (r != ASH_OK) { fz_check(ash_state_hash(s) == h); break; }
        fz_check_finite(s);
    }
    ash_destroy(s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ashs_object o;
    ashs_error err;
    ashs_result r;
    char *buf;
    if (memchr(data, '\0', size)) return 0; /* refused before the lines are read (LIMIT) */
    buf = (char *)malloc(size + 1);
    if (!buf) return 0;
    memcpy(buf, data, size);
    buf[size] = '\0';
    memset(&o, 0, sizeof o);
    memset(&err, 0, sizeof err);
    o.type = ASHS_OBJ;
    o.line = 1;
    o.scale = 1;
    r = fz_read_obj(buf, &o, &err);
    fz_check((int)r >= 0 && (int)r < ASHS_RESULT_COUNT);
    if (r != ASHS_OK) fz_check(err.code == r && strncmp(err.text, "fuzz.obj:", 9) == 0);
    else {
        fz_check_parts(&o);
        if (o.part_count > 0) fz_collide(&o);
    }
    fz_free_parts(&o);
    free(buf);
    return 0;
}

#ifdef ASH_FUZZ_MAIN
#include "tests/fuzz/fuzz_main.h"
#endif
