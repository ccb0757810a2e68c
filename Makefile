# Entry points. Every target first installs missing system packages from
# Debian's archive (scripts/install-deps.sh is idempotent and quick when all
# is present), so a fresh machine needs nothing by hand.
#   make demo    build, then run the FMPC vs LTV MPC comparison on the paper scenario
#   make test    build, then run every test (Release)
#   make asan    build and test under AddressSanitizer + UBSan
#   make bench   build and run the benchmarks
#   make format  apply clang-format;  make format-check  fail on differences
#   make install PREFIX=/usr/local
.PHONY: deps build test demo asan bench format format-check tidy install clean

PREFIX ?= /usr/local
JOBS ?= $(shell nproc)
SOURCES = $(shell git ls-files '*.cpp' '*.hpp' 2>/dev/null)

deps:
	@scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

test: build
	@ctest --preset release

demo: build
	@build/bin/fmpc compare paper --out out/paper

asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	@ctest --preset asan

bench: build
	@build/bin/fmpc_bench

format:
	@clang-format -i $(SOURCES)

format-check:
	@clang-format --dry-run --Werror $(SOURCES)

tidy: build
	@scripts/tidy.sh build

install: build
	@cmake --install build --prefix $(PREFIX)

clean:
	@rm -rf build build-debug build-asan
