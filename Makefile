# adaptive_sheet: make test | make figures | make run SCENE=... | make bench | make install | make fuzz
CC      ?= cc
CXX     ?= c++
PREFIX  ?= /usr/local
DESTDIR ?=
BUILD   ?= build
# -ffp-contract=off: no fused multiply-adds, so results are bit-identical across builds
# (the determinism hashes in tests/ depend on it)
WARN    = -Wall -Wextra -Wpedantic -Werror
CFLAGS  ?= -O2 -g
CFLAGS  += -std=c99 $(WARN) -ffp-contract=off -I.
# The unit tests use libccd hulls and CHOLMOD (implicit Euler); run_implicit_cg below runs the
# implicit suite again without CHOLMOD, through the header's built-in conjugate gradient
# (quick: ASH_TEST_QUICK=1 in tests/run_all.sh).
TEST_DEFS = -DASH_USE_CCD -DASH_USE_CHOLMOD
TEST_LIBS = -lccd -lcholmod
CXXFLAGS ?= -O2 -g
CXXFLAGS += -std=c++11 $(WARN) -ffp-contract=off -I.
LDLIBS  = -lm

TEST_SRC = $(wildcard tests/test_*.c)
# the determinism programs, one per accumulation type (rules below; defined here because
# check-build's prerequisites are expanded when it is read)
DET_BINS = $(BUILD)/det_scenes_0 $(BUILD)/det_scenes_1 $(BUILD)/det_scenes_2 $(BUILD)/det_scenes_3
TEST_OBJ = $(patsubst tests/%.c,$(BUILD)/%.o,$(TEST_SRC))

.PHONY: all test deps check-build figures figures-run bench bench-implicit install uninstall clean fuzz

all: $(BUILD)/run_tests

deps:
	@bash tools/install-deps.sh

$(BUILD):
	@mkdir -p $(BUILD)

$(BUILD)/%.o: tests/%.c adaptive_sheet.h tests/test.h | $(BUILD)
	$(CC) $(CFLAGS) $(TEST_DEFS) -c $< -o $@

$(BUILD)/impl.o: tests/impl.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) $(TEST_DEFS) -c $< -o $@

$(BUILD)/runner.o: tests/runner.c tests/test.h | $(BUILD)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/run_tests: $(BUILD)/runner.o $(BUILD)/impl.o $(TEST_OBJ)
	$(CC) $(CFLAGS) $^ -o $@ $(TEST_LIBS) $(LDLIBS)

# The header as C++ and as C99 with every accumulation type (compile checks run by the tests).
$(BUILD)/cpp_check: tests/cpp_check.cpp adaptive_sheet.h | $(BUILD)
	$(CXX) $(CXXFLAGS) $< -o $@ $(LDLIBS)

# Implicit Euler: the header as C++ with CHOLMOD; the implicit suite without CHOLMOD.
$(BUILD)/cpp_implicit_check: tests/cpp_implicit_check.cpp adaptive_sheet.h | $(BUILD)
	$(CXX) $(CXXFLAGS) -DASH_USE_CHOLMOD $< -o $@ -lcholmod $(LDLIBS)
$(BUILD)/run_implicit_cg: tests/runner.c tests/test_implicit.c tests/test.h adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) "-DSUITES(X)=X(implicit)" tests/runner.c tests/test_implicit.c -o $@ $(LDLIBS)

# The measuring instruments (surface distance, crossing counts, heavy elastica) and their suite,
# alone: they use no part of the library. Their headers also rebuild run_tests' object.
MEASURE_HDR = tests/crossings.h tests/elastica.h tools/bench/surface_distance.h
$(BUILD)/test_measure.o: $(MEASURE_HDR)
$(BUILD)/run_measure: tests/runner.c tests/test_measure.c tests/test.h $(MEASURE_HDR) | $(BUILD)
	$(CC) $(CFLAGS) "-DSUITES(X)=X(measure)" tests/runner.c tests/test_measure.c -o $@ $(LDLIBS)

$(BUILD)/accum_%: tests/accum_check.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* $< -o $@ $(LDLIBS)

# The portable spring loop without the SSE2 kernel (both must give the same bits).
$(BUILD)/accum_nosimd: tests/accum_check.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_NO_SIMD -DASH_ACCUM=1 $< -o $@ $(LDLIBS)

$(BUILD)/embed_example: examples/embed.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) $< -o $@ $(LDLIBS)

