// The header compiled as C++: create, refine, step and mesh a sheet.
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <cstdio>

int main()
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s = nullptr;
    if (ash_create(&d, &s) != ASH_OK) return 1;
    if (ash_refine_region(s, 0.4, 0.4, 0.6, 0.6, 2) != ASH_OK) return 2;
    for (int i = 0; i < 5; i++)
        if (ash_step(s) != ASH_OK) return 3;
    ash_mesh m;
    if (ash_get_mesh(s, &m) != ASH_OK || m.triangle_count <= 0) return 4;
    ash_mesh_free(s, &m);
    ash_destroy(s);
    std::puts("c++ ok");
    return 0;
}
