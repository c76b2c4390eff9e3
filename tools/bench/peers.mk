# tools/bench/peers.mk - make bench-peers: the PEER_SCENES.md scenes run by Taichi 1.7.4 and
# MuJoCo 4.0.0 (pip, into build/peers-venv) and by the library, one table of ratios in
# bench-out/peers.md and peers.csv (tools/bench/peers/README.md). Included by the top Makefile,
# which defines CC, CFLAGS (with -I.), LDLIBS, BUILD and the $(BUILD) directory rule.
# Not part of make test: it needs the network for pip, and minutes. build/bench_peers itself
# builds with the project's flags (warning-free, C99), so a build check may include it.
# bench_peers.c is compiled three times: with BENCH_PEERS_SIM once per accumulation type
# (ASH_ACCUM = 0 long double, 1 double; each a static copy of the library and the scene
# reader) and once as the main program that picks one of them with --accum.
PEERS_INIH_CFLAGS := $(shell pkg-config --cflags inih 2>/dev/null)
PEERS_INIH_LIBS   := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
PEERS_SIM_OBJ     = $(BUILD)/bench_peers_sim_0.o $(BUILD)/bench_peers_sim_1.o
# PEERS_ARGS="--repeats 1 --only hang --n 10,19" runs less (tools/bench/peers/run.sh --help).
PEERS_ARGS ?=

$(BUILD)/bench_peers_sim_%.o: tools/bench/bench_peers.c tools/bench/bench.h adaptive_sheet.h tools/ash_scene.h | $(BUILD)
	$(CC) $(CFLAGS) -DBENCH_PEERS_SIM -DASH_ACCUM=$* $(PEERS_INIH_CFLAGS) -c $< -o $@

$(BUILD)/bench_peers: tools/bench/bench_peers.c tools/bench/bench.h $(PEERS_SIM_OBJ) | $(BUILD)
	$(CC) $(CFLAGS) $< $(PEERS_SIM_OBJ) -o $@ $(PEERS_INIH_LIBS) $(LDLIBS)

.PHONY: bench-peers
bench-peers: deps $(BUILD)/bench_peers
	bash tools/bench/peers/run.sh --build $(BUILD) --out bench-out $(PEERS_ARGS)
