/* ash_scene.h - v0.1 - scene files for adaptive_sheet.h: parse, validate, override, build

   A scene file says everything one simulation needs: the sheet, the solver, the refinement
   settings, clamps, hand refinement, obstacles, the camera, what to run and what to write.
   The paper's figures, the tests and the benchmark read the same files (examples/NAME.ini), so a
   parameter lives in exactly one place.

   Do this:
       #define ASHS_IMPLEMENTATION
   before you include this file in *one* C or C++ file. The sheet's implementation is a
   separate define (ADAPTIVE_SHEET_IMPLEMENTATION); [hull] and [obj] obstacles need the sheet
   built with -DASH_USE_CCD. Link with -linih (pkg-config name "inih").

   WHY INI AND INIH  A scene is a flat list of named numbers with a few repeated groups (one
     [box] per box): INI says exactly that, has comments, and diffs well. inih is a small,
     long-fuzzed parser that is packaged everywhere (libinih-dev) and has no dependencies;
     JSON has no comments, TOML and YAML parsers are ten times the code, and a scripting
     language would make a scene a program. inih only splits lines into section, key and value:
     this file checks every line itself first (length, NUL bytes, brackets) so that each error
     says file, line, column and what was expected, and then checks every value against a
     table of keys, types, units and ranges before anything is built.

   QUICK START
       ashs_scene *sc;
       ashs_error err;
       ashs_world w;
       if (ashs_load("examples/fig6_cup.ini", &sc, &err) != ASHS_OK) { puts(err.text); ... }
       ashs_set(sc, "sheet.nx", "20");            // what --set sheet.nx=20 does
       if (ashs_build(sc, NULL, &w) != ASHS_OK) { puts(w.error); ... }
       for (k = 0; k < sc->run.steps; k++) ash_step(w.sheet);
       ashs_world_free(&w);
       ashs_free(sc);

   THE FORMAT  (units: metres, kilograms, seconds, newtons, degrees; defaults in brackets are
   those of ash_desc_default() unless said otherwise)
     Lines are `key = value`, `[section]` or comments (`;` or `#` at the start of a line, `;`
     after a space inside a line). Keys and sections are lower case. A list may go on over
     indented continuation lines. Numbers are decimal (1, -2.5, 3e-4) or a fraction (1/60);
     NaN and infinity are refused. Vectors are numbers separated by spaces or commas. Booleans
     are true/false, yes/no, on/off, 1/0. A line may hold at most 196 characters (inih's line
     buffer is 200 bytes), a file at most 1 MiB. A key may be given once per section.
     Repeated sections ([clamp] [refine] and the obstacles) each start a new item; each takes
     `enabled = false` to leave it out (handy from the command line).

     [scene]      name (the file's base name), description
     [sheet]      required. These three sections hold the sheet's settings: each key but
     [solver]     four is a field of ash_desc, and its type, unit, default, range and meaning
     [adaptivity] come from the library's table of desc fields (ash_desc_field_at), so they
                  are written down once: `ash_run --keys` prints them (examples/README-scenes.md
                  shows the same table). What scene files add to the desc: ny defaults to nx;
                  size ([sheet]): side lengths, one number for a square or two (1 m);
                  axis_u, axis_v need only be non-zero and not parallel (they are
                  normalised); feature_refinement ([adaptivity]): refine within this distance
                  of thin obstacle features, 0 = off (0 m); gust, gust_period ([sheet]): the
                  wind (desc.wind) varies by +-gust of itself, a front every gust_period
                  seconds carried downwind at its speed (0, 1 s); and narrower ranges than the
                  library checks (nx, ny 2..4096, at most 2^30 grid nodes at max_level, finite
                  sizes). The library's own rules across fields (start_level <= max_level,
                  unsplit_angle < split_angle with coarsen on, the stability bound of the
                  explicit integrators) are checked by ash_desc_check and reported at the key
                  they name.
     [clamp]      i, j: a level-0 index, `last`, `all` or a range `a..b` (`0..last`); required.
                  path: none | line | circle (none); line: path_velocity (0 0 0 m/s); circle:
                  path_radius (m, required), path_frequency (1 Hz), path_normal (0 0 1); the
                  point starts on its path: a circle is centred path_radius from the start
                  along the first in-plane axis. path_start, path_stop: the path moves between
                  these times, stop 0 = never (0 s)
     [refine]     u0 v0 u1 v1: material rectangle in [0,1] (required); level 1..max_level
                  (required): refined by hand at creation (Figure 5's bands)
     obstacles    [box] half_extents (m, required)   [sphere] radius (m, required)
                  [capsule], [cylinder] radius, half_height (m, required; along local z)
                  [plane] normal (0 0 1; solid below), draw_size (drawn square side, 2 m);
                        position is a point on it; a plane is static
                  [hull] points: x y z ... in the object's frame (4..64 points, m)
                  [obj] file: Wavefront OBJ relative to the scene file, each `o`/`g` group one
                        convex part (its faces are kept for drawing); scale (1)
                  [cup] the paper's coffee cup, its base centre at `position`: radius (outer,
                        m), height (m) required; wall thickness (radius / 10), base thickness
                        (= wall), slabs: boxes in the wall ring (24); handle (true):
                        handle_size: side of its square cross-section (1.5 wall),
                        handle_reach: how far it stands out (radius / 2), handle_height: span
                        between its arms (height / 2), handle_angle: azimuth (0 deg)
                  [poles] centres: x y pairs of vertical cylinders (required), radius (m,
                        required), z0 (0 m), z1 (1 m): their bottom and top
                  Common keys: position (0 0 0 m); rotation: axis x y z and angle (0 0 1 0,
                  deg); motion: static | kinematic | dynamic (static); kinematic: path,
                  path_velocity, path_radius, path_frequency, path_normal, path_start,
                  path_stop as for clamps, spin (deg/s) about spin_axis (0 0 1); dynamic:
                  mass (kg, required), inertia (principal moments, kg m^2; box, sphere,
                  capsule and cylinder default to the solid's), velocity (m/s),
                  angular_velocity (deg/s), use_gravity (true); friction_static (0.5),
                  friction_kinetic (0.4), restitution (0); colour (r g b in 0..1 or #rrggbb,
                  0.72 0.72 0.74); segments: facets around round shapes when drawn (48)
     [camera]     eye, target, up (0 0 1), fov (40 deg), near (0.05 m), far (50 m); without
                  [camera] the runner frames the sheet and obstacles from the front and above
     [run]        required. steps (>= 0, required); frame_every: write frame outputs every n
                  steps and after the last (10); outputs: any of shaded map obj ply csv video,
                  or none (csv); fps: video frames per second, a frame every step; 0: real
                  time, 1 / time_step, taking every k-th step when that is above 60 (0)
     [render]     width (800), height (600), samples 0|1|2|4|8 (4), background (0.92 0.92
                  0.92), sheet_front, sheet_back (the renderer's defaults), wireframe (false),
                  light: direction towards the key light (0.35 -0.45 0.82)

   OVERRIDES  ashs_set(scene, "section.key", "value") changes one value as if the file said it
     and re-validates the whole scene (on failure nothing changes). A repeated section is named
     with its 1-based position among its kind: "cylinder.2.radius"; "clamp.key" means the only
     [clamp]. A unique section that the file lacks is created. ashs_set_args applies several at
     once and validates once, so a change that is only valid with another may come first.

   ERRORS  Every call returns an ashs_result. A file that cannot be used yields an ashs_error
     with the file, line (0 for --set overrides), column (0 when it cannot be told) and a
     message, and text = "file:line:column: message". Unknown sections and keys are errors
     that name the nearest valid spelling.

   ONLY WHAT IS USED IS BUILT  No obstacles, no bodies; ashs_build never touches a renderer;
     the explicit and symplectic integrators never reach CHOLMOD.

   THREADS  No globals (inih's own configuration globals are read, never written). A scene
     may be read from several threads; ashs_set and ashs_free need exclusive use.

   REVISIONS  0.1  first version.

   LICENSE  MIT, see the end of the file.
*/
#ifndef ASH_SCENE_H
#define ASH_SCENE_H

#include <stddef.h>
#include <stdint.h>
#include "adaptive_sheet.h"

#define ASHS_VERSION_MAJOR 0
#define ASHS_VERSION_MINOR 1

#ifdef ASHS_STATIC
#define ASHSDEF static
#else
#define ASHSDEF extern
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Result codes and their messages, in one list so they cannot drift apart. */
#define ASHS__RESULTS(X) \
    X(ASHS_OK, "ok") \
    X(ASHS_ERR_NULL, "a required pointer is NULL") \
    X(ASHS_ERR_IO, "a file could not be opened or read") \
    X(ASHS_ERR_SYNTAX, "a line is not [section], key = value or a comment") \
    X(ASHS_ERR_UNKNOWN, "unknown section or key") \
    X(ASHS_ERR_TYPE, "a value has the wrong type") \
    X(ASHS_ERR_RANGE, "a value is out of its allowed range") \
    X(ASHS_ERR_NOT_FINITE, "a value is NaN or infinite") \
    X(ASHS_ERR_DUPLICATE, "a key or section is given twice") \
    X(ASHS_ERR_MISSING, "a required section or key is missing") \
    X(ASHS_ERR_LIMIT, "a line, list or file is too long, or contains a NUL byte") \
    X(ASHS_ERR_NOMEM, "out of memory") \
    X(ASHS_ERR_BUILD, "the library refused the scene")

typedef enum ashs_result {
#define ASHS__ENUM(name, msg) name,
    ASHS__RESULTS(ASHS__ENUM)
#undef ASHS__ENUM
    ASHS_RESULT_COUNT
} ashs_result;

enum {
    ASHS_MAX_LINE = 196,           /* characters per line, without the line break */
    ASHS_MAX_FILE = 1 << 20,       /* bytes per scene file */
    ASHS_MAX_NAME = 64,            /* bytes of a scene name (a description may have 255) */
    ASHS_MAX_PATH = 512,
    ASHS_MAX_HULL_POINTS = 64,     /* [hull]: faces for drawing are found by brute force */
    ASHS_MAX_LIST = 3 * 65536,     /* numbers in one list */
    ASHS_LAST = -1                 /* a clamp index that means nx - 1 or ny - 1 */
};

/* Where and why a scene was refused. */
typedef struct ashs_error {
    ashs_result code;
    char file[ASHS_MAX_PATH];  /* the scene file, "--set" for an override */
    int line, column;          /* 1-based; 0 if unknown */
    char message[512];
    char text[1100];           /* "file:line:column: message" */
} ashs_error;

typedef enum ashs_path_type { ASHS_PATH_NONE = 0, ASHS_PATH_LINE, ASHS_PATH_CIRCLE } ashs_path_type;
typedef enum ashs_motion { ASHS_MOTION_STATIC = 0, ASHS_MOTION_KINEMATIC, ASHS_MOTION_DYNAMIC } ashs_motion;
typedef enum ashs_object_type {
    ASHS_BOX = 0, ASHS_SPHERE, ASHS_CAPSULE, ASHS_CYLINDER, ASHS_PLANE, ASHS_HULL, ASHS_OBJ,
    ASHS_CUP, ASHS_POLES, ASHS_OBJECT_TYPES
} ashs_object_type;

/* Output flags of [run] outputs. Only SHADED and VIDEO need a GL context. */
enum {
    ASHS_OUT_SHADED = 1, ASHS_OUT_MAP = 2, ASHS_OUT_OBJ = 4, ASHS_OUT_PLY = 8,
    ASHS_OUT_CSV = 16, ASHS_OUT_VIDEO = 32,
    ASHS_OUT_NEEDS_GL = ASHS_OUT_SHADED | ASHS_OUT_VIDEO
};

/* A prescribed motion, relative to where the point or body starts. */
typedef struct ashs_path {
    ashs_path_type type;
    double velocity[3];       /* line, m/s */
    double radius;            /* circle, m */
    double frequency;         /* circle, turns per second */
    double normal[3];         /* circle: normal of its plane */
    double start, stop;       /* s: moves while start <= t <= stop; stop 0: for ever */
    double spin, spin_axis[3];/* bodies: deg/s about a world axis */
} ashs_path;

/* [clamp]: the level-0 masses i[0]..i[1] x j[0]..j[1] (ASHS_LAST: the last index). */
typedef struct ashs_clamp {
    int line, enabled;
    int i[2], j[2];
    ashs_path path;
} ashs_clamp;

/* [refine]: a material rectangle refined to level at creation. */
typedef struct ashs_refine {
    int line, enabled;
    double u0, v0, u1, v1;
    int level;
} ashs_refine;

/* A convex part: points in the object's frame and triangles (3 indices each) for drawing. */
typedef struct ashs_part {
    double *points;
    int point_count;
    uint32_t *faces;
    int face_count;
} ashs_part;

/* An obstacle section. Only the fields of its type are meaningful. */
typedef struct ashs_object {
    ashs_object_type type;
    int line, enabled;
    double position[3];
    double rotation[4];       /* axis x y z, angle in degrees, as in the file */
    double quat[4];           /* the same as a unit quaternion w x y z */
    double half_extents[3];   /* box */
    double radius;            /* sphere, capsule, cylinder, cup (outer), poles */
    double half_height;       /* capsule, cylinder */
    double normal[3];         /* plane */
    double draw_size;         /* plane */
    double *list;             /* hull points, poles centres (owned) */
    int list_count;           /* numbers in list */
    ashs_part *parts;         /* hull: 1, obj: one per group (owned) */
    int part_count;
    char file[ASHS_MAX_PATH]; /* obj, as written; resolved against the scene's directory */
    double scale;             /* obj */
    double height, wall, base, handle_size, handle_reach, handle_height, handle_angle; /* cup */
    int slabs, handle;        /* cup */
    double z0, z1;            /* poles */
    ashs_motion motion;
    ashs_path path;           /* kinematic */
    double mass, inertia[3], velocity[3], angular_velocity[3]; /* dynamic; deg/s */
    int use_gravity, inertia_given;
    double friction_static, friction_kinetic, restitution;
    float colour[3];
    int segments;
} ashs_object;

/* The keys of [sheet], [solver] and [adaptivity] that are not ash_desc fields, or are written
   otherwise. Every other key of those sections is a desc field and goes straight into
   scene->desc through the library's table (ash_desc_field_at): read the sheet's settings
   there. */
typedef struct ashs_sheet_cfg {
    double size[2];            /* [sheet] size: side lengths (one number for a square), m */
    double feature_refinement; /* [adaptivity] feature_refinement, m (ash_set_feature_refinement) */
    double gust, gust_period;  /* [sheet] gust (fraction of the wind), gust_period (s): desc.wind_fn */
    int nx, max_level;         /* copies of desc.nx and desc.max_level for older readers */
} ashs_sheet_cfg;

typedef struct ashs_camera {
    int given;                /* 0: the runner frames the scene itself */
    double eye[3], target[3], up[3], fov, near_z, far_z;
} ashs_camera;

typedef struct ashs_run_cfg {
    int steps, frame_every, outputs, fps;
} ashs_run_cfg;

typedef struct ashs_render_cfg {
    int width, height, samples, wireframe;
    float background[3], sheet_front[3], sheet_back[3];
    double light[3];          /* direction towards the key light */
} ashs_render_cfg;

typedef struct ashs__doc ashs__doc;

/* A validated scene. Read the fields freely; change them only through ashs_set. */
typedef struct ashs_scene {
    char name[ASHS_MAX_NAME];
    char description[256];
    char file[ASHS_MAX_PATH];   /* as loaded ("" from memory) */
    char dir[ASHS_MAX_PATH];    /* its directory, for [obj] files */
    ashs_sheet_cfg cfg;
    ash_desc desc;              /* the sheet it builds (clock, log, force: unset) */
    ashs_clamp *clamps;
    int clamp_count;
    ashs_refine *refines;
    int refine_count;
    ashs_object *objects;
    int object_count;
    ashs_camera camera;
    ashs_run_cfg run;
    ashs_render_cfg render;
    ashs_error error;           /* the last failure of ashs_set */
    ashs__doc *doc;             /* the parsed lines, for overrides */
} ashs_scene;

/* What ashs_build makes: the sheet, and the state its paths need (keep the scene alive). */
typedef struct ashs__mover ashs__mover;
typedef struct ashs_world {
    ash_sheet *sheet;
    const ashs_scene *scene;
    int *body_of_object;        /* object index -> body id, -1 if disabled */
    int body_count;
    ashs__mover *movers;        /* path state of clamps and kinematic bodies */
    int mover_count, mover_cap;
    char error[512];
} ashs_world;

/* Hooks passed to the sheet (may be NULL as a whole or field by field). */
typedef struct ashs_build_opts {
    double (*clock)(void *user);  /* seconds, monotonic: Table 1's timings */
    void *clock_user;
    ash_log_fn log;
    void *log_user;
} ashs_build_opts;

/* ---- loading ---- */

/* Reads, parses and validates a scene file. On failure *out is NULL and err (may be NULL)
   says where and why. Errors: NULL, IO, SYNTAX, UNKNOWN, TYPE, RANGE, NOT_FINITE, DUPLICATE,
   MISSING, LIMIT, NOMEM. */
ASHSDEF ashs_result ashs_load(const char *path, ashs_scene **out, ashs_error *err);

/* The same from memory (size bytes, need not end in NUL). name is used in messages;
   base_dir resolves [obj] files, NULL refuses [obj] sections (fuzzing reads no files). */
ASHSDEF ashs_result ashs_load_memory(const void *data, size_t size, const char *name,
                                     const char *base_dir, ashs_scene **out, ashs_error *err);

/* Frees a scene (NULL is ignored). Worlds built from it must be freed first. */
ASHSDEF void ashs_free(ashs_scene *scene);

/* Sets "section.key" or "section.N.key" (N: 1-based among sections of that kind) to value
   and re-validates the scene; on failure the scene is unchanged and scene->error says why.
   Errors: NULL, UNKNOWN, RANGE (no such section N), any error of ashs_load. */
ASHSDEF ashs_result ashs_set(ashs_scene *scene, const char *key, const char *value);

/* ashs_set from one "section.key=value" argument (as after --set). SYNTAX without '='. */
ASHSDEF ashs_result ashs_set_arg(ashs_scene *scene, const char *assignment);

/* Applies n "section.key=value" arguments together and validates the scene once, so their
   order does not matter (a change that is only valid with another, such as a rule that needs
   more sub-steps, can come first). All or nothing: on failure the scene is unchanged and
   scene->error names the failing argument. n = 0 changes nothing. */
ASHSDEF ashs_result ashs_set_args(ashs_scene *scene, const char *const *assignments, int n);

/* The message of the last failed ashs_set ("" if none). */
ASHSDEF const char *ashs_last_error(const ashs_scene *scene);

/* The fixed message of a result code. */
ASHSDEF const char *ashs_result_string(ashs_result r);

/* The section name of an object type ("box", "cup", ...). */
ASHSDEF const char *ashs_object_type_name(ashs_object_type type);

/* Line i (0, 1, ...) of the reference of the [sheet], [solver] and [adaptivity] keys, a
   Markdown table row (section, key, type, unit, default, accepts, what) made from the
   library's desc table (ash_desc_field_at) and this file's own keys of those sections, so the
   documentation cannot drift from the code: writes it into out (cap bytes) and returns 1, or
   returns 0 past the last line. ash_run --keys prints it. */
ASHSDEF int ashs_key_reference_line(int i, char *out, size_t cap);

/* ---- building ---- */

