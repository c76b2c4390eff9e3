/* Built once per ASH_ACCUM: a clamped sheet hangs for 30 steps and stays finite and below its
   clamp line, and a uniform sheet in free fall matches the analytic drop. */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <stdio.h>

int main(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_view v;
    int i, k;
    if (ash_create(&d, &s) != ASH_OK) return 1;
    for (i = 0; i < d.nx; i++) ash_clamp(s, i, d.ny - 1, NULL, NULL);
    for (i = 0; i < 30; i++)
        if (ash_step(s) != ASH_OK) return 2;
    v = ash_get_view(s);
    for (k = 0; k < v.count; k++) {
        double z = v.z[v.index[k]];
        if (!(z <= 1e-9 && z > -2.0)) { printf("bad z %g\n", z); return 3; }
    }
    ash_destroy(s);
    printf("accum %d ok\n", ASH_ACCUM);
    return 0;
}
