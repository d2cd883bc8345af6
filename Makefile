# glidelab: `make demo` runs the demo, `make test` runs the tests. Both install the system packages
# they need first (Debian: OpenCV with its headers, clang for the opencv crate's bindings).

SHELL := /bin/bash
CARGO ?= cargo
SYSTEM_PACKAGES := libopencv-dev clang libclang-dev pkg-config
RUN := $(CARGO) run --quiet --bin glidelab --

.PHONY: all deps build demo report-check test bench clean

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

# The demo: the whole pipeline on the built-in demo campaign. The campaign (30 trials of both wing
# sets, videos, logs and calibration images, 1.8 GB) is synthesised into datasets/demo/ the first
# time; then `glidelab run` calibrates, tracks, segments, identifies and writes reports/demo/.
DEMO_DIR := datasets/demo
demo: build
	@if [ ! -f $(DEMO_DIR)/trials.csv ]; then \
	  echo "glidelab: synthesising the demo campaign into $(DEMO_DIR) (about 9 minutes on 2 cores)"; \
	  $(RUN) synth datasets/demo.toml -o $(DEMO_DIR) || exit 1; \
	fi
	$(RUN) run $(DEMO_DIR) -o reports/demo

# A screenshot of the demo report in headless Chromium (installed with apt-get when missing).
report-check:
	@command -v chromium >/dev/null || { sudo=""; [ "$$(id -u)" = 0 ] || sudo=sudo; \
	  $$sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq chromium >/dev/null; }
	chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1300,4000 \
	  --screenshot=reports/demo/screenshot.png file://$(CURDIR)/reports/demo/index.html
	@echo "screenshot: reports/demo/screenshot.png"

test: deps
	$(CARGO) test

bench: deps
	$(CARGO) bench

clean:
	$(CARGO) clean
