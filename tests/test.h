/* A plain C test runner (tests/runner.c) for every test program: tests register themselves
   through one TEST_SUITE function per file, ENSURE fails the running test, and each program
   ends with the one summary line "N passed, N failed" that tests/run_all.sh adds up. */
#ifndef ASH_TEST_H
#define ASH_TEST_H
#include <stdio.h>
#include <math.h>

typedef void (*test_fn)(void);
void test_register(const char *name, test_fn fn, int slow);
void test_failed(const char *file, int line, const char *what);
/* Prints a measured number under the test's name (the closing notes quote these). */
void test_note(const char *fmt, ...);
/* The running test's name (for per-test files and directories). */
const char *test_current_name(void);
extern int test_current_failed;

#define ENSURE(c) do { if (!(c)) { test_failed(__FILE__, __LINE__, #c); return; } } while (0)
#define ENSURE_MSG(c, ...) do { if (!(c)) { char m_[1400]; snprintf(m_, sizeof m_, __VA_ARGS__); \
    test_failed(__FILE__, __LINE__, m_); return; } } while (0)
#define ENSURE_NEAR(a, b, tol) do { double a_ = (a), b_ = (b); if (!(fabs(a_ - b_) <= (tol))) { \
    char m_[512]; snprintf(m_, sizeof m_, "%s = %.17g, %s = %.17g, |diff| > %g", #a, a_, #b, b_, (double)(tol)); \
    test_failed(__FILE__, __LINE__, m_); return; } } while (0)
#define ENSURE_OK(expr) do { int r_ = (int)(expr); if (r_ != 0) { char m_[256]; \
    snprintf(m_, sizeof m_, "%s returned %d", #expr, r_); test_failed(__FILE__, __LINE__, m_); return; } } while (0)

/* Each test file defines one registration function, listed in runner.c's SUITES (a program
   of other suites compiles runner.c with its own list: -D'SUITES(X)=X(render)'). */
#define TEST_SUITE(name) void suite_##name(void)
#define TEST(fn) test_register(#fn, fn, 0)
/* A test of many seconds: skipped (and reported as skipped) when ASH_TEST_QUICK=1, which the
   sanitizer run of make test sets. */
#define TEST_SLOW(fn) test_register(#fn, fn, 1)

#ifdef ADAPTIVE_SHEET_H
/* Scene pieces that several test files build alike, for the files that include the library's
   declarations before this header. They live here rather than in a header of their own because
   the Makefile rebuilds every test object when test.h changes. static inline: a file that uses
   none of them gets no unused-function warning. */
#include <string.h>

/* A static plane through the origin tilted by `tilt` radians about y: normal
   (sin tilt, 0, cos tilt), downhill (cos tilt, 0, -sin tilt). 0 is the level plane z = 0, left
   with the zero rotation (the identity) so that its numbers stay exactly those of a level plane.
   `sh` holds the shape and must live until ash_add_body; friction and restitution are
   ash_body_desc_default()'s, for the caller to set. */
static inline ash_body_desc test_plane_body(ash_shape *sh, double tilt)
{
    ash_body_desc b = ash_body_desc_default();
    memset(sh, 0, sizeof *sh);
    sh->type = ASH_SHAPE_PLANE;
    if (tilt != 0) {
        sh->rotation[0] = cos(tilt); sh->rotation[2] = sin(tilt); sh->rotation[4] = 1;
        sh->rotation[6] = -sin(tilt); sh->rotation[8] = cos(tilt);
    }
    b.shapes = sh;
    b.shape_count = 1;
    return b;
}

/* A sheet made from d with gravity off and a step of 1e-6 s in one sub-step, so that a step
   leaves its shape as set, bent by `deg` degrees along the line u = u0: every mass beyond the
   line is lifted to (u - u0) tan(deg), the rest stays flat. *out is NULL on an error. */
static inline ash_result test_bent_sheet(ash_desc d, double u0, double deg, ash_sheet **out)
{
    ash_view v;
    ash_result r;
    double tn = tan(deg * 3.14159265358979323846 / 180);
    int k;
    d.gravity[2] = 0;
    d.time_step = 1e-6;
    d.substeps = 1;
    *out = NULL;
    if ((r = ash_create(&d, out)) != ASH_OK) return r;
    v = ash_get_view(*out);
    for (k = 0; k < v.count; k++) {
        double p[3], u, w;
        ash_view_uv(&v, k, &u, &w);
        p[0] = v.x[v.index[k]]; p[1] = v.y[v.index[k]];
        p[2] = u > u0 ? (u - u0) * tn : 0;
        if ((r = ash_set_point(*out, k, p, NULL)) != ASH_OK) {
            ash_destroy(*out);
            *out = NULL;
            return r;
        }
    }
    return ASH_OK;
}
#endif /* ADAPTIVE_SHEET_H */
#endif
