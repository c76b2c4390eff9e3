/* Refinement through the public API: the split condition, activation without jumps, momentum
   across refinement events, the crack-free mesh and Figure 5's hanging sheets. */
#include "adaptive_sheet.h"
#include "test.h"
#include <stdlib.h>
#include <string.h>

static ash_sheet *hanging_sheet(ash_rule rule, int steps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    int i;
    d.rule = rule;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    for (i = 0; i < d.nx; i++) ash_clamp(s, i, d.ny - 1, NULL, NULL);
    for (i = 0; i < steps; i++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return NULL; }
    return s;
}

/* Activating masses puts them on the surface: sampled anywhere, the surface is where it was. */
static void activation_does_not_move_the_surface(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_sheet *s = hanging_sheet((ash_rule)rule, 25);
        double before[41 * 41][3], worst = 0;
        int a, b, k;
        ENSURE(s != NULL);
        for (b = 0; b <= 40; b++)
            for (a = 0; a <= 40; a++) ENSURE_OK(ash_sample(s, a / 40.0, b / 40.0, before[b * 41 + a], NULL));
        ENSURE_OK(ash_refine_region(s, 0.2, 0.3, 0.55, 0.8, 3));
        for (b = 0; b <= 40; b++)
            for (a = 0; a <= 40; a++) {
                double p[3];
                ENSURE_OK(ash_sample(s, a / 40.0, b / 40.0, p, NULL));
                for (k = 0; k < 3; k++)
                    if (fabs(p[k] - before[b * 41 + a][k]) > worst) worst = fabs(p[k] - before[b * 41 + a][k]);
            }
        test_note("%s rule: largest surface move on activation %.3g m", rule ? "consistent" : "paper", worst);
        ENSURE(worst < 1e-12);
        ash_destroy(s);
    }
}

/* A free sheet (gravity off) moving unevenly: the consistent rule conserves linear momentum
   across refinement events exactly; the paper's rule adds the new masses' momentum (reported). */
static void momentum_across_refinement(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        double p0[3], p1[3], m0, m1, drift;
        int k;
        d.gravity[2] = 0;
        d.rule = (ash_rule)rule;
        ENSURE_OK(ash_create(&d, &s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double vel[3];
            vel[0] = 0.2 + 0.1 * sin(1.3 * k); vel[1] = 0.1 * cos(0.7 * k); vel[2] = 0.3 * sin(0.11 * k * k);
            ash_set_point(s, k, NULL, vel);
        }
        ash_momentum(s, p0);
        m0 = ash_total_mass(s);
        ENSURE_OK(ash_refine_region(s, 0.1, 0.1, 0.5, 0.4, 2));
        ENSURE_OK(ash_refine_region(s, 0.7, 0.6, 0.8, 0.9, 3));
        ash_momentum(s, p1);
        m1 = ash_total_mass(s);
        drift = sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) + (p1[2] - p0[2]) * (p1[2] - p0[2]));
        test_note("%s rule: mass %.6g -> %.6g kg, momentum (%.6g %.6g %.6g) -> (%.6g %.6g %.6g), |drift| %.3g kg m/s",
                  rule ? "consistent" : "paper", m0, m1, p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], drift);
        if (rule == ASH_RULE_CONSISTENT) {
            ENSURE_NEAR(m1, m0, 1e-14);
            ENSURE(drift < 1e-15);
        } else {
            ENSURE(m1 > m0); /* the paper's rule adds particles of the same mass */
        }
        ash_destroy(s);
    }
}

/* The split condition: a sheet bent by 30 degrees along a line refines there and nowhere else
   when S = 25, and not at all when S = 35. */
