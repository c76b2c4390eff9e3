/* Determinism: the same run twice gives bit-identical state. The stored hashes (the example
   scenes and this file's reference runs, per accumulation type) are checked by
   tests/determinism_scenes.c against tests/determinism_hashes.txt, which one command
   regenerates: make determinism-hashes. They hold for gcc on x86-64 with the Makefile's flags
   (-O2 -ffp-contract=off, no -ffast-math): a fused multiply-add or a reordered sum changes the
   last bits. */
#include "adaptive_sheet.h"
#include "test.h"
#include <string.h>

static uint64_t run_reference(ash_rule rule)
{
    ash_desc d = ash_desc_paper();
    ash_sheet *s;
    uint64_t h;
    int i;
    d.rule = rule;
    if (ash_create(&d, &s) != ASH_OK) return 0;
    ash_clamp(s, 0, 9, NULL, NULL);
    ash_clamp(s, 9, 9, NULL, NULL);
    for (i = 0; i < 40; i++)
        if (ash_step(s) != ASH_OK) { ash_destroy(s); return 0; }
    h = ash_state_hash(s);
    ash_destroy(s);
    return h;
}

static void same_run_twice_is_bit_identical(void)
{
    int rule;
    for (rule = 0; rule < 2; rule++) {
        uint64_t a = run_reference((ash_rule)rule), b = run_reference((ash_rule)rule);
        test_note("%s rule: final state hash %016llx", rule ? "consistent" : "paper", (unsigned long long)a);
        ENSURE(a != 0 && a == b);
    }
}

TEST_SUITE(determinism)
{
    TEST_SLOW(same_run_twice_is_bit_identical);
}
