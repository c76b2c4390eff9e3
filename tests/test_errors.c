/* Bad input: every entry point rejects wrong values with its specific code and leaves the
   sheet exactly as it was; allocation failure is injected at every allocation. */
#include "adaptive_sheet.h"
#include "test.h"
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* An allocator that fails the n-th allocation from now and counts what is outstanding. */
typedef struct { long countdown; long live; size_t bytes; } fail_alloc;
static void *fa_alloc(void *u, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    void *p;
    if (f->countdown == 0) return NULL;
    if (f->countdown > 0) f->countdown--;
    p = malloc(n);
    if (p) { f->live++; f->bytes += n; }
    return p;
}
static void fa_free(void *u, void *p, size_t n)
{
    fail_alloc *f = (fail_alloc *)u;
    if (!p) return;
    f->live--;
    f->bytes -= n;
    free(p);
}


static void create_rejects_non_finite_and_out_of_range(void)
{
    double bad[3];
    int v, field, tried = 0;
    ash_sheet *s = (ash_sheet *)1;
    bad[0] = nan(""); bad[1] = HUGE_VAL; bad[2] = -HUGE_VAL;
    ENSURE(ash_create(NULL, &s) == ASH_ERR_NULL);
    for (field = 0; field < 14; field++)
        for (v = 0; v < 3; v++) {
            ash_desc d = ash_desc_paper();
            double *f[14];
            f[0] = &d.size_x; f[1] = &d.size_y; f[2] = &d.mass; f[3] = &d.stiffness; f[4] = &d.damping;
            f[5] = &d.time_step; f[6] = &d.split_angle; f[7] = &d.split_angle_step; f[8] = &d.thickness;
            f[9] = &d.drag; f[10] = &d.gravity[1]; f[11] = &d.origin[2]; f[12] = &d.axis_u[0]; f[13] = &d.axis_v[2];
            *f[field] = bad[v];
            s = (ash_sheet *)1;
            ENSURE_MSG(ash_create(&d, &s) == ASH_ERR_NOT_FINITE && s == NULL, "field %d value %g", field, bad[v]);
            tried++;
        }
    {
        struct { const char *what; int code; } cases[16];
        int n = 0, k;
        for (k = 0; k < 13; k++) {
            ash_desc d = ash_desc_paper();
            switch (k) {
            case 0: d.mass = -1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative mass"; break;
            case 1: d.mass = 0; cases[n].code = ASH_ERR_RANGE; cases[n].what = "zero mass"; break;
            case 2: d.size_x = 0; cases[n].code = ASH_ERR_RANGE; cases[n].what = "zero size"; break;
            case 3: d.size_y = -2; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative size"; break;
            case 4: d.nx = 1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "nx = 1"; break;
            case 5: d.ny = -5; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative ny"; break;
            case 6: d.nx = 100000; cases[n].code = ASH_ERR_SIZE; cases[n].what = "nx too large"; break;
            case 7: d.nx = d.ny = 60000; d.max_level = 3; cases[n].code = ASH_ERR_SIZE; cases[n].what = "grid overflows"; break;
            case 8: d.max_level = ASH_MAX_LEVEL + 1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "max_level too large"; break;
            case 9: d.max_level = -1; cases[n].code = ASH_ERR_RANGE; cases[n].what = "negative max_level"; break;
            case 10: d.stiffness = 1e7; d.substeps = 1; cases[n].code = ASH_ERR_UNSTABLE; cases[n].what = "unstable step"; break;
            case 11: d.integrator = ASH_IMPLICIT_EULER; cases[n].code = ASH_OK; /* CG when no CHOLMOD */
                cases[n].what = "implicit accepted with or without CHOLMOD"; break;
            default: d.axis_u[0] = 2; cases[n].code = ASH_ERR_RANGE; cases[n].what = "axis not unit"; break;
            }
            s = NULL;
            ENSURE_MSG((int)ash_create(&d, &s) == cases[n].code, "%s", cases[n].what);
            if (s) ash_destroy(s);
            n++;
            tried++;
        }
    }
    test_note("%d bad descs rejected with their codes", tried);
}

static void sheet_calls_reject_bad_input_and_keep_state(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    uint64_t h;
    double nanv = nan(""), p[3] = {0, 0, 0}, q[3];
    int k, tried = 0;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    for (k = 0; k < 20; k++) ENSURE_OK(ash_step(s));
    h = ash_state_hash(s);
#define BAD(call, code) do { ENSURE_MSG((call) == (code), "%s", #call); ENSURE_MSG(ash_state_hash(s) == h, "state changed by %s", #call); \
    ENSURE(ash_last_error(s)[0] != 0 || (code) == ASH_ERR_NULL); tried++; } while (0)
    BAD(ash_clamp(s, -1, 0, NULL, NULL), ASH_ERR_RANGE);
    BAD(ash_clamp(s, 0, 10, NULL, NULL), ASH_ERR_RANGE);
    BAD(ash_clamp(NULL, 0, 0, NULL, NULL), ASH_ERR_NULL);
    BAD(ash_unclamp(s, 5, 5), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, nanv, 0, 1, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0, 0, HUGE_VAL, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0, -HUGE_VAL, 1, 1, 1), ASH_ERR_NOT_FINITE);
    BAD(ash_refine_region(s, 0.6, 0, 0.5, 1, 1), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, -0.1, 0, 0.5, 1, 1), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, 0, 0, 1, 1, 4), ASH_ERR_RANGE);
    BAD(ash_refine_region(s, 0, 0, 1, 1, -1), ASH_ERR_RANGE);
    BAD(ash_refine_region(NULL, 0, 0, 1, 1, 1), ASH_ERR_NULL);
    q[0] = nanv; q[1] = 0; q[2] = 0;
    BAD(ash_set_point(s, 0, q, NULL), ASH_ERR_NOT_FINITE);
    q[0] = 0; q[1] = HUGE_VAL;
    BAD(ash_set_point(s, 0, p, q), ASH_ERR_NOT_FINITE);
    BAD(ash_set_point(s, -1, p, NULL), ASH_ERR_RANGE);
    BAD(ash_set_point(s, 100000, p, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, nanv, 0.5, q, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, 1.5, 0.5, q, NULL), ASH_ERR_RANGE);
    BAD(ash_sample(s, 0.5, 0.5, NULL, NULL), ASH_ERR_NULL);
    BAD(ash_get_mesh(s, NULL), ASH_ERR_NULL);
    {
        int w, hh;
        uint8_t small[4];
        BAD(ash_get_cell_levels(s, small, 4, &w, &hh), ASH_ERR_RANGE);
    }
    BAD(ash_step(NULL), ASH_ERR_NULL);
