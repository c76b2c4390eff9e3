/* Tests of render/ash_render.h: images are checked by what they must show (where the sheet is,
   which side is lit, where a marker lands, which colour a refined cell has), not byte for byte.
   Registered with tests/test.h and run by tests/runner.c: render_test [filter], ending with
   "N passed, N failed"; ASH_RENDER_OUT=DIR keeps the images in DIR for inspection. */
#define _POSIX_C_SOURCE 200809L /* popen (video), mkdtemp, mkdir, clock_gettime; before any header */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASH_RENDER_IMPLEMENTATION
#include "render/ash_render.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <limits.h>
#include <time.h>
#include <unistd.h>
#include <sys/stat.h>
#include "test.h"

/* Fails the running test with the renderer's name of a result other than ASHR_OK. */
#define ENSURE_ASHR(e) do { ashr_result ar_ = (e); \
    ENSURE_MSG(ar_ == ASHR_OK, "%s returned %d (%s)", #e, (int)ar_, ashr_result_string(ar_)); } while (0)

/* Where images and exports go: $ASH_RENDER_OUT if set (made if missing; the files are kept
   there for inspection), else a temporary directory made at the first use and removed, with
   every file written into it, when the program ends. */
static char out_dir[512];
static int keep_files;
static char written[32][600];
static int nwritten;

static void remove_outputs(void)
{
    int k;
    for (k = 0; k < nwritten; k++) remove(written[k]);
    rmdir(out_dir);
}

static const char *output_dir(void)
{
    const char *keep = getenv("ASH_RENDER_OUT");
    if (out_dir[0]) return out_dir;
    if (keep && keep[0]) {
        snprintf(out_dir, sizeof out_dir, "%s", keep);
        mkdir(out_dir, 0777); /* an existing directory is fine */
        keep_files = 1;
        return out_dir;
    }
    snprintf(out_dir, sizeof out_dir, "/tmp/ash_render_test_XXXXXX");
    if (!mkdtemp(out_dir)) {
        test_failed(__FILE__, __LINE__, "mkdtemp: no temporary directory for the images");
        out_dir[0] = '\0';
        return "/nonexistent-render-test-dir";
    }
    atexit(remove_outputs);
    return out_dir;
}

/* A path in the output directory; remembered so that a temporary directory can be emptied. */
static const char *out_path(const char *name)
{
    static char p[600];
    snprintf(p, sizeof p, "%s/%s", output_dir(), name);
    if (!keep_files && out_dir[0] && nwritten < 32) {
        int k;
        for (k = 0; k < nwritten && strcmp(written[k], p) != 0; k++) {}
        if (k == nwritten) strcpy(written[nwritten++], p);
    }
    return p;
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- fixtures ---- */

typedef struct sheet_fx { ash_sheet *s; ash_mesh m; } sheet_fx;

/* A flat sheet over [0,1]^2 at z = 0 (the default desc), optionally refined in the middle. */
static int make_sheet(sheet_fx *f, int n, int refine_level)
{
    ash_desc d = ash_desc_paper();
    d.nx = d.ny = n;
    memset(f, 0, sizeof *f);
    if (ash_create(&d, &f->s) != ASH_OK) return 0;
    if (refine_level > 0 && ash_refine_region(f->s, 0.4, 0.4, 0.6, 0.6, refine_level) != ASH_OK) return 0;
    return ash_get_mesh(f->s, &f->m) == ASH_OK;
}
static void free_sheet(sheet_fx *f)
{
    if (!f->s) return;
    ash_mesh_free(f->s, &f->m);
    ash_destroy(f->s);
    f->s = NULL;
}

/* Obstacles are drawn as the tools draw them: the core's world triangles of a body
   (ash_body_triangles, the one tessellation of the shapes) through ashr_draw_triangles. */
typedef struct body_tris { float *pos; uint32_t *idx; int n; } body_tris;

static void free_body_tris(body_tris *b)
{
    free(b->pos);
    free(b->idx);
    memset(b, 0, sizeof *b);
}

/* The triangles of one static body of one shape (on a small sheet of its own), `segments`
   around round shapes, with the indices 0 .. 3 n - 1 that ashr_draw_triangles takes; 0 if the
   body is refused, has no triangles or memory runs out. */
static int shape_triangles(const ash_shape *sh, int segments, body_tris *b)
{
    ash_desc d = ash_desc_paper();
    ash_body_desc bd = ash_body_desc_default();
    ash_sheet *s = NULL;
    int id = -1, k, ok;
    memset(b, 0, sizeof *b);
    d.nx = d.ny = 2;
    bd.shapes = sh;
    bd.shape_count = 1;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    ok = ash_add_body(s, &bd, &id) == ASH_OK && (b->n = ash_body_triangles(s, id, segments, NULL, 0)) > 0;
    if (ok) {
        b->pos = (float *)malloc(sizeof(float) * 9 * (size_t)b->n);
        b->idx = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)b->n);
        ok = b->pos && b->idx && ash_body_triangles(s, id, segments, b->pos, b->n) == b->n;
    }
    ash_destroy(s);
    if (!ok) { free_body_tris(b); return 0; }
    for (k = 0; k < 3 * b->n; k++) b->idx[k] = (uint32_t)k;
    return 1;
}

static ashr_result draw_body(ashr_renderer *r, const body_tris *b, const float rgb[3])
{
    return ashr_draw_triangles(r, b->pos, 3 * b->n, b->idx, b->n, rgb);
}

/* Shapes centred at c: a sphere, a box (rot: NULL axis-aligned, else row-major with the box's
   axes as columns, as ash_shape has it), and a cylinder or capsule along rot's third column
   (NULL: along z) of length 2 hh. */
static ash_shape sphere_at(const double c[3], double radius)
{
    ash_shape sh;
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_SPHERE;
    memcpy(sh.center, c, sizeof sh.center);
    sh.radius = radius;
    return sh;
}
static ash_shape box_at(const double c[3], const double half[3], const double *rot)
{
    ash_shape sh = sphere_at(c, 0);
    sh.type = ASH_SHAPE_BOX;
    memcpy(sh.half_extents, half, sizeof sh.half_extents);
    if (rot) memcpy(sh.rotation, rot, sizeof sh.rotation);
    return sh;
}
static ash_shape round_at(ash_shape_type type, const double c[3], double radius, double hh, const double *rot)
{
    ash_shape sh = sphere_at(c, radius);
    sh.type = type;
    sh.half_height = hh;
    if (rot) memcpy(sh.rotation, rot, sizeof sh.rotation);
    return sh;
}

/* A rotation about y by 90 degrees: a shape's z axis along world x. */
static const double Z_TO_X[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0};

enum { W = 240, H = 160 };
static const float BG[4] = {0.2f, 0.2f, 0.2f, 1.0f}; /* 51 exactly */

static ashr_renderer *make_renderer(int w, int h, int samples)
{
    ashr_desc d = ashr_desc_default();
    ashr_renderer *r = NULL;
    d.width = w;
    d.height = h;
    d.samples = samples;
    memcpy(d.background, BG, sizeof BG);
    return ashr_create(&d, &r) == ASHR_OK ? r : NULL;
}

/* Looks along -z (from above, side +1) or +z (from below, -1) at the sheet's centre from 2 m,
   with tan(fov / 2) = 1/2: the view is 2 m tall at z = 0, so in a 240 x 160 image the 1 m sheet
   covers columns 80..159 and rows 40..119. up_deg turns the camera about its view axis. */
static void camera_axis(ashr_renderer *r, float side, float up_deg)
{
    float eye[3] = {0.5f, 0.5f, 2.0f * side}, at[3] = {0.5f, 0.5f, 0.0f};
    float up[3] = {(float)sin(up_deg * 3.14159265 / 180), (float)cos(up_deg * 3.14159265 / 180), 0};
    ashr_set_camera(r, eye, at, up, (float)(2.0 * atan(0.5) * 180.0 / 3.14159265358979), 0.1f, 10.0f);
}

static const uint8_t *px(const uint8_t *img, int w, int x, int y) { return img + 4 * ((size_t)y * w + x); }
static double lum(const uint8_t *p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }
static int is_bg(const uint8_t *p) { return abs(p[0] - 51) <= 1 && abs(p[1] - 51) <= 1 && abs(p[2] - 51) <= 1; }
static int same_rgb(const uint8_t *p, const uint8_t *c) { return p[0] == c[0] && p[1] == c[1] && p[2] == c[2]; }

static ashr_material white_material(void)
{
    ashr_material m = ashr_material_default();
    int k;
    for (k = 0; k < 3; k++) m.front_rgb[k] = m.back_rgb[k] = 0.9f;
    m.specular = 0;
    return m;
}

/* Mean luminance of the central 40 x 40 pixels. */
static double centre_lum(const uint8_t *img)
{
    double s = 0;
    int x, y;
    for (y = H / 2 - 20; y < H / 2 + 20; y++)
        for (x = W / 2 - 20; x < W / 2 + 20; x++) s += lum(px(img, W, x, y));
    return s / 1600.0;
}

/* ---- tests ---- */