# The C++ game loop: three sheets, a moving character, caller-owned buffers, budgets.
$(BUILD)/game_loop: examples/game_loop.cpp adaptive_sheet.h | $(BUILD)
	$(CXX) $(CXXFLAGS) $< -o $@ $(LDLIBS)

check-build: $(BUILD)/cpp_check $(BUILD)/cpp_implicit_check $(BUILD)/run_implicit_cg $(BUILD)/accum_0 $(BUILD)/accum_1 $(BUILD)/accum_2 $(BUILD)/accum_3 $(BUILD)/accum_nosimd $(BUILD)/embed_example $(BUILD)/game_loop $(BUILD)/render_test $(BUILD)/render_cpp_check $(BUILD)/run_tests_san $(BUILD)/fuzz_api_replay $(BUILD)/fuzz_scene_replay $(BUILD)/fuzz_obj_replay $(DET_BINS) $(BUILD)/bench $(BUILD)/real_float $(BUILD)/scene_test $(BUILD)/ash_run $(BUILD)/figures $(BUILD)/bench_coarsen $(BUILD)/bench_limits $(BUILD)/fold_levels

test: deps
	@$(MAKE) --no-print-directory -j$$(nproc 2>/dev/null || echo 2) check-build $(BUILD)/run_tests
	@bash tests/run_all.sh $(BUILD)

# make install [PREFIX=/usr/local] [DESTDIR=]: the two headers into $(PREFIX)/include and their
# pkg-config files, adaptive_sheet.pc and ash_render.pc (which requires osmesa and libpng), into
# $(PKGCONFIGDIR). The .pc files name $(PREFIX), never $(DESTDIR) (a staging root).
# tests/check_install.sh builds the examples against an installed copy through pkg-config only.
PKGCONFIGDIR ?= $(PREFIX)/lib/pkgconfig
INSTALL_HEADERS = adaptive_sheet.h render/ash_render.h
INSTALL_PC = adaptive_sheet.pc ash_render.pc
# versions from the headers' ASH_VERSION_* and ASHR_VERSION_* macros (one place for each)
header_version = $(shell sed -n 's/^\#define $(2)_VERSION_\(MAJOR\|MINOR\) \([0-9]*\)$$/\2/p' $(1) | paste -sd. -)
PC_SUBST = -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(call header_version,adaptive_sheet.h,ASH)|g' \
           -e 's|@ASHR_VERSION@|$(call header_version,render/ash_render.h,ASHR)|g'

install:
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PKGCONFIGDIR)
	install -m 644 $(INSTALL_HEADERS) $(DESTDIR)$(PREFIX)/include/
	for pc in $(INSTALL_PC); do \
	  sed $(PC_SUBST) tools/$$pc.in > $(DESTDIR)$(PKGCONFIGDIR)/$$pc && chmod 644 $(DESTDIR)$(PKGCONFIGDIR)/$$pc || exit 1; done

uninstall:
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/include/,$(notdir $(INSTALL_HEADERS))) \
	      $(addprefix $(DESTDIR)$(PKGCONFIGDIR)/,$(INSTALL_PC))

clean:
	rm -rf $(BUILD)

# The renderer (render/) and its tests: OSMesa + libpng.
-include render/render.mk

# The unit tests again under the address and undefined-behaviour sanitizers (slow scene tests
# skipped through ASH_TEST_QUICK=1).
SAN = -fsanitize=address,undefined -fno-sanitize-recover=all
$(BUILD)/run_tests_san: tests/runner.c tests/impl.c $(TEST_SRC) adaptive_sheet.h tests/test.h | $(BUILD)
	$(CC) -std=c99 -Wall -Wextra -Wpedantic -Werror -ffp-contract=off -I. -O1 -g $(SAN) $(TEST_DEFS) tests/runner.c tests/impl.c $(TEST_SRC) -o $@ $(TEST_LIBS) $(LDLIBS)

