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
        double ang;
        d.split_angle = S[t];
        ENSURE_OK(test_bent_sheet(d, 5 / 9.0, 30, &s)); /* a 30 degree bend along u = 5/9 */
        v = ash_get_view(s);
        ang = ash_max_crease_angle(s);
        ENSURE_NEAR(ang, 30.0, 1e-9);
        for (k = 0; k < v.count; k++) { /* point by point: 30 degrees on the bend line, 0 elsewhere */
            double u, w, tol, a = ash_point_crease_angle(s, k, &tol);
            ash_view_uv(&v, k, &u, &w);
            ENSURE(tol == S[t]);
            if (fabs(u - 5 / 9.0) < 1e-9 && w > 0 && w < 1) ENSURE_NEAR(a, 30.0, 1e-9);
            else if (fabs(u - 5 / 9.0) > 1e-9) ENSURE_NEAR(a, 0.0, 1e-9);
        }
        ENSURE(ash_point_crease_angle(s, v.count, NULL) == 0 && ash_point_crease_angle(NULL, 0, NULL) == 0);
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

/* ---- caller-owned meshes ---- */

typedef struct counting_alloc { long calls; } counting_alloc;
static void *count_alloc(void *user, size_t size) { ((counting_alloc *)user)->calls++; return malloc(size); }
static void count_free(void *user, void *p, size_t size) { (void)user; (void)size; free(p); }

/* A sheet with seeded random refinements (borders at every level pair) after a few steps. */
static ash_sheet *refined_mesh_sheet(unsigned seed, counting_alloc *ca)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    int r;
    d.nx = 7; d.ny = 9;
    d.allocator.alloc = count_alloc;
    d.allocator.free = count_free;
    d.allocator.user = ca;
    if (ash_create(&d, &s) != ASH_OK) return NULL;
    srand(seed);
    for (r = 0; r < 5; r++) {
        double u = rand() / (double)RAND_MAX * 0.8, v = rand() / (double)RAND_MAX * 0.8;
        if (ash_refine_region(s, u, v, u + 0.15, v + 0.2, 1 + rand() % 3) != ASH_OK) { ash_destroy(s); return NULL; }
    }
    for (r = 0; r < 3; r++) if (ash_step(s) != ASH_OK) { ash_destroy(s); return NULL; }
    return s;
}

/* ash_get_mesh_into writes exactly ash_get_mesh's mesh, packed or interleaved, allocating
   nothing; a short buffer gets RANGE with the counts it needs and is not written; the
   counts never pass ash_mesh_capacity, which a uniform max-level sheet meets exactly. */