static void test_result_strings(void)
{
    int k, j;
    for (k = 0; k < ASHR_RESULT_COUNT; k++) {
        ENSURE(strlen(ashr_result_string((ashr_result)k)) > 1);
        for (j = 0; j < k; j++) ENSURE(strcmp(ashr_result_string((ashr_result)k), ashr_result_string((ashr_result)j)) != 0);
    }
    ENSURE(strcmp(ashr_result_string(ASHR_RESULT_COUNT), "unknown result code") == 0);
    ENSURE(strcmp(ashr_last_error(NULL), "") == 0);
}

typedef struct counting { size_t live; int calls, fail_at; } counting;
static void *c_alloc(void *u, size_t n)
{
    counting *c = (counting *)u;
    if (c->fail_at >= 0 && c->calls++ >= c->fail_at) return NULL;
    c->live += n;
    return malloc(n);
}
static void c_free(void *u, void *p, size_t n)
{
    ((counting *)u)->live -= n;
    free(p);
}

static char logged[256];
static void log_capture(void *user, int level, const char *msg)
{
    (void)user;
    if (level == ASH_LOG_ERROR) snprintf(logged, sizeof logged, "%s", msg);
}

static void test_create_errors(void)
{
    ashr_desc d = ashr_desc_default();
    ashr_renderer *r = (ashr_renderer *)&d; /* must be set to NULL on failure */
    ENSURE(ashr_create(NULL, &r) == ASHR_ERR_NULL && r == NULL);
    ENSURE(ashr_create(&d, NULL) == ASHR_ERR_NULL);
    d.width = 0;
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_RANGE && r == NULL);
    d = ashr_desc_default();
    d.samples = 3;
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_RANGE);
    d = ashr_desc_default();
    d.background[1] = (float)NAN;
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_RANGE);
    d = ashr_desc_default();
    d.allocator.alloc = c_alloc; /* half an allocator */
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_RANGE && r == NULL);
    d = ashr_desc_default();
    d.width = d.height = 16;
    d.samples = 0; /* means 1 */
    ENSURE_ASHR(ashr_create(&d, &r));
    ENSURE(ashr_samples(r) == 1);
    ashr_destroy(r);
    ashr_destroy(NULL);
}

/* A context that cannot be made: far wider than OSMesa's maximum (16384 with llvmpipe). */
static void test_context_failure(void)
{
    ashr_desc d = ashr_desc_default();
    ashr_renderer *r = NULL;
    d.width = 100000;
    d.height = 4;
    d.log = log_capture;
    logged[0] = '\0';
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_CONTEXT);
    ENSURE(r == NULL);
    ENSURE_MSG(strstr(logged, "100000") != NULL, "message: '%s'", logged);
    d.width = d.height = 100000; /* 40 GB: refused before anything is allocated */
    ENSURE(ashr_create(&d, &r) == ASHR_ERR_CONTEXT);
}

static void test_flat_sheet_region(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 1);
    const uint8_t *img;
    int x, y, x0 = W, y0 = H, x1 = -1, y1 = -1;
    ENSURE(r && make_sheet(&f, 10, 0));
    camera_axis(r, 1, 0);
    ENSURE_ASHR(ashr_begin_frame(r));
    ENSURE_ASHR(ashr_draw_sheet(r, &f.m, NULL));
    ENSURE_ASHR(ashr_end_frame(r));
    img = ashr_pixels(r);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            if (!is_bg(px(img, W, x, y))) {
                if (x < x0) x0 = x;
                if (x > x1) x1 = x;
                if (y < y0) y0 = y;
                if (y > y1) y1 = y;
            }
    ENSURE_MSG(abs(x0 - 80) <= 2 && abs(x1 - 159) <= 2 && abs(y0 - 40) <= 2 && abs(y1 - 119) <= 2,
              "sheet covers x %d..%d, y %d..%d; expected 80..159, 40..119", x0, x1, y0, y1);
    ENSURE(is_bg(px(img, W, 0, 0)) && is_bg(px(img, W, W - 1, H - 1)) && is_bg(px(img, W, 60, 80)));
    ENSURE(px(img, W, 0, 0)[3] == 255 && px(img, W, 120, 80)[3] == 255);
    if (keep_files) ashr_write_png(r, out_path("flat_sheet.png"));
    ashr_destroy(r);
    free_sheet(&f);
}

static void test_front_back(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 1);
    ashr_material white = white_material();
    double top, bottom;
    uint8_t front[4], back[4];
    ENSURE(r && make_sheet(&f, 10, 0));
    /* the same white material on both sides: only the lighting differs */
    camera_axis(r, 1, 0);
    ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, &white); ashr_end_frame(r);
    top = centre_lum(ashr_pixels(r));
    camera_axis(r, -1, 0);
    ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, &white); ashr_end_frame(r);
    bottom = centre_lum(ashr_pixels(r));
    ENSURE_MSG(top > 1.5 * bottom && bottom > 51 + 10, "lit top %.1f, unlit bottom %.1f", top, bottom);
    /* the default material: warm red front seen from +normal, grey-blue back from below */
    camera_axis(r, 1, 0);
    ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, NULL); ashr_end_frame(r);
    memcpy(front, px(ashr_pixels(r), W, W / 2, H / 2), 4);
    camera_axis(r, -1, 0);
    ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, NULL); ashr_end_frame(r);
    memcpy(back, px(ashr_pixels(r), W, W / 2, H / 2), 4);
    ENSURE_MSG(front[0] > front[1] + 60 && front[0] > front[2] + 60, "front %d %d %d", front[0], front[1], front[2]);
    ENSURE_MSG(back[2] > back[0] + 5 && back[2] >= back[1], "back %d %d %d", back[0], back[1], back[2]);
    ashr_destroy(r);
    free_sheet(&f);
}

/* Centroid of the pixels where want(p) holds; returns their count. */
static int centroid(const uint8_t *img, int (*want)(const uint8_t *), double *cx, double *cy)
{
    int x, y, n = 0;
    double sx = 0, sy = 0;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            if (want(px(img, W, x, y))) { n++; sx += x; sy += y; }
    *cx = n ? sx / n : -1;
    *cy = n ? sy / n : -1;
    return n;
}
static int is_green(const uint8_t *p) { return p[1] > 100 && p[1] > 2 * p[0] && p[1] > 2 * p[2]; }
static int is_blue(const uint8_t *p) { return p[2] > 100 && p[2] > 2 * p[0] && p[2] > 2 * p[1]; }

/* Two markers tell a flip, a rotation and a transpose apart: a green box at material corner
   (1,1) must land top right, a blue sphere at (1,0) bottom right (rows are top-down). 1 if
   every draw succeeded. */
static int draw_markers(ashr_renderer *r, const ash_mesh *m)
{
    static const float green[3] = {0, 1, 0}, blue[3] = {0, 0, 1};
    static const double bc[3] = {0.9, 0.9, 0.05}, bh[3] = {0.05, 0.05, 0.05}, sc[3] = {0.9, 0.1, 0.05};
    ash_shape box = box_at(bc, bh, NULL), ball = sphere_at(sc, 0.05);
    body_tris b[2];
    int ok = shape_triangles(&box, 16, &b[0]) + shape_triangles(&ball, 16, &b[1]) == 2;
    ok = ok && ashr_draw_sheet(r, m, NULL) == ASHR_OK && draw_body(r, &b[0], green) == ASHR_OK &&
         draw_body(r, &b[1], blue) == ASHR_OK;
    free_body_tris(&b[0]);
    free_body_tris(&b[1]);
    return ok;
}

static void test_orientation(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 4);
    double gx, gy, bx, by;
    int ng, nb;
    ENSURE(r && make_sheet(&f, 10, 0));
    camera_axis(r, 1, 0);
    ENSURE_ASHR(ashr_begin_frame(r));
    ENSURE(draw_markers(r, &f.m));
    ENSURE_ASHR(ashr_end_frame(r));
    ng = centroid(ashr_pixels(r), is_green, &gx, &gy);
    nb = centroid(ashr_pixels(r), is_blue, &bx, &by);
    /* expected (1 m = 80 px, top faces slightly nearer): green ~ (153, 46), blue ~ (153, 113) */
    ENSURE_MSG(ng > 30 && fabs(gx - 153) < 5 && fabs(gy - 47) < 5, "green box: %d px at (%.1f, %.1f)", ng, gx, gy);
    ENSURE_MSG(nb > 30 && fabs(bx - 153) < 5 && fabs(by - 113) < 5, "blue sphere: %d px at (%.1f, %.1f)", nb, bx, by);
    ENSURE_ASHR(ashr_write_png(r, out_path("orientation.png")));
    ashr_destroy(r);
    free_sheet(&f);
}

/* Counts pixels whose luminance is strictly between background and sheet: edge blends. */
static int count_blended(const uint8_t *img, double lo, double hi)
{
    int k, n = 0;
    double a = lo + 0.1 * (hi - lo), b = hi - 0.1 * (hi - lo);
    for (k = 0; k < W * H; k++) {
        double l = lum(img + 4 * k);
        if (l > a && l < b) n++;
    }
    return n;
}