#undef BAD
    test_note("%d bad calls rejected with the state hash unchanged", tried);
    ash_destroy(s);
}

/* A hull (a tetrahedron of side 0.2 m below the sheet) and a sheet that steps onto it. */
static const double tetra[12] = {0, 0, 0, 0.2, 0, 0, 0, 0.2, 0, 0, 0, 0.2};
static const uint32_t tetra_faces[12] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};

static ash_shape hull_shape(void)
{
    ash_shape h;
    memset(&h, 0, sizeof h);
    h.type = ASH_SHAPE_HULL;
    h.points = tetra; h.point_count = 4;
    h.faces = tetra_faces; h.face_count = 4;
    return h;
}

/* One way to spoil a body desc: which field, and the code it must give. */
typedef struct body_case { const char *what; int code; } body_case;

/* Spoils body desc b (and its one shape sh) in the k-th way; returns 0 past the last. */
static int spoil_body(int k, ash_body_desc *b, ash_shape *sh, body_case *c)
{
    static double nan_points[12];
    static const uint32_t bad_faces[3] = {0, 1, 4};
    double nanv = nan(""), inf = HUGE_VAL;
    c->code = ASH_ERR_NOT_FINITE;
    switch (k) {
    case 0: b->position[0] = nanv; c->what = "position NaN"; break;
    case 1: b->position[1] = inf; c->what = "position +Inf"; break;
    case 2: b->position[2] = -inf; c->what = "position -Inf"; break;
    case 3: b->velocity[0] = nanv; c->what = "velocity NaN"; break;
    case 4: b->angular_velocity[2] = inf; c->what = "angular velocity Inf"; break;
    case 5: b->inertia[1] = nanv; c->what = "inertia NaN"; break;
    case 6: b->mass = -inf; c->what = "mass -Inf"; break;
    case 7: b->orientation[0] = nanv; c->what = "orientation NaN"; break;
    case 8: b->friction_static = nanv; c->what = "static friction NaN"; break;
    case 9: b->friction_kinetic = inf; c->what = "kinetic friction Inf"; break;
    case 10: b->restitution = nanv; c->what = "restitution NaN"; break;
    case 11: sh->center[0] = nanv; c->what = "shape centre NaN"; break;
    case 12: sh->rotation[4] = inf; c->what = "shape rotation Inf"; break;
    case 13: sh->radius = nanv; c->what = "radius NaN"; break;
    case 14: sh->half_height = inf; c->what = "half height Inf"; break;
    case 15: sh->half_extents[2] = -inf; c->what = "half extents -Inf"; break;
    case 16: memcpy(nan_points, tetra, sizeof tetra); nan_points[7] = nanv;
        *sh = hull_shape(); sh->points = nan_points; c->what = "hull point NaN"; break;
    default:
        c->code = ASH_ERR_RANGE;
        switch (k - 17) {
        case 0: b->orientation[0] = 2; c->what = "quaternion not unit"; break;
        case 1: b->friction_static = -0.1; c->what = "negative static friction"; break;
        case 2: b->friction_kinetic = b->friction_static + 0.1; c->what = "kinetic friction above static"; break;
        case 3: b->restitution = 1.5; c->what = "restitution above 1"; break;
        case 4: b->restitution = -0.5; c->what = "negative restitution"; break;
        case 5: b->dynamic = 1; b->mass = 0; c->what = "dynamic with zero mass"; break;
        case 6: b->dynamic = 1; b->mass = -1; c->what = "dynamic with negative mass"; break;
        case 7: b->dynamic = 1; b->mass = 1; b->inertia[0] = -1; c->what = "dynamic with negative inertia"; break;
        case 8: b->shape_count = -1; c->what = "negative shape count"; break;
        case 9: b->shape_count = 100001; c->what = "huge shape count"; break;
        case 10: b->shapes = NULL; c->what = "shapes NULL with a count"; break;
        case 11: sh->type = (ash_shape_type)99; c->what = "unknown shape type"; break;
        case 12: sh->type = (ash_shape_type)-1; c->what = "negative shape type"; break;
        case 13: sh->radius = -0.1; c->what = "negative radius"; break;
        case 14: sh->half_height = -1; c->what = "negative half height"; break;
        case 15: sh->half_extents[0] = -0.1; c->what = "negative half extents"; break;
        case 16: *sh = hull_shape(); sh->points = NULL; c->what = "hull without points"; break;
        case 17: *sh = hull_shape(); sh->point_count = 0; c->what = "hull of no points"; break;
        case 18: *sh = hull_shape(); sh->point_count = -3; c->what = "hull of negative count"; break;
        case 19: *sh = hull_shape(); sh->point_count = 2000000; c->what = "hull of 2e6 points"; break;
        case 20: *sh = hull_shape(); sh->faces = bad_faces; sh->face_count = 1; c->what = "hull face index out of range"; break;
        case 21: *sh = hull_shape(); sh->face_count = -1; c->what = "negative face count"; break;
        case 22: *sh = hull_shape(); sh->faces = NULL; c->what = "faces NULL with a count"; break;
        default: return 0;
        }
    }
    return 1;
}

/* Every component of every real member of ash_body_desc and ash_shape, from the library's own
   tables (ash_body_member_at, ash_shape_member_at), so a new member is covered without a new
   test: NaN, +inf and -inf give NOT_FINITE, a value past a finite bound RANGE, each with
   ash_last_error naming the member and component; the sheet's state and its bodies stay. */
static void body_refused(ash_sheet *s, const ash_body_desc *b, ash_result want, const char *label, uint64_t h0, int n0)
{
    const char *e;
    ash_result r = ash_add_body(s, b, NULL);
    e = ash_last_error(s);
    ENSURE_MSG(r == want, "%s: code %d, wanted %d (%s)", label, (int)r, (int)want, e);
    ENSURE_MSG(strncmp(e, "ash_add_body: ", 14) == 0 && strstr(e, label) == e + 14, "%s: message '%s'", label, e);
    ENSURE(ash_state_hash(s) == h0 && ash_body_count(s) == n0);
}

