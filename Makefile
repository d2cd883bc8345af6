# glidelab: `make demo` runs the demo, `make test` runs the tests. Both install the system packages
# they need first (Debian: OpenCV with its headers, clang for the opencv crate's bindings).

SHELL := /bin/bash
CARGO ?= cargo
SYSTEM_PACKAGES := libopencv-dev clang libclang-dev pkg-config
GLIDER := datasets/gliders/reference-miniature.toml
RUN := $(CARGO) run --quiet --bin glidelab --

.PHONY: all deps build demo test bench clean

all: build

# Installs the missing system packages with apt-get; silent when everything is there.
deps:
	@missing=""; \
	for p in $(SYSTEM_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "glidelab: installing system packages:$$missing"; \
	  sudo=""; [ "$$(id -u)" = 0 ] || sudo=sudo; \
	  $$sudo apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "glidelab: cargo (Rust) is needed: https://rustup.rs" >&2; exit 1; }

build: deps
	$(CARGO) build

# The demo: steady glides (Table I) and the scaling analysis (Table II) of the reference glider,
# both wing sets.
demo: build
	@for wing in large small; do \
	  echo; echo "== Steady glides, $$wing wings (the paper's Table I) =="; \
	  $(RUN) scan --glider $(GLIDER) --wing $$wing --m0 10g:30g:3 --rp1 2mm:8mm:4 || exit 1; \
	  echo; echo "== Scaling, $$wing wings (the paper's Table II) =="; \
	  $(RUN) scale --glider $(GLIDER) --wing $$wing --m0 20g --rp1 6mm --scales 0.5,1,2,4 || exit 1; \
	done

test: deps
	$(CARGO) test

bench: deps
	$(CARGO) bench

clean:
	$(CARGO) clean