static void test_msaa_edges(void)
{
    sheet_fx f;
    ashr_material white = white_material();
    int s, blended[2];
    ENSURE(make_sheet(&f, 10, 0));
    for (s = 0; s < 2; s++) {
        ashr_renderer *r = make_renderer(W, H, s ? 4 : 1);
        double sheet;
        ENSURE(r);
        ENSURE_MSG(ashr_samples(r) == (s ? 4 : 1) || (s && ashr_samples(r) >= 2), "samples %d", ashr_samples(r));
        camera_axis(r, 1, 20); /* edges at 20 degrees: every edge pixel is partly covered */
        ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, &white); ashr_end_frame(r);
        sheet = lum(px(ashr_pixels(r), W, W / 2, H / 2));
        blended[s] = count_blended(ashr_pixels(r), 51, sheet);
        if (keep_files) ashr_write_png(r, out_path(s ? "msaa4.png" : "msaa1.png"));
        ashr_destroy(r);
    }
    /* the perimeter is ~320 pixels long */
    ENSURE_MSG(blended[0] == 0 && blended[1] > 150, "blended edge pixels: %d without MSAA, %d with 4x", blended[0], blended[1]);
    {
        ashr_renderer *r = make_renderer(32, 32, 8); /* more than llvmpipe's 4: clamped */
        ENSURE(r && ashr_samples(r) >= 1 && ashr_samples(r) <= 8);
        ENSURE_ASHR(ashr_begin_frame(r));
        ENSURE_ASHR(ashr_end_frame(r));
        ashr_destroy(r);
    }
    free_sheet(&f);
}

/* A refined sheet's mesh has fans at the level borders: rendered from above it has no holes. */
static void test_refined_sheet_no_holes(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 1);
    ashr_material mat = ashr_material_default();
    int x, y, holes = 0;
    ENSURE(r && make_sheet(&f, 10, 2));
    mat.wireframe = 1;
    camera_axis(r, 1, 0);
    ashr_begin_frame(r);
    ENSURE_ASHR(ashr_draw_sheet(r, &f.m, &mat));
    ashr_end_frame(r);
    for (y = 42; y < 118; y++)
        for (x = 82; x < 158; x++) holes += is_bg(px(ashr_pixels(r), W, x, y));
    ENSURE_MSG(holes == 0, "%d background pixels inside the sheet", holes);
    if (keep_files) ashr_write_png(r, out_path("refined_wire.png"));
    ashr_destroy(r);
    free_sheet(&f);
}

static void test_wireframe(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 1);
    ashr_material mat = ashr_material_default();
    int pass, k, dark[2];
    ENSURE(r && make_sheet(&f, 10, 0));
    camera_axis(r, 1, 0);
    for (pass = 0; pass < 2; pass++) {
        mat.wireframe = pass;
        mat.wire_rgb[0] = mat.wire_rgb[1] = mat.wire_rgb[2] = 0;
        ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, &mat); ashr_end_frame(r);
        dark[pass] = 0;
        for (k = 0; k < W * H; k++) {
            const uint8_t *p = ashr_pixels(r) + 4 * k;
            dark[pass] += p[0] < 8 && p[1] < 8 && p[2] < 8;
        }
    }
    /* 10 + 10 grid lines and 9 diagonals, each ~80 px */
    ENSURE_MSG(dark[0] == 0 && dark[1] > 1000, "black pixels: %d without, %d with the overlay", dark[0], dark[1]);
    ashr_destroy(r);
    free_sheet(&f);
}

/* Each obstacle shape, as the core tessellates it (ash_body_triangles) and the tools draw it
   (ashr_draw_triangles), viewed from above shows its +z-facing part lit by the key light; a
   triangle list is lit on the side seen whichever way it winds (flat, two-sided lighting),
   so both windings of a quad are lit too. The sphere fills its outline. */
static void test_body_shapes_drawn(void)
{
    static const float white[3] = {0.9f, 0.9f, 0.9f};
    static const double c[3] = {0.5, 0.5, 0.0}, half[3] = {0.25, 0.25, 0.25};
    static const float quad_ccw[12] = {0.2f, 0.2f, 0, 0.8f, 0.2f, 0, 0.8f, 0.8f, 0, 0.2f, 0.8f, 0};
    static const float quad_cw[12] = {0.2f, 0.2f, 0, 0.2f, 0.8f, 0, 0.8f, 0.8f, 0, 0.8f, 0.2f, 0};
    double rot[9], a = 30 * 3.14159265 / 180;
    ash_shape shapes[6];
    body_tris b[6];
    ashr_renderer *r = make_renderer(W, H, 1);
    int shape;
    ENSURE(r);
    /* the box turned 30 degrees about z: its axes are the columns */
    rot[0] = cos(a); rot[1] = -sin(a); rot[2] = 0;
    rot[3] = sin(a); rot[4] = cos(a); rot[5] = 0;
    rot[6] = 0; rot[7] = 0; rot[8] = 1;
    shapes[0] = sphere_at(c, 0.3);
    shapes[1] = box_at(c, half, NULL);
    shapes[2] = box_at(c, half, rot);
    shapes[3] = round_at(ASH_SHAPE_CYLINDER, c, 0.25, 0.3, NULL);   /* z from -0.3 to 0.3 */
    shapes[4] = round_at(ASH_SHAPE_CYLINDER, c, 0.2, 0.3, Z_TO_X);  /* x from 0.2 to 0.8 */
    shapes[5] = round_at(ASH_SHAPE_CAPSULE, c, 0.2, 0.3, Z_TO_X);
    for (shape = 0; shape < 6; shape++) ENSURE_MSG(shape_triangles(&shapes[shape], shape == 0 ? 32 : 24, &b[shape]), "shape %d", shape);
    camera_axis(r, 1, 0);
    for (shape = 0; shape < 8; shape++) {
        const uint8_t *p;
        ashr_begin_frame(r);
        if (shape < 6) ENSURE_ASHR(draw_body(r, &b[shape], white));
        else ENSURE_ASHR(ashr_draw_plane(r, shape == 6 ? quad_ccw : quad_cw, white));
        ashr_end_frame(r);
        p = px(ashr_pixels(r), W, W / 2, H / 2);
        ENSURE_MSG(lum(p) > 180, "shape %d: centre luminance %.1f (%d %d %d)", shape, lum(p), p[0], p[1], p[2]);
        if (shape == 0) {
            /* the sphere's outline: radius 0.3 m at 2 m is ~24.6 px */
            ENSURE(!is_bg(px(ashr_pixels(r), W, W / 2 + 22, H / 2)) && is_bg(px(ashr_pixels(r), W, W / 2 + 27, H / 2)));
            ENSURE(!is_bg(px(ashr_pixels(r), W, W / 2, H / 2 - 22)) && is_bg(px(ashr_pixels(r), W, W / 2, H / 2 - 27)));
        }
    }
    for (shape = 0; shape < 6; shape++) free_body_tris(&b[shape]);
    ashr_destroy(r);
}

