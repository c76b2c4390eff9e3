/* Determinism: the same scene run twice gives bit-identical state, and the final state of two
   reference scenes matches a stored hash per accumulation type. The hashes hold for gcc on
   x86-64 with the Makefile's flags (-O2 -ffp-contract=off, no -ffast-math): a fused
   multiply-add or a reordered sum changes the last bits. */
#include "adaptive_sheet.h"
#include "test.h"
#include <string.h>

static uint64_t run_reference(ash_rule rule)
{
    ash_desc d = ash_desc_default();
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

/* Stored hashes of run_reference, ASH_ACCUM = 0 (long double) build. Regenerate (the note
   above prints them) when a change to the physics is intended, and say so in the commit. */
static void final_state_matches_stored_hash(void)
{
#ifndef ASH_ACCUM /* the default build: long double accumulation */
    uint64_t hp = run_reference(ASH_RULE_PAPER), hc = run_reference(ASH_RULE_CONSISTENT);
    ENSURE_MSG(hp == 0x7c9fb15d55367935ull, "paper rule hash %016llx", (unsigned long long)hp);
    ENSURE_MSG(hc == 0x8094204a93c05eccull, "consistent rule hash %016llx", (unsigned long long)hc);
#else
    test_note("no stored hash for ASH_ACCUM = %d", ASH_ACCUM);
#endif
}

TEST_SUITE(determinism)
{
    TEST_SLOW(same_run_twice_is_bit_identical);
    TEST_SLOW(final_state_matches_stored_hash);
}