static void every_body_and_shape_member_is_checked(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_shape shapes[2];
    uint64_t h0;
    int table, i, k, bad, tried = 0, n0;
    {   /* the tables against the structs, written out here independently of the library */
#define MEMBER_N(t, m) {offsetof(t, m), (int)(sizeof(((t *)0)->m) / sizeof(double))}
        static const struct { size_t offset; int count; } want_body[] = {
            MEMBER_N(ash_body_desc, position), MEMBER_N(ash_body_desc, orientation), MEMBER_N(ash_body_desc, velocity),
            MEMBER_N(ash_body_desc, angular_velocity), MEMBER_N(ash_body_desc, mass), MEMBER_N(ash_body_desc, inertia),
            MEMBER_N(ash_body_desc, friction_static), MEMBER_N(ash_body_desc, friction_kinetic), MEMBER_N(ash_body_desc, restitution)},
            want_shape[] = {MEMBER_N(ash_shape, center), MEMBER_N(ash_shape, rotation), MEMBER_N(ash_shape, radius),
                            MEMBER_N(ash_shape, half_extents), MEMBER_N(ash_shape, half_height)};
#undef MEMBER_N
        for (i = 0; i < (int)(sizeof want_body / sizeof want_body[0]); i++)
            ENSURE_MSG(ash_body_member_at(i) && ash_body_member_at(i)->offset == want_body[i].offset && ash_body_member_at(i)->count == want_body[i].count,
                       "body member row %d", i);
        ENSURE(ash_body_member_at(i) == NULL);
        for (i = 0; i < (int)(sizeof want_shape / sizeof want_shape[0]); i++)
            ENSURE_MSG(ash_shape_member_at(i) && ash_shape_member_at(i)->offset == want_shape[i].offset && ash_shape_member_at(i)->count == want_shape[i].count,
                       "shape member row %d", i);
        ENSURE(ash_shape_member_at(i) == NULL);
    }
    ENSURE_OK(ash_create(&d, &s));
    memset(shapes, 0, sizeof shapes);
    shapes[0].type = shapes[1].type = ASH_SHAPE_SPHERE;
    shapes[0].radius = shapes[1].radius = 0.1;
    shapes[1].center[2] = -0.5;
    ENSURE_OK(ash_step(s));
    h0 = ash_state_hash(s);
    n0 = ash_body_count(s);
    for (table = 0; table < 2; table++) {
        const ash_member *m;
        for (i = 0; (m = table ? ash_shape_member_at(i) : ash_body_member_at(i)) != NULL; i++)
            for (k = 0; k < m->count; k++)
                for (bad = 0; bad < 5; bad++) {
                    const double values[5] = {nan(""), HUGE_VAL, -HUGE_VAL, m->lo - 1, m->hi + 1};
                    ash_body_desc b = ash_body_desc_default();
                    ash_shape sh[2];
                    char label[96];
                    double *v;
                    if (bad == 3 && !(m->lo > -HUGE_VAL)) continue;
                    if (bad == 4 && !(m->hi < HUGE_VAL)) continue;
                    memcpy(sh, shapes, sizeof sh);
                    b.shapes = sh;
                    b.shape_count = 2;
                    v = (double *)(void *)((char *)(table ? (void *)&sh[1] : (void *)&b) + m->offset);
                    v[k] = values[bad];
                    if (m->count > 1) snprintf(label, sizeof label, "desc.%s%s[%d] must be", table ? "shapes[1]." : "", m->name, k);
                    else snprintf(label, sizeof label, "desc.%s%s must be", table ? "shapes[1]." : "", m->name);
                    body_refused(s, &b, bad < 3 ? ASH_ERR_NOT_FINITE : ASH_ERR_RANGE, label, h0, n0);
                    if (test_current_failed) { ash_destroy(s); return; }
                    tried++;
                }
    }
    {   /* and the valid desc itself is accepted: the poisoned component was the only fault */
        ash_body_desc b = ash_body_desc_default();
        b.shapes = shapes;
        b.shape_count = 2;
        ENSURE_OK(ash_add_body(s, &b, NULL));
    }
    test_note("%d poisoned components of body and shape members refused, each naming its member", tried);
    ash_destroy(s);
}

/* User callbacks that return garbage: a force, a clamp's path and a body's path that give NaN or
   infinity after the first step. Under every integrator the step is refused with NOT_FINITE
   and a message naming the callback, the sheet is rolled back (its hash unchanged), and the
   next step, with the callback well again, runs. */
typedef struct garbage { int on; double value; } garbage;
static void garbage_force(void *user, const ash_force_point *p, double f[3])
{
    const garbage *g = (const garbage *)user;
    f[0] = f[1] = 0;
    f[2] = g->on && p->u > 0.4 && p->v > 0.6 ? g->value : 0.001;
}
static void garbage_path(void *user, double t, double p[3])
{
    const garbage *g = (const garbage *)user;
    p[0] = 0; p[1] = g->on ? g->value : 0; p[2] = 0.01 * t;
}
static void garbage_body_path(void *user, double t, double pos[3], double q[4])
{
    const garbage *g = (const garbage *)user;
    pos[0] = pos[1] = 0; pos[2] = -1 - t;
    q[0] = 1; q[1] = q[2] = 0; q[3] = g->on ? g->value : 0;
}

static void callbacks_returning_garbage_are_named(void)
{
    static const char *const want[3] = {"ash_step: desc.force returned", "ash_step: the path of clamp or pin 0 returned",
                                        "ash_step: the path of body 0 returned"};
    int integ, which, bad;
    for (integ = 0; integ < ASH_INTEGRATOR_COUNT; integ++)
        for (which = 0; which < 3; which++)
            for (bad = 0; bad < 2; bad++) {
                garbage g = {0, bad ? HUGE_VAL : nan("")};
                ash_desc d = ash_desc_default();
                ash_sheet *s;
                uint64_t h;
                ash_result r;
                d.integrator = (ash_integrator)integ;
                d.drag = 0.5; /* explicit Euler needs it with bending */
                d.nx = d.ny = 5;
                d.max_level = d.initial_room = 1; /* small and cheap: the callbacks are the point */
                if (which == 0) { d.force = garbage_force; d.force_user = &g; }
#ifndef ASH_USE_CHOLMOD
                if (integ == ASH_IMPLICIT_EULER) continue;
#endif
                ENSURE_OK(ash_create(&d, &s));
                if (which == 1) ENSURE_OK(ash_clamp(s, 0, 0, garbage_path, &g));
                if (which == 2) {
                    ash_body_desc b = ash_body_desc_default();
                    ash_shape sh;
                    memset(&sh, 0, sizeof sh);
                    sh.type = ASH_SHAPE_SPHERE;
                    sh.radius = 0.1;
                    b.shapes = &sh;
                    b.shape_count = 1;
                    b.path = garbage_body_path;
                    b.path_user = &g;
                    ENSURE_OK(ash_add_body(s, &b, NULL));
                }
                ENSURE_OK(ash_step(s));
                h = ash_state_hash(s);
                g.on = 1;
                r = ash_step(s);
                ENSURE_MSG(r == ASH_ERR_NOT_FINITE && strstr(ash_last_error(s), want[which]) == ash_last_error(s),
                           "integrator %d, callback %d, %s: code %d, '%s'", integ, which, bad ? "inf" : "NaN", (int)r, ash_last_error(s));
                ENSURE(ash_state_hash(s) == h);
                g.on = 0;
                ENSURE_OK(ash_step(s));
                ENSURE_MSG(ash_last_error(s)[0] == 0, "a successful step left '%s'", ash_last_error(s)); /* cleared */
                ash_destroy(s);
            }
}