static void test_draw_errors(void)
{
    static const float e[3] = {0, 0, 1}, t[3] = {0, 0, 0}, up[3] = {0, 1, 0}, rgb[3] = {1, 1, 1};
    static const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const uint32_t bad[3] = {0, 1, 3}, good[3] = {0, 1, 2};
    sheet_fx f;
    ashr_renderer *r = make_renderer(32, 32, 1);
    float nan3[3] = {0, (float)NAN, 0};
    ashr_material mat = ashr_material_default();
    ENSURE(r && make_sheet(&f, 4, 0));
    ENSURE(ashr_draw_sheet(r, &f.m, NULL) == ASHR_ERR_STATE);
    ENSURE(ashr_end_frame(r) == ASHR_ERR_STATE);
    ENSURE(ashr_set_camera(r, e, e, up, 40, 0.1f, 10) == ASHR_ERR_RANGE);
    ENSURE(ashr_set_camera(r, e, t, e, 40, 0.1f, 10) == ASHR_ERR_RANGE); /* up along the view */
    ENSURE(ashr_set_camera(r, e, t, up, 180, 0.1f, 10) == ASHR_ERR_RANGE);
    ENSURE(ashr_set_camera(r, e, t, up, 40, 0, 10) == ASHR_ERR_RANGE);
    ENSURE(ashr_set_camera(r, nan3, t, up, 40, 0.1f, 10) == ASHR_ERR_RANGE);
    ENSURE(strlen(ashr_last_error(r)) > 0);
    ENSURE(ashr_set_light(r, 3, e, rgb) == ASHR_ERR_RANGE);
    ENSURE(ashr_set_light(r, ASHR_LIGHT_KEY, t, rgb) == ASHR_ERR_RANGE);
    ENSURE_ASHR(ashr_set_light(r, ASHR_LIGHT_AMBIENT, NULL, rgb));
    ENSURE_ASHR(ashr_begin_frame(r));
    ENSURE(ashr_draw_sheet(r, NULL, NULL) == ASHR_ERR_NULL);
    mat.shininess = 200; /* GL would raise GL_INVALID_VALUE */
    ENSURE(ashr_draw_sheet(r, &f.m, &mat) == ASHR_ERR_RANGE);
    mat = ashr_material_default();
    mat.front_rgb[2] = (float)NAN;
    ENSURE(ashr_draw_sheet(r, &f.m, &mat) == ASHR_ERR_RANGE);
    ENSURE(ashr_draw_triangles(r, pos, 3, bad, 1, rgb) == ASHR_ERR_RANGE);
    ENSURE_MSG(strstr(ashr_last_error(r), "index 3") != NULL, "%s", ashr_last_error(r));
    ENSURE(ashr_draw_triangles(r, pos, 3, bad, -1, rgb) == ASHR_ERR_RANGE);
    ENSURE(ashr_draw_triangles(r, pos, 3, good, 1, nan3) == ASHR_ERR_RANGE);
    ENSURE_MSG(strstr(ashr_last_error(r), "rgb") != NULL, "%s", ashr_last_error(r));
    ENSURE(ashr_draw_triangles(r, pos, 2, good, 1, rgb) == ASHR_ERR_RANGE); /* index 2 of 2 vertices */
    ENSURE(ashr_draw_triangles(r, pos, 3, bad, 0, rgb) == ASHR_OK);         /* nothing to draw */
    {
        float quad[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
        quad[10] = (float)INFINITY;
        ENSURE(ashr_draw_plane(r, quad, rgb) == ASHR_ERR_RANGE);
        ENSURE(ashr_draw_plane(r, quad, NULL) == ASHR_ERR_NULL);
    }
    ENSURE_ASHR(ashr_end_frame(r));
    ashr_destroy(r);
    free_sheet(&f);
}

/* Every draw and setting call fed NULL, NaN, infinities, negative and huge values, and calls
   out of order: each is refused with its code, and the frame drawn around the refused calls is
   exactly the frame drawn without them (the renderer's state did not change). */
static void test_bad_input_keeps_the_frame(void)
{
    static const float e[3] = {0.5f, -1.5f, 1.5f}, t[3] = {0.5f, 0.5f, 0}, up[3] = {0, 0, 1}, rgb[3] = {0.3f, 0.6f, 0.9f};
    static const double c[3] = {0.5, 0.5, 0.1}, half[3] = {0.1, 0.1, 0.1}, o[3] = {0.5, 0.5, 0}, big[3] = {0.6, 0.6, 0.6};
    static const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const float quad[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    static const uint32_t idx[3] = {0, 1, 2};
    const float nanf_ = (float)NAN, inf = (float)INFINITY;
    float bad3[3][3], badtri[9], corners[12];
    sheet_fx f;
    ashr_renderer *r = make_renderer(48, 32, 1);
    uint8_t *ref = (uint8_t *)malloc(48 * 32 * 4);
    ash_shape box_s = box_at(c, half, NULL), ball_s = sphere_at(o, 0.15), big_s = box_at(o, big, NULL);
    body_tris box, ball, big_box;
    ash_mesh bm;
    ashr_material mat;
    int pass, k, tried = 0;
    ENSURE(r && ref && make_sheet(&f, 4, 1));
    ENSURE(shape_triangles(&box_s, 12, &box) && shape_triangles(&ball_s, 12, &ball) && shape_triangles(&big_s, 12, &big_box));
    for (k = 0; k < 3; k++) { bad3[0][k] = bad3[1][k] = bad3[2][k] = 0.2f; }
    bad3[0][1] = nanf_; bad3[1][2] = inf; bad3[2][0] = -inf;
    for (pass = 0; pass < 2; pass++) {
#define REFUSED(call, code) do { if (pass) { ashr_result r_ = (call); ENSURE_MSG(r_ == (code), "%s: %s, expected %s", #call, \
        ashr_result_string(r_), ashr_result_string(code)); tried++; } } while (0)
        /* before the frame: camera and lights (they take effect at begin_frame) */
        ENSURE_ASHR(ashr_set_camera(r, e, t, up, 40, 0.1f, 10));
        for (k = 0; k < 3; k++) {
            REFUSED(ashr_set_camera(r, bad3[k], t, up, 40, 0.1f, 10), ASHR_ERR_RANGE);
            REFUSED(ashr_set_camera(r, e, bad3[k], up, 40, 0.1f, 10), ASHR_ERR_RANGE);
            REFUSED(ashr_set_camera(r, e, t, bad3[k], 40, 0.1f, 10), ASHR_ERR_RANGE);
            REFUSED(ashr_set_light(r, ASHR_LIGHT_KEY, bad3[k], rgb), ASHR_ERR_RANGE);
            REFUSED(ashr_set_light(r, ASHR_LIGHT_FILL, up, bad3[k]), ASHR_ERR_RANGE);
            REFUSED(ashr_set_light(r, ASHR_LIGHT_AMBIENT, NULL, bad3[k]), ASHR_ERR_RANGE);
        }
        REFUSED(ashr_set_camera(NULL, e, t, up, 40, 0.1f, 10), ASHR_ERR_NULL);
        REFUSED(ashr_set_camera(r, NULL, t, up, 40, 0.1f, 10), ASHR_ERR_NULL);
        REFUSED(ashr_set_camera(r, e, NULL, up, 40, 0.1f, 10), ASHR_ERR_NULL);
        REFUSED(ashr_set_camera(r, e, t, NULL, 40, 0.1f, 10), ASHR_ERR_NULL);
        REFUSED(ashr_set_camera(r, e, t, up, nanf_, 0.1f, 10), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, inf, 0.1f, 10), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, -40, 0.1f, 10), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, 40, -0.1f, 10), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, 40, 0.1f, 0.05f), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, 40, 0.1f, inf), ASHR_ERR_RANGE);
        REFUSED(ashr_set_camera(r, e, t, up, 40, 1e-30f, 1e30f), ASHR_OK); /* huge but valid */
        if (pass) ENSURE_ASHR(ashr_set_camera(r, e, t, up, 40, 0.1f, 10));
        REFUSED(ashr_set_light(NULL, ASHR_LIGHT_KEY, up, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_set_light(r, ASHR_LIGHT_KEY, NULL, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_set_light(r, ASHR_LIGHT_KEY, up, NULL), ASHR_ERR_NULL);
        REFUSED(ashr_set_light(r, -1, up, rgb), ASHR_ERR_RANGE);
        REFUSED(ashr_set_light(r, 1000000, up, rgb), ASHR_ERR_RANGE);
        /* drawing outside a frame */
        REFUSED(ashr_end_frame(r), ASHR_ERR_STATE);
        REFUSED(ashr_draw_triangles(r, tri, 3, idx, 1, rgb), ASHR_ERR_STATE);
        REFUSED(draw_body(r, &box, rgb), ASHR_ERR_STATE);
        REFUSED(ashr_draw_plane(r, quad, rgb), ASHR_ERR_STATE);
        REFUSED(ashr_draw_sheet(r, &f.m, NULL), ASHR_ERR_STATE);
        REFUSED(ashr_begin_frame(NULL), ASHR_ERR_NULL);
        if (pass) { /* begin inside a frame starts it again: what was drawn is gone */
            ENSURE_ASHR(ashr_begin_frame(r));
            ENSURE_ASHR(draw_body(r, &big_box, rgb));
        }
        ENSURE_ASHR(ashr_begin_frame(r));
        ENSURE_ASHR(ashr_draw_sheet(r, &f.m, NULL));
        /* inside the frame */
        REFUSED(ashr_draw_sheet(NULL, &f.m, NULL), ASHR_ERR_NULL);
        bm = f.m; bm.vertex_count = -1;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_RANGE);
        bm = f.m; bm.triangle_count = -5;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_RANGE);
        bm = f.m; bm.triangle_count = INT_MAX;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_RANGE);
        bm = f.m; bm.vertex_count = 2;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_RANGE); /* indices past the vertices */
        bm = f.m; bm.positions = NULL;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_NULL);
        bm = f.m; bm.indices = NULL;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_NULL);
        bm = f.m; bm.normals = NULL;
        REFUSED(ashr_draw_sheet(r, &bm, NULL), ASHR_ERR_NULL);
        mat = ashr_material_default(); mat.specular = -0.5f;
        REFUSED(ashr_draw_sheet(r, &f.m, &mat), ASHR_ERR_RANGE);
        mat = ashr_material_default(); mat.shininess = inf;
        REFUSED(ashr_draw_sheet(r, &f.m, &mat), ASHR_ERR_RANGE);
        mat = ashr_material_default(); mat.wire_rgb[0] = -inf;
        REFUSED(ashr_draw_sheet(r, &f.m, &mat), ASHR_ERR_RANGE);
        memcpy(badtri, tri, sizeof tri); badtri[4] = nanf_;
        REFUSED(ashr_draw_triangles(r, badtri, 3, idx, 1, rgb), ASHR_ERR_RANGE);
        badtri[4] = inf;
        REFUSED(ashr_draw_triangles(r, badtri, 3, idx, 1, rgb), ASHR_ERR_RANGE);
        REFUSED(ashr_draw_triangles(NULL, tri, 3, idx, 1, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_draw_triangles(r, NULL, 3, idx, 1, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_draw_triangles(r, tri, 3, NULL, 1, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_draw_triangles(r, tri, 3, idx, 1, NULL), ASHR_ERR_NULL);
        REFUSED(ashr_draw_triangles(r, tri, -3, idx, 1, rgb), ASHR_ERR_RANGE);
        REFUSED(ashr_draw_triangles(r, tri, 3, idx, INT_MAX, rgb), ASHR_ERR_RANGE);
        for (k = 0; k < 3; k++) {
            /* a bad vertex first, in the middle and last of a body's triangles: every one is checked */
            int v = k == 0 ? 0 : k == 1 ? 3 * box.n / 2 : 3 * box.n - 1;
            float keep[3];
            REFUSED(ashr_draw_triangles(r, tri, 3, idx, 1, bad3[k]), ASHR_ERR_RANGE);
            REFUSED(ashr_draw_plane(r, quad, bad3[k]), ASHR_ERR_RANGE);
            REFUSED(draw_body(r, &box, bad3[k]), ASHR_ERR_RANGE);
            memcpy(keep, box.pos + 3 * v, sizeof keep);
            memcpy(box.pos + 3 * v, bad3[k], sizeof keep);
            REFUSED(draw_body(r, &box, rgb), ASHR_ERR_RANGE);
            memcpy(box.pos + 3 * v, keep, sizeof keep);
        }
        REFUSED(ashr_draw_triangles(r, box.pos, 3 * box.n - 1, box.idx, box.n, rgb), ASHR_ERR_RANGE); /* the last index */
        for (k = 0; k < 12; k++) corners[k] = (float)(k % 3 == 2 ? 0 : (k / 3) % 2);
        corners[7] = nanf_;
        REFUSED(ashr_draw_plane(r, corners, rgb), ASHR_ERR_RANGE);
        REFUSED(ashr_draw_plane(r, NULL, rgb), ASHR_ERR_NULL);
        REFUSED(ashr_draw_plane(NULL, corners, rgb), ASHR_ERR_NULL);
        ENSURE_ASHR(draw_body(r, &box, rgb));
        ENSURE_ASHR(draw_body(r, &ball, rgb));
        REFUSED(ashr_end_frame(NULL), ASHR_ERR_NULL);
        ENSURE_ASHR(ashr_end_frame(r));
        if (!pass) {
            int drawn = 0;
            memcpy(ref, ashr_pixels(r), 48 * 32 * 4);
            for (k = 0; k < 48 * 32; k++) drawn += !is_bg(ref + 4 * k);
            ENSURE_MSG(drawn > 100, "only %d of 1536 pixels drawn: the reference frame shows nothing", drawn);
        }
        else ENSURE_MSG(memcmp(ref, ashr_pixels(r), 48 * 32 * 4) == 0, "the frame around the refused calls differs");
#undef REFUSED
    }
    ENSURE(ashr_pixels(NULL) == NULL && ashr_samples(NULL) == 0);
    ENSURE(ashr_write_png(NULL, out_path("x.png")) == ASHR_ERR_NULL);
    ENSURE(ashr_write_png(r, NULL) == ASHR_ERR_NULL);
    ENSURE(ashr_write_png(r, "/nonexistent-dir/x.png") == ASHR_ERR_IO);
    tried += 3;
    test_note("%d bad renderer calls refused with their codes; the frame is bit-identical", tried);
    free_body_tris(&box);
    free_body_tris(&ball);
    free_body_tris(&big_box);
    free(ref);
    ashr_destroy(r);
    free_sheet(&f);
}

/* The functions without GL: images, maps, grids, exports, video; NULL, bad sizes, bad files. */
static void test_bad_input_images_and_exports(void)
{
    static uint8_t img[16 * 16 * 4];
    const uint8_t *imgs[2];
    uint8_t *back = NULL, lv[4] = {0, 1, 2, 1}, out[64 * 48 * 4];
    int w = 0, h = 0, rect[4], tried = 0;
    sheet_fx f;
    ash_mesh bm;
    ashr_video *v = NULL;
    const char *junk = out_path("junk.png");
    FILE *fp;
    ENSURE(make_sheet(&f, 3, 0));
    imgs[0] = imgs[1] = img;
#define REFUSED(call, code) do { ashr_result r_ = (call); ENSURE_MSG(r_ == (code), "%s: %s, expected %s", #call, \
        ashr_result_string(r_), ashr_result_string(code)); tried++; } while (0)
    REFUSED(ashr_png_write(NULL, img, 16, 16, 64), ASHR_ERR_NULL);
    REFUSED(ashr_png_write(out_path("a.png"), NULL, 16, 16, 64), ASHR_ERR_NULL);
    REFUSED(ashr_png_write(out_path("a.png"), img, 0, 16, 64), ASHR_ERR_RANGE);
    REFUSED(ashr_png_write(out_path("a.png"), img, 16, -1, 64), ASHR_ERR_RANGE);
    REFUSED(ashr_png_write(out_path("a.png"), img, 16, 16, 63), ASHR_ERR_RANGE); /* stride < 4 w */
    REFUSED(ashr_png_write(out_path("a.png"), img, INT_MAX, INT_MAX, INT_MAX), ASHR_ERR_RANGE);
    REFUSED(ashr_png_write("/nonexistent-dir/a.png", img, 16, 16, 64), ASHR_ERR_IO);
    REFUSED(ashr_png_read(NULL, &back, &w, &h, NULL), ASHR_ERR_NULL);
    REFUSED(ashr_png_read(junk, NULL, &w, &h, NULL), ASHR_ERR_NULL);
    REFUSED(ashr_png_read("/nonexistent-dir/a.png", &back, &w, &h, NULL), ASHR_ERR_IO);
    fp = fopen(junk, "wb");
    ENSURE(fp != NULL);
    fputs("\x89PNG\r\n\x1a\n this is not really a PNG", fp);
    fclose(fp);
    REFUSED(ashr_png_read(junk, &back, &w, &h, NULL), ASHR_ERR_PNG);
    ENSURE(back == NULL);
    ashr_png_free(NULL, 0, 0, NULL);
    REFUSED(ashr_refinement_map_rect(0, 2, 64, 48, 1, rect), ASHR_ERR_RANGE);
    REFUSED(ashr_refinement_map_rect(2, 2, 2, 2, 1, rect), ASHR_ERR_RANGE);
    REFUSED(ashr_refinement_map(NULL, 2, 2, NULL, 0, 2, 64, 48, out, 0), ASHR_ERR_NULL);
    REFUSED(ashr_refinement_map(lv, 2, 2, NULL, 0, 2, 64, 48, NULL, 0), ASHR_ERR_NULL);
    REFUSED(ashr_refinement_map(lv, 2, 2, NULL, 3, 2, 64, 48, out, 0), ASHR_ERR_NULL); /* springs NULL, count 3 */
    REFUSED(ashr_refinement_map(lv, -2, 2, NULL, 0, 2, 64, 48, out, 0), ASHR_ERR_RANGE);
    REFUSED(ashr_refinement_map(lv, 2, 2, NULL, 0, 11, 64, 48, out, 0), ASHR_ERR_RANGE);
    REFUSED(ashr_refinement_map(lv, 2, 2, NULL, 0, -1, 64, 48, out, 0), ASHR_ERR_RANGE);
    REFUSED(ashr_refinement_map(lv, 2, 2, NULL, 0, 2, 0, 48, out, 0), ASHR_ERR_RANGE);
    REFUSED(ashr_compose_grid(NULL, 2, 16, 16, 2, out), ASHR_ERR_NULL);
    REFUSED(ashr_compose_grid(imgs, 2, 16, 16, 2, NULL), ASHR_ERR_NULL);
    REFUSED(ashr_compose_grid(imgs, 0, 16, 16, 2, out), ASHR_ERR_RANGE);
    REFUSED(ashr_compose_grid(imgs, 2, 16, 16, 0, out), ASHR_ERR_RANGE);
    REFUSED(ashr_compose_grid(imgs, 2, -16, 16, 2, out), ASHR_ERR_RANGE);
    REFUSED(ashr_write_obj(NULL, &f.m), ASHR_ERR_NULL);
    REFUSED(ashr_write_obj(out_path("a.obj"), NULL), ASHR_ERR_NULL);
    REFUSED(ashr_write_ply(NULL, &f.m), ASHR_ERR_NULL);
    REFUSED(ashr_write_ply(out_path("a.ply"), NULL), ASHR_ERR_NULL);
    bm = f.m; bm.vertex_count = -1;
    REFUSED(ashr_write_obj(out_path("a.obj"), &bm), ASHR_ERR_RANGE);
    REFUSED(ashr_write_ply(out_path("a.ply"), &bm), ASHR_ERR_RANGE);
    bm = f.m; bm.vertex_count = 2; /* indices past the vertices */
    REFUSED(ashr_write_obj(out_path("a.obj"), &bm), ASHR_ERR_RANGE);
    REFUSED(ashr_write_ply(out_path("a.ply"), &bm), ASHR_ERR_RANGE);
    REFUSED(ashr_write_obj("/nonexistent-dir/a.obj", &f.m), ASHR_ERR_IO);
    REFUSED(ashr_write_ply("/nonexistent-dir/a.ply", &f.m), ASHR_ERR_IO);
    REFUSED(ashr_video_open(NULL, 16, 16, 30, NULL, &v), ASHR_ERR_NULL);
    REFUSED(ashr_video_open(out_path("a.mp4"), 16, 16, 30, NULL, NULL), ASHR_ERR_NULL);
    REFUSED(ashr_video_open(out_path("a.mp4"), 0, 16, 30, NULL, &v), ASHR_ERR_RANGE);
    REFUSED(ashr_video_open(out_path("a.mp4"), 16, 16, 0, NULL, &v), ASHR_ERR_RANGE);
    REFUSED(ashr_video_open(out_path("a.mp4"), 16, 16, -30, NULL, &v), ASHR_ERR_RANGE);
    ENSURE(v == NULL);
    REFUSED(ashr_video_write(NULL, img), ASHR_ERR_NULL);