static void split_condition_at_a_known_angle(void)
{
    double S[2] = {25, 35};
    int t;
    for (t = 0; t < 2; t++) {
        ash_desc d = ash_desc_paper();
        ash_sheet *s;
        ash_view v;
        int k, refined_on_line = 0, refined_off_line = 0;
        double ang, tan30 = tan(30 * 3.14159265358979 / 180);
        d.gravity[2] = 0;
        d.split_angle = S[t];
        d.time_step = 1e-6;
        d.substeps = 1;
        ENSURE_OK(ash_create(&d, &s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double p[3], u, w;
            ash_view_uv(&v, k, &u, &w);
            p[0] = v.x[v.index[k]]; p[1] = v.y[v.index[k]];
            p[2] = u > 5 / 9.0 ? (u - 5 / 9.0) * tan30 : 0; /* a 30 degree bend along u = 5/9 */
            ash_set_point(s, k, p, NULL);
        }
        ang = ash_max_crease_angle(s);
        ENSURE_NEAR(ang, 30.0, 1e-9);
        ENSURE_OK(ash_step(s));
        v = ash_get_view(s);
        for (k = 0; k < v.count; k++) {
            double u, w;
            if (v.level[v.index[k]] == 0) continue;
            ash_view_uv(&v, k, &u, &w);
            if (fabs(u - 5 / 9.0) < 1.01 / 9) refined_on_line++;
            else refined_off_line++;
        }
        test_note("S = %g: crease %.9f deg, %d masses refined at the bend, %d elsewhere", S[t], ang, refined_on_line, refined_off_line);
        ENSURE(refined_off_line == 0);
        if (t == 0) ENSURE(refined_on_line > 0);
        else ENSURE(refined_on_line == 0);
        ash_destroy(s);
    }
}

typedef struct { uint32_t a, b; int count; } edge_rec;
static int cmp_edge(const void *x, const void *y)
{
    const edge_rec *p = (const edge_rec *)x, *q = (const edge_rec *)y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    return (p->b > q->b) - (p->b < q->b);
}

/* The mesh of a refined sheet is a manifold without cracks: every edge is shared by two
   triangles except on the sheet's outline, and no vertex lies inside another triangle's edge
   (no T-junction) in the parameter domain. */
static void mesh_is_crack_free(void)
{
    ash_sheet *s = hanging_sheet(ASH_RULE_PAPER, 20);
    ash_mesh m;
    edge_rec *e;
    int t, k, n, boundary = 0, bad = 0, tj = 0;
    double area = 0;
    ENSURE(s != NULL);
    ENSURE_OK(ash_refine_region(s, 0.3, 0.3, 0.45, 0.6, 3));
    ENSURE_OK(ash_refine_region(s, 0.7, 0.7, 0.7, 0.7, 2));
    ENSURE_OK(ash_get_mesh(s, &m));
    e = (edge_rec *)malloc(sizeof(edge_rec) * 3 * (size_t)m.triangle_count);
    for (t = 0; t < m.triangle_count; t++)
        for (k = 0; k < 3; k++) {
            uint32_t a = m.indices[3 * t + k], b = m.indices[3 * t + (k + 1) % 3];
            e[3 * t + k].a = a < b ? a : b;
            e[3 * t + k].b = a < b ? b : a;
        }
    for (t = 0; t < m.triangle_count; t++) {
        const float *p = m.uvs + 2 * m.indices[3 * t], *q = m.uvs + 2 * m.indices[3 * t + 1], *r = m.uvs + 2 * m.indices[3 * t + 2];
        double ar = 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]));
        ENSURE_MSG(ar > 0, "triangle %d is not counter-clockwise in (u, v)", t);
        area += ar;
    }
    n = 3 * m.triangle_count;
    qsort(e, (size_t)n, sizeof *e, cmp_edge);
    for (k = 0; k < n;) {
        int j = k;
        while (j < n && e[j].a == e[k].a && e[j].b == e[k].b) j++;
        if (j - k == 1) {
            const float *p = m.uvs + 2 * e[k].a, *q = m.uvs + 2 * e[k].b;
            int on_outline = (p[0] == q[0] && (p[0] == 0 || p[0] == 1)) || (p[1] == q[1] && (p[1] == 0 || p[1] == 1));
            boundary++;
            if (!on_outline) bad++;
        } else if (j - k != 2) {
            bad++;
        }
        k = j;
    }
    /* T-junctions: a vertex strictly inside a triangle edge (uv), brute force */
    for (k = 0; k < m.vertex_count; k++) {
        const float *v = m.uvs + 2 * k;
        for (t = 0; t < m.triangle_count; t++) {
            int c;
            for (c = 0; c < 3; c++) {
                const float *p = m.uvs + 2 * m.indices[3 * t + c], *q = m.uvs + 2 * m.indices[3 * t + (c + 1) % 3];
                double cr = (q[0] - p[0]) * (v[1] - p[1]) - (q[1] - p[1]) * (v[0] - p[0]);
                double dt = (v[0] - p[0]) * (q[0] - p[0]) + (v[1] - p[1]) * (q[1] - p[1]);
                double l2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]);
                if (fabs(cr) < 1e-9 && dt > 1e-9 && dt < l2 - 1e-9) tj++;
            }
        }
    }
    test_note("%d vertices, %d triangles, %d outline edges, %d bad edges, %d T-junctions, uv area %.12f",
              m.vertex_count, m.triangle_count, boundary, bad, tj, area);
    ENSURE(bad == 0 && tj == 0);
    ENSURE_NEAR(area, 1.0, 1e-6); /* uvs are floats */
    free(e);
    ash_mesh_free(s, &m);
    ash_destroy(s);
}