/* ash_add_body and the other body calls: each bad value gets its code, and neither the sheet's
   state nor its bodies change. */
static void bodies_reject_bad_input_and_keep_state(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_body_desc good = ash_body_desc_default();
    ash_shape box;
    uint64_t h;
    int k, id = -7, tried = 0;
    double pos[3], q[4];
    memset(&box, 0, sizeof box);
    box.type = ASH_SHAPE_BOX;
    box.half_extents[0] = box.half_extents[1] = box.half_extents[2] = 0.1;
    good.shapes = &box; good.shape_count = 1;
    good.position[0] = 0.5; good.position[1] = 0.5; good.position[2] = -0.3;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_add_body(s, &good, &id));
    ENSURE(id == 0);
    for (k = 0; k < 5; k++) ENSURE_OK(ash_step(s));
    h = ash_state_hash(s);
    ENSURE(ash_add_body(NULL, &good, &id) == ASH_ERR_NULL);
    ENSURE(ash_add_body(s, NULL, &id) == ASH_ERR_NULL && ash_state_hash(s) == h && ash_body_count(s) == 1);
    tried += 2;
    for (k = 0;; k++) {
        ash_body_desc b = good;
        ash_shape sh = box;
        body_case c;
        ash_result r;
        b.shapes = &sh;
        if (!spoil_body(k, &b, &sh, &c)) break;
        id = -7;
        r = ash_add_body(s, &b, &id);
#ifndef ASH_USE_CCD
        if (sh.type == ASH_SHAPE_HULL && c.code != ASH_ERR_RANGE && r == ASH_ERR_UNAVAILABLE) continue;
#endif
        ENSURE_MSG((int)r == c.code, "%s: %s, expected %s", c.what, ash_result_string(r), ash_result_string((ash_result)c.code));
        ENSURE_MSG(ash_state_hash(s) == h && ash_body_count(s) == 1 && id == -7, "%s changed the sheet", c.what);
        ENSURE_MSG(ash_last_error(s)[0] != '\0', "%s: no message", c.what);
        tried++;
    }
    ENSURE(ash_get_body(NULL, 0, pos, q, NULL, NULL) == ASH_ERR_NULL);
    ENSURE(ash_get_body(s, -1, pos, q, NULL, NULL) == ASH_ERR_RANGE);
    ENSURE(ash_get_body(s, 1, pos, q, NULL, NULL) == ASH_ERR_RANGE);
    ENSURE(ash_get_body(s, 0, NULL, NULL, NULL, NULL) == ASH_OK); /* every output may be NULL */
    ENSURE(ash_body_triangles(s, 1, 8, NULL, 0) == 0 && ash_body_triangles(s, -1, 8, NULL, 0) == 0);
    ENSURE(ash_body_triangles(NULL, 0, 8, NULL, 0) == 0);
    ENSURE(ash_body_triangles(s, 0, -5, NULL, 0) == 12); /* segments are clamped; a box is 12 triangles */
    ENSURE(ash_set_feature_refinement(NULL, 0.1) == ASH_ERR_NULL);
    ENSURE(ash_set_feature_refinement(s, nan("")) == ASH_ERR_NOT_FINITE);
    ENSURE(ash_set_feature_refinement(s, HUGE_VAL) == ASH_ERR_NOT_FINITE);
    ENSURE(ash_set_feature_refinement(s, -0.01) == ASH_ERR_RANGE);
    tried += 11;
    ENSURE(ash_state_hash(s) == h);
    for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s)); /* and it still steps */
    test_note("%d bad body calls rejected with their codes; state and bodies unchanged", tried);
    ash_destroy(s);
}

/* Huge but finite values are not refused, so they must not break anything: a 1e200 m hull
   (libccd's EPA followed a NULL pointer on it), a 1e300 m sphere far away, and a body at 1e300 m. */
static void huge_bodies_do_not_break_the_step(void)
{
    static double huge[12];
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    ash_body_desc b = ash_body_desc_default();
    ash_shape sh;
    int k, c;
    for (c = 0; c < 3; c++) {
        d.nx = d.ny = 4;
        d.origin[0] = d.origin[1] = -0.5;
        d.origin[2] = 0.02;
        d.max_level = 1;
        ENSURE_OK(ash_create(&d, &s));
        b = ash_body_desc_default();
        memset(&sh, 0, sizeof sh);
        if (c == 0) {
            for (k = 0; k < 12; k++) huge[k] = 1e200 * (k % 3 == k / 3 ? 1 : 0);
            huge[9] = huge[10] = huge[11] = -1e200;
            sh.type = ASH_SHAPE_HULL; sh.points = huge; sh.point_count = 4;
        } else if (c == 1) {
            sh.type = ASH_SHAPE_SPHERE; sh.radius = 1e300; sh.center[2] = 3e300;
        } else {
            sh.type = ASH_SHAPE_BOX; sh.half_extents[0] = sh.half_extents[1] = sh.half_extents[2] = 1;
            b.position[0] = 1e300;
        }
        b.shapes = &sh; b.shape_count = 1;
#ifndef ASH_USE_CCD
        if (c == 0) { ENSURE(ash_add_body(s, &b, NULL) == ASH_ERR_UNAVAILABLE); ash_destroy(s); continue; }
#endif
        ENSURE_OK(ash_add_body(s, &b, NULL));
        for (k = 0; k < 3; k++) {
            uint64_t h = ash_state_hash(s);
            ash_result r = ash_step(s);
            ash_view v = ash_get_view(s);
            int p;
            if (r != ASH_OK) { ENSURE_MSG(ash_state_hash(s) == h, "case %d: a failed step changed the state", c); break; }
            for (p = 0; p < v.count; p++) ENSURE_MSG(isfinite(v.z[v.index[p]]) && isfinite(v.vz[v.index[p]]), "case %d: non-finite point", c);
        }
        ash_destroy(s);
    }
}

/* Calls in the wrong order, or on what is not there: each gives its code (or, for queries, a
   zero answer) and changes nothing. */