# Fuzzing: libFuzzer harnesses (clang-14) and a replay main under gcc's sanitizers, so the
# committed corpora and crash reproducers run even where clang is missing. Three harnesses:
# api (operations on a sheet), scene (scene files: parse, override, build, step) and obj (the
# OBJ reader of [obj] obstacles). make fuzz FUZZ_SECONDS=600 runs each for that long; new
# crashes land in tests/fuzz/reproducers_NAME/ (commit them with the fix).
FUZZ_SECONDS ?= 600
CLANG ?= clang-14
FUZZ_NAMES = api scene obj
FUZZ_CFLAGS_api = -DASH_USE_CCD
FUZZ_LIBS_api = -lccd $(LDLIBS)
FUZZ_CFLAGS_scene = -DASH_USE_CCD
FUZZ_LIBS_scene = -linih -lccd $(LDLIBS)
FUZZ_CFLAGS_obj = -DASH_USE_CCD
FUZZ_LIBS_obj = -linih -lccd $(LDLIBS)
FUZZ_DEPS = adaptive_sheet.h tools/ash_scene.h tests/fuzz/fuzz_main.h tests/fuzz/fuzz_check.h
# gcc's -fsanitize=undefined leaves out float-cast-overflow, which clang's includes: added, so
# that what libFuzzer found replays here too.
FUZZ_SAN = $(SAN) -fsanitize=float-cast-overflow
$(BUILD)/fuzz_%_replay: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) | $(BUILD)
	$(CC) -std=gnu99 -Wall -Wextra -Werror -ffp-contract=off -I. -O1 -g $(FUZZ_SAN) -DASH_FUZZ_MAIN $(FUZZ_CFLAGS_$*) $< -o $@ $(FUZZ_LIBS_$*)
$(BUILD)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) | $(BUILD)
	$(CLANG) -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -I. $(FUZZ_CFLAGS_$*) $< -o $@ $(FUZZ_LIBS_$*)

fuzz: $(foreach n,$(FUZZ_NAMES),$(BUILD)/fuzz_$(n))
	@for n in $(FUZZ_NAMES); do bash tests/fuzz/run_fuzz.sh $(BUILD) $$n $(FUZZ_SECONDS) tests/fuzz/reproducers_$$n/ || exit 1; done

# Scene files, the runner and the figure tool (tools/).
-include tools/tools.mk
-include tools/bench/peers.mk

# make run SCENE=FILE [ARGS="--set sheet.nx=20"]: one scene file rendered into out/NAME/ (the
# README's scene example).
SCENE ?= examples/quickstart.ini
.PHONY: run run-scene
run: deps
	@$(MAKE) --no-print-directory run-scene
run-scene: $(BUILD)/ash_run
	$(BUILD)/ash_run $(SCENE) $(ARGS)

# The README's main command: the paper's figures, and Figures 6-8 with the recommended cloth, into figures/.
figures: deps
	@$(MAKE) --no-print-directory figures-run

# make bench: speed against error (tools/bench/), results into bench-out/; a copy of one run's
# results is committed in tools/bench/results/. The scene runner (bench_sim.c) and the
# throughput kernels are compiled once per accumulation type (ASH_ACCUM=0..3, each its own
# static copy of the library). make bench BENCH_ARGS="--only sweep" runs one section;
# the implicit integrator's runs use CHOLMOD (BENCH_DEFS= BENCH_LIBS= for the built-in CG).
BENCH_DEFS ?= -DASH_USE_CHOLMOD
BENCH_LIBS ?= -lcholmod
BENCH_ARGS ?=
BENCH_INIH_CFLAGS := $(shell pkg-config --cflags inih 2>/dev/null)
BENCH_INIH_LIBS := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
BENCH_OBJ = $(BUILD)/bench_kernel_0.o $(BUILD)/bench_kernel_1.o $(BUILD)/bench_kernel_2.o $(BUILD)/bench_kernel_3.o \
            $(BUILD)/bench_sim_0.o $(BUILD)/bench_sim_1.o $(BUILD)/bench_sim_2.o $(BUILD)/bench_sim_3.o
BENCH_SRC = tools/bench/bench.c tools/bench/bench_common.c tools/bench/bench_scenes.c tools/bench/bench_sections.c \
            tools/bench/bench_equal.c
BENCH_HDR = tools/bench/bench.h tools/bench/bench_run.h tools/bench/surface_distance.h
$(BUILD)/bench_kernel_%.o: tools/bench/bench_kernel.c tools/bench/bench.h adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* -c $< -o $@
$(BUILD)/bench_sim_%.o: tools/bench/bench_sim.c tools/bench/bench.h adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* -DASH_USE_CCD $(BENCH_DEFS) $(BENCH_INIH_CFLAGS) -c $< -o $@
$(BUILD)/bench: $(BENCH_SRC) $(BENCH_HDR) $(BENCH_OBJ) | $(BUILD)
	$(CC) $(CFLAGS) $(BENCH_SRC) $(BENCH_OBJ) -o $@ $(BENCH_INIH_LIBS) -lccd $(BENCH_LIBS) $(LDLIBS)
