# clathrate — the two entry points are `make figures` and `make test`.
CARGO  ?= cargo
SCALE  ?= full
THREADS ?= 2
BIN    := target/release/clathrate

.PHONY: all build test figures figures-smoke bench lint fmt clean-cache

all: build

build:
	$(CARGO) build --release --locked

# The test suite CI runs (smoke-scale pipelines, analytic checks, determinism).
test:
	$(CARGO) test --release --locked

# Runs every pipeline (cached in data/cache) and writes figures/ (PNG + SVG + CSV).
figures: build
	$(BIN) figures --scale $(SCALE) --threads $(THREADS) --out figures --cache data/cache

figures-smoke:
	$(MAKE) figures SCALE=smoke

# Particle-steps per second of the granular and Mie kernels, 1 and 2 threads,
# with the Mie cutoff and time-step error tables.
bench: build
	$(BIN) bench --sizes 10000,40000 --threads 1,2 --steps 200 --mie

lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --release --locked --all-targets -- -D warnings

fmt:
	$(CARGO) fmt

clean-cache:
	rm -rf data/cache