/* Creates the sheet (ash_create with scene->desc and opts' hooks), refines the [refine]
   rectangles, clamps, adds one body per enabled obstacle (body ids in body_of_object) and sets
   feature refinement. The scene must outlive the world. On failure everything is freed and
   out->error says why. Errors: NULL, NOMEM, BUILD (the library's message in out->error). */
ASHSDEF ashs_result ashs_build(const ashs_scene *scene, const ashs_build_opts *opts,
                               ashs_world *out);

/* Destroys the sheet and the path state (NULL or a zeroed world is ignored). */
ASHSDEF void ashs_world_free(ashs_world *world);

/* The world position of level-0 mass (i, j) of the scene's flat sheet at creation. */
ASHSDEF void ashs_rest_position(const ashs_scene *scene, int i, int j, double pos[3]);

/* ---- fuzzing ---- */

/* Parses and validates size bytes as a scene file and frees the result; never reads other
   files, never builds a sheet. Always returns 0 (the libFuzzer convention). */
ASHSDEF int ashs_fuzz_one(const uint8_t *data, size_t size);

#ifdef __cplusplus
}
#endif
#endif /* ASH_SCENE_H */

/* ======================================================================================== */
#ifdef ASHS_IMPLEMENTATION
#ifndef ASHS__IMPLEMENTED
#define ASHS__IMPLEMENTED

#include <ini.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#if defined(ASHS_MALLOC) != defined(ASHS_FREE) || defined(ASHS_MALLOC) != defined(ASHS_REALLOC)
#error "define all of ASHS_MALLOC, ASHS_REALLOC and ASHS_FREE, or none"
#endif
#ifndef ASHS_MALLOC
#include <stdlib.h>
#define ASHS_MALLOC(size) malloc(size)
#define ASHS_REALLOC(ptr, size) realloc(ptr, size)
#define ASHS_FREE(ptr) free(ptr)
#endif

#define ASHS__PI 3.14159265358979323846
#define ASHS__KEY_MAX 32

/* >>util ------------------------------------------------------------------------------- */

ASHSDEF const char *ashs_result_string(ashs_result r)
{
    static const char *const msg[] = {
#define ASHS__MSG(name, text) text,
        ASHS__RESULTS(ASHS__MSG)
#undef ASHS__MSG
    };
    if ((int)r < 0 || (int)r >= ASHS_RESULT_COUNT) return "unknown result";
    return msg[r];
}

/* Copies at most cap - 1 bytes and always terminates (strncpy does neither reliably). */
static void ashs__copy(char *dst, size_t cap, const char *src)
{
    size_t n = strlen(src);
    if (n >= cap) n = cap - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

/* Grows *p to hold at least need elements of elem bytes; sizes are overflow-checked. */
static int ashs__grow(void **p, int *cap, int need, size_t elem)
{
    int ncap = *cap ? *cap : 8;
    void *q;
    if (need <= *cap) return 1;
    while (ncap < need) {
        if (ncap > (1 << 28)) return 0;
        ncap *= 2;
    }
    if ((size_t)ncap > ((size_t)-1) / elem) return 0;
    q = ASHS_REALLOC(*p, (size_t)ncap * elem);
    if (!q) return 0;
    *p = q;
    *cap = ncap;
    return 1;
}

static char ashs__lower(char c) { return (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c; }

/* Edit distance (Levenshtein, case-insensitive) of two short names, for "did you mean". */
static int ashs__distance(const char *a, const char *b)
{
    int row[ASHS__KEY_MAX + 2], i, j, la = (int)strlen(a), lb = (int)strlen(b);
    if (la > ASHS__KEY_MAX || lb > ASHS__KEY_MAX) return 99;
    for (j = 0; j <= lb; j++) row[j] = j;
    for (i = 1; i <= la; i++) {
        int diag = row[0], up;
        row[0] = i;
        for (j = 1; j <= lb; j++) {
            int best = diag + (ashs__lower(a[i - 1]) != ashs__lower(b[j - 1]));
            up = row[j];
            if (up + 1 < best) best = up + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            diag = up;
            row[j] = best;
        }
    }
    return row[lb];
}

/* The closest of names (NULL-terminated, stride bytes apart) to word, or NULL if none is
   close enough to be a likely typo. */
static const char *ashs__nearest(const char *word, const char *const *names, size_t stride)
{
    const char *best = NULL;
    int bestd = 99, limit = (int)strlen(word) / 3 + 1;
    const char *const *p;
    if (limit < 2) limit = 2;
    for (p = names; *p; p = (const char *const *)(const void *)((const char *)p + stride)) {
        int d = ashs__distance(word, *p);
        if (d < bestd) { bestd = d; best = *p; }
    }
    return bestd <= limit ? best : NULL;
}

/* Records the first error only: later ones are usually consequences of it. */
static ashs_result ashs__fail(ashs_error *e, ashs_result code, const char *file, int line, int col,
                              const char *fmt, ...)
{
    va_list ap;
    if (!e || e->code != ASHS_OK) return code;
    e->code = code;
    ashs__copy(e->file, sizeof e->file, file ? file : "");
    e->line = line;
    e->column = col;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
    if (line > 0 && col > 0) snprintf(e->text, sizeof e->text, "%s:%d:%d: %s", e->file, line, col, e->message);
    else if (line > 0) snprintf(e->text, sizeof e->text, "%s:%d: %s", e->file, line, e->message);
    else snprintf(e->text, sizeof e->text, "%s: %s", e->file, e->message);
    return code;
}

static void ashs__clear_error(ashs_error *e)
{
    memset(e, 0, sizeof *e);
    e->code = ASHS_OK;
}

/* >>doc: lines as inih splits them ------------------------------------------------------ */

typedef struct ashs__section {
    char name[ASHS__KEY_MAX];
    int line, col;
} ashs__section;

typedef struct ashs__entry {
    int section;              /* -1: removed by an override */
    char key[ASHS__KEY_MAX];
    char *value;
    int line, col, key_col;   /* line 0: from ashs_set */
    int cont;                 /* an indented continuation of the entry before it */
    char *origin;             /* ashs_set: the "section.key=value" text, for messages */
} ashs__entry;

struct ashs__doc {
    char file[ASHS_MAX_PATH];
    ashs__section *sec;
    int nsec, seccap;
    ashs__entry *ent;
    int nent, entcap;
    /* parse state */
    const char *buf;
    size_t size, pos;
    int line, last_line, ends_in_newline, prev_key, cur_cont, cur_key_col, cur_val_col;
    const char *cur;          /* the raw line being parsed and its length */
    size_t cur_len;
    ashs_error *err;
};

static void ashs__doc_free(ashs__doc *d)
{
    int k;
    if (!d) return;
    for (k = 0; k < d->nent; k++) { ASHS_FREE(d->ent[k].value); ASHS_FREE(d->ent[k].origin); }
    ASHS_FREE(d->ent);
    ASHS_FREE(d->sec);
    ASHS_FREE(d);
}

static char *ashs__strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = (char *)ASHS_MALLOC(n);
    if (p) memcpy(p, s, n);
    return p;
}

static ashs_result ashs__add_section(ashs__doc *d, const char *name, size_t n, int line, int col)
{
    ashs__section *s;
    if (!ashs__grow((void **)&d->sec, &d->seccap, d->nsec + 1, sizeof *d->sec)) return ASHS_ERR_NOMEM;
    s = &d->sec[d->nsec++];
    if (n >= sizeof s->name) n = sizeof s->name - 1;
    memcpy(s->name, name, n);
    s->name[n] = '\0';
    s->line = line;
    s->col = col;
    return ASHS_OK;
}

static ashs_result ashs__add_entry(ashs__doc *d, int sec, const char *key, const char *value, int line,
                                   int col, int key_col, int cont)
{
    ashs__entry *e;
    if (!ashs__grow((void **)&d->ent, &d->entcap, d->nent + 1, sizeof *d->ent)) return ASHS_ERR_NOMEM;
    e = &d->ent[d->nent];
    memset(e, 0, sizeof *e);
    e->value = ashs__strdup(value);
    if (!e->value) return ASHS_ERR_NOMEM;
    d->nent++;
    e->section = sec;
    ashs__copy(e->key, sizeof e->key, key);
    e->line = line;
    e->col = col;
    e->key_col = key_col;
    e->cont = cont;
    return ASHS_OK;
}

/* An error at a line of the file being parsed, with a hint when the file ends inside it. */
static ashs_result ashs__parse_fail(ashs__doc *d, ashs_result code, int col, const char *what)
{
    const char *hint = "";
    if (d->line == d->last_line && !d->ends_in_newline) hint = " (the file ends inside this line: is it truncated?)";
    return ashs__fail(d->err, code, d->file, d->line, col, "%s%s", what, hint);
}

/* Checks the whole buffer before inih sees it: NUL bytes and over-long lines would otherwise
   be cut silently by inih's fixed line buffer. Also counts lines and notes the last newline. */
static ashs_result ashs__prescan(ashs__doc *d)
{
    size_t i, start = 0;
    int line = 1;
    char msg[160];
    for (i = 0; i <= d->size; i++) {
        int end = i == d->size || d->buf[i] == '\n';
        if (i < d->size && d->buf[i] == '\0') {
            d->line = line;
            snprintf(msg, sizeof msg, "a NUL byte (is this a text file?)");
            return ashs__fail(d->err, ASHS_ERR_LIMIT, d->file, line, (int)(i - start) + 1, "%s", msg);
        }
        if (!end) continue;
        {
            size_t len = i - start;
            if (len > 0 && d->buf[i - 1] == '\r') len--;
            if (len > ASHS_MAX_LINE)
                return ashs__fail(d->err, ASHS_ERR_LIMIT, d->file, line, ASHS_MAX_LINE + 1,
                                  "the line has %lu characters; at most %d fit inih's line buffer "
                                  "(continue a long list on indented lines)", (unsigned long)len, ASHS_MAX_LINE);
        }
        if (i < d->size) { line++; start = i + 1; }
    }
    d->ends_in_newline = d->size == 0 || d->buf[d->size - 1] == '\n';
    d->last_line = d->ends_in_newline ? line - 1 : line;
    return ASHS_OK;
}

static int ashs__is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/* "[name]" with an optional comment after it; anything else is reported at its column. */
static ashs_result ashs__section_line(ashs__doc *d, size_t at)
{
    const char *s = d->cur;
    size_t n = d->cur_len, close = at + 1, k;
    while (close < n && s[close] != ']') close++;
    if (close >= n)
        return ashs__parse_fail(d, ASHS_ERR_SYNTAX, (int)n + 1, "expected ']' to close the section name");
    for (k = close + 1; k < n && ashs__is_space(s[k]); k++) {}
    if (k < n && s[k] != ';' && s[k] != '#')
        return ashs__parse_fail(d, ASHS_ERR_SYNTAX, (int)k + 1, "expected the end of the line after ']'");
    if (close == at + 1) return ashs__parse_fail(d, ASHS_ERR_SYNTAX, (int)at + 2, "expected a section name inside '[ ]'");
    if (close - at - 1 >= ASHS__KEY_MAX)
        return ashs__parse_fail(d, ASHS_ERR_UNKNOWN, (int)at + 2, "the section name is too long to be one of this format's");
    d->prev_key = 0;
    if (ashs__add_section(d, s + at + 1, close - at - 1, d->line, (int)at + 2) != ASHS_OK)
        return ashs__fail(d->err, ASHS_ERR_NOMEM, d->file, d->line, 0, "out of memory");
    return ASHS_OK;
}

/* Classifies the raw line the way inih will read it (comment, continuation, section or
   key = value) and checks what inih would only report as "error on line n". */
static ashs_result ashs__classify(ashs__doc *d)
{
    const char *s = d->cur;
    size_t n = d->cur_len, at = 0, k;
    while (at < n && ashs__is_space(s[at])) at++;
    d->cur_cont = 0;
    if (at == n || s[at] == ';' || s[at] == '#') return ASHS_OK;
    if (at > 0 && d->prev_key) { d->cur_cont = 1; d->cur_val_col = (int)at + 1; return ASHS_OK; }
    if (s[at] == '[') return ashs__section_line(d, at);
    for (k = at; k < n && s[k] != '=' && s[k] != ':'; k++)
        if (s[k] == ';' && k > at && ashs__is_space(s[k - 1])) break;
    if (k >= n || s[k] == ';')
        return ashs__parse_fail(d, ASHS_ERR_SYNTAX, (int)at + 1, "expected 'key = value', a [section] or a comment");
    if (k == at) return ashs__parse_fail(d, ASHS_ERR_SYNTAX, (int)at + 1, "expected a key name before '='");
    d->cur_key_col = (int)at + 1;
    for (k++; k < n && ashs__is_space(s[k]); k++) {}
    d->cur_val_col = (int)k + 1;
    d->prev_key = 1;
    return ASHS_OK;
}

/* inih's reader: hands it one line at a time, so the handler always knows the line. */
static char *ashs__reader(char *str, int num, void *stream)
{
    ashs__doc *d = (ashs__doc *)stream;
    size_t e = d->pos, len, copy;
    if (d->err->code != ASHS_OK || d->pos >= d->size) return NULL;
    while (e < d->size && d->buf[e] != '\n') e++;
    len = e - d->pos;
    d->cur = d->buf + d->pos;
    d->cur_len = len > 0 && d->cur[len - 1] == '\r' ? len - 1 : len;
    d->line++;
    d->pos = e < d->size ? e + 1 : e;
    copy = d->cur_len;
    if (num < 3 || copy + 2 > (size_t)num) {
        ashs__parse_fail(d, ASHS_ERR_LIMIT, num, "the line does not fit inih's line buffer");
        return NULL;
    }
    if (ashs__classify(d) != ASHS_OK) return NULL;
    memcpy(str, d->cur, copy);
    str[copy] = '\n';
    str[copy + 1] = '\0';
    return str;
}

/* inih's handler: one call per key = value line and per continuation line. */
static int ashs__handler(void *user, const char *section, const char *name, const char *value)
{
    ashs__doc *d = (ashs__doc *)user;
    ashs_result r;
    (void)section; /* the reader has recorded the sections, with their lines */
    if (d->err->code != ASHS_OK) return 0;
    if (d->nsec == 0) {
        ashs__parse_fail(d, ASHS_ERR_SYNTAX, d->cur_key_col, "a key outside any section: put it under [sheet], [run], ...");
        return 0;
    }
    if (strlen(name) >= ASHS__KEY_MAX) {
        ashs__fail(d->err, ASHS_ERR_UNKNOWN, d->file, d->line, d->cur_key_col, "the key '%.40s...' is too long to be one of this format's", name);
        return 0;
    }
    r = ashs__add_entry(d, d->nsec - 1, name, value, d->line, d->cur_val_col, d->cur_cont ? d->cur_val_col : d->cur_key_col,
                        d->cur_cont);
    if (r != ASHS_OK) { ashs__fail(d->err, r, d->file, d->line, 0, "out of memory"); return 0; }
    return 1;
}

/* Splits buf into sections and entries; the first problem is left in *err. */
static ashs_result ashs__parse(ashs__doc *d, const char *buf, size_t size, ashs_error *err)
{
    int rc;
    d->err = err;
    d->buf = buf;
    d->size = size;
    if (size >= 3 && (unsigned char)buf[0] == 0xEF && (unsigned char)buf[1] == 0xBB && (unsigned char)buf[2] == 0xBF) {
        d->buf += 3; /* a UTF-8 byte order mark: inih would skip it too */
        d->size -= 3;
    }
    if (size > ASHS_MAX_FILE)
        return ashs__fail(err, ASHS_ERR_LIMIT, d->file, 0, 0, "the file has %lu bytes; a scene may have at most %d",
                          (unsigned long)size, ASHS_MAX_FILE);
    if (ashs__prescan(d) != ASHS_OK) return err->code;
    rc = ini_parse_stream(ashs__reader, d, ashs__handler, d);
    if (err->code != ASHS_OK) return err->code;
    if (rc == -2) return ashs__fail(err, ASHS_ERR_NOMEM, d->file, 0, 0, "out of memory in inih");
    if (rc != 0) return ashs__fail(err, ASHS_ERR_SYNTAX, d->file, rc, 0, "inih could not read this line");
    d->buf = NULL;
    d->cur = NULL;
    return ASHS_OK;
}

/* >>values ----------------------------------------------------------------------------- */

typedef enum ashs__type {
    ASHS__INT, ASHS__REAL, ASHS__VEC, ASHS__BOOL, ASHS__ENUM, ASHS__FLAGS, ASHS__STRING,
    ASHS__LIST, ASHS__RANGE, ASHS__COLOUR
} ashs__type;

enum { ASHS__REQUIRED = 1, ASHS__GT = 2 /* lo is excluded */ };

/* One key of a section: where its value goes and what it may be. */
typedef struct ashs__key {
    const char *name;
    ashs__type type;
    int flags;
    int n, nmin;              /* VEC: components (nmin..n accepted); LIST: group size; STRING: cap */
    size_t offset;            /* into the section's struct */
    double lo, hi;            /* per component */
    const char *unit;
    const char *const *names; /* ENUM and FLAGS: NULL-terminated */
    const ash_desc_field *field; /* a desc field's key: the value goes into scene->desc */
} ashs__key;

/* Where a value came from, for messages. */
typedef struct ashs__at {
    const char *file;
    int line, col;
    const char *section, *key;
    const char *origin;       /* the --set text, or NULL */
    int last_unterminated;    /* the file's last line, which has no newline */
} ashs__at;

static ashs_result ashs__vfail(ashs_error *e, ashs_result code, const ashs__at *at, int col_off, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (at->origin) return ashs__fail(e, code, "--set", 0, 0, "%s: %s.%s: %s", at->origin, at->section, at->key, msg);
    return ashs__fail(e, code, at->file, at->line, at->col > 0 ? at->col + col_off : 0, "%s.%s: %s%s", at->section, at->key, msg,
                      at->last_unterminated ? " (the file ends inside this line: is it truncated?)" : "");
}

/* The next token of a list: separated by spaces, tabs or commas. Returns its length. */
static size_t ashs__token(const char *s, size_t *pos)
{
    size_t p = *pos, n = 0;
    while (s[p] && (ashs__is_space(s[p]) || s[p] == ',')) p++;
    *pos = p;
    while (s[p + n] && !ashs__is_space(s[p + n]) && s[p + n] != ',') n++;
    return n;
}

static int ashs__is_nonfinite_word(const char *t, size_t n)
{
    char w[4];
    size_t k, off = (n > 0 && (t[0] == '-' || t[0] == '+'));
    if (n - off < 3) return 0;
    for (k = 0; k < 3; k++) w[k] = ashs__lower(t[off + k]);
    w[3] = '\0';
    return strcmp(w, "nan") == 0 || strcmp(w, "inf") == 0;
}

/* A decimal number, strictly: no hex, no words, nothing after it. */
static int ashs__decimal(const char *t, size_t n, double *out)
{
    char tmp[64], *end;
    size_t k;
    if (n == 0 || n >= sizeof tmp) return 0;
    for (k = 0; k < n; k++)
        if (!((t[k] >= '0' && t[k] <= '9') || t[k] == '.' || t[k] == '-' || t[k] == '+' || t[k] == 'e' || t[k] == 'E')) return 0;
    memcpy(tmp, t, n);
    tmp[n] = '\0';
    errno = 0;
    *out = strtod(tmp, &end);
    if (end != tmp + n) return 0;
    if (errno == ERANGE && fabs(*out) > 1.0) { *out = HUGE_VAL; return 1; } /* caught as not finite */
    return 1;
}

/* One number token: decimal or a fraction p/q. */
static ashs_result ashs__number(ashs_error *e, const ashs__at *at, const char *t, size_t n, int col_off, double *out)
{
    const char *slash = (const char *)memchr(t, '/', n);
    double a, b;
    if (ashs__is_nonfinite_word(t, n))
        return ashs__vfail(e, ASHS_ERR_NOT_FINITE, at, col_off, "'%.*s' is not allowed: NaN and infinity are refused", (int)n, t);
    if (slash) {
        size_t na = (size_t)(slash - t);
        if (!ashs__decimal(t, na, &a) || !ashs__decimal(slash + 1, n - na - 1, &b))
            return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected a number or a fraction p/q, got '%.*s'", (int)n, t);
        if (b == 0) return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "'%.*s' divides by zero", (int)n, t);
        a /= b;
    } else if (!ashs__decimal(t, n, &a)) {
        return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected a number, got '%.*s'", (int)n, t);
    }
    if (!(a == a) || a - a != 0.0)
        return ashs__vfail(e, ASHS_ERR_NOT_FINITE, at, col_off, "'%.*s' is too large for a double", (int)n, t);
    *out = a;
    return ASHS_OK;
}

