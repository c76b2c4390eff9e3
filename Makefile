# adaptive_sheet: make test | make figures | make bench | make install | make fuzz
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
TEST_DEFS = -DASH_USE_CCD
TEST_LIBS = -lccd
CXXFLAGS ?= -O2 -g
CXXFLAGS += -std=c++11 $(WARN) -ffp-contract=off -I.
LDLIBS  = -lm

TEST_SRC = $(wildcard tests/test_*.c)
TEST_OBJ = $(patsubst tests/%.c,$(BUILD)/%.o,$(TEST_SRC))

.PHONY: all test deps check-build figures figures-run bench install uninstall clean fuzz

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

$(BUILD)/accum_%: tests/accum_check.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* $< -o $@ $(LDLIBS)

$(BUILD)/embed_example: examples/embed.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) $< -o $@ $(LDLIBS)

check-build: $(BUILD)/cpp_check $(BUILD)/accum_0 $(BUILD)/accum_1 $(BUILD)/accum_2 $(BUILD)/accum_3 $(BUILD)/embed_example $(BUILD)/render_test $(BUILD)/render_cpp_check $(BUILD)/run_tests_san $(BUILD)/fuzz_api_replay $(BUILD)/bench $(BUILD)/real_float $(BUILD)/scene_test $(BUILD)/ash_run $(BUILD)/figures

test: deps
	@$(MAKE) --no-print-directory check-build $(BUILD)/run_tests
	@bash tests/run_all.sh $(BUILD)

install:
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig
	install -m 644 adaptive_sheet.h $(DESTDIR)$(PREFIX)/include/
	@if [ -f render/ash_render.h ]; then install -m 644 render/ash_render.h $(DESTDIR)$(PREFIX)/include/; fi
	sed -e 's|@PREFIX@|$(PREFIX)|g' tools/adaptive_sheet.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/adaptive_sheet.pc

uninstall:
	rm -f $(DESTDIR)$(PREFIX)/include/adaptive_sheet.h $(DESTDIR)$(PREFIX)/include/ash_render.h \
	      $(DESTDIR)$(PREFIX)/lib/pkgconfig/adaptive_sheet.pc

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
# committed corpus and crash reproducers run even where clang is missing.
# make fuzz FUZZ_SECONDS=600 runs each harness longer.
FUZZ_SECONDS ?= 600
CLANG ?= clang-14
$(BUILD)/fuzz_api_replay: tests/fuzz/fuzz_api.c adaptive_sheet.h | $(BUILD)
	$(CC) -std=gnu99 -Wall -Wextra -Werror -ffp-contract=off -I. -O1 -g $(SAN) -DASH_FUZZ_MAIN $< -o $@ $(LDLIBS)
$(BUILD)/fuzz_api: tests/fuzz/fuzz_api.c adaptive_sheet.h | $(BUILD)
	$(CLANG) -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -I. $< -o $@ $(LDLIBS)

fuzz: $(BUILD)/fuzz_api
	@mkdir -p $(BUILD)/corpus_api && cp tests/fuzz/corpus_api/* $(BUILD)/corpus_api/
	$(BUILD)/fuzz_api -max_total_time=$(FUZZ_SECONDS) -max_len=256 -timeout=10 \
	  -artifact_prefix=tests/fuzz/reproducers_api/ $(BUILD)/corpus_api

# Scene files, the runner and the figure tool (tools/).
-include tools/tools.mk

# The README's main command: the paper's figures into figures/.
figures: deps
	@$(MAKE) --no-print-directory figures-run

# make bench: speed against error (tools/bench/), results into bench-out/; a copy of one run's
# results is committed in tools/bench/results/. The scene runner (bench_sim.c) and the
# throughput kernels are compiled once per accumulation type (ASH_ACCUM=0..3, each its own
# static copy of the library). make bench BENCH_ARGS="--only sweep" runs one section;
# BENCH_DEFS=-DASH_USE_CHOLMOD BENCH_LIBS=-lcholmod adds the implicit integrator's runs.
BENCH_DEFS ?=
BENCH_LIBS ?=
BENCH_ARGS ?=
BENCH_INIH_CFLAGS := $(shell pkg-config --cflags inih 2>/dev/null)
BENCH_INIH_LIBS := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
BENCH_OBJ = $(BUILD)/bench_kernel_0.o $(BUILD)/bench_kernel_1.o $(BUILD)/bench_kernel_2.o $(BUILD)/bench_kernel_3.o \
            $(BUILD)/bench_sim_0.o $(BUILD)/bench_sim_1.o $(BUILD)/bench_sim_2.o $(BUILD)/bench_sim_3.o
BENCH_SRC = tools/bench/bench.c tools/bench/bench_common.c tools/bench/bench_scenes.c tools/bench/bench_sections.c
BENCH_HDR = tools/bench/bench.h tools/bench/bench_run.h
$(BUILD)/bench_kernel_%.o: tools/bench/bench_kernel.c tools/bench/bench.h adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* -c $< -o $@
$(BUILD)/bench_sim_%.o: tools/bench/bench_sim.c tools/bench/bench.h adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_ACCUM=$* -DASH_USE_CCD $(BENCH_DEFS) $(BENCH_INIH_CFLAGS) -c $< -o $@
$(BUILD)/bench: $(BENCH_SRC) $(BENCH_HDR) $(BENCH_OBJ) | $(BUILD)
	$(CC) $(CFLAGS) $(BENCH_SRC) $(BENCH_OBJ) -o $@ $(BENCH_INIH_LIBS) -lccd $(BENCH_LIBS) $(LDLIBS)
bench: deps $(BUILD)/bench
	$(BUILD)/bench --out bench-out $(BENCH_ARGS)

# Float storage (ASH_REAL) and the header under clang, when present.
$(BUILD)/real_float: tests/accum_check.c adaptive_sheet.h | $(BUILD)
	$(CC) $(CFLAGS) -DASH_REAL=float -DASH_ACCUM=1 $< -o $@ $(LDLIBS)