static void mesh_into_caller_buffers_matches_get_mesh(void)
{
    unsigned seed;
    for (seed = 1; seed <= 4; seed++) {
        counting_alloc ca = {0};
        ash_sheet *s = refined_mesh_sheet(seed, &ca);
        ash_mesh m;
        ash_mesh_buffers b;
        float *pos, *nrm, *uv, *inter;
        uint8_t *lev;
        uint32_t *idx;
        int nv, nt, v, k, maxv, maxt;
        long before;
        uint64_t h;
        ENSURE(s != NULL);
        ENSURE_OK(ash_get_mesh(s, &m));
        nv = m.vertex_count; nt = m.triangle_count;
        ENSURE(ash_mesh_capacity(NULL, &maxv, &maxt) == ASH_ERR_RANGE);
        {
            ash_desc d = ash_get_desc(s);
            ENSURE_OK(ash_mesh_capacity(&d, &maxv, &maxt));
            ENSURE_MSG(nv <= maxv && nt <= maxt, "seed %u: %d vertices, %d triangles past the capacity %d, %d", seed, nv, nt, maxv, maxt);
        }
        pos = (float *)malloc(sizeof(float) * 3 * (size_t)nv); nrm = (float *)malloc(sizeof(float) * 3 * (size_t)nv);
        uv = (float *)malloc(sizeof(float) * 2 * (size_t)nv); lev = (uint8_t *)malloc((size_t)nv);
        idx = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (size_t)nt); inter = (float *)malloc(sizeof(float) * 8 * (size_t)nv);
        ENSURE(pos && nrm && uv && lev && idx && inter);
        memset(&b, 0, sizeof b);
        b.positions = pos; b.normals = nrm; b.uvs = uv; b.levels = lev; b.indices = idx;
        /* short by one triangle: RANGE, the counts, nothing written, nothing changed */
        b.vertex_capacity = nv; b.triangle_capacity = nt - 1;
        memset(idx, 0xAB, sizeof(uint32_t) * 3 * (size_t)nt);
        h = ash_state_hash(s);
        ENSURE(ash_get_mesh_into(s, &b) == ASH_ERR_RANGE);
        ENSURE(b.vertex_count == nv && b.triangle_count == nt && idx[0] == 0xABABABABu && ash_state_hash(s) == h);
        ENSURE(strstr(ash_last_error(s), "ash_get_mesh_into") == ash_last_error(s));
        /* packed */
        b.triangle_capacity = nt;
        before = ca.calls;
        ENSURE_OK(ash_get_mesh_into(s, &b));
        ENSURE_MSG(ca.calls == before, "ash_get_mesh_into allocated %ld times", ca.calls - before);
        ENSURE(b.vertex_count == nv && b.triangle_count == nt);
        ENSURE(memcmp(pos, m.positions, sizeof(float) * 3 * (size_t)nv) == 0 && memcmp(nrm, m.normals, sizeof(float) * 3 * (size_t)nv) == 0);
        ENSURE(memcmp(uv, m.uvs, sizeof(float) * 2 * (size_t)nv) == 0 && memcmp(lev, m.levels, (size_t)nv) == 0);
        ENSURE(memcmp(idx, m.indices, sizeof(uint32_t) * 3 * (size_t)nt) == 0);
        /* interleaved: position, normal, uv in 8 floats */
        memset(&b, 0, sizeof b);
        b.positions = inter; b.normals = inter + 3; b.uvs = inter + 6; b.indices = idx;
        b.vertex_capacity = nv; b.triangle_capacity = nt; b.stride = 8;
        ENSURE_OK(ash_get_mesh_into(s, &b));
        for (v = 0; v < nv; v++)
            for (k = 0; k < 3; k++) {
                ENSURE(inter[8 * v + k] == m.positions[3 * v + k] && inter[8 * v + 3 + k] == m.normals[3 * v + k]);
                if (k < 2) ENSURE(inter[8 * v + 6 + k] == m.uvs[2 * v + k]);
            }
        b.stride = 2;
        ENSURE(ash_get_mesh_into(s, &b) == ASH_ERR_RANGE);
        free(pos); free(nrm); free(uv); free(lev); free(idx); free(inter);
        ash_mesh_free(s, &m);
        ash_destroy(s);
    }
    {   /* the capacity is met exactly by the finest uniform sheet */
        ash_desc d = ash_desc_default();
        ash_sheet *s;
        ash_mesh m;
        int maxv, maxt;
        d.nx = 5; d.ny = 4; d.max_level = d.start_level = d.initial_room = 2; d.adaptive = 0;
        ENSURE_OK(ash_create(&d, &s));
        ENSURE_OK(ash_get_mesh(s, &m));
        ENSURE_OK(ash_mesh_capacity(&d, &maxv, &maxt));
        ENSURE_MSG(m.vertex_count == maxv && m.triangle_count == maxt, "%d, %d against %d, %d", m.vertex_count, m.triangle_count, maxv, maxt);
        ash_mesh_free(s, &m);
        ash_destroy(s);
    }
}

/* The topology number holds while only positions move and changes with the vertex set. */
static void mesh_topology_changes_with_the_vertex_set(void)
{
    ash_desc d = ash_desc_default();
    ash_sheet *s;
    ash_mesh m0, m1;
    uint64_t t0, t1;
    int k;
    d.adaptive = 0;
    d.coarsen = 0;
    ENSURE_OK(ash_create(&d, &s));
    ENSURE_OK(ash_refine_region(s, 0.2, 0.2, 0.4, 0.5, 2));
    t0 = ash_mesh_topology(s);
    ENSURE_OK(ash_get_mesh(s, &m0));
    for (k = 0; k < 5; k++) ENSURE_OK(ash_step(s));
    ENSURE(ash_mesh_topology(s) == t0);
    ENSURE_OK(ash_get_mesh(s, &m1));
    ENSURE(m1.vertex_count == m0.vertex_count && m1.triangle_count == m0.triangle_count);
    ENSURE(memcmp(m1.indices, m0.indices, sizeof(uint32_t) * 3 * (size_t)m0.triangle_count) == 0);
    ENSURE(memcmp(m1.uvs, m0.uvs, sizeof(float) * 2 * (size_t)m0.vertex_count) == 0);
    ENSURE(memcmp(m1.positions, m0.positions, sizeof(float) * 3 * (size_t)m0.vertex_count) != 0);
    ash_mesh_free(s, &m1);
    ENSURE_OK(ash_refine_region(s, 0.7, 0.7, 0.8, 0.8, 1));
    t1 = ash_mesh_topology(s);
    ENSURE(t1 != t0 && t1 != 0);
    ENSURE(ash_mesh_topology(NULL) == 0);
    ash_mesh_free(s, &m0);
    ash_destroy(s);
}

TEST_SUITE(refine)
{
    TEST(activation_does_not_move_the_surface);
    TEST(momentum_across_refinement);
    TEST(split_condition_at_a_known_angle);
    TEST(mesh_is_crack_free);
    TEST(mesh_into_caller_buffers_matches_get_mesh);
    TEST(mesh_topology_changes_with_the_vertex_set);
    TEST_SLOW(figure5_hanging_sheets);
}
