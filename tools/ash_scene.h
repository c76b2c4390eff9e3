/* ash_scene.h - v0.1 - scene files for adaptive_sheet.h: parse, validate, override, build

   A scene file says everything one simulation needs: the sheet, the solver, the refinement
   settings, clamps, hand refinement, obstacles, the camera, what to run and what to write.
   The paper's figures, the tests and the benchmark read the same files (examples/*.ini), so a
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
     [sheet]      required. nx (10), ny (= nx): level-0 masses, 2..4096; size: side lengths,
                  one number for a square or two (1 1, m); origin: position of material point
                  (0,0) (0 0 0, m); axis_u, axis_v: directions of u and v, normalised
                  (1 0 0, 0 1 0); mass: total mass of the level-0 sheet (0.1 kg); stiffness: k
                  (100 N/m); damping: c along each spring (0.2 N s/m); drag: air drag per unit
                  mass (0 1/s); gravity (0 0 -9.81 m/s^2); thickness: collision radius of a
                  point (0.005 m)
     [solver]     time_step: one step T (1/60 s); substeps: level-0 sub-steps per step, 0 =
                  the smallest stable count (0); integrator: explicit | symplectic | implicit
                  (explicit; implicit needs a build with ASH_USE_CHOLMOD); check_stability (true)
     [adaptivity] adaptive: refine where the sheet creases (true); rule: paper | consistent
                  (paper); split_angle: S (25 deg); split_angle_step: dS (15 deg);
                  max_level 0..10 (3); initial_room 0..10 (2); start_level (0);
                  feature_refinement: refine within this distance of thin obstacle features,
                  0 = off (0 m)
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
                  [plane] normal (0 0 1; solid below), draw_size (drawn square side, 2 m)
                  [hull] points: x y z ... (4..64 points, m)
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
                  or none (csv); fps: video frame rate, 0 = 1 / (time_step frame_every)
                  clamped to 1..60 (0)
     [render]     width (800), height (600), samples 0|1|2|4|8 (4), background (0.92 0.92
                  0.92), sheet_front, sheet_back (the renderer's defaults), wireframe (false)

   OVERRIDES  ashs_set(scene, "section.key", "value") changes one value as if the file said it
     and re-validates the whole scene (on failure nothing changes). A repeated section is named
     with its 1-based position among its kind: "cylinder.2.radius"; "clamp.key" means the only
     [clamp]. A unique section that the file lacks is created.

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
    ASHS_MAX_NAME = 64,            /* scene names and descriptions are cut at 255 */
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
typedef enum ashs_motion { ASHS_STATIC = 0, ASHS_KINEMATIC, ASHS_DYNAMIC } ashs_motion;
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

/* [sheet], [solver] and [adaptivity] as written (desc below is what they build). */
typedef struct ashs_sheet_cfg {
    int nx, ny;
    double size[2], origin[3], axis_u[3], axis_v[3];
    double mass, stiffness, damping, drag, gravity[3], thickness;
    double time_step;
    int substeps, integrator, check_stability;
    int adaptive, rule;
    double split_angle, split_angle_step;
    int max_level, initial_room, start_level;
    double feature_refinement;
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

/* The message of the last failed ashs_set ("" if none). */
ASHSDEF const char *ashs_last_error(const ashs_scene *scene);

/* The fixed message of a result code. */
ASHSDEF const char *ashs_result_string(ashs_result r);

/* The section name of an object type ("box", "cup", ...). */
ASHSDEF const char *ashs_object_type_name(ashs_object_type type);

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
} ashs__key;

/* Where a value came from, for messages. */
typedef struct ashs__at {
    const char *file;
    int line, col;
    const char *section, *key;
    const char *origin;       /* the --set text, or NULL */
} ashs__at;