/* Figure 5: a clamped 10 x 10 sheet hanging, unrefined and with two bands refined by hand, for
   both rules. Dashpots act along springs only, so the sheet swings like a pendulum for a long
   time; we compare what does not depend on the phase: the free edge's lowest mean height in
   the first swing (as in the peer scene "hang"), and at the end the sheet's stretched length
   (clamped edge to free edge along each level-0 column) and free-edge width. */
static double free_edge_mean_z(ash_sheet *s)
{
    double z = 0, pos[3];
    int i;
    for (i = 0; i <= 9; i++) {
        ash_sample(s, i / 9.0, 0.0, pos, NULL);
        z += pos[2];
    }
    return z / 10;
}

static void sheet_dimensions(ash_sheet *s, double *length, double *width)
{
    double len = 0, a[3], b[3];
    int i, j;
    for (i = 0; i <= 9; i++)
        for (j = 0; j < 9; j++) {
            ash_sample(s, i / 9.0, j / 9.0, a, NULL);
            ash_sample(s, i / 9.0, (j + 1) / 9.0, b, NULL);
            len += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        }
    *length = len / 10;
    ash_sample(s, 0.0, 0.0, a, NULL);
    ash_sample(s, 1.0, 0.0, b, NULL);
    *width = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static void run_pair(ash_rule rule, double drag, int steps, double *low, double len[2], double wid[2])
{
    ash_desc d = ash_desc_paper();
    ash_sheet *sh[2];
    int i, k, m;
    d.rule = rule;
    d.drag = drag;
    d.adaptive = 0; /* Figure 5 refines by hand */
    low[0] = low[1] = 0;
    for (m = 0; m < 2; m++) {
        if (ash_create(&d, &sh[m]) != ASH_OK) return;
        for (i = 0; i < d.nx; i++) ash_clamp(sh[m], i, d.ny - 1, NULL, NULL);
    }
    ash_refine_region(sh[1], 0.0, 0.25, 1.0, 0.35, 2);
    ash_refine_region(sh[1], 0.0, 0.6, 1.0, 0.7, 2);
    for (k = 0; k < steps; k++)
        for (m = 0; m < 2; m++) {
            double z;
            if (ash_step(sh[m]) != ASH_OK) return;
            z = free_edge_mean_z(sh[m]);
            if (k < 60 && z < low[m]) low[m] = z;
        }
    for (m = 0; m < 2; m++) {
        sheet_dimensions(sh[m], &len[m], &wid[m]);
        ash_destroy(sh[m]);
    }
}

static void figure5_hanging_sheets(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        double low[2], len[2], wid[2], slow[2], slen[2], swid[2];
        const char *name = rule ? "consistent" : "paper";
        run_pair((ash_rule)rule, 0.0, 60, low, len, wid);
        run_pair((ash_rule)rule, 4.0, 240, slow, slen, swid); /* air drag settles the swing */
        test_note("%s rule, free swing: free edge lowest mean height %.4f m unrefined, %.4f m with two bands (%+.2f %%)",
                  name, low[0], low[1], 100 * (low[1] - low[0]) / -low[0]);
        test_note("%s rule, settled (drag 4/s, 4 s): length %.4f / %.4f m (%+.2f %%), free-edge width %.4f / %.4f m (%+.2f %%)",
                  name, slen[0], slen[1], 100 * (slen[1] - slen[0]) / slen[0], swid[0], swid[1],
                  100 * (swid[1] - swid[0]) / swid[0]);
        ENSURE(low[0] < -0.9 && low[0] > -1.2 && low[1] < -0.9 && low[1] > -1.3);
        ENSURE(slen[0] > 0.99 && slen[0] < 1.1);
        if (rule == ASH_RULE_CONSISTENT) {
            ENSURE(fabs(low[1] - low[0]) < 0.01);
            ENSURE(fabs(slen[1] - slen[0]) / slen[0] < 0.005);
            ENSURE(fabs(swid[1] - swid[0]) / swid[0] < 0.01);
        }
    }
}

TEST_SUITE(refine)
{
    TEST(activation_does_not_move_the_surface);
    TEST(momentum_across_refinement);
    TEST(split_condition_at_a_known_angle);
    TEST(mesh_is_crack_free);
    TEST_SLOW(figure5_hanging_sheets);
}
