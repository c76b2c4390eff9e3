# tools/tools.mk - the scene runner, the figure tool and the scene tests; included by the top
# Makefile, which defines CC, CFLAGS (with -I.), BUILD and the $(BUILD) directory rule.
# Every program is one translation unit holding the implementations of adaptive_sheet.h (with
# libccd hulls), render/ash_render.h, tools/ash_scene.h and tools/ash_scene_run.h.
# Link OSMesa, libpng and inih, never -lGL (see render/ash_render.h), and CHOLMOD, so that a
# scene's `[solver] integrator = implicit` solves through it (without ASH_USE_CHOLMOD the
# library would fall back to its built-in conjugate gradient).
TOOLS_PKG_CFLAGS := $(shell pkg-config --cflags osmesa libpng inih) -DASH_USE_CHOLMOD
TOOLS_PKG_LIBS   := $(shell pkg-config --libs osmesa libpng inih) -lccd -lcholmod -lm
TOOLS_HEADERS    := adaptive_sheet.h render/ash_render.h tools/ash_scene.h tools/ash_scene_run.h

$(BUILD)/ash_run: tools/ash_run.c $(TOOLS_HEADERS) | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(TOOLS_PKG_CFLAGS) $< -o $@ $(TOOLS_PKG_LIBS)

$(BUILD)/figures: tools/figures.c $(TOOLS_HEADERS) | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(TOOLS_PKG_CFLAGS) $< -o $@ $(TOOLS_PKG_LIBS)

# The scene tests, run by the common test runner (tests/runner.c) with the one suite.
$(BUILD)/scene_test: tests/scene_test.c tests/runner.c tests/test.h $(TOOLS_HEADERS) | $(BUILD)
	$(CC) $(CFLAGS) -DASH_USE_CCD $(TOOLS_PKG_CFLAGS) "-DSUITES(X)=X(scene)" tests/scene_test.c tests/runner.c -o $@ $(TOOLS_PKG_LIBS)

# `make figures` runs this: the paper's Figures 5-8 and the two animations, and Figures 6-8 with the recommended cloth, into figures/.
.PHONY: figures-run tools
figures-run: $(BUILD)/figures
	$(BUILD)/figures --out figures

tools: $(BUILD)/ash_run $(BUILD)/figures $(BUILD)/scene_test
