/* Runs every registered test (or those whose name contains argv[1]) and ends with the line
   "N passed, N failed" (", N skipped" when ASH_TEST_QUICK=1 left slow tests out). Every test
   program links it: run_tests, run_implicit_cg, run_tests_san, render_test and scene_test. */
#include "test.h"
#include <stdarg.h>
#include <string.h>
#include <stdlib.h>
#include <time.h>

#define MAX_TESTS 512
static struct { const char *name; test_fn fn; int slow; } tests[MAX_TESTS];
static int ntests;
int test_current_failed;
static const char *current;

void test_register(const char *name, test_fn fn, int slow)
{
    if (ntests < MAX_TESTS) { tests[ntests].name = name; tests[ntests].fn = fn; tests[ntests].slow = slow; ntests++; }
}
void test_failed(const char *file, int line, const char *what)
{
    printf("  FAIL %s (%s:%d): %s\n", current, file, line, what);
    test_current_failed = 1;
}
const char *test_current_name(void)
{
    return current ? current : "";
}
void test_note(const char *fmt, ...)
{
    va_list ap;
    printf("  note %s: ", current);
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
}

#ifndef SUITES /* a build may run fewer suites: -D'SUITES(X)=X(implicit)' */
#define SUITES(X) X(core) X(physics) X(refine) X(errors) X(collide) X(determinism) X(hard) X(coarsen) X(implicit) X(measure) X(bending) X(multirate) X(contact_physics) X(embed) X(paths) X(thin) X(self)
#endif
#define DECLARE(n) void suite_##n(void);
SUITES(DECLARE)

int main(int argc, char **argv)
{
    int i, passed = 0, failed = 0, skipped = 0;
    const char *q = getenv("ASH_TEST_QUICK");
    int quick = q && q[0] == '1';
#define CALL(n) suite_##n();
    SUITES(CALL)
    for (i = 0; i < ntests; i++) {
        clock_t c0;
        if (argc > 1 && !strstr(tests[i].name, argv[1])) continue;
        if (quick && tests[i].slow) { printf("skip %s (slow; ASH_TEST_QUICK=1)\n", tests[i].name); skipped++; continue; }
        current = tests[i].name;
        test_current_failed = 0;
        c0 = clock();
        tests[i].fn();
        if (test_current_failed) failed++;
        else passed++;
        printf("%s %s (%.2f s)\n", test_current_failed ? "FAIL" : "ok  ", tests[i].name,
               (double)(clock() - c0) / CLOCKS_PER_SEC);
        fflush(stdout);
    }
    if (skipped) printf("%d passed, %d failed, %d skipped\n", passed, failed, skipped);
    else printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