#undef REFUSED
    test_note("%d bad image, export and video calls refused with their codes", tried);
    free_sheet(&f);
}

/* Draws the frame of test_allocation_failure_everywhere; each draw's result into rs. */
enum { ALLOC_BODIES = 5 };

/* The obstacles of that frame, each with more triangles than the last, so that the scratch
   grows at every one: a box (12), a cylinder (64 around: 384), a capsule (32: 1088), spheres
   (64: 2176; 256: 8704). 0 if one could not be made. */
static int alloc_bodies(body_tris b[ALLOC_BODIES])
{
    static const double c[3] = {0.5, 0.5, 0.1}, o[3] = {0, 0, 0}, half[3] = {0.1, 0.1, 0.1};
    ash_shape sh[ALLOC_BODIES];
    static const int seg[ALLOC_BODIES] = {12, 64, 32, 64, 256};
    int k, ok = 1;
    sh[0] = box_at(c, half, NULL);
    sh[1] = round_at(ASH_SHAPE_CYLINDER, c, 0.05, 0.15, NULL);
    sh[2] = round_at(ASH_SHAPE_CAPSULE, c, 0.05, 0.15, Z_TO_X);
    sh[3] = sphere_at(c, 0.2);
    sh[4] = sphere_at(o, 0.1);
    for (k = 0; k < ALLOC_BODIES; k++) ok &= shape_triangles(&sh[k], seg[k], &b[k]);
    for (k = 1; ok && k < ALLOC_BODIES; k++) ok = b[k].n > b[k - 1].n;
    return ok;
}