static ashs_result ashs__vfail(ashs_error *e, ashs_result code, const ashs__at *at, int col_off, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (at->origin) return ashs__fail(e, code, "--set", 0, 0, "%s: %s.%s: %s", at->origin, at->section, at->key, msg);
    return ashs__fail(e, code, at->file, at->line, at->col > 0 ? at->col + col_off : 0, "%s.%s: %s", at->section, at->key, msg);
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
    char want[96];
    int bad = (k->flags & ASHS__GT) ? !(v > k->lo) : !(v >= k->lo);
    if (!bad && !(v <= k->hi)) bad = 1;
    if (!bad) return ASHS_OK;
    ashs__range_text(k, want, sizeof want);
    return ashs__vfail(e, ASHS_ERR_RANGE, at, col_off, "must be %s (got %g)", want, v);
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
    {name, type, flags, n, nmin, offsetof(st, field), lo, hi, unit, names}
#define ASHS__END {NULL, ASHS__INT, 0, 0, 0, 0, 0, 0, NULL, NULL}

static const char *const ashs__integrators[] = {"explicit", "symplectic", "implicit", NULL};
static const char *const ashs__rules[] = {"paper", "consistent", NULL};
static const char *const ashs__paths[] = {"none", "line", "circle", NULL};
static const char *const ashs__motions[] = {"static", "kinematic", "dynamic", NULL};
static const char *const ashs__outputs[] = {"shaded", "map", "obj", "ply", "csv", "video", NULL};

typedef ashs_sheet_cfg ashs__cfg;

static const ashs__key ashs__scene_keys[] = {
    ASHS__K("name", ASHS__STRING, 0, ASHS_MAX_NAME, 0, ashs_scene, name, 0, 0, NULL, NULL),
    ASHS__K("description", ASHS__STRING, 0, 256, 0, ashs_scene, description, 0, 0, NULL, NULL),
    ASHS__END};

static const ashs__key ashs__sheet_keys[] = {
    ASHS__K("nx", ASHS__INT, 0, 1, 1, ashs__cfg, nx, 2, 4096, NULL, NULL),
    ASHS__K("ny", ASHS__INT, 0, 1, 1, ashs__cfg, ny, 2, 4096, NULL, NULL),
    ASHS__K("size", ASHS__VEC, ASHS__GT, 2, 1, ashs__cfg, size, 0, 1e6, "m", NULL),
    ASHS__K("origin", ASHS__VEC, 0, 3, 3, ashs__cfg, origin, -1e6, 1e6, "m", NULL),
    ASHS__K("axis_u", ASHS__VEC, 0, 3, 3, ashs__cfg, axis_u, -1e6, 1e6, NULL, NULL),
    ASHS__K("axis_v", ASHS__VEC, 0, 3, 3, ashs__cfg, axis_v, -1e6, 1e6, NULL, NULL),
    ASHS__K("mass", ASHS__REAL, ASHS__GT, 1, 1, ashs__cfg, mass, 0, 1e9, "kg", NULL),
    ASHS__K("stiffness", ASHS__REAL, ASHS__GT, 1, 1, ashs__cfg, stiffness, 0, 1e12, "N/m", NULL),
    ASHS__K("damping", ASHS__REAL, 0, 1, 1, ashs__cfg, damping, 0, 1e12, "N s/m", NULL),
    ASHS__K("drag", ASHS__REAL, 0, 1, 1, ashs__cfg, drag, 0, 1e6, "1/s", NULL),
    ASHS__K("gravity", ASHS__VEC, 0, 3, 3, ashs__cfg, gravity, -1e6, 1e6, "m/s^2", NULL),
    ASHS__K("thickness", ASHS__REAL, 0, 1, 1, ashs__cfg, thickness, 0, 1e3, "m", NULL),
    ASHS__END};

static const ashs__key ashs__solver_keys[] = {
    ASHS__K("time_step", ASHS__REAL, ASHS__GT, 1, 1, ashs__cfg, time_step, 0, 1e3, "s", NULL),
    ASHS__K("substeps", ASHS__INT, 0, 1, 1, ashs__cfg, substeps, 0, 1000000, NULL, NULL),
    ASHS__K("integrator", ASHS__ENUM, 0, 1, 1, ashs__cfg, integrator, 0, 0, NULL, ashs__integrators),
    ASHS__K("check_stability", ASHS__BOOL, 0, 1, 1, ashs__cfg, check_stability, 0, 0, NULL, NULL),
    ASHS__END};

static const ashs__key ashs__adapt_keys[] = {
    ASHS__K("adaptive", ASHS__BOOL, 0, 1, 1, ashs__cfg, adaptive, 0, 0, NULL, NULL),
    ASHS__K("rule", ASHS__ENUM, 0, 1, 1, ashs__cfg, rule, 0, 0, NULL, ashs__rules),
    ASHS__K("split_angle", ASHS__REAL, 0, 1, 1, ashs__cfg, split_angle, 0, 180, "deg", NULL),
    ASHS__K("split_angle_step", ASHS__REAL, 0, 1, 1, ashs__cfg, split_angle_step, 0, 180, "deg", NULL),
    ASHS__K("max_level", ASHS__INT, 0, 1, 1, ashs__cfg, max_level, 0, ASH_MAX_LEVEL, NULL, NULL),
    ASHS__K("initial_room", ASHS__INT, 0, 1, 1, ashs__cfg, initial_room, 0, ASH_MAX_LEVEL, NULL, NULL),
    ASHS__K("start_level", ASHS__INT, 0, 1, 1, ashs__cfg, start_level, 0, ASH_MAX_LEVEL, NULL, NULL),
    ASHS__K("feature_refinement", ASHS__REAL, 0, 1, 1, ashs__cfg, feature_refinement, 0, 1e3, "m", NULL),
    ASHS__END};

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
    ASHS__END};

typedef struct ashs__ctx ashs__ctx;

/* A section kind: its keys, whether it may repeat, and how its struct is found. */
typedef struct ashs__secdef {
    const char *name;
    int repeated, required;
    const ashs__key *keys, *keys2; /* keys2: the keys every obstacle shares */
    int object_type;               /* -1 unless an obstacle */
    void *(*open)(ashs__ctx *cx);  /* the struct the keys write into; NULL: out of memory */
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
};