/* The range a key allows, as text for messages ("> 0 kg", "in 2..4096"). */
static void ashs__range_text(const ashs__key *k, char *out, size_t cap)
{
    const char *u = k->unit ? k->unit : "";
    const char *sp = *u ? " " : "";
    int lo_inf = k->lo <= -1e300, hi_inf = k->hi >= 1e300;
    if (k->type == ASHS__INT) snprintf(out, cap, "in %.0f..%.0f", k->lo, k->hi);
    else if (lo_inf && hi_inf) snprintf(out, cap, "finite");
    else if (hi_inf) snprintf(out, cap, "%s %g%s%s", (k->flags & ASHS__GT) ? ">" : ">=", k->lo, sp, u);
    else if (k->flags & ASHS__GT) snprintf(out, cap, "> %g and <= %g%s%s", k->lo, k->hi, sp, u);
    else snprintf(out, cap, "in %g..%g%s%s", k->lo, k->hi, sp, u);
}

static ashs_result ashs__check_range(ashs_error *e, const ashs__at *at, const ashs__key *k, double v, int col_off)
{
    const char *u = k->unit ? k->unit : "", *sp = *u ? " " : "";
    int low = (k->flags & ASHS__GT) ? !(v > k->lo) : !(v >= k->lo);
    if (!low && v <= k->hi) return ASHS_OK;
    if (k->hi - k->lo <= 1e3) { /* a short interval: say all of it */
        char want[96];
        ashs__range_text(k, want, sizeof want);
        return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "must be %s (got %g)", want, v);
    }
    if (low) return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "must be %s %g%s%s (got %g)", (k->flags & ASHS__GT) ? ">" : ">=", k->lo, sp, u, v);
    return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "must be <= %g%s%s (got %g)", k->hi, sp, u, v);
}

static ashs_result ashs__parse_int(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, int *out)
{
    size_t pos = 0, n = ashs__token(v, &pos), p2;
    long x;
    char tmp[32], *end;
    if (n == 0) return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected an integer, got nothing");
    p2 = pos + n;
    if (ashs__token(v, &p2) != 0) return ashs__vfail(e, ASHS_ERR_TYPE, at, (int)p2, "expected one integer, got '%s'", v);
    if (ashs__is_nonfinite_word(v + pos, n)) return ashs__vfail(e, ASHS_ERR_NOT_FINITE, at, (int)pos, "'%.*s' is not an integer", (int)n, v + pos);
    if (n >= sizeof tmp) return ashs__vfail(e, ASHS_ERR_RANGE, at, (int)pos, "'%.20s...' is too long for an integer", v + pos);
    memcpy(tmp, v + pos, n);
    tmp[n] = '\0';
    errno = 0;
    x = strtol(tmp, &end, 10);
    if (end != tmp + n || (tmp[0] == '+' && n == 1)) return ashs__vfail(e, ASHS_ERR_TYPE, at, (int)pos, "expected an integer, got '%s'", tmp);
    if (errno == ERANGE || x < k->lo || x > k->hi) {
        char want[96];
        ashs__range_text(k, want, sizeof want);
        return ashs__vfail(e, ASHS_ERR_RANGE, at, (int)pos, "must be %s (got %s)", want, tmp);
    }
    *out = (int)x;
    return ASHS_OK;
}

/* nmin..n numbers into out (REAL is VEC with n = 1). One number given for a VEC with nmin 1
   and n 2 fills both (a square "size"). */
static ashs_result ashs__parse_vec(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, double *out)
{
    double tmp[4];
    size_t pos = 0, n;
    int count = 0, j;
    ashs_result r;
    while ((n = ashs__token(v, &pos)) > 0) {
        if (count == k->n)
            return ashs__vfail(e, ASHS_ERR_TYPE, at, (int)pos, "expected %d number%s, got more ('%s')", k->n, k->n > 1 ? "s" : "", v);
        r = ashs__number(e, at, v + pos, n, (int)pos, &tmp[count]);
        if (r != ASHS_OK) return r;
        r = ashs__check_range(e, at, k, tmp[count], (int)pos);
        if (r != ASHS_OK) return r;
        count++;
        pos += n;
    }
    if (count < k->nmin) {
        if (count == 0) return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected %s, got nothing", k->n > 1 ? "numbers" : "a number");
        return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected %d numbers, got %d ('%s')", k->n, count, v);
    }
    for (j = 0; j < k->n; j++) out[j] = tmp[j < count ? j : count - 1];
    return ASHS_OK;
}

static ashs_result ashs__parse_bool(ashs_error *e, const ashs__at *at, const char *v, int *out)
{
    static const char *const yes[] = {"true", "yes", "on", "1"}, *const no[] = {"false", "no", "off", "0"};
    int k;
    for (k = 0; k < 4; k++) {
        if (strcmp(v, yes[k]) == 0) { *out = 1; return ASHS_OK; }
        if (strcmp(v, no[k]) == 0) { *out = 0; return ASHS_OK; }
    }
    return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected true or false, got '%s'", v);
}

static int ashs__name_index(const char *const *names, const char *t, size_t n)
{
    int k;
    for (k = 0; names[k]; k++)
        if (strlen(names[k]) == n && strncmp(names[k], t, n) == 0) return k;
    return -1;
}

/* "expected one of a, b, c; got 'x' (did you mean 'y'?)" */
static ashs_result ashs__name_fail(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *t, size_t n, int col_off)
{
    char list[200] = "", word[ASHS__KEY_MAX];
    const char *near;
    int j;
    for (j = 0; k->names[j]; j++) {
        if (j) strncat(list, ", ", sizeof list - strlen(list) - 1);
        strncat(list, k->names[j], sizeof list - strlen(list) - 1);
    }
    ashs__copy(word, n + 1 < sizeof word ? n + 1 : sizeof word, t);
    near = ashs__nearest(word, k->names, sizeof(const char *));
    if (near) return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected one of %s; got '%.*s' (did you mean '%s'?)", list, (int)n, t, near);
    return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected one of %s; got '%.*s'", list, (int)n, t);
}

static ashs_result ashs__parse_enum(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, int *out)
{
    int idx = ashs__name_index(k->names, v, strlen(v));
    if (idx < 0) return ashs__name_fail(e, at, k, v, strlen(v), 0);
    *out = idx;
    return ASHS_OK;
}

/* Names from k->names as bits; "none" alone is 0. */
static ashs_result ashs__parse_flags(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, int *out)
{
    size_t pos = 0, n;
    int bits = 0;
    if (strcmp(v, "none") == 0) { *out = 0; return ASHS_OK; }
    while ((n = ashs__token(v, &pos)) > 0) {
        int idx = ashs__name_index(k->names, v + pos, n);
        if (idx < 0) return ashs__name_fail(e, at, k, v + pos, n, (int)pos);
        bits |= 1 << idx;
        pos += n;
    }
    if (pos == 0 && !*v) return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected output names or none, got nothing");
    *out = bits;
    return ASHS_OK;
}

static ashs_result ashs__parse_string(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, char *out)
{
    size_t n = strlen(v);
    if (n >= 2 && v[0] == '"' && v[n - 1] == '"') { v++; n -= 2; } /* inih keeps quotes */
    if (n == 0 && (k->flags & ASHS__REQUIRED)) return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected a text, got nothing");
    if (n >= (size_t)k->n) return ashs__vfail(e, ASHS_ERR_LIMIT, at, 0, "is %lu characters long; at most %d", (unsigned long)n, k->n - 1);
    memcpy(out, v, n);
    out[n] = '\0';
    return ASHS_OK;
}

/* One clamp index: a number, "last", "all" or "a..b". */
static ashs_result ashs__index_word(ashs_error *e, const ashs__at *at, const char *t, size_t n, int col_off, int *out)
{
    char tmp[16], *end;
    long x;
    if (n == 4 && strncmp(t, "last", 4) == 0) { *out = ASHS_LAST; return ASHS_OK; }
    if (n == 0 || n >= sizeof tmp) return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected an index, 'last', 'all' or 'a..b'");
    memcpy(tmp, t, n);
    tmp[n] = '\0';
    x = strtol(tmp, &end, 10);
    if (end != tmp + n) return ashs__vfail(e, ASHS_ERR_TYPE, at, col_off, "expected an index, 'last', 'all' or 'a..b', got '%s'", tmp);
    if (x < 0 || x > 65535) return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "index %ld is outside 0..65535", x);
    *out = (int)x;
    return ASHS_OK;
}

static ashs_result ashs__parse_range(ashs_error *e, const ashs__at *at, const char *v, int *out)
{
    const char *dots = strstr(v, "..");
    size_t n = strlen(v);
    ashs_result r;
    if (strcmp(v, "all") == 0) { out[0] = 0; out[1] = ASHS_LAST; return ASHS_OK; }
    if (!dots) {
        r = ashs__index_word(e, at, v, n, 0, &out[0]);
        out[1] = out[0];
        return r;
    }
    r = ashs__index_word(e, at, v, (size_t)(dots - v), 0, &out[0]);
    if (r == ASHS_OK) r = ashs__index_word(e, at, dots + 2, n - (size_t)(dots - v) - 2, (int)(dots - v) + 2, &out[1]);
    return r;
}

static int ashs__hex(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    c = ashs__lower(c);
    return (c >= 'a' && c <= 'f') ? c - 'a' + 10 : -1;
}

/* "#rrggbb" or three numbers in 0..1. */
static ashs_result ashs__parse_colour(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, float *out)
{
    double rgb[3];
    int j;
    ashs_result r;
    if (v[0] == '#') {
        if (strlen(v) != 7) return ashs__vfail(e, ASHS_ERR_TYPE, at, 0, "expected #rrggbb, got '%s'", v);
        for (j = 0; j < 6; j++)
            if (ashs__hex(v[1 + j]) < 0) return ashs__vfail(e, ASHS_ERR_TYPE, at, 1 + j, "expected a hex digit in '%s'", v);
        for (j = 0; j < 3; j++) out[j] = (float)(16 * ashs__hex(v[1 + 2 * j]) + ashs__hex(v[2 + 2 * j])) / 255.0f;
        return ASHS_OK;
    }
    r = ashs__parse_vec(e, at, k, v, rgb);
    if (r != ASHS_OK) return r;
    for (j = 0; j < 3; j++) out[j] = (float)rgb[j];
    return ASHS_OK;
}

/* Appends the numbers of v to a list (hull points, pole centres) of doubles. */
static ashs_result ashs__append_list(ashs_error *e, const ashs__at *at, const ashs__key *k, const char *v, double **list,
                                     int *count, int *cap)
{
    size_t pos = 0, n;
    while ((n = ashs__token(v, &pos)) > 0) {
        double x;
        ashs_result r = ashs__number(e, at, v + pos, n, (int)pos, &x);
        if (r == ASHS_OK) r = ashs__check_range(e, at, k, x, (int)pos);
        if (r != ASHS_OK) return r;
        if (*count >= ASHS_MAX_LIST) return ashs__vfail(e, ASHS_ERR_LIMIT, at, (int)pos, "more than %d numbers", ASHS_MAX_LIST);
        if (!ashs__grow((void **)list, cap, *count + 1, sizeof(double))) return ashs__vfail(e, ASHS_ERR_NOMEM, at, 0, "out of memory");
        (*list)[(*count)++] = x;
        pos += n;
    }
    return ASHS_OK;
}

/* >>schema ----------------------------------------------------------------------------- */

#define ASHS__BIG 1e300
#define ASHS__K(name, type, flags, n, nmin, st, field, lo, hi, unit, names) \
    {name, type, flags, n, nmin, offsetof(st, field), lo, hi, unit, names, NULL}
#define ASHS__END {NULL, ASHS__INT, 0, 0, 0, 0, 0, 0, NULL, NULL, NULL}

static const char *const ashs__paths[] = {"none", "line", "circle", NULL};
static const char *const ashs__motions[] = {"static", "kinematic", "dynamic", NULL};
static const char *const ashs__outputs[] = {"shaded", "map", "obj", "ply", "csv", "video", NULL};

typedef ashs_sheet_cfg ashs__cfg;

static const ashs__key ashs__scene_keys[] = {
    ASHS__K("name", ASHS__STRING, 0, ASHS_MAX_NAME, 0, ashs_scene, name, 0, 0, NULL, NULL),
    ASHS__K("description", ASHS__STRING, 0, 256, 0, ashs_scene, description, 0, 0, NULL, NULL),
    ASHS__END};

/* [sheet], [solver] and [adaptivity]: the desc fields' keys come from the library's table
   (ashs__desc_keys); these are the sections' own. */
static const ashs__key ashs__sheet_keys[] = {
    ASHS__K("size", ASHS__VEC, ASHS__GT, 2, 1, ashs__cfg, size, 0, 1e6, "m", NULL),
    ASHS__K("gust", ASHS__REAL, 0, 1, 1, ashs__cfg, gust, 0, 1, "", NULL),
    ASHS__K("gust_period", ASHS__REAL, ASHS__GT, 1, 1, ashs__cfg, gust_period, 0, 1e6, "s", NULL),
    ASHS__END};

static const ashs__key ashs__solver_keys[] = {ASHS__END};

static const ashs__key ashs__adapt_keys[] = {
    ASHS__K("feature_refinement", ASHS__REAL, 0, 1, 1, ashs__cfg, feature_refinement, 0, 1e3, "m", NULL),
    ASHS__END};

/* The reference of those own keys (ashs_key_reference_line): default and doc. */
static const char *const ashs__own_key_docs[][3] = {
    {"size", "1", "side lengths size_x, size_y: one number for a square, or two"},
    {"gust", "0", "gusts: the wind's speed varies by this fraction of itself, a front moving downwind at it (desc.wind_fn)"},
    {"gust_period", "1", "seconds from one gust to the next"},
    {"feature_refinement", "0", "refine leaf cells within this distance of thin obstacle features; 0: off"},
};

/* The path keys, shared by clamps and bodies (whose path is a member of another struct). */
#define ASHS__PATH_KEYS(st, p) \
    ASHS__K("path", ASHS__ENUM, 0, 1, 1, st, p.type, 0, 0, NULL, ashs__paths), \
    ASHS__K("path_velocity", ASHS__VEC, 0, 3, 3, st, p.velocity, -1e6, 1e6, "m/s", NULL), \
    ASHS__K("path_radius", ASHS__REAL, ASHS__GT, 1, 1, st, p.radius, 0, 1e6, "m", NULL), \
    ASHS__K("path_frequency", ASHS__REAL, 0, 1, 1, st, p.frequency, -1e6, 1e6, "Hz", NULL), \
    ASHS__K("path_normal", ASHS__VEC, 0, 3, 3, st, p.normal, -1e6, 1e6, NULL, NULL), \
    ASHS__K("path_start", ASHS__REAL, 0, 1, 1, st, p.start, 0, 1e9, "s", NULL), \
    ASHS__K("path_stop", ASHS__REAL, 0, 1, 1, st, p.stop, 0, 1e9, "s", NULL)

static const ashs__key ashs__clamp_keys[] = {
    ASHS__K("i", ASHS__RANGE, ASHS__REQUIRED, 2, 2, ashs_clamp, i, 0, 0, NULL, NULL),
    ASHS__K("j", ASHS__RANGE, ASHS__REQUIRED, 2, 2, ashs_clamp, j, 0, 0, NULL, NULL),
    ASHS__PATH_KEYS(ashs_clamp, path),
    ASHS__K("enabled", ASHS__BOOL, 0, 1, 1, ashs_clamp, enabled, 0, 0, NULL, NULL),
    ASHS__END};

static const ashs__key ashs__refine_keys[] = {
    ASHS__K("u0", ASHS__REAL, ASHS__REQUIRED, 1, 1, ashs_refine, u0, 0, 1, NULL, NULL),
    ASHS__K("v0", ASHS__REAL, ASHS__REQUIRED, 1, 1, ashs_refine, v0, 0, 1, NULL, NULL),
    ASHS__K("u1", ASHS__REAL, ASHS__REQUIRED, 1, 1, ashs_refine, u1, 0, 1, NULL, NULL),
    ASHS__K("v1", ASHS__REAL, ASHS__REQUIRED, 1, 1, ashs_refine, v1, 0, 1, NULL, NULL),
    ASHS__K("level", ASHS__INT, ASHS__REQUIRED, 1, 1, ashs_refine, level, 1, ASH_MAX_LEVEL, NULL, NULL),
    ASHS__K("enabled", ASHS__BOOL, 0, 1, 1, ashs_refine, enabled, 0, 0, NULL, NULL),
    ASHS__END};

typedef ashs_object ashs__obj;

static const ashs__key ashs__object_keys[] = {
    ASHS__K("position", ASHS__VEC, 0, 3, 3, ashs__obj, position, -1e6, 1e6, "m", NULL),
    ASHS__K("rotation", ASHS__VEC, 0, 4, 4, ashs__obj, rotation, -1e6, 1e6, NULL, NULL),
    ASHS__K("motion", ASHS__ENUM, 0, 1, 1, ashs__obj, motion, 0, 0, NULL, ashs__motions),
    ASHS__PATH_KEYS(ashs__obj, path),
    ASHS__K("spin", ASHS__REAL, 0, 1, 1, ashs__obj, path.spin, -1e6, 1e6, "deg/s", NULL),
    ASHS__K("spin_axis", ASHS__VEC, 0, 3, 3, ashs__obj, path.spin_axis, -1e6, 1e6, NULL, NULL),
    ASHS__K("mass", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, mass, 0, 1e9, "kg", NULL),
    ASHS__K("inertia", ASHS__VEC, 0, 3, 3, ashs__obj, inertia, 0, 1e9, "kg m^2", NULL),
    ASHS__K("velocity", ASHS__VEC, 0, 3, 3, ashs__obj, velocity, -1e6, 1e6, "m/s", NULL),
    ASHS__K("angular_velocity", ASHS__VEC, 0, 3, 3, ashs__obj, angular_velocity, -1e6, 1e6, "deg/s", NULL),
    ASHS__K("use_gravity", ASHS__BOOL, 0, 1, 1, ashs__obj, use_gravity, 0, 0, NULL, NULL),
    ASHS__K("friction_static", ASHS__REAL, 0, 1, 1, ashs__obj, friction_static, 0, 100, NULL, NULL),
    ASHS__K("friction_kinetic", ASHS__REAL, 0, 1, 1, ashs__obj, friction_kinetic, 0, 100, NULL, NULL),
    ASHS__K("restitution", ASHS__REAL, 0, 1, 1, ashs__obj, restitution, 0, 1, NULL, NULL),
    ASHS__K("colour", ASHS__COLOUR, 0, 3, 3, ashs__obj, colour, 0, 1, NULL, NULL),
    ASHS__K("segments", ASHS__INT, 0, 1, 1, ashs__obj, segments, 3, 256, NULL, NULL),
    ASHS__K("enabled", ASHS__BOOL, 0, 1, 1, ashs__obj, enabled, 0, 0, NULL, NULL),
    ASHS__END};