static void wrong_order_and_null_calls(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s = NULL, *none = NULL;
    ash_mesh m;
    ash_view v;
    ash_stats st;
    uint64_t h;
    double p[3] = {1, 1, 1}, u = 5, vv = 5, ke = 1, pe = 1, ee = 1;
    int k;
    d.nx = 0;
    ENSURE(ash_create(&d, &none) == ASH_ERR_RANGE && none == NULL);
    /* everything after a failed create gets the NULL sheet */
    ENSURE(ash_step(none) == ASH_ERR_NULL);
    ENSURE(ash_clamp(none, 0, 0, NULL, NULL) == ASH_ERR_NULL);
    ENSURE(ash_unclamp(none, 0, 0) == ASH_ERR_NULL);
    ENSURE(ash_set_point(none, 0, p, NULL) == ASH_ERR_NULL);
    ENSURE(ash_get_mesh(none, &m) == ASH_ERR_NULL);
    ENSURE(ash_sample(none, 0.5, 0.5, p, NULL) == ASH_ERR_NULL);
    ENSURE(ash_get_cell_levels(none, NULL, 0, &k, &k) == ASH_ERR_NULL);
    ENSURE(ash_get_springs(none, NULL, 0) == 0);
    v = ash_get_view(none);
    ENSURE(v.count == 0 && v.index == NULL);
    st = ash_get_stats(none);
    ENSURE(st.steps == 0 && st.active_points == 0);
    ENSURE(ash_time(none) == 0 && ash_total_mass(none) == 0 && ash_max_crease_angle(none) == 0);
    ENSURE(ash_state_hash(none) == 0 && ash_max_penetration(none) == 0 && ash_body_count(none) == 0);
    ENSURE(ash_get_desc(none).nx == 0);
    ash_momentum(none, p);
    ENSURE(p[0] == 0 && p[1] == 0 && p[2] == 0);
    ash_energy(none, &ke, &pe, &ee);
    ENSURE(ke == 0 && pe == 0 && ee == 0);
    ENSURE(strlen(ash_last_error(none)) > 0);
    ash_mesh_free(none, &m);
    ash_destroy(none);
    /* on a live sheet */
    d = ash_desc_paper();
    ENSURE_OK(ash_create(&d, &s));
    for (k = 0; k < 4; k++) ENSURE_OK(ash_step(s));
    h = ash_state_hash(s);
    ENSURE(ash_unclamp(s, 3, 3) == ASH_ERR_RANGE && ash_state_hash(s) == h); /* never clamped */
    ENSURE_OK(ash_clamp(s, 3, 3, NULL, NULL));
    ENSURE_OK(ash_unclamp(s, 3, 3));
    ENSURE(ash_state_hash(s) == h);                                       /* clamp + unclamp: as before */
    ENSURE(ash_unclamp(s, 3, 3) == ASH_ERR_RANGE && ash_state_hash(s) == h); /* twice */
    v = ash_get_view(s);
    ash_view_uv(&v, v.count, &u, &vv); /* one past the end */
    ENSURE(u == 0 && vv == 0);
    ash_view_uv(&v, -1, &u, &vv);
    ash_view_uv(NULL, 0, &u, &vv);
    ash_view_uv(&v, 0, NULL, NULL);
    ENSURE(ash_set_point(s, v.count, p, NULL) == ASH_ERR_RANGE && ash_state_hash(s) == h);
    ENSURE_OK(ash_set_point(s, 0, NULL, NULL)); /* both NULL: nothing to set */
    ENSURE(ash_state_hash(s) == h);
    ENSURE_OK(ash_get_mesh(s, &m));
    ENSURE_OK(ash_step(s));                  /* the mesh is a copy: it outlives the step */
    ENSURE(m.vertex_count > 0 && isfinite(m.positions[0]));
    ash_mesh_free(s, &m);
    ENSURE(m.positions == NULL && m.vertex_count == 0);
    ash_mesh_free(s, &m);                    /* twice: the zeroed mesh is ignored */
    ash_mesh_free(s, NULL);
    ash_destroy(s);
    test_note("wrong-order and NULL calls: codes or zero answers, no change, no crash");
}

/* Rejected calls in the middle of a run leave no trace: the run ends exactly where an
   undisturbed one does. */
static void rejected_calls_leave_no_trace_in_the_run(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *a, *b;
    ash_body_desc bd = ash_body_desc_default();
    ash_shape sh;
    double nanv = nan(""), p[3] = {0, 0, 0};
    int k;
    memset(&sh, 0, sizeof sh);
    sh.type = ASH_SHAPE_SPHERE; sh.radius = -1;
    bd.shapes = &sh; bd.shape_count = 1;
    ENSURE_OK(ash_create(&d, &a));
    ENSURE_OK(ash_create(&d, &b));
    ash_clamp(a, 0, 9, NULL, NULL); ash_clamp(b, 0, 9, NULL, NULL);
    for (k = 0; k < 12; k++) {
        ENSURE_OK(ash_step(a));
        p[0] = nanv;
        ENSURE(ash_set_point(b, k, p, NULL) == ASH_ERR_NOT_FINITE);
        ENSURE(ash_refine_region(b, 0, 0, nanv, 1, 2) == ASH_ERR_NOT_FINITE);
        ENSURE(ash_add_body(b, &bd, NULL) == ASH_ERR_RANGE);
        ENSURE(ash_unclamp(b, 5, 5) == ASH_ERR_RANGE);
        ENSURE(ash_set_feature_refinement(b, -1) == ASH_ERR_RANGE);
        ENSURE_OK(ash_step(b));
    }
    ENSURE(ash_state_hash(a) == ash_state_hash(b));
    ENSURE(ash_body_count(b) == 0);
    ash_destroy(a);
    ash_destroy(b);
}

/* A step above the stability bound (check disabled) blows up; the step that produces a
   non-finite value is rolled back and reported. */
static void diverging_step_is_rolled_back(void)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int k;
    uint64_t h = 0;
    ash_result r = ASH_OK;
    d.stiffness = 1e6;
    d.substeps = 1;
    d.check_stability = 0;
    d.adaptive = 0;
    ENSURE_OK(ash_create(&d, &s));
    ash_clamp(s, 0, 9, NULL, NULL);
    for (k = 0; k < 2000 && r == ASH_OK; k++) {
        h = ash_state_hash(s);
        r = ash_step(s);
    }
    {
        double ke;
        ash_energy(s, &ke, NULL, NULL);
        test_note("diverged at step %d: %s; kinetic energy of the state kept: %.3g J", k, ash_last_error(s), ke);
        /* caught while it runs away, not only at the first infinity (then ke was ~1e300 J) */
        ENSURE(ke < 1e12);
    }
    ENSURE(r == ASH_ERR_DIVERGED);
    ENSURE(ash_state_hash(s) == h);
    ash_destroy(s);
    d.check_stability = 1;
    ENSURE(ash_create(&d, &s) == ASH_ERR_UNSTABLE);
}

