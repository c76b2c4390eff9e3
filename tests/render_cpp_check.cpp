// render/ash_render.h compiled as C++: render one frame of a sheet and check the sheet shows.
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASH_RENDER_IMPLEMENTATION
#include "render/ash_render.h"
#include <cstdio>

int main()
{
    ash_desc d = ash_desc_default();
    ash_sheet *s = nullptr;
    if (ash_create(&d, &s) != ASH_OK) return 1;
    ash_mesh m;
    if (ash_get_mesh(s, &m) != ASH_OK) return 2;
    ashr_desc rd = ashr_desc_default();
    rd.width = 64;
    rd.height = 48;
    ashr_renderer *r = nullptr;
    if (ashr_create(&rd, &r) != ASHR_OK) return 3;
    const float centre[3] = {0.5f, 0.5f, 0.1f}, grey[3] = {0.5f, 0.5f, 0.5f};
    if (ashr_begin_frame(r) != ASHR_OK || ashr_draw_sheet(r, &m, nullptr) != ASHR_OK ||
        ashr_draw_sphere(r, centre, 0.05f, 12, grey) != ASHR_OK || ashr_end_frame(r) != ASHR_OK)
        return 4;
    const uint8_t *p = ashr_pixels(r) + 4 * (24 * 64 + 32); // the image centre: on the sheet
    int on_sheet = p[0] != 235 || p[1] != 235 || p[2] != 235;
    ashr_destroy(r);
    ash_mesh_free(s, &m);
    ash_destroy(s);
    if (!on_sheet) return 5;
    std::puts("render c++ ok");
    return 0;
}