static const ashs__key ashs__box_keys[] = {
    ASHS__K("half_extents", ASHS__VEC, ASHS__REQUIRED | ASHS__GT, 3, 3, ashs__obj, half_extents, 0, 1e6, "m", NULL),
    ASHS__END};
static const ashs__key ashs__sphere_keys[] = {
    ASHS__K("radius", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, radius, 0, 1e6, "m", NULL),
    ASHS__END};
static const ashs__key ashs__capsule_keys[] = {
    ASHS__K("radius", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, radius, 0, 1e6, "m", NULL),
    ASHS__K("half_height", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, half_height, 0, 1e6, "m", NULL),
    ASHS__END};
static const ashs__key ashs__plane_keys[] = {
    ASHS__K("normal", ASHS__VEC, 0, 3, 3, ashs__obj, normal, -1e6, 1e6, NULL, NULL),
    ASHS__K("draw_size", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, draw_size, 0, 1e6, "m", NULL),
    ASHS__END};
static const ashs__key ashs__hull_keys[] = {
    ASHS__K("points", ASHS__LIST, ASHS__REQUIRED, 3, 0, ashs__obj, list, -1e6, 1e6, "m", NULL),
    ASHS__END};
static const ashs__key ashs__obj_keys[] = {
    ASHS__K("file", ASHS__STRING, ASHS__REQUIRED, ASHS_MAX_PATH, 0, ashs__obj, file, 0, 0, NULL, NULL),
    ASHS__K("scale", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, scale, 0, 1e6, NULL, NULL),
    ASHS__END};
static const ashs__key ashs__cup_keys[] = {
    ASHS__K("radius", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, radius, 0, 1e6, "m", NULL),
    ASHS__K("height", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, height, 0, 1e6, "m", NULL),
    ASHS__K("wall", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, wall, 0, 1e6, "m", NULL),
    ASHS__K("base", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, base, 0, 1e6, "m", NULL),
    ASHS__K("slabs", ASHS__INT, 0, 1, 1, ashs__obj, slabs, 6, 256, NULL, NULL),
    ASHS__K("handle", ASHS__BOOL, 0, 1, 1, ashs__obj, handle, 0, 0, NULL, NULL),
    ASHS__K("handle_size", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, handle_size, 0, 1e6, "m", NULL),
    ASHS__K("handle_reach", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, handle_reach, 0, 1e6, "m", NULL),
    ASHS__K("handle_height", ASHS__REAL, ASHS__GT, 1, 1, ashs__obj, handle_height, 0, 1e6, "m", NULL),
    ASHS__K("handle_angle", ASHS__REAL, 0, 1, 1, ashs__obj, handle_angle, -360, 360, "deg", NULL),
    ASHS__END};
static const ashs__key ashs__poles_keys[] = {
    ASHS__K("centres", ASHS__LIST, ASHS__REQUIRED, 2, 0, ashs__obj, list, -1e6, 1e6, "m", NULL),
    ASHS__K("radius", ASHS__REAL, ASHS__REQUIRED | ASHS__GT, 1, 1, ashs__obj, radius, 0, 1e6, "m", NULL),
    ASHS__K("z0", ASHS__REAL, 0, 1, 1, ashs__obj, z0, -1e6, 1e6, "m", NULL),
    ASHS__K("z1", ASHS__REAL, 0, 1, 1, ashs__obj, z1, -1e6, 1e6, "m", NULL),
    ASHS__END};

static const ashs__key ashs__camera_keys[] = {
    ASHS__K("eye", ASHS__VEC, ASHS__REQUIRED, 3, 3, ashs_camera, eye, -1e6, 1e6, "m", NULL),
    ASHS__K("target", ASHS__VEC, ASHS__REQUIRED, 3, 3, ashs_camera, target, -1e6, 1e6, "m", NULL),
    ASHS__K("up", ASHS__VEC, 0, 3, 3, ashs_camera, up, -1e6, 1e6, NULL, NULL),
    ASHS__K("fov", ASHS__REAL, ASHS__GT, 1, 1, ashs_camera, fov, 0, 179, "deg", NULL),
    ASHS__K("near", ASHS__REAL, ASHS__GT, 1, 1, ashs_camera, near_z, 0, 1e6, "m", NULL),
    ASHS__K("far", ASHS__REAL, ASHS__GT, 1, 1, ashs_camera, far_z, 0, 1e9, "m", NULL),
    ASHS__END};

static const ashs__key ashs__run_keys[] = {
    ASHS__K("steps", ASHS__INT, ASHS__REQUIRED, 1, 1, ashs_run_cfg, steps, 0, 10000000, NULL, NULL),
    ASHS__K("frame_every", ASHS__INT, 0, 1, 1, ashs_run_cfg, frame_every, 1, 10000000, NULL, NULL),
    ASHS__K("outputs", ASHS__FLAGS, 0, 1, 1, ashs_run_cfg, outputs, 0, 0, NULL, ashs__outputs),
    ASHS__K("fps", ASHS__INT, 0, 1, 1, ashs_run_cfg, fps, 0, 240, NULL, NULL),
    ASHS__END};

static const ashs__key ashs__render_keys[] = {
    ASHS__K("width", ASHS__INT, 0, 1, 1, ashs_render_cfg, width, 16, 8192, NULL, NULL),
    ASHS__K("height", ASHS__INT, 0, 1, 1, ashs_render_cfg, height, 16, 8192, NULL, NULL),
    ASHS__K("samples", ASHS__INT, 0, 1, 1, ashs_render_cfg, samples, 0, 8, NULL, NULL),
    ASHS__K("background", ASHS__COLOUR, 0, 3, 3, ashs_render_cfg, background, 0, 1, NULL, NULL),
    ASHS__K("sheet_front", ASHS__COLOUR, 0, 3, 3, ashs_render_cfg, sheet_front, 0, 1, NULL, NULL),
    ASHS__K("sheet_back", ASHS__COLOUR, 0, 3, 3, ashs_render_cfg, sheet_back, 0, 1, NULL, NULL),
    ASHS__K("wireframe", ASHS__BOOL, 0, 1, 1, ashs_render_cfg, wireframe, 0, 0, NULL, NULL),
    ASHS__K("light", ASHS__VEC, 0, 3, 3, ashs_render_cfg, light, -1e6, 1e6, NULL, NULL),
    ASHS__END};

typedef struct ashs__ctx ashs__ctx;

enum { ASHS__MAX_DESC_KEYS = 64 };

/* The key of desc field f, made from its table row: the range scene files accept, its unit,
   its names. */
static ashs__key ashs__desc_key(const ash_desc_field *f)
{
    static const ashs__type types[] = {ASHS__INT, ASHS__BOOL, ASHS__ENUM, ASHS__REAL, ASHS__VEC};
    ashs__key k;
    memset(&k, 0, sizeof k);
    k.name = f->key;
    k.type = types[f->type];
    k.flags = (f->flags & ASH_FIELD_LO_OPEN) ? ASHS__GT : 0;
    k.n = k.nmin = f->type == ASH_FIELD_VEC3 ? 3 : 1;
    k.lo = f->file_lo;
    k.hi = f->file_hi;
    k.unit = f->unit[0] ? f->unit : NULL;
    k.names = f->names;
    k.field = f;
    return k;
}

/* Every desc field with a scene key into keys (NULL-terminated). */
static void ashs__desc_keys(ashs__key *keys)
{
    int i, n = 0;
    for (i = 0; i < ash_desc_field_count() && n < ASHS__MAX_DESC_KEYS; i++)
        if (ash_desc_field_at(i)->key) keys[n++] = ashs__desc_key(ash_desc_field_at(i));
    memset(&keys[n], 0, sizeof keys[n]);
}

/* Does key k belong to section name: a desc field's key to the section of its row. */
static int ashs__key_in_section(const ashs__key *k, const char *name)
{
    return !k->field || strcmp(k->field->section, name) == 0;
}

/* A section kind: its keys, whether it may repeat, and how its struct is found. */
typedef struct ashs__secdef {
    const char *name;
    int repeated, required;
    const ashs__key *keys, *keys2; /* keys2: the keys every obstacle shares */
    int object_type;               /* -1 unless an obstacle */
    void *(*open)(ashs__ctx *cx);  /* the struct the keys write into; NULL: out of memory */
    ashs_result (*finish)(ashs__ctx *cx, void *base); /* checks across its keys (may be NULL) */
} ashs__secdef;

struct ashs__ctx {
    const ashs__doc *doc;
    ashs_scene *sc;
    ashs_error *err;
    int sec;                       /* the doc section being compiled */
    const ashs__secdef *def;
    int list_cap;                  /* capacity of the current object's list */
    int allow_files;
    int clamp_cap, refine_cap, object_cap;
    ashs__key desc_keys[ASHS__MAX_DESC_KEYS + 1]; /* every desc field's key (ashs__desc_keys) */
};

/* >>compile ---------------------------------------------------------------------------- */

static void ashs__path_defaults(ashs_path *p)
{
    memset(p, 0, sizeof *p);
    p->frequency = 1.0;
    p->normal[2] = 1.0;
    p->spin_axis[2] = 1.0;
}

static void ashs__scene_defaults(ashs_scene *sc)
{
    int k;
    sc->desc = ash_desc_default();
    sc->cfg.size[0] = sc->desc.size_x; sc->cfg.size[1] = sc->desc.size_y;
    sc->cfg.feature_refinement = 0;
    sc->cfg.gust = 0;
    sc->cfg.gust_period = 1;
    sc->camera.up[2] = 1; sc->camera.fov = 40; sc->camera.near_z = 0.05; sc->camera.far_z = 50;
    sc->run.frame_every = 10; sc->run.outputs = ASHS_OUT_CSV;
    sc->render.width = 800; sc->render.height = 600; sc->render.samples = 4;
    for (k = 0; k < 3; k++) sc->render.background[k] = 0.92f;
    sc->render.sheet_front[0] = 0.78f; sc->render.sheet_front[1] = 0.22f; sc->render.sheet_front[2] = 0.18f;
    sc->render.sheet_back[0] = 0.62f; sc->render.sheet_back[1] = 0.68f; sc->render.sheet_back[2] = 0.78f;
    sc->render.light[0] = 0.35; sc->render.light[1] = -0.45; sc->render.light[2] = 0.82; /* the renderer's */
}

static void ashs__object_defaults(ashs_object *o, ashs_object_type type)
{
    ash_body_desc b = ash_body_desc_default();
    memset(o, 0, sizeof *o);
    o->type = type;
    o->enabled = 1;
    o->rotation[2] = 1;
    o->quat[0] = 1;
    o->normal[2] = 1;
    o->draw_size = 2;
    o->scale = 1;
    o->slabs = 24;
    o->handle = 1;
    o->z1 = 1;
    o->use_gravity = 1;
    o->friction_static = b.friction_static;
    o->friction_kinetic = b.friction_kinetic;
    o->restitution = b.restitution;
    o->colour[0] = o->colour[1] = 0.72f;
    o->colour[2] = 0.74f;
    o->segments = 48;
    ashs__path_defaults(&o->path);
}

static void *ashs__open_scene(ashs__ctx *cx) { return cx->sc; }
static void *ashs__open_cfg(ashs__ctx *cx) { return &cx->sc->cfg; }
static void *ashs__open_camera(ashs__ctx *cx) { cx->sc->camera.given = 1; return &cx->sc->camera; }
static void *ashs__open_run(ashs__ctx *cx) { return &cx->sc->run; }
static void *ashs__open_render(ashs__ctx *cx) { return &cx->sc->render; }

/* A new zeroed item at the end of a repeated section's array (NULL: out of memory). */
static void *ashs__new_item(void **items, int *cap, int *count, size_t size)
{
    unsigned char *p;
    if (!ashs__grow(items, cap, *count + 1, size)) return NULL;
    p = (unsigned char *)*items + size * (size_t)(*count)++;
    memset(p, 0, size);
    return p;
}

static void *ashs__open_clamp(ashs__ctx *cx)
{
    ashs_clamp *c = (ashs_clamp *)ashs__new_item((void **)&cx->sc->clamps, &cx->clamp_cap, &cx->sc->clamp_count, sizeof *c);
    if (!c) return NULL;
    c->line = cx->doc->sec[cx->sec].line;
    c->enabled = 1;
    ashs__path_defaults(&c->path);
    return c;
}

static void *ashs__open_refine(ashs__ctx *cx)
{
    ashs_refine *r = (ashs_refine *)ashs__new_item((void **)&cx->sc->refines, &cx->refine_cap, &cx->sc->refine_count, sizeof *r);
    if (!r) return NULL;
    r->line = cx->doc->sec[cx->sec].line;
    r->enabled = 1;
    return r;
}

static void *ashs__open_object(ashs__ctx *cx)
{
    ashs_object *o = (ashs_object *)ashs__new_item((void **)&cx->sc->objects, &cx->object_cap, &cx->sc->object_count, sizeof *o);
    if (!o) return NULL;
    ashs__object_defaults(o, (ashs_object_type)cx->def->object_type);
    o->line = cx->doc->sec[cx->sec].line;
    cx->list_cap = 0;
    return o;
}

/* Where a key of section s was given (the last time), or -1. */
static int ashs__find(const ashs__doc *d, int s, const char *key)
{
    int k, found = -1;
    for (k = 0; k < d->nent; k++)
        if (d->ent[k].section == s && !d->ent[k].cont && strcmp(d->ent[k].key, key) == 0) found = k;
    return found;
}

static ashs__at ashs__at_entry(const ashs__ctx *cx, const ashs__entry *e)
{
    ashs__at at;
    at.file = cx->doc->file;
    at.line = e->line;
    at.col = e->col;
    at.section = cx->doc->sec[e->section].name;
    at.key = e->key;
    at.origin = e->origin;
    at.last_unterminated = e->line > 0 && e->line == cx->doc->last_line && !cx->doc->ends_in_newline;
    return at;
}

/* An error about key of section s: at the key's value if it was given, else at the section's
   header (s < 0: the section is absent and so is the line). */
static ashs_result ashs__fail_key(ashs__ctx *cx, int s, const char *key, ashs_result code, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    int e = s >= 0 ? ashs__find(cx->doc, s, key) : -1;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (e >= 0) {
        ashs__at at = ashs__at_entry(cx, &cx->doc->ent[e]);
        return ashs__vfail(cx->err, code, &at, 0, "%s", msg);
    }
    if (s >= 0) return ashs__fail(cx->err, code, cx->doc->file, cx->doc->sec[s].line, cx->doc->sec[s].col, "[%s] %s", cx->doc->sec[s].name, msg);
    return ashs__fail(cx->err, code, cx->doc->file, 0, 0, "%s", msg);
}

static const ashs__key *ashs__key_in(const ashs__key *keys, const char *name)
{
    for (; keys && keys->name; keys++)
        if (strcmp(keys->name, name) == 0) return keys;
    return NULL;
}

/* The key tables of the current section: its own, the shared ones, the desc fields'. */
static void ashs__key_tables(const ashs__ctx *cx, const ashs__key *tables[3])
{
    tables[0] = cx->def->keys;
    tables[1] = cx->def->keys2;
    tables[2] = cx->desc_keys;
}

/* The key called name in the current section, or NULL. */
static const ashs__key *ashs__lookup(const ashs__ctx *cx, const char *name)
{
    const ashs__key *tables[3];
    int t;
    ashs__key_tables(cx, tables);
    for (t = 0; t < 3; t++) { /* names are unique in a table */
        const ashs__key *k = ashs__key_in(tables[t], name);
        if (k && ashs__key_in_section(k, cx->def->name)) return k;
    }
    return NULL;
}