/* Allocation failure at every allocation of a create, a refinement that regenerates the grid,
   and a step that refines: an error is returned, nothing leaks, the state is intact. Each
   loop fails allocation n = 0, 1, 2, ... until the call gets through, so every allocation it
   makes has failed once. */
enum { MAX_INJECTIONS = 100000 };

static void allocation_failure_everywhere(void)
{
    long n;
    int failures = 0, done = 0;
    for (n = 0; n < MAX_INJECTIONS && !done; n++) {
        fail_alloc fa = {0, 0, 0};
        ash_desc d = ash_desc_paper();
        ash_sheet *s = NULL;
        ash_result r;
        fa.countdown = n;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        r = ash_create(&d, &s);
        if (r == ASH_OK) { ash_destroy(s); ENSURE(fa.live == 0 && fa.bytes == 0); done = 1; break; }
        ENSURE(r == ASH_ERR_NOMEM && s == NULL);
        ENSURE_MSG(fa.live == 0 && fa.bytes == 0, "create failing at allocation %ld leaked %ld blocks", n, fa.live);
        failures++;
    }
    ENSURE_MSG(done, "create never succeeded");
    test_note("create: %ld allocations, each failed once", n);
    for (n = 0, done = 0; n < MAX_INJECTIONS && !done; n++) {
        fail_alloc fa = {-1, 0, 0};
        ash_desc d = ash_desc_paper();
        ash_sheet *s = NULL;
        ash_result r;
        uint64_t h;
        int k;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        ENSURE_OK(ash_create(&d, &s));
        for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s));
        h = ash_state_hash(s);
        fa.countdown = n;
        r = ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 3); /* room 2 -> 3 regenerates */
        if (r == ASH_OK) {
            ENSURE(ash_get_stats(s).room == 3); /* the regeneration happened */
            ash_destroy(s);
            ENSURE(fa.live == 0);
            done = 1;
            break;
        }
        ENSURE(r == ASH_ERR_NOMEM);
        ENSURE_MSG(ash_state_hash(s) == h, "refinement failing at allocation %ld changed the state", n);
        fa.countdown = -1;
        for (k = 0; k < 3; k++) ENSURE_OK(ash_step(s)); /* and the sheet still works */
        ash_destroy(s);
        ENSURE_MSG(fa.live == 0, "leak after refinement failure %ld", n);
        failures++;
    }
    ENSURE_MSG(done, "the refinement never succeeded");
    test_note("refinement with regeneration: %ld allocations, each failed once", n);
    for (n = 0, done = 0; n < MAX_INJECTIONS && !done; n++) {
        fail_alloc fa = {-1, 0, 0};
        ash_desc d = ash_desc_paper();
        ash_sheet *s = NULL;
        ash_result r = ASH_OK;
        uint64_t h = 0;
        int k, i;
        d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
        d.split_angle = 5; d.split_angle_step = 2; /* refines fast, to level 3 */
        d.nx = d.ny = 5;
        ENSURE_OK(ash_create(&d, &s));
        for (i = 0; i < 5; i++) ash_clamp(s, i, 4, NULL, NULL);
        fa.countdown = n;
        for (k = 0; k < 40 && r == ASH_OK; k++) {
            h = ash_state_hash(s);
            r = ash_step(s);
        }
        if (r == ASH_OK) { ENSURE(ash_get_stats(s).finest_level == 3); ash_destroy(s); ENSURE(fa.live == 0); done = 1; break; }
        ENSURE(r == ASH_ERR_NOMEM);
        ENSURE_MSG(ash_state_hash(s) == h, "step failing at allocation %ld changed the state", n);
        ash_destroy(s);
        ENSURE(fa.live == 0);
        failures++;
    }
    ENSURE_MSG(done, "the refining steps never succeeded");
    test_note("40 refining steps: %ld allocations, each failed once", n);
    test_note("%d injected allocation failures: each returned NOMEM, no leak, state intact", failures);
}

/* The same for the calls around collisions and output: adding a hull body, a step with
   contacts and feature refinement, and building the mesh. */
static void allocation_failure_in_bodies_and_mesh(void)
{
    long n;
    int failures = 0, done = 0, stage;
    for (stage = 0; stage < 3; stage++) {
        for (n = 0, done = 0; n < MAX_INJECTIONS && !done; n++) {
            fail_alloc fa = {-1, 0, 0};
            ash_desc d = ash_desc_paper();
            ash_sheet *s = NULL;
            ash_body_desc b = ash_body_desc_default();
            ash_shape sh[2];
            ash_mesh m;
            ash_result r = ASH_OK;
            uint64_t h = 0;
            int k;
            d.allocator.alloc = fa_alloc; d.allocator.free = fa_free; d.allocator.user = &fa;
            d.nx = d.ny = 6;
            d.origin[0] = d.origin[1] = -0.5;
            d.origin[2] = 0.21; /* 1 cm above the hull's apex: contacts from the third step */
            memset(sh, 0, sizeof sh);
#ifdef ASH_USE_CCD
            sh[0] = hull_shape();
#else
            sh[0].type = ASH_SHAPE_BOX; sh[0].half_extents[0] = sh[0].half_extents[1] = sh[0].half_extents[2] = 0.1;
#endif
            sh[1].type = ASH_SHAPE_CYLINDER; sh[1].radius = 0.02; sh[1].half_height = 0.1; sh[1].center[0] = 0.3;
            b.shapes = sh; b.shape_count = 2;
            ENSURE_OK(ash_create(&d, &s));
            ENSURE_OK(ash_set_feature_refinement(s, 0.05));
            if (stage > 0) {
                ENSURE_OK(ash_add_body(s, &b, NULL));
                for (k = 0; k < (stage == 2 ? 4 : 0); k++) ENSURE_OK(ash_step(s));
            }
            h = ash_state_hash(s);
            fa.countdown = n;
            if (stage == 0) r = ash_add_body(s, &b, NULL);
            else if (stage == 1) for (k = 0; k < 5 && r == ASH_OK; k++) { h = ash_state_hash(s); r = ash_step(s); }
            else r = ash_get_mesh(s, &m);
            fa.countdown = -1;
            if (r == ASH_OK) {
                if (stage == 1) ENSURE_MSG(ash_get_stats(s).contacts > 0, "the steps met nothing");
                if (stage == 2) { ENSURE(m.triangle_count > 0); ash_mesh_free(s, &m); }
                ash_destroy(s);
                ENSURE(fa.live == 0);
                done = 1;
                break;
            }
            ENSURE_MSG(r == ASH_ERR_NOMEM, "stage %d, allocation %ld: %s", stage, n, ash_result_string(r));
            ENSURE_MSG(ash_state_hash(s) == h, "stage %d failing at allocation %ld changed the state", stage, n);
            ENSURE_MSG(ash_body_count(s) == (stage > 0), "stage %d failing at allocation %ld changed the bodies", stage, n);
            if (stage == 2) ENSURE(m.positions == NULL && m.vertex_count == 0);
            ENSURE_OK(ash_step(s)); /* still usable */
            ash_destroy(s);
            ENSURE_MSG(fa.live == 0 && fa.bytes == 0, "stage %d failing at allocation %ld leaked %ld blocks", stage, n, fa.live);
            failures++;
        }
        ENSURE_MSG(done, "stage %d never succeeded", stage);
        test_note("%s: %ld allocations, each failed once", stage == 0 ? "add a hull body" : stage == 1 ? "5 steps with contacts" : "get the mesh", n);
    }
    test_note("%d injected allocation failures: each returned NOMEM, no leak, state and bodies intact", failures);
}

