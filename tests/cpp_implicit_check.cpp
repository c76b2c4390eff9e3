// The header as C++ with the implicit integrator: refine, step (GMRES path), mesh.
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <cstdio>

int main()
{
    ash_desc d = ash_desc_paper();
    d.integrator = ASH_IMPLICIT_EULER;
    ash_sheet *s = nullptr;
    if (ash_create(&d, &s) != ASH_OK) return 1;
    if (ash_clamp(s, 0, 9, nullptr, nullptr) != ASH_OK) return 2;
    if (ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 2) != ASH_OK) return 3;
    for (int i = 0; i < 20; i++)
        if (ash_step(s) != ASH_OK) { std::puts(ash_last_error(s)); return 4; }
    ash_stats st = ash_get_stats(s);
    if (st.solver_analyses < 1 || st.solver_factorizations < 20) return 5;
    ash_destroy(s);
    std::printf("c++ implicit ok: %lld analyses, %lld factorisations\n", (long long)st.solver_analyses, (long long)st.solver_factorizations);
    return 0;
}