/* "unknown key 'stifness' in [sheet] (did you mean 'stiffness'?)" */
static ashs_result ashs__unknown_key(ashs__ctx *cx, const ashs__entry *e)
{
    const char *names[80];
    const ashs__key *tables[3], *k;
    const char *near;
    int n = 0, t;
    ashs__key_tables(cx, tables);
    for (t = 0; t < 3; t++)
        for (k = tables[t]; k && k->name && n < 79; k++)
            if (ashs__key_in_section(k, cx->def->name)) names[n++] = k->name;
    names[n] = NULL;
    near = ashs__nearest(e->key, names, sizeof(const char *));
    if (e->origin)
        return ashs__fail(cx->err, ASHS_ERR_UNKNOWN, "--set", 0, 0, "%s: unknown key '%s' in [%s]%s%s%s", e->origin, e->key,
                          cx->def->name, near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
    return ashs__fail(cx->err, ASHS_ERR_UNKNOWN, cx->doc->file, e->line, e->key_col, "unknown key '%s' in [%s]%s%s%s", e->key,
                      cx->def->name, near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
}

/* Parses one value of a desc field's key and sets the field in scene->desc. */
static ashs_result ashs__apply_field(ashs__ctx *cx, const ashs__key *k, const ashs__at *at, const char *value)
{
    double v[3] = {0, 0, 0};
    int x = 0;
    ashs_result r;
    switch (k->type) {
    case ASHS__INT: r = ashs__parse_int(cx->err, at, k, value, &x); v[0] = x; break;
    case ASHS__BOOL: r = ashs__parse_bool(cx->err, at, value, &x); v[0] = x; break;
    case ASHS__ENUM: r = ashs__parse_enum(cx->err, at, k, value, &x); v[0] = x; break;
    default: r = ashs__parse_vec(cx->err, at, k, value, v); break;
    }
    if (r == ASHS_OK) ash_desc_set(&cx->sc->desc, k->field, v);
    return r;
}

/* Parses one value into base + k->offset (a desc field's into scene->desc). */
static ashs_result ashs__apply(ashs__ctx *cx, const ashs__key *k, const ashs__entry *e, void *base)
{
    char *p = (char *)base + k->offset;
    ashs__at at = ashs__at_entry(cx, e);
    if (k->field) return ashs__apply_field(cx, k, &at, e->value);
    switch (k->type) {
    case ASHS__INT: return ashs__parse_int(cx->err, &at, k, e->value, (int *)(void *)p);
    case ASHS__REAL:
    case ASHS__VEC: return ashs__parse_vec(cx->err, &at, k, e->value, (double *)(void *)p);
    case ASHS__BOOL: return ashs__parse_bool(cx->err, &at, e->value, (int *)(void *)p);
    case ASHS__ENUM: return ashs__parse_enum(cx->err, &at, k, e->value, (int *)(void *)p);
    case ASHS__FLAGS: return ashs__parse_flags(cx->err, &at, k, e->value, (int *)(void *)p);
    case ASHS__STRING: return ashs__parse_string(cx->err, &at, k, e->value, p);
    case ASHS__RANGE: return ashs__parse_range(cx->err, &at, e->value, (int *)(void *)p);
    case ASHS__COLOUR: return ashs__parse_colour(cx->err, &at, k, e->value, (float *)(void *)p);
    case ASHS__LIST: {
        ashs_object *o = (ashs_object *)base; /* lists belong to obstacles only */
        return ashs__append_list(cx->err, &at, k, e->value, &o->list, &o->list_count, &cx->list_cap);
    }
    }
    return ASHS_OK;
}

/* Was this key given earlier in the same section? */
static int ashs__earlier(const ashs__doc *d, int upto)
{
    int k;
    for (k = 0; k < upto; k++)
        if (d->ent[k].section == d->ent[upto].section && !d->ent[k].cont && strcmp(d->ent[k].key, d->ent[upto].key) == 0)
            return k;
    return -1;
}

/* Every entry of section s into base, in file order. */
static ashs_result ashs__compile_entries(ashs__ctx *cx, int s, void *base)
{
    const ashs__doc *d = cx->doc;
    const ashs__key *last = NULL;
    int k;
    for (k = 0; k < d->nent; k++) {
        const ashs__entry *e = &d->ent[k];
        const ashs__key *key;
        ashs_result r;
        int prev;
        if (e->section != s) continue;
        if (e->cont) {
            if (last && last->type == ASHS__LIST) {
                r = ashs__apply(cx, last, e, base);
                if (r != ASHS_OK) return r;
                continue;
            }
            return ashs__fail(cx->err, ASHS_ERR_SYNTAX, d->file, e->line, e->col,
                              "this indented line continues '%s', which is not a list: remove the indentation "
                              "(inih reads an indented line as the continuation of the key before it)", last ? last->name : e->key);
        }
        key = ashs__lookup(cx, e->key);
        if (!key) return ashs__unknown_key(cx, e);
        prev = ashs__earlier(d, k);
        if (prev >= 0)
            return ashs__fail(cx->err, ASHS_ERR_DUPLICATE, d->file, e->line, e->key_col, "'%s' is given twice in this [%s] (first at line %d)",
                              e->key, cx->def->name, d->ent[prev].line);
        r = ashs__apply(cx, key, e, base);
        if (r != ASHS_OK) return r;
        last = key;
    }
    return ASHS_OK;
}

/* Every REQUIRED key of the section must be there. */
static ashs_result ashs__check_required(ashs__ctx *cx, int s)
{
    const ashs__key *tables[3];
    int t;
    ashs__key_tables(cx, tables);
    for (t = 0; t < 3; t++) {
        const ashs__key *k;
        for (k = tables[t]; k && k->name; k++) {
            int e, j;
            if (!(k->flags & ASHS__REQUIRED) || ashs__find(cx->doc, s, k->name) >= 0) continue;
            if (cx->doc->sec[s].line > 0)
                return ashs__fail(cx->err, ASHS_ERR_MISSING, cx->doc->file, cx->doc->sec[s].line, cx->doc->sec[s].col,
                                  "[%s] needs the key '%s'", cx->def->name, k->name);
            for (e = -1, j = 0; j < cx->doc->nent && e < 0; j++) if (cx->doc->ent[j].section == s) e = j;
            return ashs__fail(cx->err, ASHS_ERR_MISSING, "--set", 0, 0, "%s: the file has no [%s], and a new one needs the key '%s'",
                              e >= 0 && cx->doc->ent[e].origin ? cx->doc->ent[e].origin : cx->def->name, cx->def->name, k->name);
        }
    }
    return ASHS_OK;
}

/* >>geometry --------------------------------------------------------------------------- */

static double ashs__dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double ashs__len3(const double *a) { return sqrt(ashs__dot3(a, a)); }
static void ashs__cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Unit quaternion (w x y z) of a rotation by deg degrees about axis (need not be unit). */
static void ashs__quat_axis_angle(const double *axis, double deg, double q[4])
{
    double n = ashs__len3(axis), h = 0.5 * deg * ASHS__PI / 180.0, s;
    if (!(n > 0) || deg == 0) { q[0] = 1; q[1] = q[2] = q[3] = 0; return; }
    s = sin(h) / n;
    q[0] = cos(h); q[1] = axis[0] * s; q[2] = axis[1] * s; q[3] = axis[2] * s;
}

static void ashs__quat_mul(const double a[4], const double b[4], double o[4])
{
    double r[4];
    r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    memcpy(o, r, sizeof r);
}

/* The rotation that takes +z to the unit vector n (a plane's normal). */
static void ashs__quat_z_to(const double n[3], double q[4])
{
    double z[3] = {0, 0, 1}, axis[3], c = n[2];
    ashs__cross3(z, n, axis);
    if (ashs__len3(axis) < 1e-12) {
        double x[3] = {1, 0, 0};
        ashs__quat_axis_angle(x, c > 0 ? 0 : 180, q);
        return;
    }
    ashs__quat_axis_angle(axis, acos(c < -1 ? -1 : (c > 1 ? 1 : c)) * 180.0 / ASHS__PI, q);
}

/* Two unit vectors spanning the plane normal to n (n need not be unit). */
static void ashs__plane_basis(const double *n, double *e1, double *e2)
{
    double u[3], a[3] = {1, 0, 0}, len = ashs__len3(n), d;
    int k;
    for (k = 0; k < 3; k++) u[k] = n[k] / len;
    if (fabs(u[0]) > 0.9) { a[0] = 0; a[1] = 1; }
    d = ashs__dot3(a, u);
    for (k = 0; k < 3; k++) e1[k] = a[k] - d * u[k];
    len = ashs__len3(e1);
    for (k = 0; k < 3; k++) e1[k] /= len;
    ashs__cross3(u, e1, e2);
}

/* Triangles of the convex hull of a few points, by brute force: a triple is a face when no
   point lies on its outer side. Coplanar points give overlapping triangles, which draw the
   same. Returns the count (0 if all points lie in one plane), or -1 without memory; faces are
   wound outwards. */
static int ashs__hull_faces(const double *p, int n, uint32_t **faces)
{
    int a, b, c, m, nf = 0, cap = 0, solid = 0;
    double scale = 0;
    *faces = NULL;
    for (a = 0; a < 3 * n; a++) if (fabs(p[a]) > scale) scale = fabs(p[a]);
    for (a = 0; a < n; a++)
        for (b = a + 1; b < n; b++)
            for (c = b + 1; c < n; c++) {
                double e1[3], e2[3], nr[3], len;
                int above = 0, below = 0;
                for (m = 0; m < 3; m++) { e1[m] = p[3 * b + m] - p[3 * a + m]; e2[m] = p[3 * c + m] - p[3 * a + m]; }
                ashs__cross3(e1, e2, nr);
                len = ashs__len3(nr);
                if (!(len > 1e-12 * scale * scale)) continue;
                for (m = 0; m < n && !(above && below); m++) {
                    double d[3], s;
                    int q;
                    for (q = 0; q < 3; q++) d[q] = p[3 * m + q] - p[3 * a + q];
                    s = ashs__dot3(d, nr) / len;
                    if (s > 1e-9 * scale) above = 1;
                    else if (s < -1e-9 * scale) below = 1;
                }
                if (above && below) continue;
                solid |= above || below;
                if (!ashs__grow((void **)faces, &cap, nf + 1, 3 * sizeof(uint32_t))) { ASHS_FREE(*faces); *faces = NULL; return -1; }
                (*faces)[3 * nf] = (uint32_t)a;
                (*faces)[3 * nf + 1] = (uint32_t)(above ? c : b); /* others below: a b c is outward */
                (*faces)[3 * nf + 2] = (uint32_t)(above ? b : c);
                nf++;
            }
    return solid ? nf : 0; /* all points in one plane: no volume */
}

/* >>obj: Wavefront files of convex parts ------------------------------------------------ */

typedef struct ashs__objfile {
    const char *path;
    int line;
    double *v;                /* vertices, 3 each */
    int nv, vcap;
    uint32_t *tri;            /* the current group's triangles, global vertex indices */
    int ntri, tcap;
    int *map;                 /* global vertex -> index in the current part, or -1 */
    ashs_object *o;
    int part_cap;
    ashs_error *err;
} ashs__objfile;

static ashs_result ashs__obj_fail(ashs__objfile *f, ashs_result code, const char *what)
{
    return ashs__fail(f->err, code, f->path, f->line, 0, "%s (the [obj] at line %d)", what, f->o->line);
}

/* Turns the triangles gathered since the last `o`/`g` into one part. */
static ashs_result ashs__obj_flush(ashs__objfile *f)
{
    ashs_part *part;
    int k, np = 0;
    if (f->ntri == 0) return ASHS_OK;
    if (!ashs__grow((void **)&f->o->parts, &f->part_cap, f->o->part_count + 1, sizeof *part)) return ashs__obj_fail(f, ASHS_ERR_NOMEM, "out of memory");
    part = &f->o->parts[f->o->part_count++];
    memset(part, 0, sizeof *part);
    {
        int *m = (int *)ASHS_REALLOC(f->map, sizeof(int) * (size_t)(f->nv ? f->nv : 1));
        if (!m) return ashs__obj_fail(f, ASHS_ERR_NOMEM, "out of memory");
        f->map = m;
    }
    part->points = (double *)ASHS_MALLOC(sizeof(double) * 3 * (size_t)f->nv + 1); /* at most every vertex */
    part->faces = (uint32_t *)ASHS_MALLOC(sizeof(uint32_t) * 3 * (size_t)f->ntri);
    if (!part->points || !part->faces) return ashs__obj_fail(f, ASHS_ERR_NOMEM, "out of memory");
    for (k = 0; k < f->nv; k++) f->map[k] = -1;
    for (k = 0; k < 3 * f->ntri; k++) {
        uint32_t g = f->tri[k];
        if (f->map[g] < 0) {
            memcpy(part->points + 3 * np, f->v + 3 * g, 3 * sizeof(double));
            f->map[g] = np++;
        }
        part->faces[k] = (uint32_t)f->map[g];
    }
    part->point_count = np;
    part->face_count = f->ntri;
    f->ntri = 0;
    return ASHS_OK;
}

/* One "f a b c ..." line: indices 1-based or negative (relative), "i/t/n" forms; fanned. */
static ashs_result ashs__obj_face(ashs__objfile *f, const char *s)
{
    uint32_t idx[3];
    int n = 0;
    size_t pos = 0, len;
    while ((len = ashs__token(s, &pos)) > 0) {
        long x = strtol(s + pos, NULL, 10);
        if (x < 0) x += f->nv + 1;
        if (x < 1 || x > f->nv) return ashs__obj_fail(f, ASHS_ERR_RANGE, "a face refers to a vertex that is not defined before it");
        if (n < 2) idx[n] = (uint32_t)(x - 1);
        else {
            idx[2] = (uint32_t)(x - 1);
            if (!ashs__grow((void **)&f->tri, &f->tcap, f->ntri + 1, 3 * sizeof(uint32_t))) return ashs__obj_fail(f, ASHS_ERR_NOMEM, "out of memory");
            memcpy(f->tri + 3 * f->ntri++, idx, sizeof idx);
            idx[1] = idx[2];
        }
        n++;
        pos += len;
    }
    if (n < 3) return ashs__obj_fail(f, ASHS_ERR_SYNTAX, "a face needs at least 3 vertices");
    return ASHS_OK;
}

static ashs_result ashs__obj_vertex(ashs__objfile *f, const char *s)
{
    double x[3];
    char *end;
    int k;
    for (k = 0; k < 3; k++) {
        x[k] = strtod(s, &end);
        if (end == s || !(x[k] == x[k]) || x[k] - x[k] != 0) return ashs__obj_fail(f, ASHS_ERR_TYPE, "expected 'v x y z' with finite numbers");
        s = end;
    }
    for (k = 0; k < 3; k++) /* the range of [hull] points, which a scaled vertex must keep too */
        if (!(fabs(x[k] * f->o->scale) <= 1e6)) return ashs__obj_fail(f, ASHS_ERR_RANGE, "a vertex lies outside -1e6..1e6 m (after scale)");
    if (f->nv >= 1000000) return ashs__obj_fail(f, ASHS_ERR_LIMIT, "more than 1000000 vertices");
    if (!ashs__grow((void **)&f->v, &f->vcap, f->nv + 1, 3 * sizeof(double))) return ashs__obj_fail(f, ASHS_ERR_NOMEM, "out of memory");
    for (k = 0; k < 3; k++) f->v[3 * f->nv + k] = x[k] * f->o->scale;
    f->nv++;
    return ASHS_OK;
}

static ashs_result ashs__obj_line(ashs__objfile *f, char *s)
{
    while (ashs__is_space(*s)) s++;
    if (s[0] == 'v' && ashs__is_space(s[1])) return ashs__obj_vertex(f, s + 2);
    if (s[0] == 'f' && ashs__is_space(s[1])) return ashs__obj_face(f, s + 2);
    if ((s[0] == 'o' || s[0] == 'g') && (ashs__is_space(s[1]) || !s[1])) return ashs__obj_flush(f);
    return ASHS_OK; /* vt, vn, s, usemtl, mtllib, comments: not needed for collision */
}

static ashs_result ashs__read_file(const char *path, size_t limit, char **out, size_t *size)
{
    FILE *fp = fopen(path, "rb");
    char *buf;
    size_t n;
    *out = NULL;
    if (!fp) return ASHS_ERR_IO;
    buf = (char *)ASHS_MALLOC(limit + 2);
    if (!buf) { fclose(fp); return ASHS_ERR_NOMEM; }
    n = fread(buf, 1, limit + 1, fp);
    if (ferror(fp)) { fclose(fp); ASHS_FREE(buf); return ASHS_ERR_IO; }
    fclose(fp);
    buf[n] = '\0';
    *out = buf;
    *size = n;
    return n > limit ? ASHS_ERR_LIMIT : ASHS_OK;
}

/* Reads the OBJ text in buf (NUL-terminated, modified in place) line by line into f, then
   closes the last part. The file reader and the OBJ fuzz harness share it. */
static ashs_result ashs__obj_text(ashs__objfile *f, char *buf)
{
    ashs_result r = ASHS_OK;
    char *line;
    for (line = buf; r == ASHS_OK && line && *line;) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = '\0';
        f->line++;
        r = ashs__obj_line(f, line);
        line = nl ? nl + 1 : NULL;
    }
    return r == ASHS_OK ? ashs__obj_flush(f) : r;
}

/* Loads an [obj]: one part per o/g group that has faces, points scaled. */
static ashs_result ashs__load_obj(ashs__ctx *cx, ashs_object *o, const char *path)
{
    ashs__objfile f;
    char *buf;
    size_t size;
    ashs_result r = ashs__read_file(path, 16u << 20, &buf, &size);
    memset(&f, 0, sizeof f);
    f.path = path; f.o = o; f.err = cx->err;
    if (r == ASHS_ERR_IO) { ASHS_FREE(buf); return ashs__fail(cx->err, r, cx->doc->file, o->line, 0, "[obj] cannot read '%s'", path); }
    if (r != ASHS_OK) { ASHS_FREE(buf); return ashs__fail(cx->err, r, cx->doc->file, o->line, 0, "[obj] '%s' is larger than 16 MiB or memory ran out", path); }
    if (memchr(buf, '\0', size)) { ASHS_FREE(buf); return ashs__fail(cx->err, ASHS_ERR_LIMIT, path, 0, 0, "a NUL byte: not an OBJ text file"); }
    r = ashs__obj_text(&f, buf);
    if (r == ASHS_OK && o->part_count == 0) r = ashs__fail(cx->err, ASHS_ERR_MISSING, path, 0, 0, "no faces: an [obj] needs convex parts made of faces");
    ASHS_FREE(buf); ASHS_FREE(f.v); ASHS_FREE(f.tri); ASHS_FREE(f.map);
    return r;
}

/* >>checks: what one key cannot say alone ------------------------------------------------ */

static ashs_result ashs__finish_path(ashs__ctx *cx, const ashs_path *p)
{
    int s = cx->sec;
    if (p->type == ASHS_PATH_CIRCLE && ashs__find(cx->doc, s, "path_radius") < 0)
        return ashs__fail_key(cx, s, "path", ASHS_ERR_MISSING, "path = circle needs path_radius (m)");
    if (p->type == ASHS_PATH_CIRCLE && !(ashs__len3(p->normal) > 0))
        return ashs__fail_key(cx, s, "path_normal", ASHS_ERR_RANGE, "must not be zero");
    if (p->stop > 0 && p->stop < p->start)
        return ashs__fail_key(cx, s, "path_stop", ASHS_ERR_RANGE, "must be >= path_start (%g s), or 0 for never", p->start);
    if (!(ashs__len3(p->spin_axis) > 0))
        return ashs__fail_key(cx, s, "spin_axis", ASHS_ERR_RANGE, "must not be zero");
    return ASHS_OK;
}

/* A clamp index against the grid: ASHS_LAST resolves to n - 1. */
static ashs_result ashs__finish_index(ashs__ctx *cx, const char *key, const int *r, int n)
{
    int a = r[0] == ASHS_LAST ? n - 1 : r[0], b = r[1] == ASHS_LAST ? n - 1 : r[1];
    if (a >= n || b >= n) return ashs__fail_key(cx, cx->sec, key, ASHS_ERR_RANGE, "index %d is outside 0..%d (the sheet has %d masses along it)", a >= n ? a : b, n - 1, n);
    if (a > b) return ashs__fail_key(cx, cx->sec, key, ASHS_ERR_RANGE, "the range %d..%d is empty", a, b);
    return ASHS_OK;
}

static ashs_result ashs__finish_clamp(ashs__ctx *cx, void *base)
{
    ashs_clamp *c = (ashs_clamp *)base;
    ashs_result r = ashs__finish_index(cx, "i", c->i, cx->sc->desc.nx);
    if (r == ASHS_OK) r = ashs__finish_index(cx, "j", c->j, cx->sc->desc.ny);
    if (r == ASHS_OK) r = ashs__finish_path(cx, &c->path);
    return r;
}

static ashs_result ashs__finish_refine(ashs__ctx *cx, void *base)
{
    ashs_refine *f = (ashs_refine *)base;
    if (f->u0 > f->u1) return ashs__fail_key(cx, cx->sec, "u1", ASHS_ERR_RANGE, "must be >= u0 (%g)", f->u0);
    if (f->v0 > f->v1) return ashs__fail_key(cx, cx->sec, "v1", ASHS_ERR_RANGE, "must be >= v0 (%g)", f->v0);
    if (f->enabled && f->level > cx->sc->desc.max_level) /* a disabled one waits for a deeper max_level */
        return ashs__fail_key(cx, cx->sec, "level", ASHS_ERR_RANGE, "must be <= adaptivity.max_level (%d)", cx->sc->desc.max_level);
    return ASHS_OK;
}

/* Principal moments of the solid shape of mass m, when the type has a formula. */
static int ashs__default_inertia(ashs_object *o)
{
    double m = o->mass, r = o->radius, h = o->half_height, *e = o->half_extents;
    switch (o->type) {
    case ASHS_BOX:
        o->inertia[0] = m / 3 * (e[1] * e[1] + e[2] * e[2]);
        o->inertia[1] = m / 3 * (e[0] * e[0] + e[2] * e[2]);
        o->inertia[2] = m / 3 * (e[0] * e[0] + e[1] * e[1]);
        return 1;
    case ASHS_SPHERE: o->inertia[0] = o->inertia[1] = o->inertia[2] = 0.4 * m * r * r; return 1;
    case ASHS_CAPSULE: h += 0.5 * r; /* as a cylinder of about the same length */ /* fall through */
    case ASHS_CYLINDER:
        o->inertia[0] = o->inertia[1] = m * (3 * r * r + 4 * h * h) / 12;
        o->inertia[2] = 0.5 * m * r * r;
        return 1;
    default: return 0;
    }
}

static ashs_result ashs__finish_motion(ashs__ctx *cx, ashs_object *o)
{
    int s = cx->sec;
    if (o->type == ASHS_PLANE && o->motion != ASHS_MOTION_STATIC) return ashs__fail_key(cx, s, "motion", ASHS_ERR_RANGE, "a plane cannot move");
    if (o->motion == ASHS_MOTION_KINEMATIC && o->path.type == ASHS_PATH_NONE && o->path.spin == 0)
        return ashs__fail_key(cx, s, "motion", ASHS_ERR_MISSING, "motion = kinematic needs a path (line or circle) or a spin");
    if (o->motion != ASHS_MOTION_KINEMATIC && (o->path.type != ASHS_PATH_NONE || o->path.spin != 0))
        return ashs__fail_key(cx, s, o->path.type != ASHS_PATH_NONE ? "path" : "spin", ASHS_ERR_RANGE, "only a body with motion = kinematic follows a path or spins");
    if (o->motion != ASHS_MOTION_DYNAMIC) return ASHS_OK;
    if (ashs__find(cx->doc, s, "mass") < 0) return ashs__fail_key(cx, s, "motion", ASHS_ERR_MISSING, "motion = dynamic needs mass (kg)");
    o->inertia_given = ashs__find(cx->doc, s, "inertia") >= 0;
    if (!o->inertia_given && !ashs__default_inertia(o))
        return ashs__fail_key(cx, s, "motion", ASHS_ERR_MISSING, "a dynamic [%s] needs inertia (kg m^2): it has no formula", cx->def->name);
    return ASHS_OK;
}

static ashs_result ashs__finish_hull(ashs__ctx *cx, ashs_object *o)
{
    int n = o->list_count / 3, nf;
    uint32_t *faces;
    if (o->list_count % 3) return ashs__fail_key(cx, cx->sec, "points", ASHS_ERR_TYPE, "needs x y z triples (got %d numbers)", o->list_count);
    if (n < 4 || n > ASHS_MAX_HULL_POINTS)
        return ashs__fail_key(cx, cx->sec, "points", ASHS_ERR_RANGE, "needs 4..%d points (got %d; use an [obj] for more)", ASHS_MAX_HULL_POINTS, n);
    nf = ashs__hull_faces(o->list, n, &faces);
    if (nf < 0) return ashs__fail(cx->err, ASHS_ERR_NOMEM, cx->doc->file, o->line, 0, "out of memory");
    if (nf < 4) { ASHS_FREE(faces); return ashs__fail_key(cx, cx->sec, "points", ASHS_ERR_RANGE, "the points are coplanar: a hull needs volume"); }
    o->parts = (ashs_part *)ASHS_MALLOC(sizeof *o->parts);
    if (!o->parts) { ASHS_FREE(faces); return ashs__fail(cx->err, ASHS_ERR_NOMEM, cx->doc->file, o->line, 0, "out of memory"); }
    o->part_count = 1;
    o->parts[0].points = o->list; /* shared with list: freed once, see ashs__free_compiled */
    o->parts[0].point_count = n;
    o->parts[0].faces = faces;
    o->parts[0].face_count = nf;
    return ASHS_OK;
}

static ashs_result ashs__finish_cup(ashs__ctx *cx, ashs_object *o)
{
    if (o->wall == 0) o->wall = o->radius / 10;
    if (o->base == 0) o->base = o->wall;
    if (o->handle_size == 0) o->handle_size = 1.5 * o->wall;
    if (o->handle_reach == 0) o->handle_reach = o->radius / 2;
    if (o->handle_height == 0) o->handle_height = o->height / 2;
    if (!(o->wall < o->radius)) return ashs__fail_key(cx, cx->sec, "wall", ASHS_ERR_RANGE, "must be < radius (%g m)", o->radius);
    if (!(o->base < o->height)) return ashs__fail_key(cx, cx->sec, "base", ASHS_ERR_RANGE, "must be < height (%g m)", o->height);
    if (!(o->handle_height + o->handle_size <= o->height))
        return ashs__fail_key(cx, cx->sec, "handle_height", ASHS_ERR_RANGE, "handle_height + handle_size must be <= height (%g m)", o->height);
    return ASHS_OK;
}

static ashs_result ashs__finish_poles(ashs__ctx *cx, ashs_object *o)
{
    if (o->list_count % 2 || o->list_count == 0)
        return ashs__fail_key(cx, cx->sec, "centres", ASHS_ERR_TYPE, "needs x y pairs (got %d numbers)", o->list_count);
    if (o->list_count / 2 > 4096) return ashs__fail_key(cx, cx->sec, "centres", ASHS_ERR_LIMIT, "more than 4096 poles");
    if (!(o->z1 > o->z0)) return ashs__fail_key(cx, cx->sec, "z1", ASHS_ERR_RANGE, "must be > z0 (%g m)", o->z0);
    return ASHS_OK;
}

/* Resolves an [obj] file against the scene's directory (absolute paths stay). */
static ashs_result ashs__finish_objfile(ashs__ctx *cx, ashs_object *o)
{
    char path[2 * ASHS_MAX_PATH + 2];
    if (!cx->allow_files) return ashs__fail_key(cx, cx->sec, "file", ASHS_ERR_IO, "this scene was not loaded from a file, so it may read no [obj] files");
    if (o->file[0] == '/' || !cx->sc->dir[0]) ashs__copy(path, sizeof path, o->file);
    else snprintf(path, sizeof path, "%s/%s", cx->sc->dir, o->file);
    return ashs__load_obj(cx, o, path);
}

static ashs_result ashs__finish_shape(ashs__ctx *cx, ashs_object *o)
{
#ifndef ASH_USE_CCD
    if (o->type == ASHS_HULL || o->type == ASHS_OBJ)
        return ashs__fail(cx->err, ASHS_ERR_RANGE, cx->doc->file, o->line, 0, "[%s] needs adaptive_sheet built with -DASH_USE_CCD (libccd)", cx->def->name);
#endif
    switch (o->type) {
    case ASHS_PLANE:
        if (!(ashs__len3(o->normal) > 0)) return ashs__fail_key(cx, cx->sec, "normal", ASHS_ERR_RANGE, "must not be zero");
        if (o->rotation[3] != 0) return ashs__fail_key(cx, cx->sec, "rotation", ASHS_ERR_RANGE, "a plane is turned by its normal, not by rotation");
        return ASHS_OK;
    case ASHS_HULL: return ashs__finish_hull(cx, o);
    case ASHS_OBJ: return ashs__finish_objfile(cx, o);
    case ASHS_CUP: return ashs__finish_cup(cx, o);
    case ASHS_POLES: return ashs__finish_poles(cx, o);
    default: return ASHS_OK;
    }
}

static ashs_result ashs__finish_object(ashs__ctx *cx, void *base)
{
    ashs_object *o = (ashs_object *)base;
    ashs_result r;
    if (o->rotation[3] != 0 && !(ashs__len3(o->rotation) > 0))
        return ashs__fail_key(cx, cx->sec, "rotation", ASHS_ERR_RANGE, "the axis (first three numbers) must not be zero");
    ashs__quat_axis_angle(o->rotation, o->rotation[3], o->quat);
    if (o->type == ASHS_PLANE) {
        double n[3];
        int k;
        for (k = 0; k < 3; k++) n[k] = o->normal[k] / (ashs__len3(o->normal) > 0 ? ashs__len3(o->normal) : 1);
        ashs__quat_z_to(n, o->quat);
    }
    if (o->friction_kinetic > o->friction_static)
        return ashs__fail_key(cx, cx->sec, "friction_kinetic", ASHS_ERR_RANGE, "must be <= friction_static (%g)", o->friction_static);
    r = ashs__finish_path(cx, &o->path);
    if (r == ASHS_OK) r = ashs__finish_motion(cx, o);
    if (r == ASHS_OK) r = ashs__finish_shape(cx, o);
    return r;
}

static ashs_result ashs__finish_camera(ashs__ctx *cx, void *base)
{
    ashs_camera *c = (ashs_camera *)base;
    double f[3], s[3];
    int k;
    for (k = 0; k < 3; k++) f[k] = c->target[k] - c->eye[k];
    if (!(ashs__len3(f) > 0)) return ashs__fail_key(cx, cx->sec, "target", ASHS_ERR_RANGE, "must differ from eye");
    ashs__cross3(f, c->up, s);
    if (!(ashs__len3(s) > 1e-9 * ashs__len3(f) * ashs__len3(c->up)))
        return ashs__fail_key(cx, cx->sec, "up", ASHS_ERR_RANGE, "must not be zero or parallel to the view (target - eye)");
    if (!(c->far_z > c->near_z)) return ashs__fail_key(cx, cx->sec, "far", ASHS_ERR_RANGE, "must be > near (%g m)", c->near_z);
    return ASHS_OK;
}

static ashs_result ashs__finish_render(ashs__ctx *cx, void *base)
{
    ashs_render_cfg *r = (ashs_render_cfg *)base;
    if (r->samples != 0 && r->samples != 1 && r->samples != 2 && r->samples != 4 && r->samples != 8)
        return ashs__fail_key(cx, cx->sec, "samples", ASHS_ERR_RANGE, "must be 0, 1, 2, 4 or 8 (got %d)", r->samples);
    if (!(ashs__len3(r->light) > 0)) return ashs__fail_key(cx, cx->sec, "light", ASHS_ERR_RANGE, "must not be zero");
    return ASHS_OK;
}

/* >>sections --------------------------------------------------------------------------- */

#define ASHS__OBSTACLE(name, keys, type) {name, 1, 0, keys, ashs__object_keys, type, ashs__open_object, ashs__finish_object}

static const ashs__secdef ashs__secdefs[] = {
    {"scene", 0, 0, ashs__scene_keys, NULL, -1, ashs__open_scene, NULL},
    {"sheet", 0, 1, ashs__sheet_keys, NULL, -1, ashs__open_cfg, NULL},
    {"solver", 0, 0, ashs__solver_keys, NULL, -1, ashs__open_cfg, NULL},
    {"adaptivity", 0, 0, ashs__adapt_keys, NULL, -1, ashs__open_cfg, NULL},
    {"clamp", 1, 0, ashs__clamp_keys, NULL, -1, ashs__open_clamp, ashs__finish_clamp},
    {"refine", 1, 0, ashs__refine_keys, NULL, -1, ashs__open_refine, ashs__finish_refine},
    ASHS__OBSTACLE("box", ashs__box_keys, ASHS_BOX),
    ASHS__OBSTACLE("sphere", ashs__sphere_keys, ASHS_SPHERE),
    ASHS__OBSTACLE("capsule", ashs__capsule_keys, ASHS_CAPSULE),
    ASHS__OBSTACLE("cylinder", ashs__capsule_keys, ASHS_CYLINDER),
    ASHS__OBSTACLE("plane", ashs__plane_keys, ASHS_PLANE),
    ASHS__OBSTACLE("hull", ashs__hull_keys, ASHS_HULL),
    ASHS__OBSTACLE("obj", ashs__obj_keys, ASHS_OBJ),
    ASHS__OBSTACLE("cup", ashs__cup_keys, ASHS_CUP),
    ASHS__OBSTACLE("poles", ashs__poles_keys, ASHS_POLES),
    {"camera", 0, 0, ashs__camera_keys, NULL, -1, ashs__open_camera, ashs__finish_camera},
    {"run", 0, 1, ashs__run_keys, NULL, -1, ashs__open_run, NULL},
    {"render", 0, 0, ashs__render_keys, NULL, -1, ashs__open_render, ashs__finish_render},
    {NULL, 0, 0, NULL, NULL, -1, NULL, NULL}};

enum { ASHS__NDEFS = sizeof ashs__secdefs / sizeof ashs__secdefs[0] - 1 };

ASHSDEF const char *ashs_object_type_name(ashs_object_type type)
{
    int k;
    for (k = 0; k < ASHS__NDEFS; k++)
        if (ashs__secdefs[k].object_type == (int)type) return ashs__secdefs[k].name;
    return "?";
}

static int ashs__def_index(const char *name)
{
    int k;
    for (k = 0; k < ASHS__NDEFS; k++)
        if (strcmp(ashs__secdefs[k].name, name) == 0) return k;
    return -1;
}

/* The first doc section called name, or -1. */
static int ashs__sec_of(const ashs__doc *d, const char *name)
{
    int k;
    for (k = 0; k < d->nsec; k++)
        if (strcmp(d->sec[k].name, name) == 0) return k;
    return -1;
}

static ashs_result ashs__unknown_section(ashs__ctx *cx, int s)
{
    const ashs__section *sec = &cx->doc->sec[s];
    const char *near = ashs__nearest(sec->name, &ashs__secdefs[0].name, sizeof ashs__secdefs[0]);
    return ashs__fail(cx->err, ASHS_ERR_UNKNOWN, cx->doc->file, sec->line, sec->col, "unknown section [%s]%s%s%s", sec->name,
                      near ? " (did you mean [" : "", near ? near : "", near ? "]?)" : "");
}

/* Pass 1: every section's keys into the scene. */
static ashs_result ashs__compile_sections(ashs__ctx *cx)
{
    int s, first[ASHS__NDEFS], k;
    for (k = 0; k < ASHS__NDEFS; k++) first[k] = 0;
    for (s = 0; s < cx->doc->nsec; s++) {
        int d = ashs__def_index(cx->doc->sec[s].name);
        void *base;
        ashs_result r;
        if (d < 0) return ashs__unknown_section(cx, s);
        if (!ashs__secdefs[d].repeated && first[d])
            return ashs__fail(cx->err, ASHS_ERR_DUPLICATE, cx->doc->file, cx->doc->sec[s].line, cx->doc->sec[s].col,
                              "[%s] appears again (first at line %d); only [clamp], [refine] and obstacle sections repeat",
                              cx->doc->sec[s].name, first[d]);
        if (!first[d]) first[d] = cx->doc->sec[s].line > 0 ? cx->doc->sec[s].line : -1;
        cx->sec = s;
        cx->def = &ashs__secdefs[d];
        base = cx->def->open(cx);
        if (!base) return ashs__fail(cx->err, ASHS_ERR_NOMEM, cx->doc->file, 0, 0, "out of memory");
        r = ashs__compile_entries(cx, s, base);
        if (r == ASHS_OK) r = ashs__check_required(cx, s);
        if (r != ASHS_OK) return r;
    }
    for (k = 0; k < ASHS__NDEFS; k++)
        if (ashs__secdefs[k].required && !first[k])
            return ashs__fail(cx->err, ASHS_ERR_MISSING, cx->doc->file, 0, 0, "no [%s] section: every scene needs [sheet] and [run] (with steps)",
                              ashs__secdefs[k].name);
    return ASHS_OK;
}

/* Pass 3: the checks of each section, now that the sheet is known (sections come in any
   order). The k-th section of a kind is the k-th item of its array. */
static ashs_result ashs__finish_sections(ashs__ctx *cx)
{
    int s, nclamp = 0, nrefine = 0, nobj = 0;
    for (s = 0; s < cx->doc->nsec; s++) {
        const ashs__secdef *def = &ashs__secdefs[ashs__def_index(cx->doc->sec[s].name)];
        void *base;
        ashs_result r;
        if (!def->finish) continue;
        cx->sec = s;
        cx->def = def;
        if (def->open == ashs__open_clamp) base = &cx->sc->clamps[nclamp++];
        else if (def->open == ashs__open_refine) base = &cx->sc->refines[nrefine++];
        else if (def->open == ashs__open_object) base = &cx->sc->objects[nobj++];
        else base = def->open(cx);
        r = def->finish(cx, base);
        if (r != ASHS_OK) return r;
    }
    return ASHS_OK;
}

/* >>sheet: [sheet], [solver] and [adaptivity] into scene->desc --------------------------- */

/* Scene files take any axes that are neither zero nor parallel, and normalise them. */
static ashs_result ashs__finish_axes(ashs__ctx *cx, int sh)
{
    ash_desc *d = &cx->sc->desc;
    double lu = ashs__len3(d->axis_u), lv = ashs__len3(d->axis_v), x[3];
    int k;
    if (!(lu > 1e-12)) return ashs__fail_key(cx, sh, "axis_u", ASHS_ERR_RANGE, "must not be zero");
    if (!(lv > 1e-12)) return ashs__fail_key(cx, sh, "axis_v", ASHS_ERR_RANGE, "must not be zero");
    for (k = 0; k < 3; k++) { d->axis_u[k] /= lu; d->axis_v[k] /= lv; }
    ashs__cross3(d->axis_u, d->axis_v, x);
    if (!(ashs__len3(x) > 1e-6)) return ashs__fail_key(cx, sh, "axis_v", ASHS_ERR_RANGE, "must not be parallel to axis_u");
    return ASHS_OK;
}

/* Where desc field name is written in a scene file: its row's [section] and key, or the
   section's own key that writes it (size_x, size_y: size). 0 if nowhere. */
static int ashs__field_place(const char *name, size_t n, const char **section, const char **key)
{
    const ash_desc_field *f;
    char buf[64];
    if (n >= sizeof buf) return 0;
    memcpy(buf, name, n);
    buf[n] = '\0';
    f = ash_desc_field_named(buf);
    if (!f) return 0;
    *section = f->section;
    *key = f->key ? f->key : (strcmp(buf, "size_x") == 0 || strcmp(buf, "size_y") == 0 ? "size" : NULL);
    return *key != NULL;
}

/* A message of ash_desc_check in scene words: every "desc.field" becomes "section.key". */
static void ashs__scene_words(const char *in, char *out, size_t cap)
{
    size_t o = 0;
    while (*in && o + 1 < cap) {
        const char *sec, *key;
        size_t n = 0;
        if (strncmp(in, "desc.", 5) == 0) {
            while (in[5 + n] == '_' || (in[5 + n] >= 'a' && in[5 + n] <= 'z')) n++;
            if (ashs__field_place(in + 5, n, &sec, &key)) {
                o += (size_t)snprintf(out + o, cap - o, "%s.%s", sec, key);
                in += 5 + n;
                continue;
            }
        }
        out[o++] = *in++;
    }
    out[o < cap ? o : cap - 1] = '\0';
}

/* The library's own check of the desc the keys made, reported at the key it names (its rules
   across fields: start_level, unsplit_angle, the stability bound). */
static ashs_result ashs__check_desc(ashs__ctx *cx)
{
    char msg[256], words[400];
    const char *sec = NULL, *key = NULL, *rest = msg;
    size_t n = 0;
    ash_result r = ash_desc_check(&cx->sc->desc, msg, sizeof msg);
    if (r == ASH_OK) return ASHS_OK;
    if (strncmp(msg, "desc.", 5) == 0) { /* it begins with the field: the key to point at */
        while (msg[5 + n] == '_' || (msg[5 + n] >= 'a' && msg[5 + n] <= 'z')) n++;
        if (ashs__field_place(msg + 5, n, &sec, &key)) rest = msg + 5 + n;
        while (*rest == ':' || *rest == ' ') rest++;
    }
    ashs__scene_words(rest, words, sizeof words);
    if (!key) return ashs__fail(cx->err, ASHS_ERR_RANGE, cx->doc->file, 0, 0, "%s", words);
    return ashs__fail_key(cx, ashs__sec_of(cx->doc, sec), key, r == ASH_ERR_NOT_FINITE ? ASHS_ERR_NOT_FINITE : ASHS_ERR_RANGE,
                          "%s", words);
}

/* Pass 2: the sheet, before the sections that refer to it. */
static ashs_result ashs__finish_sheet(ashs__ctx *cx)
{
    ashs_sheet_cfg *c = &cx->sc->cfg;
    ash_desc *d = &cx->sc->desc;
    int sh = ashs__sec_of(cx->doc, "sheet"), ad = ashs__sec_of(cx->doc, "adaptivity");
    double nodes;
    ashs_result r;
    if (sh < 0 || ashs__find(cx->doc, sh, "ny") < 0) d->ny = d->nx; /* a scene's ny defaults to nx */
    d->size_x = c->size[0];
    d->size_y = c->size[1];
    r = ashs__finish_axes(cx, sh);
    if (r != ASHS_OK) return r;
    nodes = (ldexp(d->nx - 1.0, d->max_level) + 1) * (ldexp(d->ny - 1.0, d->max_level) + 1);
    if (nodes > 1073741824.0) /* scene files stay below the library's 2^31 */
        return ashs__fail_key(cx, ad, "max_level", ASHS_ERR_RANGE, "a %d x %d sheet refined to level %d needs %.3g grid nodes (at most 2^30): "
                              "lower max_level or nx, ny", d->nx, d->ny, d->max_level, nodes);
    c->nx = d->nx;
    c->max_level = d->max_level;
    return ashs__check_desc(cx);
}

/* Line i of the key reference (see ashs_key_reference_line): the desc sections' own keys and
   the desc fields' keys, section by section. */
static int ashs__reference_key(int i, const char **section, const ashs__key **own, const ash_desc_field **field)
{
    static const char *const sections[] = {"sheet", "solver", "adaptivity"};
    const ashs__key *owns[3];
    int s, k;
    owns[0] = ashs__sheet_keys; owns[1] = ashs__solver_keys; owns[2] = ashs__adapt_keys;
    for (s = 0; s < 3; s++) {
        *section = sections[s];
        for (k = 0; k < ash_desc_field_count(); k++) {
            const ash_desc_field *f = ash_desc_field_at(k);
            if (f->key && strcmp(f->section, sections[s]) == 0 && i-- == 0) { *own = NULL; *field = f; return 1; }
        }
        for (k = 0; owns[s][k].name; k++)
            if (i-- == 0) { *own = &owns[s][k]; *field = NULL; return 1; }
    }
    return 0;
}

/* The type of a key as the reference says it. */
static const char *ashs__type_text(const ashs__key *k)
{
    switch (k->type) {
    case ASHS__INT: return "integer";
    case ASHS__BOOL: return "boolean";
    case ASHS__ENUM: return "name";
    case ASHS__REAL: return "number";
    case ASHS__VEC: return k->n == 3 ? "3 numbers" : "1 or 2 numbers";
    default: return "?";
    }
}

/* A desc field's default in scene-file words. */
static void ashs__default_text(const ash_desc_field *f, char *out, size_t cap)
{
    if (strcmp(f->name, "ny") == 0) snprintf(out, cap, "nx");
    else if (f->type == ASH_FIELD_BOOL) snprintf(out, cap, "%s", f->def[0] ? "true" : "false");
    else if (f->type == ASH_FIELD_ENUM) snprintf(out, cap, "%s", f->names[(int)f->def[0]]);
    else if (f->type == ASH_FIELD_VEC3) snprintf(out, cap, "%g %g %g", f->def[0], f->def[1], f->def[2]);
    else snprintf(out, cap, "%g", f->def[0]);
}

/* The values a key accepts in scene-file words: its range, or its names. */
static void ashs__accepts_text(const ashs__key *k, char *out, size_t cap)
{
    size_t n = 0;
    int j;
    out[0] = '\0';
    if (k->type == ASHS__BOOL) return;
    if (k->type != ASHS__ENUM) { ashs__range_text(k, out, cap); return; }
    for (j = 0; k->names[j] && n < cap; j++) n += (size_t)snprintf(out + n, cap - n, "%s%s", j ? ", " : "", k->names[j]);
}

ASHSDEF int ashs_key_reference_line(int i, char *out, size_t cap)
{
    const char *section, *def = "", *doc = "";
    const ashs__key *own;
    const ash_desc_field *f;
    ashs__key k;
    char dtext[64], range[160];
    if (!out || cap == 0) return 0;
    if (i == 0) { snprintf(out, cap, "| section | key | type | unit | default | accepts | what |"); return 1; }
    if (i == 1) { snprintf(out, cap, "|---|---|---|---|---|---|---|"); return 1; }
    if (!ashs__reference_key(i - 2, &section, &own, &f)) return 0;
    if (f) {
        k = ashs__desc_key(f);
        ashs__default_text(f, dtext, sizeof dtext);
        def = dtext;
        doc = f->doc;
    } else {
        size_t j;
        k = *own;
        for (j = 0; j < sizeof ashs__own_key_docs / sizeof ashs__own_key_docs[0]; j++)
            if (strcmp(ashs__own_key_docs[j][0], k.name) == 0) { def = ashs__own_key_docs[j][1]; doc = ashs__own_key_docs[j][2]; }
    }
    ashs__accepts_text(&k, range, sizeof range);
    snprintf(out, cap, "| [%s] | %s | %s | %s | %s | %s | %s |", section, k.name, ashs__type_text(&k), k.unit ? k.unit : "",
             def, range, doc);
    return 1;
}

/* >>scene: load, free, override ----------------------------------------------------------- */

static void ashs__free_compiled(ashs_scene *sc)
{
    int k, p;
    for (k = 0; k < sc->object_count; k++) {
        ashs_object *o = &sc->objects[k];
        for (p = 0; p < o->part_count; p++) {
            if (o->parts[p].points != o->list) ASHS_FREE(o->parts[p].points);
            ASHS_FREE(o->parts[p].faces);
        }
        ASHS_FREE(o->parts);
        ASHS_FREE(o->list);
    }
    ASHS_FREE(sc->objects);
    ASHS_FREE(sc->clamps);
    ASHS_FREE(sc->refines);
    sc->objects = NULL; sc->clamps = NULL; sc->refines = NULL;
    sc->object_count = sc->clamp_count = sc->refine_count = 0;
}

/* Compiles doc into a fresh scene body: all three passes. */
static ashs_result ashs__compile(ashs__doc *doc, ashs_scene *sc, int allow_files, ashs_error *err)
{
    ashs__ctx cx;
    ashs_result r;
    memset(&cx, 0, sizeof cx);
    cx.doc = doc; cx.sc = sc; cx.err = err; cx.allow_files = allow_files;
    ashs__desc_keys(cx.desc_keys);
    ashs__scene_defaults(sc);
    r = ashs__compile_sections(&cx);
    if (r == ASHS_OK) r = ashs__finish_sheet(&cx);
    if (r == ASHS_OK) r = ashs__finish_sections(&cx);
    if (r != ASHS_OK) ashs__free_compiled(sc);
    return r;
}

/* The scene's name and directory from its path: "examples/fig6_cup.ini" -> "fig6_cup". */
static void ashs__names_from_path(ashs_scene *sc, const char *path)
{
    const char *slash = strrchr(path, '/'), *base = slash ? slash + 1 : path, *dot = strrchr(base, '.');
    size_t n = dot && dot > base ? (size_t)(dot - base) : strlen(base);
    ashs__copy(sc->file, sizeof sc->file, path);
    if (slash) {
        size_t dn = (size_t)(slash - path);
        if (dn >= sizeof sc->dir) dn = sizeof sc->dir - 1;
        memcpy(sc->dir, path, dn);
        sc->dir[dn] = '\0';
        if (dn == 0) ashs__copy(sc->dir, sizeof sc->dir, "/");
    }
    if (n >= sizeof sc->name) n = sizeof sc->name - 1;
    memcpy(sc->name, base, n);
    sc->name[n] = '\0';
}

static ashs_result ashs__load_buffer(const char *buf, size_t size, const char *name, const char *dir, int allow_files,
                                     ashs_scene **out, ashs_error *err)
{
    ashs_scene *sc = (ashs_scene *)ASHS_MALLOC(sizeof *sc);
    ashs__doc *doc = (ashs__doc *)ASHS_MALLOC(sizeof *doc);
    char keep_name[ASHS_MAX_NAME];
    ashs_result r;
    if (!sc || !doc) { ASHS_FREE(sc); ASHS_FREE(doc); return ashs__fail(err, ASHS_ERR_NOMEM, name, 0, 0, "out of memory"); }
    memset(sc, 0, sizeof *sc);
    memset(doc, 0, sizeof *doc);
    ashs__copy(doc->file, sizeof doc->file, name);
    if (allow_files) ashs__names_from_path(sc, name);
    else ashs__copy(sc->name, sizeof sc->name, name);
    if (dir) ashs__copy(sc->dir, sizeof sc->dir, dir);
    ashs__copy(keep_name, sizeof keep_name, sc->name);
    r = ashs__parse(doc, buf, size, err);
    if (r == ASHS_OK) r = ashs__compile(doc, sc, allow_files, err);
    if (r != ASHS_OK) { ashs__doc_free(doc); ASHS_FREE(sc); return r; }
    if (!sc->name[0]) ashs__copy(sc->name, sizeof sc->name, keep_name);
    sc->doc = doc;
    *out = sc;
    return ASHS_OK;
}

ASHSDEF ashs_result ashs_load(const char *path, ashs_scene **out, ashs_error *err)
{
    ashs_error local;
    char *buf;
    size_t size;
    ashs_result r;
    if (!err) err = &local;
    ashs__clear_error(err);
    if (!out) return ashs__fail(err, ASHS_ERR_NULL, "", 0, 0, "out is NULL");
    *out = NULL;
    if (!path) return ashs__fail(err, ASHS_ERR_NULL, "", 0, 0, "path is NULL");
    r = ashs__read_file(path, ASHS_MAX_FILE, &buf, &size);
    if (r == ASHS_ERR_IO) { ASHS_FREE(buf); return ashs__fail(err, r, path, 0, 0, "cannot open or read the file"); }
    if (r == ASHS_ERR_LIMIT) { ASHS_FREE(buf); return ashs__fail(err, r, path, 0, 0, "the file is larger than %d bytes", ASHS_MAX_FILE); }
    if (r != ASHS_OK) { ASHS_FREE(buf); return ashs__fail(err, r, path, 0, 0, "out of memory"); }
    r = ashs__load_buffer(buf, size, path, NULL, 1, out, err);
    ASHS_FREE(buf);
    return r;
}

ASHSDEF ashs_result ashs_load_memory(const void *data, size_t size, const char *name, const char *base_dir, ashs_scene **out,
                                     ashs_error *err)
{
    ashs_error local;
    if (!err) err = &local;
    ashs__clear_error(err);
    if (!out) return ashs__fail(err, ASHS_ERR_NULL, "", 0, 0, "out is NULL");
    *out = NULL;
    if (!data && size) return ashs__fail(err, ASHS_ERR_NULL, "", 0, 0, "data is NULL");
    return ashs__load_buffer(size ? (const char *)data : "", size, name ? name : "(memory)", base_dir, base_dir != NULL, out, err);
}

ASHSDEF void ashs_free(ashs_scene *sc)
{
    if (!sc) return;
    ashs__free_compiled(sc);
    ashs__doc_free(sc->doc);
    ASHS_FREE(sc);
}

ASHSDEF const char *ashs_last_error(const ashs_scene *sc) { return sc ? sc->error.text : "scene is NULL"; }

ASHSDEF int ashs_fuzz_one(const uint8_t *data, size_t size)
{
    ashs_scene *sc = NULL;
    ashs_error err;
    if (ashs_load_memory(data, size, "fuzz", NULL, &sc, &err) == ASHS_OK) ashs_free(sc);
    return 0;
}

/* Splits "section.key" or "section.N.key". Returns 0 if malformed; n is 0 when not given. */
static int ashs__split_key(const char *full, char *sec, char *key, int *n)
{
    const char *d1 = strchr(full, '.'), *d2;
    size_t ls;
    *n = 0;
    if (!d1 || d1 == full) return 0;
    ls = (size_t)(d1 - full);
    if (ls >= ASHS__KEY_MAX) return 0;
    memcpy(sec, full, ls);
    sec[ls] = '\0';
    d2 = strchr(d1 + 1, '.');
    if (d2) {
        char *end;
        long x = strtol(d1 + 1, &end, 10);
        if (end != d2 || x < 1 || x > 1000000) return 0;
        *n = (int)x;
        d1 = d2;
    }
    if (!d1[1] || strlen(d1 + 1) >= ASHS__KEY_MAX || strchr(d1 + 1, '.')) return 0;
    ashs__copy(key, ASHS__KEY_MAX, d1 + 1);
    return 1;
}

/* The doc section an override names; a unique section the file lacks is created. */
static ashs_result ashs__set_section(ashs_scene *sc, const char *sec, int n, const char *full, int *out)
{
    ashs__doc *d = sc->doc;
    int def = ashs__def_index(sec), count = 0, k, pick = -1;
    ashs_error *e = &sc->error;
    if (def < 0) {
        const char *near = ashs__nearest(sec, &ashs__secdefs[0].name, sizeof ashs__secdefs[0]);
        return ashs__fail(e, ASHS_ERR_UNKNOWN, "--set", 0, 0, "%s: unknown section [%s]%s%s%s", full, sec,
                          near ? " (did you mean [" : "", near ? near : "", near ? "]?)" : "");
    }
    for (k = 0; k < d->nsec; k++)
        if (strcmp(d->sec[k].name, sec) == 0 && (++count == n || (n == 0 && pick < 0))) pick = k;
    if (n == 0 && count > 1)
        return ashs__fail(e, ASHS_ERR_RANGE, "--set", 0, 0, "%s: the scene has %d [%s] sections: say which, as %s.N.key", full, count, sec, sec);
    if (n > count && !(count == 0 && n == 1 && !ashs__secdefs[def].repeated))
        return ashs__fail(e, ASHS_ERR_RANGE, "--set", 0, 0, "%s: the scene has %d [%s] section%s", full, count, sec, count == 1 ? "" : "s");
    if (pick < 0) {
        if (ashs__secdefs[def].repeated)
            return ashs__fail(e, ASHS_ERR_RANGE, "--set", 0, 0, "%s: the scene has no [%s] to change", full, sec);
        if (ashs__add_section(d, sec, strlen(sec), 0, 0) != ASHS_OK) return ashs__fail(e, ASHS_ERR_NOMEM, "--set", 0, 0, "out of memory");
        pick = d->nsec - 1;
    }
    *out = pick;
    return ASHS_OK;
}

/* Recompiles after an override; on success the new body replaces the old one. */
static ashs_result ashs__recompile(ashs_scene *sc)
{
    ashs_scene tmp;
    ashs_result r;
    memset(&tmp, 0, sizeof tmp);
    memcpy(tmp.name, sc->name, sizeof tmp.name);
    memcpy(tmp.file, sc->file, sizeof tmp.file);
    memcpy(tmp.dir, sc->dir, sizeof tmp.dir);
    tmp.description[0] = '\0';
    r = ashs__compile(sc->doc, &tmp, sc->file[0] != '\0' || sc->dir[0] != '\0', &sc->error);
    if (r != ASHS_OK) return r;
    ashs__free_compiled(sc);
    tmp.doc = sc->doc;
    tmp.error = sc->error;
    *sc = tmp;
    return ASHS_OK;
}

/* What an override changed in the doc, so that a failed one can be taken back. */
typedef struct ashs__change {
    int entry, added, old_line, old_nsec;
    char *old_value, *old_origin;
} ashs__change;

/* Puts value into key of doc section s (hiding the old value's continuation lines). */
static ashs_result ashs__change_entry(ashs__doc *d, int s, const char *key, const char *value, const char *full, ashs__change *c)
{
    int e = ashs__find(d, s, key), k;
    if (e < 0) {
        if (ashs__add_entry(d, s, key, value, 0, 0, 0, 0) != ASHS_OK) return ASHS_ERR_NOMEM;
        c->entry = d->nent - 1;
        c->added = 1;
    } else {
        char *v = ashs__strdup(value);
        if (!v) return ASHS_ERR_NOMEM;
        c->entry = e;
        c->old_value = d->ent[e].value; c->old_origin = d->ent[e].origin; c->old_line = d->ent[e].line;
        d->ent[e].value = v; d->ent[e].origin = NULL; d->ent[e].line = 0;
        for (k = e + 1; k < d->nent && d->ent[k].cont && d->ent[k].section == s; k++) d->ent[k].section = -2 - s; /* hidden */
    }
    d->ent[c->entry].origin = ashs__strdup(full);
    return d->ent[c->entry].origin ? ASHS_OK : ASHS_ERR_NOMEM;
}

/* keep 1: the change stays (hidden lines are dropped); 0: the doc is as it was. */
static void ashs__finish_change(ashs__doc *d, ashs__change *c, int keep)
{
    int k;
    ashs__entry *e = &d->ent[c->entry];
    if (keep) {
        ASHS_FREE(c->old_value);
        ASHS_FREE(c->old_origin);
        for (k = 0; k < d->nent; k++) if (d->ent[k].section <= -2) d->ent[k].section = -1;
        return;
    }
    ASHS_FREE(e->origin);
    ASHS_FREE(e->value);
    if (c->added) d->nent--;
    else {
        e->value = c->old_value; e->origin = c->old_origin; e->line = c->old_line;
        for (k = 0; k < d->nent; k++) if (d->ent[k].section <= -2) d->ent[k].section = -2 - d->ent[k].section;
    }
    d->nsec = c->old_nsec;
}

/* Puts one override into the doc without validating it: c records how to take it back. */
static ashs_result ashs__stage(ashs_scene *sc, const char *key, const char *value, ashs__change *c)
{
    char sec[ASHS__KEY_MAX], name[ASHS__KEY_MAX], full[400];
    int n, s = -1;
    ashs_result r;
    memset(c, 0, sizeof *c);
    c->entry = -1;
    c->old_nsec = sc->doc->nsec;
    if (!key || !value) return ashs__fail(&sc->error, ASHS_ERR_NULL, "--set", 0, 0, "key or value is NULL");
    snprintf(full, sizeof full, "%s=%s", key, value);
    if (!ashs__split_key(key, sec, name, &n))
        return ashs__fail(&sc->error, ASHS_ERR_SYNTAX, "--set", 0, 0, "%s: expected section.key=value or section.N.key=value", full);
    if (strlen(value) > ASHS_MAX_LINE)
        return ashs__fail(&sc->error, ASHS_ERR_LIMIT, "--set", 0, 0, "%.40s...: the value is longer than %d characters", full, ASHS_MAX_LINE);
    r = ashs__set_section(sc, sec, n, full, &s);
    if (r != ASHS_OK) return r;
    r = ashs__change_entry(sc->doc, s, name, value, full, c);
    if (r != ASHS_OK) {
        if (c->entry >= 0) ashs__finish_change(sc->doc, c, 0);
        else sc->doc->nsec = c->old_nsec;
        c->entry = -2; /* taken back already */
        return ashs__fail(&sc->error, r, "--set", 0, 0, "out of memory");
    }
    return ASHS_OK;
}

/* Validates the staged changes cs[0..n) together; keeps them all or takes them all back (the
   newest first, so each finds the doc as it left it). */
static ashs_result ashs__commit(ashs_scene *sc, ashs__change *cs, int n, ashs_result r)
{
    int k;
    if (r == ASHS_OK) r = ashs__recompile(sc);
    if (r == ASHS_OK) { /* every change was staged */
        for (k = 0; k < n; k++) ashs__finish_change(sc->doc, &cs[k], 1);
        return ASHS_OK;
    }
    for (k = n - 1; k >= 0; k--) {
        if (cs[k].entry >= 0) ashs__finish_change(sc->doc, &cs[k], 0);
        else if (cs[k].entry == -1) sc->doc->nsec = cs[k].old_nsec; /* -2: taken back already */
    }
    return r;
}

ASHSDEF ashs_result ashs_set(ashs_scene *sc, const char *key, const char *value)
{
    ashs__change c;
    if (!sc) return ASHS_ERR_NULL;
    ashs__clear_error(&sc->error);
    return ashs__commit(sc, &c, 1, ashs__stage(sc, key, value, &c));
}

/* Splits "section.key = value" into key (trimmed, in buf) and *value. */
static ashs_result ashs__split_arg(ashs_scene *sc, const char *assignment, char key[128], const char **value)
{
    const char *eq;
    size_t n;
    if (!assignment) return ashs__fail(&sc->error, ASHS_ERR_NULL, "--set", 0, 0, "assignment is NULL");
    eq = strchr(assignment, '=');
    if (!eq || eq == assignment) return ashs__fail(&sc->error, ASHS_ERR_SYNTAX, "--set", 0, 0, "%.100s: expected section.key=value", assignment);
    n = (size_t)(eq - assignment);
    if (n >= 128) return ashs__fail(&sc->error, ASHS_ERR_SYNTAX, "--set", 0, 0, "%.60s...: the key is too long", assignment);
    memcpy(key, assignment, n);
    key[n] = '\0';
    while (n > 0 && ashs__is_space(key[n - 1])) key[--n] = '\0';
    for (eq++; ashs__is_space(*eq); eq++) {}
    *value = eq;
    return ASHS_OK;
}

ASHSDEF ashs_result ashs_set_arg(ashs_scene *sc, const char *assignment)
{
    return ashs_set_args(sc, &assignment, 1);
}

ASHSDEF ashs_result ashs_set_args(ashs_scene *sc, const char *const *assignments, int n)
{
    ashs__change *cs;
    ashs_result r = ASHS_OK;
    int k, staged = 0;
    if (!sc) return ASHS_ERR_NULL;
    ashs__clear_error(&sc->error);
    if (n <= 0) return ASHS_OK;
    if (!assignments) return ashs__fail(&sc->error, ASHS_ERR_NULL, "--set", 0, 0, "assignments is NULL");
    cs = (ashs__change *)ASHS_MALLOC(sizeof(ashs__change) * (size_t)n);
    if (!cs) return ashs__fail(&sc->error, ASHS_ERR_NOMEM, "--set", 0, 0, "out of memory");
    for (k = 0; k < n && r == ASHS_OK; k++) {
        char key[128];
        const char *value = NULL;
        r = ashs__split_arg(sc, assignments[k], key, &value);
        if (r == ASHS_OK) r = ashs__stage(sc, key, value, &cs[staged++]);
    }
    r = ashs__commit(sc, cs, staged, r);
    ASHS_FREE(cs);
    return r;
}

/* >>build ------------------------------------------------------------------------------ */

/* What a path callback needs: the path and where its point or body started. */
struct ashs__mover {
    const ashs_path *path;
    double start[3];
    double q0[4];
};

/* The offset of a path at time t from its start, and the time it has moved for. */
static double ashs__path_offset(const ashs_path *p, double t, double off[3])
{
    double tau = t - p->start, e1[3], e2[3], w, c, s;
    int k;
    if (tau < 0) tau = 0;
    if (p->stop > 0 && tau > p->stop - p->start) tau = p->stop - p->start;
    off[0] = off[1] = off[2] = 0;
    if (p->type == ASHS_PATH_LINE)
        for (k = 0; k < 3; k++) off[k] = p->velocity[k] * tau;
    else if (p->type == ASHS_PATH_CIRCLE) {
        /* the start lies on the circle: its centre is radius away along -e1 */
        ashs__plane_basis(p->normal, e1, e2);
        w = 2 * ASHS__PI * p->frequency * tau;
        c = cos(w) - 1;
        s = sin(w);
        for (k = 0; k < 3; k++) off[k] = p->radius * (c * e1[k] + s * e2[k]);
    }
    return tau;
}

static void ashs__clamp_path(void *user, double t, double pos[3])
{
    const ashs__mover *m = (const ashs__mover *)user;
    double off[3];
    int k;
    ashs__path_offset(m->path, t, off);
    for (k = 0; k < 3; k++) pos[k] = m->start[k] + off[k];
}

static void ashs__body_path(void *user, double t, double pos[3], double quat[4])
{
    const ashs__mover *m = (const ashs__mover *)user;
    double off[3], spin[4], tau = ashs__path_offset(m->path, t, off);
    int k;
    for (k = 0; k < 3; k++) pos[k] = m->start[k] + off[k];
    ashs__quat_axis_angle(m->path->spin_axis, m->path->spin * tau, spin);
    ashs__quat_mul(spin, m->q0, quat);
}

ASHSDEF void ashs_rest_position(const ashs_scene *sc, int i, int j, double pos[3])
{
    const ash_desc *d = &sc->desc;
    double u = i * d->size_x / (d->nx - 1), v = j * d->size_y / (d->ny - 1);
    int k;
    for (k = 0; k < 3; k++) pos[k] = d->origin[k] + u * d->axis_u[k] + v * d->axis_v[k];
}

static ashs_result ashs__build_fail(ashs_world *w, const char *what, const char *detail)
{
    snprintf(w->error, sizeof w->error, "%s: %s", what, detail);
    return ASHS_ERR_BUILD;
}

static ashs__mover *ashs__new_mover(ashs_world *w, const ashs_path *p)
{
    ashs__mover *m;
    if (w->mover_count >= w->mover_cap) return NULL; /* counted before: pointers must not move */
    m = &w->movers[w->mover_count++];
    memset(m, 0, sizeof *m);
    m->path = p;
    m->q0[0] = 1;
    return m;
}

static int ashs__resolve(int x, int n) { return x == ASHS_LAST ? n - 1 : x; }

static ashs_result ashs__build_clamps(ashs_world *w)
{
    const ashs_scene *sc = w->scene;
    int c, i, j;
    for (c = 0; c < sc->clamp_count; c++) {
        const ashs_clamp *cl = &sc->clamps[c];
        if (!cl->enabled) continue;
        for (j = ashs__resolve(cl->j[0], sc->desc.ny); j <= ashs__resolve(cl->j[1], sc->desc.ny); j++)
            for (i = ashs__resolve(cl->i[0], sc->desc.nx); i <= ashs__resolve(cl->i[1], sc->desc.nx); i++) {
                ashs__mover *m = NULL;
                ash_result r;
                if (cl->path.type != ASHS_PATH_NONE) {
                    m = ashs__new_mover(w, &cl->path);
                    if (!m) return ashs__build_fail(w, "ashs_build", "mover count mismatch");
                    ashs_rest_position(sc, i, j, m->start);
                }
                r = ash_clamp(w->sheet, i, j, m ? ashs__clamp_path : NULL, m);
                if (r != ASH_OK) return ashs__build_fail(w, "ash_clamp", ash_last_error(w->sheet));
            }
    }
    return ASHS_OK;
}

static ash_shape ashs__shape(ash_shape_type type, double x, double y, double z)
{
    ash_shape s;
    memset(&s, 0, sizeof s);
    s.type = type;
    s.center[0] = x; s.center[1] = y; s.center[2] = z;
    return s;
}

/* A box turned by angle a about the body's z axis (columns of rotation: the shape's axes). */
static ash_shape ashs__zbox(double r, double a, double z, double hx, double hy, double hz)
{
    double c = cos(a), s = sin(a);
    ash_shape b = ashs__shape(ASH_SHAPE_BOX, r * c, r * s, z);
    b.half_extents[0] = hx; b.half_extents[1] = hy; b.half_extents[2] = hz;
    b.rotation[0] = c; b.rotation[1] = -s; b.rotation[3] = s; b.rotation[4] = c; b.rotation[8] = 1;
    return b;
}

/* The paper's cup: a ring of slabs whose outer faces touch, a base disc, and a handle of
   square cross-section from three boxes (two arms and an upright). Returns the count. */
static int ashs__cup_shapes(const ashs_object *o, ash_shape *out)
{
    int k, n = 0;
    double R = o->radius, w = o->wall, H = o->height, hs = 0.5 * o->handle_size, a = o->handle_angle * ASHS__PI / 180;
    for (k = 0; k < o->slabs; k++)
        out[n++] = ashs__zbox(R - 0.5 * w, 2 * ASHS__PI * k / o->slabs, 0.5 * H, 0.5 * w, R * tan(ASHS__PI / o->slabs), 0.5 * H);
    out[n] = ashs__shape(ASH_SHAPE_CYLINDER, 0, 0, 0.5 * o->base);
    out[n].radius = R - 0.5 * w;
    out[n++].half_height = 0.5 * o->base;
    if (o->handle) {
        double r0 = R - 0.5 * w, r1 = R + o->handle_reach, zc = 0.5 * H, dz = 0.5 * o->handle_height;
        out[n++] = ashs__zbox(0.5 * (r0 + r1), a, zc - dz, 0.5 * (r1 - r0), hs, hs);
        out[n++] = ashs__zbox(0.5 * (r0 + r1), a, zc + dz, 0.5 * (r1 - r0), hs, hs);
        out[n++] = ashs__zbox(r1 - hs, a, zc, hs, hs, dz + hs);
    }
    return n;
}

static int ashs__shape_count(const ashs_object *o)
{
    if (o->type == ASHS_CUP) return o->slabs + 1 + 3 * o->handle;
    if (o->type == ASHS_POLES) return o->list_count / 2;
    if (o->type == ASHS_OBJ) return o->part_count;
    return 1;
}

static void ashs__hull_shape(const ashs_part *p, ash_shape *s)
{
    *s = ashs__shape(ASH_SHAPE_HULL, 0, 0, 0);
    s->points = p->points;
    s->point_count = p->point_count;
    s->faces = p->faces;
    s->face_count = p->face_count;
}

/* The shapes of an obstacle in its body frame. */
static int ashs__object_shapes(const ashs_object *o, ash_shape *out)
{
    int k;
    switch (o->type) {
    case ASHS_BOX: out[0] = ashs__shape(ASH_SHAPE_BOX, 0, 0, 0); memcpy(out[0].half_extents, o->half_extents, sizeof o->half_extents); return 1;
    case ASHS_SPHERE: out[0] = ashs__shape(ASH_SHAPE_SPHERE, 0, 0, 0); out[0].radius = o->radius; return 1;
    case ASHS_CAPSULE:
    case ASHS_CYLINDER:
        out[0] = ashs__shape(o->type == ASHS_CAPSULE ? ASH_SHAPE_CAPSULE : ASH_SHAPE_CYLINDER, 0, 0, 0);
        out[0].radius = o->radius;
        out[0].half_height = o->half_height;
        return 1;
    case ASHS_PLANE: out[0] = ashs__shape(ASH_SHAPE_PLANE, 0, 0, 0); return 1;
    case ASHS_HULL: ashs__hull_shape(&o->parts[0], &out[0]); return 1;
    case ASHS_OBJ: for (k = 0; k < o->part_count; k++) ashs__hull_shape(&o->parts[k], &out[k]); return o->part_count;
    case ASHS_CUP: return ashs__cup_shapes(o, out);
    case ASHS_POLES:
        for (k = 0; k < o->list_count / 2; k++) {
            out[k] = ashs__shape(ASH_SHAPE_CYLINDER, o->list[2 * k], o->list[2 * k + 1], 0.5 * (o->z0 + o->z1));
            out[k].radius = o->radius;
            out[k].half_height = 0.5 * (o->z1 - o->z0);
        }
        return o->list_count / 2;
    default: return 0;
    }
}

static void ashs__body_motion(ashs_world *w, const ashs_object *o, ash_body_desc *b)
{
    int k;
    if (o->motion == ASHS_MOTION_KINEMATIC) {
        ashs__mover *m = ashs__new_mover(w, &o->path);
        if (!m) return;
        memcpy(m->start, o->position, sizeof m->start);
        memcpy(m->q0, o->quat, sizeof m->q0);
        b->path = ashs__body_path;
        b->path_user = m;
    } else if (o->motion == ASHS_MOTION_DYNAMIC) {
        b->dynamic = 1;
        b->mass = o->mass;
        b->use_gravity = o->use_gravity;
        for (k = 0; k < 3; k++) {
            b->inertia[k] = o->inertia[k];
            b->velocity[k] = o->velocity[k];
            b->angular_velocity[k] = o->angular_velocity[k] * ASHS__PI / 180;
        }
    }
}

static ashs_result ashs__build_object(ashs_world *w, int index)
{
    const ashs_object *o = &w->scene->objects[index];
    int n = ashs__shape_count(o), id = -1;
    ash_shape *shapes = (ash_shape *)ASHS_MALLOC(sizeof(ash_shape) * (size_t)(n > 0 ? n : 1));
    ash_body_desc b = ash_body_desc_default();
    ash_result r;
    if (!shapes) return ASHS_ERR_NOMEM;
    b.shape_count = ashs__object_shapes(o, shapes);
    b.shapes = shapes;
    memcpy(b.position, o->position, sizeof b.position);
    memcpy(b.orientation, o->quat, sizeof b.orientation);
    b.friction_static = o->friction_static;
    b.friction_kinetic = o->friction_kinetic;
    b.restitution = o->restitution;
    ashs__body_motion(w, o, &b);
    r = ash_add_body(w->sheet, &b, &id);
    ASHS_FREE(shapes);
    if (r != ASH_OK) {
        char what[64];
        snprintf(what, sizeof what, "ash_add_body ([%s] at line %d)", ashs_object_type_name(o->type), o->line);
        return ashs__build_fail(w, what, ash_last_error(w->sheet));
    }
    w->body_of_object[index] = id;
    w->body_count++;
    return ASHS_OK;
}

/* Path callbacks keep pointers into the mover array, so it is sized once, up front. */
static int ashs__count_movers(const ashs_scene *sc)
{
    int k, n = 0;
    for (k = 0; k < sc->clamp_count; k++) {
        const ashs_clamp *c = &sc->clamps[k];
        if (!c->enabled || c->path.type == ASHS_PATH_NONE) continue;
        n += (ashs__resolve(c->i[1], sc->desc.nx) - ashs__resolve(c->i[0], sc->desc.nx) + 1) *
             (ashs__resolve(c->j[1], sc->desc.ny) - ashs__resolve(c->j[0], sc->desc.ny) + 1);
    }
    for (k = 0; k < sc->object_count; k++) n += sc->objects[k].enabled && sc->objects[k].motion == ASHS_MOTION_KINEMATIC;
    return n;
}

static ashs_result ashs__build_parts(ashs_world *w)
{
    const ashs_scene *sc = w->scene;
    ashs_result r = ASHS_OK;
    int k;
    for (k = 0; k < sc->refine_count && r == ASHS_OK; k++) {
        const ashs_refine *f = &sc->refines[k];
        if (f->enabled && ash_refine_region(w->sheet, f->u0, f->v0, f->u1, f->v1, f->level) != ASH_OK)
            r = ashs__build_fail(w, "ash_refine_region", ash_last_error(w->sheet));
    }
    if (r == ASHS_OK) r = ashs__build_clamps(w);
    for (k = 0; k < sc->object_count && r == ASHS_OK; k++)
        if (sc->objects[k].enabled) r = ashs__build_object(w, k);
    if (r == ASHS_OK && sc->cfg.feature_refinement > 0 &&
        ash_set_feature_refinement(w->sheet, sc->cfg.feature_refinement) != ASH_OK)
        r = ashs__build_fail(w, "ash_set_feature_refinement", ash_last_error(w->sheet));
    return r;
}

/* [sheet] gust: desc.wind scaled by 1 + gust sin(2 pi (t - s / |wind|) / gust_period), s the
   distance downwind: a train of gust fronts carried by the mean wind. */
static void ashs__gust_wind(void *user, double t, const double pos[3], double w[3])
{
    const ashs_scene *sc = (const ashs_scene *)user;
    const double *m = sc->desc.wind;
    double speed = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]), s = 0, f;
    int k;
    if (speed > 0) s = (pos[0] * m[0] + pos[1] * m[1] + pos[2] * m[2]) / speed;
    f = 1 + sc->cfg.gust * sin(2 * 3.14159265358979323846 * (t - (speed > 0 ? s / speed : 0)) / sc->cfg.gust_period);
    for (k = 0; k < 3; k++) w[k] = m[k] * f;
}

