# The two set-up commands of the README. Each installs what it needs through
# deploy/install-deps.sh, so both work on a fresh Debian 12 machine as root.
BUILD ?= build
JOBS ?= 2
SHARED ?= $(abspath ../shared)
DEMO_OUT ?= demo_out

.PHONY: deps build demo test bench clean interop

deps:
	./deploy/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DARTICULA_SHARED_DIR=$(SHARED)
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	./$(BUILD)/clients/cli/articula demo --shared $(SHARED) -o $(DEMO_OUT)
	./$(BUILD)/clients/cli/articula align $(DEMO_OUT)/session.mcap -o $(DEMO_OUT)/alignment.TextGrid \
	    -o $(DEMO_OUT)/alignment.json -o $(DEMO_OUT)/frame_phones.tsv --picture $(DEMO_OUT)/alignment.png
	./deploy/demo-daemon.sh $(BUILD) $(DEMO_OUT) $(DEMO_OUT)/session.mcap

# The interop tests read our MCAP files with the official TypeScript reader
# and check our .glb files with the Khronos glTF Validator, test-side tools
# installed from npm (versions pinned by package-lock.json).
interop:
	npm ci --prefix tests/interop --no-audit --no-fund --loglevel=error

test: build interop
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	./$(BUILD)/bench/articula_bench_reconstruct --benchmark_min_time=1
	./$(BUILD)/bench/articula_bench_session --benchmark_min_time=2
	./$(BUILD)/bench/articula_bench_sim --benchmark_min_time=1
	./$(BUILD)/bench/articula_bench_daemon --seconds 60 --lossless-seconds 20
	taskset -c 0 ./$(BUILD)/bench/articula_bench_align --benchmark_min_time=3
	for s in 30 120 600; do taskset -c 0 ./$(BUILD)/bench/articula_bench_align --long $$s; done

clean:
	rm -rf $(BUILD) $(DEMO_OUT)
