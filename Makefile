# fibershear: set-up, build, run and test on Debian 12 (run as root, or with sudo available).
#   make run       install missing packages, build the fibershear command, run the default case
#   make test      install missing packages, build everything, run the test suite (no
#                  validation-long)
#   make validate  the long validation tests
#   make bench     build and run the benchmarks
#   make debug     build with sanitizers and run the unit tests

PACKAGES := g++ cmake ninja-build pkg-config libfftw3-dev libtomlplusplus-dev libcli11-dev \
            libhdf5-dev nlohmann-json3-dev libgsl-dev libgtest-dev libgmock-dev \
            libbenchmark-dev gnuplot-nox clang-14 libclang-rt-14-dev clang-format-14 clang-tidy-14 \
            python3-vtk9 python3-h5py libopenmpi-dev openmpi-bin
JOBS ?= $(shell nproc)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
RUN_DIR ?= runs/default-$(shell date +%Y%m%d-%H%M%S)

.PHONY: deps configure build run test validate bench debug clean

deps:
	@missing=$$(for p in $(PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | \
	    grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	    echo "installing:" $$missing; \
	    $(SUDO) apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

configure: deps
	cmake --preset release

build: configure
	cmake --build --preset release -j $(JOBS)

# The command alone: the test suite is built by `make test`.
run: configure
	cmake --build --preset release -j $(JOBS) --target fibershear
	./build/release/fibershear run --out $(RUN_DIR)

test: build
	cd build/release && OMP_NUM_THREADS=1 ctest -LE validation-long --output-on-failure -j $(JOBS) --timeout 900

validate: build
	cd build/release && ctest -L validation-long --output-on-failure --timeout 3600

bench: deps
	cmake --preset bench
	cmake --build --preset bench -j $(JOBS)
	for b in build/bench/bench/bench_*; do $$b; done

debug: deps
	cmake --preset debug
	cmake --build --preset debug -j $(JOBS)
	cd build/debug && ctest -L unit --output-on-failure -j $(JOBS)

clean:
	rm -rf build
