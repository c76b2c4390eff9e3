/* Determinism of the example scenes and of two reference runs, per accumulation type.

       det_scenes_N TABLE [EXAMPLES_DIR]      checks against the stored table
       det_scenes_N --print [EXAMPLES_DIR]    prints this build's rows

   Built once per ASH_ACCUM (build/det_scenes_0 .. _3). For every example scene (examples/NAME.ini) it builds the
   scene, runs a short prefix of steps, and hashes the final state (ash_state_hash of the
   sheet, and each body's pose and velocities); each run is done twice and must be
   bit-identical. The hashes are then compared with the stored table (TABLE, rows
   "accum name steps hash": tests/determinism_hashes.txt).

   Regenerate the table after an intended change of the physics (and say so in the commit):
       make determinism-hashes
   The hashes hold for the Makefile's build: gcc on x86-64, -O2 -ffp-contract=off (no fused
   multiply-adds), no -ffast-math, glibc's libm, and Debian's libccd (double precision) for
   hulls. Another compiler, -march=native (FMA) or -ffast-math may change the last bits: the
   runs stay bit-identical to each other, the table no longer matches. */
#define _POSIX_C_SOURCE 200809L
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
#define ASHS_IMPLEMENTATION
#include "tools/ash_scene.h"
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* How long a scene runs: DET_MIN_STEPS, or until DET_AFTER_CONTACT steps after its first
   contact (the paper's cup and poles are reached after about 10 steps, the peer poles after
   about 18), at most DET_MAX_STEPS: contacts and refinement have started, and the whole
   check stays cheap. The reference runs are those of tests/test_determinism.c, shortened. */
enum { DET_MIN_STEPS = 10, DET_AFTER_CONTACT = 2, DET_MAX_STEPS = 24, DET_REFERENCE_STEPS = 20, DET_MAX_SCENES = 64 };

#define DET_REGENERATE "make determinism-hashes"

static uint64_t det_mix(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    size_t k;
    for (k = 0; k < n; k++) { h ^= b[k]; h *= 1099511628211ull; }
    return h;
}

/* The sheet's state hash and every body's pose and velocities (bodies are outside it). */
static uint64_t det_world_hash(const ash_sheet *s)
{
    uint64_t h = ash_state_hash(s);
    int b, n = ash_body_count(s);
    for (b = 0; b < n; b++) {
        double pose[13];
        ash_get_body(s, b, pose, pose + 3, pose + 7, pose + 10);
        h = det_mix(h, pose, sizeof pose);
    }
    return h;
}

/* Runs a scene for *steps steps, or (*steps 0) for as long as the rule above says and stores
   the count; 0 (with a message printed) on failure. */
static uint64_t det_run_scene(const char *path, int *steps)
{
    ashs_scene *sc;
    ashs_error err;
    ashs_world w;
    uint64_t h;
    int k, n = *steps ? *steps : DET_MAX_STEPS, first_contact = -1;
    if (ashs_load(path, &sc, &err) != ASHS_OK) { printf("    %s\n", err.text); return 0; }
    if (ashs_build(sc, NULL, &w) != ASHS_OK) { printf("    %s: %s\n", path, w.error); ashs_free(sc); return 0; }
    for (k = 0; k < n; k++) {
        ash_result r = ash_step(w.sheet);
        if (r != ASH_OK) {
            printf("    %s: step %d: %s\n", path, k + 1, ash_last_error(w.sheet));
            ashs_world_free(&w);
            ashs_free(sc);
            return 0;
        }
        if (first_contact < 0 && ash_get_stats(w.sheet).contacts > 0) first_contact = k + 1;
        if (!*steps && k + 1 >= DET_MIN_STEPS && (first_contact < 0 ? w.body_count == 0 : k + 1 >= first_contact + DET_AFTER_CONTACT))
            break;
    }
    *steps = k < n ? k + 1 : n;
    h = det_world_hash(w.sheet);
    ashs_world_free(&w);
    ashs_free(sc);
    return h;
}

/* tests/test_determinism.c's reference: the default sheet clamped at two corners. */
static uint64_t det_run_reference(ash_rule rule, int steps)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    uint64_t h;
    int k;
    d.rule = rule;
    if (ash_create(&d, &s) != ASH_OK) { printf("    ash_create failed\n"); return 0; }
    ash_clamp(s, 0, 9, NULL, NULL);
    ash_clamp(s, 9, 9, NULL, NULL);
    for (k = 0; k < steps; k++)
        if (ash_step(s) != ASH_OK) { printf("    step %d: %s\n", k + 1, ash_last_error(s)); ash_destroy(s); return 0; }
    h = det_world_hash(s);
    ash_destroy(s);
    return h;
}

typedef struct det_row { char name[128]; int steps; uint64_t hash; } det_row;

static int det_cmp(const void *a, const void *b) { return strcmp(((const det_row *)a)->name, ((const det_row *)b)->name); }