static void alloc_frame(ashr_renderer *r, const ash_mesh *m, const body_tris b[ALLOC_BODIES], ashr_result rs[7])
{
    static const float rgb[3] = {0.8f, 0.8f, 0.2f};
    static const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const uint32_t idx[3] = {0, 1, 2};
    int k;
    rs[0] = ashr_draw_sheet(r, m, NULL);
    rs[1] = ashr_draw_triangles(r, tri, 3, idx, 1, rgb);
    for (k = 0; k < ALLOC_BODIES; k++) rs[2 + k] = draw_body(r, &b[k], rgb);
}

/* Allocation failing at every allocation of a renderer's life: create, a frame with every kind
   of draw, and reading a PNG back. Each failing call returns NOMEM, the renderer stays usable
   (its next frame is the reference frame, bit for bit), and nothing is left allocated. */
static void test_allocation_failure_everywhere(void)
{
    sheet_fx f;
    uint8_t *ref = (uint8_t *)malloc(48 * 32 * 4), *img = NULL;
    const char *png = out_path("alloc.png");
    int n, k, done = 0, failures = 0, w, h;
    ashr_result res, rs[7];
    ashr_renderer *r = NULL;
    ashr_desc d = ashr_desc_default();
    counting cnt = {0, 0, -1};
    body_tris b[ALLOC_BODIES];
    ENSURE(ref && make_sheet(&f, 4, 1));
    ENSURE(alloc_bodies(b));
    d.width = 48; d.height = 32; d.samples = 1;
    memcpy(d.background, BG, sizeof BG);
    ENSURE_ASHR(ashr_create(&d, &r)); /* the reference, with the default allocator */
    ENSURE_ASHR(ashr_begin_frame(r));
    alloc_frame(r, &f.m, b, rs);
    ENSURE_ASHR(ashr_end_frame(r));
    for (k = 0; k < 7; k++) ENSURE_ASHR(rs[k]);
    memcpy(ref, ashr_pixels(r), 48 * 32 * 4);
    ashr_destroy(r);
    d.allocator.alloc = c_alloc; d.allocator.free = c_free; d.allocator.user = &cnt;
    for (n = 0; n < 1000 && !done; n++) {
        int failed = 0;
        r = NULL;
        cnt.calls = 0; cnt.fail_at = n; cnt.live = 0;
        res = ashr_create(&d, &r);
        if (res != ASHR_OK) {
            ENSURE_MSG(res == ASHR_ERR_NOMEM && r == NULL && cnt.live == 0, "create failing at allocation %d: %s, %lu bytes live",
                      n, ashr_result_string(res), (unsigned long)cnt.live);
            failures++;
            continue;
        }
        ENSURE_ASHR(ashr_begin_frame(r));
        alloc_frame(r, &f.m, b, rs);
        ENSURE_ASHR(ashr_end_frame(r));
        for (k = 0; k < 7; k++) {
            ENSURE_MSG(rs[k] == ASHR_OK || rs[k] == ASHR_ERR_NOMEM, "draw %d: %s", k, ashr_result_string(rs[k]));
            failed += rs[k] != ASHR_OK;
        }
        if (failed) failures++;
        else done = 1;
        cnt.fail_at = -1; /* memory is back: the whole frame again */
        ENSURE_ASHR(ashr_begin_frame(r));
        alloc_frame(r, &f.m, b, rs);
        ENSURE_ASHR(ashr_end_frame(r));
        for (k = 0; k < 7; k++) ENSURE_ASHR(rs[k]);
        ENSURE_MSG(memcmp(ashr_pixels(r), ref, 48 * 32 * 4) == 0, "allocation %d failing: the next frame differs", n);
        ashr_destroy(r);
        ENSURE_MSG(cnt.live == 0, "allocation %d failing: %lu bytes still live", n, (unsigned long)cnt.live);
    }
    ENSURE_MSG(done, "never got through");
    ENSURE_ASHR(ashr_png_write(png, ref, 48, 32, 48 * 4)); /* read back, failing at each allocation */
    for (k = 0; k < 100; k++) {
        cnt.calls = 0; cnt.fail_at = k; cnt.live = 0;
        res = ashr_png_read(png, &img, &w, &h, &d.allocator);
        if (res == ASHR_OK) break;
        ENSURE_MSG(res == ASHR_ERR_NOMEM && img == NULL && cnt.live == 0, "png_read failing at allocation %d: %s", k, ashr_result_string(res));
        failures++;
    }
    ENSURE(res == ASHR_OK && w == 48 && h == 32 && memcmp(img, ref, 48 * 32 * 4) == 0);
    ashr_png_free(img, w, h, &d.allocator);
    ENSURE(cnt.live == 0);
    test_note("%d injected allocation failures (%d in a renderer's create and frame, %d in a PNG read): each NOMEM, "
              "no leak, the next frame bit-identical", failures, failures - k, k);
    for (k = 0; k < ALLOC_BODIES; k++) free_body_tris(&b[k]);
    free(ref);
    free_sheet(&f);
}

/* Two renderers, interleaved: each keeps its own context, buffer and clear colour. */
static void test_two_renderers(void)
{
    ashr_desc d = ashr_desc_default();
    ashr_renderer *a = NULL, *b = NULL;
    d.width = d.height = 16;
    d.background[0] = 1; d.background[1] = 0; d.background[2] = 0;
    ENSURE_ASHR(ashr_create(&d, &a));
    d.background[0] = 0; d.background[2] = 1;
    d.samples = 1;
    ENSURE_ASHR(ashr_create(&d, &b));
    ashr_begin_frame(a); ashr_end_frame(a);
    ashr_begin_frame(b); ashr_end_frame(b);
    ENSURE(ashr_pixels(a)[0] == 255 && ashr_pixels(a)[2] == 0);
    ENSURE(ashr_pixels(b)[0] == 0 && ashr_pixels(b)[2] == 255);
    ashr_destroy(a);
    ENSURE_ASHR(ashr_begin_frame(b));
    ENSURE_ASHR(ashr_end_frame(b));
    ENSURE(ashr_pixels(b)[2] == 255);
    ashr_destroy(b);
}

static void test_allocator(void)
{
    static const float rgb[3] = {1, 1, 1};
    static const double c[3] = {0.5, 0.5, 0};
    ash_shape ball = sphere_at(c, 0.2);
    body_tris b[3];
    counting cnt = {0, 0, -1};
    ashr_desc d = ashr_desc_default();
    ashr_renderer *r = NULL;
    int k;
    for (k = 0; k < 3; k++) ENSURE(shape_triangles(&ball, 8 << k, &b[k])); /* 8, 16, 32 around */
    d.width = d.height = 32;
    d.allocator.alloc = c_alloc;
    d.allocator.free = c_free;
    d.allocator.user = &cnt;
    ENSURE_ASHR(ashr_create(&d, &r));
    ashr_begin_frame(r);
    for (k = 0; k < 2; k++) { /* the scratch vertices, then the scratch indices, fail to grow */
        cnt.calls = 0;
        cnt.fail_at = k;
        ENSURE(draw_body(r, &b[1], rgb) == ASHR_ERR_NOMEM);
    }
    cnt.fail_at = -1;
    for (k = 0; k < 3; k++) ENSURE_ASHR(draw_body(r, &b[k], rgb)); /* grows the scratch */
    ashr_end_frame(r);
    for (k = 0; k < 3; k++) free_body_tris(&b[k]);
    ENSURE(cnt.live > 0);
    ashr_destroy(r);
    ENSURE_MSG(cnt.live == 0, "%lu bytes still live", (unsigned long)cnt.live);
    for (k = 0; k < 2; k++) { /* the renderer, then its colour buffer, fails */
        cnt.calls = 0;
        cnt.fail_at = k;
        ENSURE(ashr_create(&d, &r) == ASHR_ERR_NOMEM && r == NULL);
        ENSURE(cnt.live == 0);
    }
}

