/* Built once per ASH_ACCUM (and once more with ASH_NO_SIMD, and with ASH_REAL=float): a clamped
   sheet hangs for 30 steps and stays finite and below its clamp line, and the fast force kernels
   give the same bits as the general gather. */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#include <stdio.h>

/* The fast force kernels (same-level springs evaluated once, the SSE2 spring pass, the consistent
   rule's separate force pass) against the general gather: every accumulation type must give the
   bit-identical state and the same spring count over a few hundred sub-steps. */
static void kc_path(void *user, double t, double pos[3])
{
    (void)user;
    pos[0] = 0.1 * sin(9.0 * t); pos[1] = 1.0; pos[2] = 0.05 * t;
}

static void kc_force(void *user, const ash_force_point *p, double *f)
{
    (void)user;
    f[0] = p->mass * 2.0 * sin(7.0 * p->t + 5.0 * p->u); f[1] = 0.0; f[2] = p->mass * 3.0 * cos(4.0 * p->t + 3.0 * p->v);
}

/* scene 0: uneven adaptive sheet (two refined patches, refinement on, clamps, one on a path,
   an external force); 1: uniform sheet; 2: half the sheet collapsed onto one point (springs
   with coincident ends). Returns the state hash mixed with the spring count and sub-steps. */
static uint64_t kc_run(int scene, ash_rule rule, ash_integrator integ, int general, int64_t *substeps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    uint64_t h;
    int i, steps = 6;
    d.rule = rule; d.integrator = integ;
    d.nx = 6; d.ny = 5; d.max_level = 2; d.initial_room = 2;
    if (scene == 0) { d.force = kc_force; d.split_angle = 12.0; d.split_angle_step = 6.0; }
    if (scene == 1) { d.start_level = 2; d.adaptive = 0; steps = 3; }
    if (ash_create(&d, &s) != ASH_OK) return 0;
    s->general_kernels = general;
    if (scene == 0) {
        ash_refine_region(s, 0.0, 0.5, 0.3, 1.0, 2);
        ash_refine_region(s, 0.6, 0.0, 0.9, 0.3, 1);
        ash_clamp(s, d.nx - 1, d.ny - 1, kc_path, NULL);
    }
    if (scene == 2) {
        ash_view v = ash_get_view(s);
        double p[3] = {0.3, 0.2, 0.0};
        for (i = 0; i < v.count / 2; i++) ash_set_point(s, i, p, NULL);
    }
    ash_clamp(s, 0, d.ny - 1, NULL, NULL);
    *substeps = 0;
    for (i = 0; i < steps; i++) {
        if (ash_step(s) != ASH_OK) break;
        *substeps += ash_get_stats(s).substeps;
    }
    h = ash_state_hash(s) ^ ((uint64_t)ash_get_stats(s).spring_evals_sum * 0x9E3779B97F4A7C15ull) ^
        (uint64_t)i << 56;
    ash_destroy(s);
    return h;
}

static int kc_fast_matches_general(void)
{
    int scene, rule, integ, bad = 0;
    for (scene = 0; scene < 3; scene++)
        for (rule = 0; rule < 2; rule++)
            for (integ = 0; integ < 2; integ++) {
                int64_t n0, n1;
                uint64_t fast = kc_run(scene, (ash_rule)rule, (ash_integrator)integ, 0, &n0);
                uint64_t gen = kc_run(scene, (ash_rule)rule, (ash_integrator)integ, 1, &n1);
                if (fast == 0 || fast != gen || n0 != n1 || (scene != 1 && n0 < 200)) {
                    printf("scene %d rule %d integrator %d: fast %016llx general %016llx, %lld / %lld sub-steps\n",
                           scene, rule, integ, (unsigned long long)fast, (unsigned long long)gen,
                           (long long)n0, (long long)n1);
                    bad = 1;
                }
            }
    return bad;
}

int main(void)
{
    ash_desc d = ash_desc_paper();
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
    if (kc_fast_matches_general()) return 4;
    printf("accum %d ok\n", ASH_ACCUM);
    return 0;
}
