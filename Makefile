# The README's two commands: `make demo` and `make test`. Both install what
# their target needs and is missing (scripts/install-deps.sh TARGET, apt-get;
# it says what), configure, build and run. `make` alone builds build/tetvr.
BUILD ?= build
JOBS ?= $(shell nproc)
export OMPI_ALLOW_RUN_AS_ROOT=1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

.PHONY: all deps configure build demo test test-long test-nompi test-asan test-tsan fuzz-smoke fuzz bench clean format

all: build

deps:
	@./scripts/install-deps.sh build

$(BUILD)/build.ninja:
	@./scripts/install-deps.sh build
	cmake --preset release

configure: $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The NASA Blunt Fin (share/data/bluntfin: its original PLOT3D files and
# their provenance) read directly as hexahedra, its bow shock in density
# with the legend, the fin and the plate drawn opaque inside the volume (the
# no-slip walls: Momentum 0); the Oxygen Post's post and floor the same way;
# and the synthetic wing with its wing, pylon and missile (the generator's
# `body` walls). docs/surfaces.md. Builds the CLI alone (make test builds
# the rest).
demo:
	@./scripts/install-deps.sh demo
	@$(MAKE) --no-print-directory configure
	cmake --build $(BUILD) -j $(JOBS) --target tetvr_cli
	$(BUILD)/tetvr render share/data/bluntfin/bluntfinxyz.bin --q share/data/bluntfin/bluntfinq.bin \
	  --field density --tf share/bluntfin_tf.json --surface boundary:Momentum=0 \
	  --camera share/bluntfin_camera.json --size 800x500 --legend --out demo.png --stats $(BUILD)/demo_stats.json
	$(BUILD)/tetvr render data/oxygen_post_tet/postxyz.bin --q data/oxygen_post_tet/postq.bin \
	  --field VelocityMagnitude --tf share/post_tf.json --surface boundary:Momentum=0 \
	  --camera share/post_camera.json --size 640x480 --legend --out demo_post.png --no-table
	$(BUILD)/tetvr generate wing --cells 200000 --out $(BUILD)/demo_wing.vtu
	$(BUILD)/tetvr render $(BUILD)/demo_wing.vtu --tf share/wing_tf.json --camera share/wing_camera.json \
	  --surface boundary:body=1:steel --size 800x600 --legend --out demo_wing.png --no-table
	@echo "wrote demo.png (Blunt Fin), demo_post.png (Oxygen Post) and demo_wing.png; explore it live: $(BUILD)/tetvr view share/data/bluntfin/bluntfinxyz.bin --q share/data/bluntfin/bluntfinq.bin"

test:
	@./scripts/install-deps.sh test
	@$(MAKE) --no-print-directory build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE long
	./scripts/check-python.sh

# The ctest cases labelled long (more MPI rank counts and stress runs, the
# ones the others cover on a small machine), run by CI after make test.
test-long: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L long

# Without MPI (-DTETVR_MPI=OFF, build-nompi): the library, the CLI (one
# process, threads) and their unit and regression tests, and the install.
test-nompi:
	@NOMPI=1 ./scripts/install-deps.sh build
	cmake --preset nompi
	cmake --build build-nompi -j $(JOBS) --target tetvr_cli tetvr_unit_tests tetvr_regression_tests tetvr_derived_data
	cd build-nompi && ctest --output-on-failure -j $(JOBS) -L "unit|regression|install"

test-asan:
	@./scripts/install-deps.sh build
	cmake --preset asan
	cmake --build build-asan -j $(JOBS) --target tetvr_unit_tests
	cd build-asan && LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp ctest --output-on-failure -j $(JOBS) -L unit

# The threaded and in-process-parallel unit tests under ThreadSanitizer.
test-tsan:
	@./scripts/install-deps.sh build
	cmake --preset tsan
	cmake --build build-tsan -j $(JOBS) --target tetvr_unit_tests
	cd build-tsan && TSAN_OPTIONS=halt_on_error=1 ./tests/tetvr_unit_tests \
	  --gtest_filter='*Threads*:*ThreadOptions*:*LocalTransport*:*SegmentExchange*:*Decomposition*:*OrderedMerge*'

# libFuzzer on every reader and parser (clang, ASan + UBSan): a short run of
# each (CI), or the long one (FUZZ_SECONDS per target).
fuzz-smoke: build
	SECONDS_PER_TARGET=10 ./scripts/fuzz.sh
FUZZ_SECONDS ?= 1800
fuzz: build
	CPU_SECONDS_PER_TARGET=$(FUZZ_SECONDS) ./scripts/fuzz.sh

bench:
	@./scripts/install-deps.sh bench
	@$(MAKE) --no-print-directory build
	./bench/run_bench.sh

clean:
	rm -rf $(BUILD) build-nompi build-asan build-tsan build-fuzz
