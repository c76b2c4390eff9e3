/* Invariant checks shared by the fuzz harnesses (include after adaptive_sheet.h). A failed
   check aborts, which libFuzzer and the replay main both report as a crash. */
#ifndef FUZZ_CHECK_H
#define FUZZ_CHECK_H
#include <stdlib.h>

static void fz_check(int ok) { if (!ok) abort(); }

/* Every active point's position and velocity is finite. */
static void fz_check_finite(ash_sheet *s)
{
    ash_view v = ash_get_view(s);
    int k;
    for (k = 0; k < v.count; k++) {
        int i = v.index[k];
        double sum = v.x[i] + v.y[i] + v.z[i] + v.vx[i] + v.vy[i] + v.vz[i];
        fz_check(sum == sum && sum - sum == 0);
    }
}

#endif