/* ---- the desc table (ash_desc_field_at) and ash_desc_check ---- */

/* The table against the struct and the documented defaults (the manual's QUICK START and the
   comments at ash_desc): every row a distinct member inside ash_desc, found by name, its file
   range inside its checked range, its enum names complete, and ash_desc_default giving the
   documented values. */
static void desc_table_describes_the_struct(void)
{
    ash_desc d = ash_desc_default(), p = ash_desc_paper();
    int i, j, n = ash_desc_field_count();
    ENSURE(n > 20 && ash_desc_field_at(-1) == NULL && ash_desc_field_at(n) == NULL);
    ENSURE(ash_desc_field_named("no_such_field") == NULL && ash_desc_field_named(NULL) == NULL);
    for (i = 0; i < n; i++) {
        const ash_desc_field *f = ash_desc_field_at(i);
        size_t size = f->type == ASH_FIELD_VEC3 ? 3 * sizeof(double) : f->type == ASH_FIELD_REAL ? sizeof(double) : sizeof(int);
        double v[3], w[3] = {7, 8, 9};
        ash_desc e = d;
        ENSURE_MSG(f->offset + size <= sizeof(ash_desc), "%s lies outside ash_desc", f->name);
        ENSURE_MSG(ash_desc_field_named(f->name) == f, "%s is not found by its name", f->name);
        for (j = 0; j < i; j++) ENSURE_MSG(ash_desc_field_at(j)->offset != f->offset, "%s shares its member", f->name);
        ENSURE_MSG(f->file_lo >= f->lo && f->file_hi <= f->hi && f->file_lo <= f->file_hi, "%s: file range outside its range", f->name);
        ENSURE_MSG(f->section && (!strcmp(f->section, "sheet") || !strcmp(f->section, "solver") || !strcmp(f->section, "adaptivity")),
                   "%s: section %s", f->name, f->section ? f->section : "NULL");
        ENSURE_MSG(f->doc && f->doc[0] && f->unit, "%s: no doc or unit", f->name);
        if (f->type == ASH_FIELD_ENUM) {
            for (j = 0; f->names[j]; j++) continue;
            ENSURE_MSG(j == (int)f->hi + 1 && f->lo == 0, "%s: %d names for 0..%g", f->name, j, f->hi);
        }
        ash_desc_get(&d, f, v);
        ENSURE_MSG(v[0] == f->def[0] && (f->type != ASH_FIELD_VEC3 || (v[1] == f->def[1] && v[2] == f->def[2])),
                   "%s: ash_desc_default gives %g, the table %g", f->name, v[0], f->def[0]);
        ash_desc_set(&e, f, w);
        ash_desc_get(&e, f, v);
        ENSURE_MSG(v[0] == 7 && (f->type != ASH_FIELD_VEC3 || (v[1] == 8 && v[2] == 9)), "%s: set then get gives %g", f->name, v[0]);
    }
    ENSURE(d.nx == 10 && d.ny == 10 && d.size_x == 1 && d.size_y == 1 && d.mass == 0.1 && d.stiffness == 100);
    ENSURE(d.damping == 0.2 && d.gravity[2] == -9.81 && d.axis_u[0] == 1 && d.axis_v[1] == 1 && d.drag == 0);
    ENSURE(d.time_step == 1.0 / 60.0 && d.substeps == 0 && d.split_angle == 25 && d.split_angle_step == 15);
    ENSURE(d.max_level == 3 && d.initial_room == 2 && d.start_level == 0 && d.adaptive == 1 && d.coarsen == 1);
    ENSURE(d.unsplit_angle == 10 && d.coarsen_steps == 30 && d.coarsen_lookahead == 10 && d.check_stability == 1);
    ENSURE(d.rule == ASH_RULE_CONSISTENT && d.integrator == ASH_SYMPLECTIC_EULER && d.thickness == 0.005);
    ENSURE(d.bending == 9.807e-6 && d.coarsen_in_contact == 1);
    ENSURE(d.force == NULL && d.allocator.alloc == NULL && d.log == NULL && d.clock == NULL);
    /* the paper's model: the same sheet with the paper's rule, forward Euler, no bending, no coarsening */
    ENSURE(p.rule == ASH_RULE_PAPER && p.integrator == ASH_EXPLICIT_EULER && p.bending == 0 && p.coarsen == 0 &&
           p.coarsen_in_contact == 0);
    p.rule = d.rule; p.integrator = d.integrator; p.bending = d.bending; p.coarsen = d.coarsen;
    p.coarsen_in_contact = d.coarsen_in_contact;
    ENSURE(memcmp(&p, &d, sizeof d) == 0);
    test_note("%d desc fields, defaults as documented", n);
}

/* ash_desc_check(d) must return code with a message that names the field and holds each of
   the (non-NULL) words. */
static int desc_fails(const ash_desc *d, ash_result code, const char *w1, const char *w2, const char *w3, char *msg)
{
    ash_result r = ash_desc_check(d, msg, 256);
    return r == code && strstr(msg, w1) == msg && (!w2 || strstr(msg, w2)) && (!w3 || strstr(msg, w3));
}

/* Every row's own rule: a value just outside each finite bound is refused with RANGE (SIZE
   above nx and ny) and a message "desc.name ... unit (got value)"; NaN and infinity in a real
   or a vector component with NOT_FINITE; the coarsening fields only while coarsen is on. */
