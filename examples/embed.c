/* The README's embedding example: a 10 x 10 sheet pinned at two corners, stepped for one
   second, then meshed for an engine. Build: cc -std=c99 -I.. embed.c -lm */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <stdio.h>

int main(void)
{
    ash_desc desc = ash_desc_default();   /* 10 x 10 masses, 1 m, S = 25, dS = 15, 3 levels */
    ash_sheet *sheet;
    ash_mesh mesh;
    int step;
    if (ash_create(&desc, &sheet) != ASH_OK) return 1;
    ash_clamp(sheet, 0, 9, NULL, NULL);   /* pin two corners where they are */
    ash_clamp(sheet, 9, 9, NULL, NULL);
    for (step = 0; step < 60; step++)
        if (ash_step(sheet) != ASH_OK) { fprintf(stderr, "%s\n", ash_last_error(sheet)); return 1; }
    if (ash_get_mesh(sheet, &mesh) != ASH_OK) return 1;
    printf("%d active masses, %d triangles, finest level %d\n", ash_get_stats(sheet).active_points,
           mesh.triangle_count, ash_get_stats(sheet).finest_level);
    /* upload mesh.positions, mesh.normals and mesh.indices here */
    ash_mesh_free(sheet, &mesh);
    ash_destroy(sheet);
    return 0;
}