bench: deps $(BUILD)/bench $(BUILD)/bench_coarsen $(BUILD)/bench_implicit $(BUILD)/bench_limits
	$(BUILD)/bench --out bench-out $(BENCH_ARGS)
	$(BUILD)/bench_coarsen --out bench-out
	$(BUILD)/bench_limits --out bench-out
	$(BUILD)/bench_implicit --seconds 0.25 --csv bench-out/implicit.csv > bench-out/implicit.txt
# Coarsening (issue 9): examples/crease_lift.ini with and without, against a uniform reference.
$(BUILD)/bench_coarsen: tools/bench/bench_coarsen.c adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(shell pkg-config --cflags inih) $< -o $@ $(shell pkg-config --libs inih) -lccd $(LDLIBS)

# Automatic sub-steps against the smallest stable count (bisection), and per-scene costs (ns per
# spring, collision ns per point-sub-step, bytes per active point): tools/bench/bench_limits.c,
# into bench-out/substeps.md and costs.md; one run's copies are in tools/bench/results/.
$(BUILD)/bench_limits: tools/bench/bench_limits.c tools/bench/bench.h adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(BENCH_INIH_CFLAGS) $< -o $@ $(BENCH_INIH_LIBS) -lccd $(LDLIBS)

# Where a scene refines, per level, against the points above their split angle at that time:
#     make build/fold_levels && build/fold_levels examples/cup_cloth.ini --set adaptivity.max_level=4
$(BUILD)/fold_levels: tools/bench/fold_levels.c adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(BENCH_INIH_CFLAGS) $< -o $@ $(BENCH_INIH_LIBS) -lccd $(LDLIBS)

# Determinism: the example scenes' final state hashes per accumulation type, against the table
# tests/determinism_hashes.txt. The hashes hold for this Makefile's flags (gcc, -O2,
# -ffp-contract=off, no -ffast-math) on x86-64. After an intended change of the physics:
#     make determinism-hashes
# rewrites the table (commit it and say why).
$(BUILD)/det_scenes_%: tests/determinism_scenes.c adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* -DASH_USE_CCD $< -o $@ -linih -lccd $(LDLIBS)
.PHONY: determinism-hashes
determinism-hashes: $(DET_BINS)
	@{ echo "# accum scene steps final-state-hash: written by make determinism-hashes (tests/determinism_scenes.c)"; \
	  echo "# gcc -O2 -ffp-contract=off on x86-64; regenerate after an intended change of the physics"; \
	  for a in 0 1 2 3; do $(BUILD)/det_scenes_$$a --print examples || exit 1; done; } > tests/determinism_hashes.txt.new
	@mv tests/determinism_hashes.txt.new tests/determinism_hashes.txt
	@echo "wrote tests/determinism_hashes.txt"; cat tests/determinism_hashes.txt

# make bench-implicit: implicit (CHOLMOD) against explicit Euler at equal error on hanging
# sheets (tools/bench/bench_implicit.c); one run's output is in tools/bench/results/implicit.txt.
$(BUILD)/bench_implicit: tools/bench/bench_implicit.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CHOLMOD $< -o $@ -lcholmod $(LDLIBS)
bench-implicit: deps $(BUILD)/bench_implicit
	@mkdir -p bench-out
	$(BUILD)/bench_implicit --seconds 0.25 --csv bench-out/implicit.csv | tee bench-out/implicit.txt

# Float storage (ASH_REAL) and the header under clang, when present.
$(BUILD)/real_float: tests/accum_check.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_REAL=float -DASH_ACCUM=1 $< -o $@ $(LDLIBS)

# make bench-contacts: self-crossings of the sheet, pole pierces and box-edge pierces, counted by
# tests/crossings.h on the mesh (tools/bench/bench_contacts.c; not part of make test). Writes
# bench-out/contacts.md; one full run is committed as tools/bench/results/contacts.md.
.PHONY: bench-contacts
$(BUILD)/bench_contacts: tools/bench/bench_contacts.c adaptive_sheet.h tools/ash_scene.h tests/crossings.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(BENCH_INIH_CFLAGS) $< -o $@ $(BENCH_INIH_LIBS) -lccd $(LDLIBS)
bench-contacts: deps $(BUILD)/bench_contacts
	$(BUILD)/bench_contacts --out bench-out $(BENCH_ARGS)