static void test_png_roundtrip(void)
{
    sheet_fx f;
    ashr_renderer *r = make_renderer(W, H, 4);
    uint8_t *img = NULL, small[3 * 32], *back = NULL;
    int w, h, k, y;
    ENSURE(r && make_sheet(&f, 10, 0));
    camera_axis(r, 1, 0);
    ashr_begin_frame(r); ENSURE(draw_markers(r, &f.m)); ashr_end_frame(r);
    ENSURE_ASHR(ashr_write_png(r, out_path("roundtrip.png")));
    ENSURE_ASHR(ashr_png_read(out_path("roundtrip.png"), &img, &w, &h, NULL));
    ENSURE(w == W && h == H);
    ENSURE(memcmp(img, ashr_pixels(r), (size_t)W * H * 4) == 0);
    ashr_png_free(img, w, h, NULL);
    /* a 5 x 3 image whose rows are 32 bytes apart, the last 12 of each garbage */
    for (k = 0; k < 3 * 32; k++) small[k] = (uint8_t)(k * 7 + 3); /* alpha varies: an RGBA file */
    ENSURE_ASHR(ashr_png_write(out_path("stride.png"), small, 5, 3, 32));
    ENSURE_ASHR(ashr_png_read(out_path("stride.png"), &back, &w, &h, NULL));
    ENSURE(w == 5 && h == 3);
    for (y = 0; y < 3; y++) ENSURE(memcmp(back + 20 * y, small + 32 * y, 20) == 0);
    ashr_png_free(back, w, h, NULL);
    ENSURE(ashr_png_write(out_path("x.png"), small, 5, 3, 19) == ASHR_ERR_RANGE);
    ENSURE(ashr_png_read("/nonexistent/dir/x.png", &back, &w, &h, NULL) == ASHR_ERR_IO && back == NULL);
    ENSURE(ashr_png_write("/nonexistent/dir/x.png", small, 5, 3, 32) == ASHR_ERR_IO);
    ENSURE(ashr_write_obj(out_path("notpng.obj"), &f.m) == ASHR_OK);
    ENSURE(ashr_png_read(out_path("notpng.obj"), &back, &w, &h, NULL) == ASHR_ERR_PNG && back == NULL);
    ashr_destroy(r);
    free_sheet(&f);
}

static void test_obj_export(void)
{
    sheet_fx f;
    FILE *in;
    char line[256];
    int nv = 0, nvn = 0, nvt = 0, nf = 0, bad = 0;
    ENSURE(make_sheet(&f, 10, 2));
    ENSURE(f.m.triangle_count > 2 * 81); /* refined: more than the 10 x 10 grid's triangles */
    ENSURE_ASHR(ashr_write_obj(out_path("sheet.obj"), &f.m));
    ENSURE((in = fopen(out_path("sheet.obj"), "r")) != NULL);
    while (fgets(line, sizeof line, in)) {
        unsigned a[9];
        float x, y, z;
        if (sscanf(line, "v %f %f %f", &x, &y, &z) == 3) {
            /* %.9g round-trips floats exactly */
            bad += nv >= f.m.vertex_count || x != f.m.positions[3 * nv] || z != f.m.positions[3 * nv + 2];
            nv++;
        } else if (!strncmp(line, "vn ", 3)) nvn++;
        else if (!strncmp(line, "vt ", 3)) nvt++;
        else if (!strncmp(line, "f ", 2)) {
            int ok = sscanf(line, "f %u/%u/%u %u/%u/%u %u/%u/%u", a, a + 1, a + 2, a + 3, a + 4, a + 5, a + 6, a + 7, a + 8) == 9;
            int k;
            for (k = 0; ok && k < 3; k++)
                ok = a[3 * k] == a[3 * k + 1] && a[3 * k] == a[3 * k + 2] && nf < f.m.triangle_count &&
                     a[3 * k] == f.m.indices[3 * nf + k] + 1;
            bad += !ok;
            nf++;
        }
    }
    fclose(in);
    ENSURE_MSG(nv == f.m.vertex_count && nvn == nv && nvt == nv && nf == f.m.triangle_count && bad == 0,
              "v %d vn %d vt %d f %d (mesh %d, %d), %d bad lines", nv, nvn, nvt, nf, f.m.vertex_count, f.m.triangle_count, bad);
    free_sheet(&f);
}

static void test_ply_export(void)
{
    sheet_fx f;
    FILE *in;
    char line[256];
    int nv = -1, nf = -1, has_level = 0, body = 0, vlines = 0, flines = 0, bad = 0, in_header = 1;
    ENSURE(make_sheet(&f, 10, 2));
    ENSURE_ASHR(ashr_write_ply(out_path("sheet.ply"), &f.m));
    ENSURE((in = fopen(out_path("sheet.ply"), "r")) != NULL);
    ENSURE(fgets(line, sizeof line, in) && !strcmp(line, "ply\n"));
    while (fgets(line, sizeof line, in)) {
        if (in_header) {
            sscanf(line, "element vertex %d", &nv);
            sscanf(line, "element face %d", &nf);
            has_level |= !strcmp(line, "property uchar level\n");
            in_header = strcmp(line, "end_header\n") != 0;
            continue;
        }
        if (body < nv) {
            float v[8];
            unsigned level;
            bad += sscanf(line, "%f %f %f %f %f %f %f %f %u", v, v + 1, v + 2, v + 3, v + 4, v + 5, v + 6, v + 7, &level) != 9 ||
                   level != f.m.levels[body] || v[6] != f.m.uvs[2 * body];
            vlines++;
        } else {
            unsigned n, a, b, c;
            int t = body - nv;
            bad += sscanf(line, "%u %u %u %u", &n, &a, &b, &c) != 4 || n != 3 || t >= f.m.triangle_count ||
                   a != f.m.indices[3 * t] || c != f.m.indices[3 * t + 2];
            flines++;
        }
        body++;
    }
    fclose(in);
    ENSURE_MSG(nv == f.m.vertex_count && nf == f.m.triangle_count && has_level, "header: %d vertices, %d faces", nv, nf);
    ENSURE_MSG(vlines == nv && flines == nf && bad == 0, "%d vertex lines, %d face lines, %d bad", vlines, flines, bad);
    free_sheet(&f);
}

static void test_level_palette(void)
{
    uint8_t a[3], b[3];
    int l, m;
    for (l = 0; l <= 10; l++) {
        ashr_level_colour(l, a);
        for (m = 0; m < l; m++) {
            ashr_level_colour(m, b);
            ENSURE(!same_rgb(a, b));
            ENSURE_MSG(lum(a) < lum(b), "level %d not darker than level %d", l, m);
        }
    }
    ashr_level_colour(-3, a); ashr_level_colour(0, b); ENSURE(same_rgb(a, b));
    ashr_level_colour(42, a); ashr_level_colour(10, b); ENSURE(same_rgb(a, b));
    ashr_level_colour(0, a);
    ENSURE(lum(a) > 240); /* level 0 light */
}

/* The map of a sheet refined by hand: every cell's pixels must mostly show the colour of its
   level in ash_get_cell_levels (springs cross some of them), and never another level's. */
