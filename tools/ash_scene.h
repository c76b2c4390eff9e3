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