ASHSDEF ashs_result ashs_build(const ashs_scene *sc, const ashs_build_opts *opts, ashs_world *w)
{
    ash_desc d;
    ash_result ar;
    ashs_result r;
    int k;
    if (!w) return ASHS_ERR_NULL;
    memset(w, 0, sizeof *w);
    if (!sc) { snprintf(w->error, sizeof w->error, "ashs_build: scene is NULL"); return ASHS_ERR_NULL; }
    w->scene = sc;
    d = sc->desc;
    if (opts) { d.clock = opts->clock; d.clock_user = opts->clock_user; d.log = opts->log; d.log_user = opts->log_user; }
    if (sc->cfg.gust > 0) { d.wind_fn = ashs__gust_wind; d.wind_user = (void *)sc; }
    w->mover_cap = ashs__count_movers(sc);
    w->movers = (ashs__mover *)ASHS_MALLOC(sizeof(ashs__mover) * (size_t)(w->mover_cap + 1));
    w->body_of_object = (int *)ASHS_MALLOC(sizeof(int) * (size_t)(sc->object_count + 1));
    if (!w->movers || !w->body_of_object) { ashs_world_free(w); return ASHS_ERR_NOMEM; }
    for (k = 0; k < sc->object_count; k++) w->body_of_object[k] = -1;
    ar = ash_create(&d, &w->sheet);
    if (ar != ASH_OK) {
        ashs_world_free(w); /* clears the world, so the message comes after it */
        snprintf(w->error, sizeof w->error, "ash_create: %s", ash_result_string(ar));
        return ar == ASH_ERR_NOMEM ? ASHS_ERR_NOMEM : ASHS_ERR_BUILD;
    }
    r = ashs__build_parts(w);
    if (r != ASHS_OK) {
        char keep[sizeof w->error];
        memcpy(keep, w->error, sizeof keep);
        ashs_world_free(w);
        memcpy(w->error, keep, sizeof keep);
    }
    return r;
}

ASHSDEF void ashs_world_free(ashs_world *w)
{
    if (!w) return;
    ash_destroy(w->sheet);
    ASHS_FREE(w->movers);
    ASHS_FREE(w->body_of_object);
    memset(w, 0, sizeof *w);
}

#endif /* ASHS__IMPLEMENTED */
#endif /* ASHS_IMPLEMENTATION */

/*
   MIT License

   Copyright (c) 2026 the adaptive_sheet authors

   Permission is hereby granted, free of charge, to any person obtaining a copy of this software
   and associated documentation files (the "Software"), to deal in the Software without
   restriction, including without limitation the rights to use, copy, modify, merge, publish,
   distribute, sublicense, and/or sell copies of the Software, and to permit persons to whom the
   Software is furnished to do so, subject to the following conditions:

   The above copyright notice and this permission notice shall be included in all copies or
   substantial portions of the Software.

   THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING
   BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND
   NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM,
   DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
   OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
*/