static void desc_check_refuses_each_bound(void)
{
    int i, k, tried = 0;
    char msg[256], name[64], got[64];
    for (i = 0; i < ash_desc_field_count(); i++) {
        const ash_desc_field *f = ash_desc_field_at(i);
        int comps = f->type == ASH_FIELD_VEC3 ? 3 : 1;
        for (k = 0; k < 4 * comps; k++) {
            ash_desc d = ash_desc_paper();
            int comp = k < 2 ? comps - 1 : (k - 2) % comps; /* bounds on the last component; NaN and -inf on each */
            double v[3], bad;
            ash_result want = ASH_ERR_RANGE;
            if (k == 0) { if (!(f->lo > -HUGE_VAL)) continue; bad = (f->flags & ASH_FIELD_LO_OPEN) ? f->lo : f->lo - 1; }
            else if (k == 1) { if (!(f->hi < HUGE_VAL)) continue; bad = f->hi + 1; if (f->flags & ASH_FIELD_SIZE) want = ASH_ERR_SIZE; }
            else if (k >= 2 + 2 * comps) continue;
            else { if (f->type != ASH_FIELD_REAL && f->type != ASH_FIELD_VEC3) continue; bad = k < 2 + comps ? nan("") : -HUGE_VAL; want = ASH_ERR_NOT_FINITE; }
            if (f->flags & ASH_FIELD_IF_COARSEN) d.coarsen = 1;
            ash_desc_get(&d, f, v);
            v[comp] = bad;
            ash_desc_set(&d, f, v);
            if (comps == 3) snprintf(name, sizeof name, "desc.%s[%d]", f->name, comp);
            else snprintf(name, sizeof name, "desc.%s ", f->name);
            snprintf(got, sizeof got, "(got %g)", bad);
            ENSURE_MSG(desc_fails(&d, want, name, got, k < 2 && f->unit[0] && f->type != ASH_FIELD_VEC3 ? f->unit : NULL, msg),
                       "%.40s = %g: code %d, '%.300s'", f->name, bad, (int)ash_desc_check(&d, msg, sizeof msg), msg);
            if (f->flags & ASH_FIELD_IF_COARSEN) { /* unused with coarsen off, so not checked */
                d.coarsen = 0;
                ENSURE_MSG(ash_desc_check(&d, msg, sizeof msg) == ASH_OK, "%.40s = %g refused with coarsen off: %.300s", f->name, bad, msg);
            }
            tried++;
        }
    }
    test_note("%d out-of-range or non-finite fields refused with their codes and messages", tried);
}

static void log_into(void *user, int level, const char *message)
{
    char *buf = (char *)user;
    (void)level;
    snprintf(buf, 256, "%s", message);
}

/* The rules across fields, the example of the brief word for word, and ash_create logging the
   same message ash_desc_check writes. */
static void desc_check_rules_across_fields(void)
{
    ash_desc d;
    ash_sheet *s = NULL;
    char msg[256], logged[256];
    d = ash_desc_paper(); d.stiffness = -100;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_ERR_RANGE && strcmp(msg, "desc.stiffness must be > 0 N/m (got -100)") == 0);
    d = ash_desc_default(); d.integrator = ASH_EXPLICIT_EULER; /* the cloth's bending modes need drag under forward Euler */
    ENSURE(desc_fails(&d, ASH_ERR_UNSTABLE, "desc.drag:", "bending", "got 0 1/s", msg));
    d.drag = 0.5;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_OK);
    d = ash_desc_paper(); d.axis_u[0] = 2;
    ENSURE(desc_fails(&d, ASH_ERR_RANGE, "desc.axis_u ", "unit vector", NULL, msg));
    d = ash_desc_paper(); d.start_level = 4;
    ENSURE(desc_fails(&d, ASH_ERR_RANGE, "desc.start_level ", "desc.max_level = 3", "(got 4)", msg));
    d = ash_desc_paper(); d.coarsen = 1; d.unsplit_angle = 25;
    ENSURE(desc_fails(&d, ASH_ERR_RANGE, "desc.unsplit_angle ", "desc.split_angle = 25 deg", "(got 25)", msg));
    d.coarsen = 0;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_OK);
    d = ash_desc_paper(); d.allocator.alloc = fa_alloc;
    ENSURE(desc_fails(&d, ASH_ERR_NULL, "desc.allocator", NULL, NULL, msg));
    d = ash_desc_paper(); d.nx = d.ny = 60000;
    ENSURE(desc_fails(&d, ASH_ERR_SIZE, "desc.max_level", "2^31", NULL, msg));
    d = ash_desc_paper(); d.stiffness = 1e7; d.substeps = 1;
    ENSURE(desc_fails(&d, ASH_ERR_UNSTABLE, "desc.substeps", "stability bound", "explicit Euler", msg));
    d.check_stability = 0;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_OK);
    d = ash_desc_paper(); d.damping = 0;
    ENSURE(desc_fails(&d, ASH_ERR_UNSTABLE, "desc.damping", "without damping", NULL, msg));
    d.integrator = ASH_SYMPLECTIC_EULER;
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_OK);
    ENSURE(ash_desc_check(NULL, msg, sizeof msg) == ASH_ERR_NULL);
    ENSURE(ash_desc_check(&d, NULL, 0) == ASH_OK);
    d = ash_desc_paper(); d.mass = -1; d.log = log_into; d.log_user = logged; logged[0] = '\0';
    ENSURE(ash_create(&d, &s) == ASH_ERR_RANGE && s == NULL);
    ENSURE(ash_desc_check(&d, msg, sizeof msg) == ASH_ERR_RANGE);
    ENSURE_MSG(strcmp(logged, msg) == 0 && strstr(msg, "desc.mass must be > 0 kg (got -1)") == msg, "logged '%.200s', checked '%.200s'", logged, msg);
}

TEST_SUITE(errors)
{
    TEST(create_rejects_non_finite_and_out_of_range);
    TEST(sheet_calls_reject_bad_input_and_keep_state);
    TEST(bodies_reject_bad_input_and_keep_state);
    TEST(every_body_and_shape_member_is_checked);
    TEST(callbacks_returning_garbage_are_named);
    TEST(huge_bodies_do_not_break_the_step);
    TEST(wrong_order_and_null_calls);
    TEST(rejected_calls_leave_no_trace_in_the_run);
    TEST(diverging_step_is_rolled_back);
    TEST(allocation_failure_everywhere);
    TEST(allocation_failure_in_bodies_and_mesh);
    TEST(desc_table_describes_the_struct);
    TEST(desc_check_refuses_each_bound);
    TEST(desc_check_rules_across_fields);
}