/* The example scenes, sorted by name. */
static int det_list_scenes(const char *dir, det_row *rows, int cap)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d) return -1;
    while ((e = readdir(d)) != NULL && n < cap) {
        size_t len = strlen(e->d_name);
        if (len < 5 || len >= sizeof rows[0].name || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
        memcpy(rows[n].name, e->d_name, len + 1);
        rows[n].steps = 0; /* the first run decides */
        n++;
    }
    closedir(d);
    qsort(rows, (size_t)n, sizeof rows[0], det_cmp);
    return n;
}

/* Computes every row twice; 0 (with a message) if a run fails or differs from its twin. */
static int det_compute(const char *dir, det_row *rows, int n)
{
    int k, pass;
    for (k = 0; k < n; k++) {
        uint64_t h[2];
        for (pass = 0; pass < 2; pass++) {
            if (strncmp(rows[k].name, "reference_", 10) == 0) {
                ash_rule rule = strcmp(rows[k].name, "reference_consistent") == 0 ? ASH_RULE_CONSISTENT : ASH_RULE_PAPER;
                h[pass] = det_run_reference(rule, rows[k].steps);
            } else {
                char path[1200];
                snprintf(path, sizeof path, "%.1000s/%.128s", dir, rows[k].name);
                h[pass] = det_run_scene(path, &rows[k].steps);
            }
            if (h[pass] == 0) { printf("FAIL %s (ASH_ACCUM=%d): the run failed\n", rows[k].name, ASH_ACCUM); return 0; }
        }
        if (h[0] != h[1]) {
            printf("FAIL %s (ASH_ACCUM=%d): two runs differ (%016llx, %016llx): not deterministic\n", rows[k].name, ASH_ACCUM,
                   (unsigned long long)h[0], (unsigned long long)h[1]);
            return 0;
        }
        rows[k].hash = h[0];
    }
    return 1;
}

/* Compares with the table's rows of this ASH_ACCUM; every row must match and none be missing. */
static int det_check(const char *table, const det_row *rows, int n)
{
    FILE *f = fopen(table, "r");
    char line[512];
    int k, found[DET_MAX_SCENES + 2], ok = 1, stored = 0;
    if (!f) { printf("FAIL cannot read %s; create it with: %s\n", table, DET_REGENERATE); return 0; }
    memset(found, 0, sizeof found);
    while (fgets(line, sizeof line, f)) {
        int accum, steps;
        char name[128];
        unsigned long long h;
        if (line[0] == '#' || sscanf(line, "%d %127s %d %llx", &accum, name, &steps, &h) != 4 || accum != ASH_ACCUM) continue;
        stored++;
        for (k = 0; k < n && strcmp(rows[k].name, name) != 0; k++) {}
        if (k == n) { printf("FAIL %s: the table has a row for %s, which is not computed (stale table)\n", table, name); ok = 0; continue; }
        found[k] = 1;
        if (rows[k].steps != steps || rows[k].hash != (uint64_t)h) {
            printf("FAIL %s (ASH_ACCUM=%d, %d steps): final state hash %016llx, the table says %016llx after %d steps\n",
                   name, ASH_ACCUM, rows[k].steps, (unsigned long long)rows[k].hash, h, steps);
            ok = 0;
        } else printf("ok   %s (ASH_ACCUM=%d, %d steps): %016llx\n", name, ASH_ACCUM, steps, h);
    }
    fclose(f);
    for (k = 0; k < n; k++)
        if (!found[k]) { printf("FAIL %s (ASH_ACCUM=%d): no row in %s\n", rows[k].name, ASH_ACCUM, table); ok = 0; }
    if (!ok)
        printf("If the physics changed on purpose, regenerate the table with\n    %s\nand say why in the commit. "
               "The hashes hold for gcc -O2 -ffp-contract=off on x86-64 (see tests/determinism_scenes.c).\n",
               DET_REGENERATE);
    else printf("%d stored hashes match for ASH_ACCUM=%d; every run was bit-identical to its twin\n", stored, ASH_ACCUM);
    return ok;
}

int main(int argc, char **argv)
{
    det_row rows[DET_MAX_SCENES + 2];
    int print = argc > 1 && strcmp(argv[1], "--print") == 0, n, k;
    const char *table = print ? NULL : argc > 1 ? argv[1] : NULL, *dir = argc > 2 ? argv[2] : "examples";
    if (!print && !table) { fprintf(stderr, "usage: det_scenes TABLE [EXAMPLES_DIR] | det_scenes --print [EXAMPLES_DIR]\n"); return 2; }
    n = det_list_scenes(dir, rows, DET_MAX_SCENES);
    if (n <= 0) { printf("FAIL no scenes in %s\n", dir); return 1; }
    snprintf(rows[n].name, sizeof rows[n].name, "reference_paper");
    snprintf(rows[n + 1].name, sizeof rows[n + 1].name, "reference_consistent");
    rows[n].steps = rows[n + 1].steps = DET_REFERENCE_STEPS;
    n += 2;
    if (!det_compute(dir, rows, n)) return 1;
    if (print) {
        for (k = 0; k < n; k++) printf("%d %s %d %016llx\n", ASH_ACCUM, rows[k].name, rows[k].steps, (unsigned long long)rows[k].hash);
        return 0;
    }
    return det_check(table, rows, n) ? 0 : 1;
}
