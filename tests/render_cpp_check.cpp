// render/ash_render.h compiled as C++: render one frame of a sheet with an obstacle (its
// triangles from ash_body_triangles) and check the sheet shows.
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASH_RENDER_IMPLEMENTATION
#include "render/ash_render.h"
#include <cstdio>
#include <vector>

int main()
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s = nullptr;
    if (ash_create(&d, &s) != ASH_OK) return 1;
    ash_mesh m;
    if (ash_get_mesh(s, &m) != ASH_OK) return 2;
    ash_shape ball = ash_shape();
    ball.type = ASH_SHAPE_SPHERE;
    ball.center[0] = 0.5; ball.center[1] = 0.5; ball.center[2] = 0.1;
    ball.radius = 0.05;
    ash_body_desc bd = ash_body_desc_default();
    bd.shapes = &ball;
    bd.shape_count = 1;
    int id = -1;
    if (ash_add_body(s, &bd, &id) != ASH_OK) return 6;
    const int n = ash_body_triangles(s, id, 12, nullptr, 0);
    std::vector<float> tris(9 * static_cast<size_t>(n > 0 ? n : 1));
    std::vector<uint32_t> idx(3 * static_cast<size_t>(n > 0 ? n : 1));
    if (n <= 0 || ash_body_triangles(s, id, 12, tris.data(), n) != n) return 7;
    for (size_t k = 0; k < idx.size(); k++) idx[k] = static_cast<uint32_t>(k);
    ashr_desc rd = ashr_desc_default();
    rd.width = 64;
    rd.height = 48;
    ashr_renderer *r = nullptr;
    if (ashr_create(&rd, &r) != ASHR_OK) return 3;
    const float grey[3] = {0.5f, 0.5f, 0.5f};
    if (ashr_begin_frame(r) != ASHR_OK || ashr_draw_sheet(r, &m, nullptr) != ASHR_OK ||
        ashr_draw_triangles(r, tris.data(), 3 * n, idx.data(), n, grey) != ASHR_OK || ashr_end_frame(r) != ASHR_OK)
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