static void test_refinement_map(void)
{
    enum { MW = 420, MH = 320 };
    static uint8_t img[MW * MH * 4];
    static int match[64 * 64], other[64 * 64], total[64 * 64];
    sheet_fx f;
    uint8_t *levels;
    ash_spring *springs;
    size_t ns;
    int cw, ch, rc[4], x, y, l, worst = 1000, i, maxl;
    uint8_t c0[3];
    ENSURE(make_sheet(&f, 10, 2));
    /* and a level-1 strip off the diagonal, so a flip or transpose of the map is seen */
    ENSURE_OK(ash_refine_region(f.s, 0.7, 0.75, 0.95, 0.8, 1));
    ENSURE_OK(ash_get_cell_levels(f.s, NULL, 0, &cw, &ch));
    ENSURE(cw <= 64 && ch <= 64);
    levels = (uint8_t *)malloc((size_t)cw * ch);
    ns = ash_get_springs(f.s, NULL, 0);
    springs = (ash_spring *)malloc(ns * sizeof *springs);
    ENSURE(levels && springs);
    ENSURE_OK(ash_get_cell_levels(f.s, levels, (size_t)cw * ch, &cw, &ch));
    ENSURE(ash_get_springs(f.s, springs, ns) == ns);
    /* the hand refinement: the centre cell at level 2, a corner cell at level 0 */
    ENSURE(levels[(ch / 2) * cw + cw / 2] == 2 && levels[0] == 0 && levels[cw * ch - 1] == 0);
    ENSURE(levels[(int)(0.78 * ch) * cw + (int)(0.85 * cw)] == 1 && levels[(int)(0.95 * ch) * cw + (int)(0.78 * cw)] == 0);
    maxl = ash_get_desc(f.s).max_level;
    ENSURE_ASHR(ashr_refinement_map(levels, cw, ch, springs, ns, maxl, MW, MH, img, 1));
    ENSURE_ASHR(ashr_refinement_map_rect(cw, ch, MW, MH, 1, rc));
    ENSURE(rc[2] - rc[0] == rc[3] - rc[1]); /* square cells, square domain */
    memset(match, 0, sizeof match); memset(other, 0, sizeof other); memset(total, 0, sizeof total);
    for (y = rc[1]; y < rc[3]; y++)
        for (x = rc[0]; x < rc[2]; x++) {
            /* the documented mapping: u to the right, v up */
            double u = (x + 0.5 - rc[0]) / (rc[2] - rc[0]), v = (rc[3] - (y + 0.5)) / (rc[3] - rc[1]);
            int ci = (int)(u * cw), cj = (int)(v * ch), k = cj * cw + ci;
            const uint8_t *p = px(img, MW, x, y);
            total[k]++;
            for (l = 0; l <= 10; l++) {
                uint8_t c[3];
                ashr_level_colour(l, c);
                if (same_rgb(p, c)) { if (l == levels[k]) match[k]++; else other[k]++; }
            }
        }
    for (i = 0; i < cw * ch; i++) {
        ENSURE_MSG(other[i] == 0, "cell %d (level %d) shows another level's colour", i, levels[i]);
        if (100 * match[i] / total[i] < worst) worst = 100 * match[i] / total[i];
    }
    ENSURE_MSG(worst >= 25, "a cell shows its level's colour in only %d%% of its pixels", worst);
    ashr_level_colour(0, c0);
    ENSURE(same_rgb(px(img, MW, rc[0] + 2, rc[3] - 4), c0) || same_rgb(px(img, MW, rc[0] + 4, rc[3] - 2), c0));
    /* the springs: the row of level-0 masses at v = 1/9 is a dark line between masses */
    {
        int row = (int)floor(rc[3] - (1.0 / 9.0) * (rc[3] - rc[1])), dark = 0, n = 0;
        for (x = rc[0] + 5; x < rc[0] + (rc[2] - rc[0]) / 3; x++, n++) dark += lum(px(img, MW, x, row)) < lum(c0) - 60;
        ENSURE_MSG(dark == n, "%d of %d pixels of a spring line are dark", dark, n);
    }
    /* the legend: a swatch of each level 0..max_level and dark text, right of the plot */
    for (l = 0; l <= maxl; l++) {
        uint8_t c[3];
        int n = 0;
        ashr_level_colour(l, c);
        for (y = 0; y < MH; y++)
            for (x = rc[2] + 2; x < MW; x++) n += same_rgb(px(img, MW, x, y), c);
        ENSURE_MSG(n >= 50, "legend swatch of level %d: %d pixels", l, n);
    }
    {
        int ink = 0;
        for (y = 0; y < MH; y++)
            for (x = rc[2] + 2; x < MW; x++) ink += lum(px(img, MW, x, y)) < 60;
        ENSURE_MSG(ink > 4 * 60, "legend text: %d dark pixels", ink);
    }
    if (keep_files) ashr_png_write(out_path("refinement_map.png"), img, MW, MH, MW * 4);
    ENSURE(ashr_refinement_map(levels, cw, ch, springs, ns, 11, MW, MH, img, 1) == ASHR_ERR_RANGE);
    ENSURE(ashr_refinement_map(levels, cw, ch, springs, ns, 3, 20, 20, img, 1) == ASHR_ERR_RANGE);
    ENSURE(ashr_refinement_map(levels, cw, ch, NULL, 5, 3, MW, MH, img, 1) == ASHR_ERR_NULL);
    free(levels);
    free(springs);
    free_sheet(&f);
}

static void test_compose_grid(void)
{
    uint8_t tiles[3][4 * 3 * 4], out[8 * 6 * 4];
    const uint8_t *list[3];
    static const uint8_t want[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
    int t, k, x, y;
    for (t = 0; t < 3; t++) {
        for (k = 0; k < 12; k++) { memcpy(tiles[t] + 4 * k, want[t], 3); tiles[t][4 * k + 3] = 255; }
        list[t] = tiles[t];
    }
    ENSURE_ASHR(ashr_compose_grid(list, 3, 4, 3, 2, out));
    for (y = 0; y < 6; y++)
        for (x = 0; x < 8; x++) ENSURE_MSG(same_rgb(px(out, 8, x, y), want[(y / 3) * 2 + x / 4]), "pixel %d %d", x, y);
    ENSURE(ashr_compose_grid(list, 0, 4, 3, 2, out) == ASHR_ERR_RANGE);
}

static void test_video(void)
{
    enum { VW = 65, VH = 48 }; /* odd width: padded to even by ffmpeg's filter */
    static uint8_t frame[VW * VH * 4];
    ashr_video *v = NULL;
    ashr_result res;
    FILE *f;
    long size;
    int k, i;
    ENSURE(ashr_video_open("/nonexistent/dir/x.mp4", VW, VH, 10, NULL, &v) != ASHR_OK && v == NULL);
    res = ashr_video_open(out_path("clip.mp4"), VW, VH, 10, NULL, &v);
    if (res == ASHR_ERR_UNAVAILABLE) {
        ENSURE(system("command -v ffmpeg >/dev/null 2>&1") != 0); /* popen is compiled in here */
        test_note("ffmpeg not found: video skipped");
        return;
    }
    ENSURE_ASHR(res);
    for (k = 0; k < 10; k++) {
        for (i = 0; i < VW * VH; i++) {
            frame[4 * i] = (uint8_t)(25 * k); frame[4 * i + 1] = (uint8_t)i; frame[4 * i + 2] = 128; frame[4 * i + 3] = 255;
        }
        ENSURE_ASHR(ashr_video_write(v, frame));
    }
    ENSURE_ASHR(ashr_video_close(v));
    ENSURE((f = fopen(out_path("clip.mp4"), "rb")) != NULL);
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fclose(f);
    ENSURE_MSG(size > 500, "clip.mp4 is %ld bytes", size);
}

/* Timing of the brief's case: 1024 x 768, 4x MSAA, a 73 x 73 mesh (5329 vertices, 10368
   triangles), made wavy so it is not a trivial plane; and PNG writing of that frame. The sheet
   is 73 x 73 at level 0 rather than start_level 3 (the same mesh size), because start_level 3
   currently trips the assertion undo_n < undo_cap in ash_create. */
static void test_timing(void)
{
    sheet_fx f;
    ashr_desc d = ashr_desc_default();
    ashr_renderer *r = NULL;
    int k, frames = 10, bgpix = 0;
    double t0, t_frame, t_png;
    float eye[3] = {0.5f, -0.5f, 0.9f}, at[3] = {0.5f, 0.5f, 0}, up[3] = {0, 0, 1};
    ENSURE(make_sheet(&f, 73, 0));
    ENSURE(f.m.vertex_count == 73 * 73);
    for (k = 0; k < f.m.vertex_count; k++) {
        float *p = f.m.positions + 3 * k, *n = f.m.normals + 3 * k;
        double dx = 0.72 * cos(9 * p[0]) * cos(7 * p[1]), dy = -0.56 * sin(9 * p[0]) * sin(7 * p[1]);
        double len = sqrt(1 + dx * dx + dy * dy);
        p[2] = 0.08f * (float)(sin(9 * p[0]) * cos(7 * p[1]));
        n[0] = (float)(-dx / len); n[1] = (float)(-dy / len); n[2] = (float)(1 / len);
    }
    d.width = 1024; d.height = 768; d.samples = 4;
    ENSURE_ASHR(ashr_create(&d, &r));
    ashr_set_camera(r, eye, at, up, 45, 0.05f, 20);
    ashr_begin_frame(r); ashr_draw_sheet(r, &f.m, NULL); ashr_end_frame(r); /* warm-up */
    t0 = now_s();
    for (k = 0; k < frames; k++) {
        ENSURE_ASHR(ashr_begin_frame(r));
        ENSURE_ASHR(ashr_draw_sheet(r, &f.m, NULL));
        ENSURE_ASHR(ashr_end_frame(r));
    }
    t_frame = (now_s() - t0) / frames;
    t0 = now_s();
    for (k = 0; k < 3; k++) ENSURE_ASHR(ashr_write_png(r, out_path("timing.png")));
    t_png = (now_s() - t0) / 3;
    for (k = 0; k < 1024 * 768; k++) {
        const uint8_t *p = ashr_pixels(r) + 4 * k;
        bgpix += p[0] == 235 && p[1] == 235 && p[2] == 235; /* default background 0.92 */
    }
    ENSURE_MSG(bgpix < 1024 * 768 * 3 / 5, "the sheet covers little of the frame (%d background pixels)", bgpix);
    test_note("1024x768 %dx MSAA frame of a 73x73 mesh: %.1f ms", ashr_samples(r), 1e3 * t_frame);
    test_note("PNG write of that frame (level 1, SUB): %.1f ms", 1e3 * t_png);
    ENSURE(t_frame < 1.0);
    ashr_destroy(r);
    free_sheet(&f);
}

TEST_SUITE(render)
{
    TEST(test_result_strings);
    TEST(test_create_errors);
    TEST(test_context_failure);
    TEST(test_flat_sheet_region);
    TEST(test_front_back);
    TEST(test_orientation);
    TEST(test_msaa_edges);
    TEST(test_refined_sheet_no_holes);
    TEST(test_wireframe);
    TEST(test_body_shapes_drawn);
    TEST(test_draw_errors);
    TEST(test_bad_input_keeps_the_frame);
    TEST(test_bad_input_images_and_exports);
    TEST(test_allocation_failure_everywhere);
    TEST(test_two_renderers);
    TEST(test_allocator);
    TEST(test_png_roundtrip);
    TEST(test_obj_export);
    TEST(test_ply_export);
    TEST(test_level_palette);
    TEST(test_refinement_map);
    TEST(test_compose_grid);
    TEST(test_video);
    TEST(test_timing);
}
