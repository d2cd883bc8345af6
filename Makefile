# glidelab: `make demo` runs the demo, `make test` runs the tests. Both install the system packages
# they need first (Debian: OpenCV with its headers, clang for the opencv and ffmpeg-next crates'
# bindings, FFmpeg's libraries for decoding video to grey, libnetcdf for the Seaglider files).

SHELL := /bin/bash
CARGO ?= cargo
SYSTEM_PACKAGES := libopencv-dev clang libclang-dev pkg-config libnetcdf-dev libavcodec-dev libavformat-dev \
  libavutil-dev libswscale-dev
RUN := $(CARGO) run --quiet --bin glidelab --

.PHONY: all deps build demo report-check test bench fuzz clean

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
	  echo "glidelab: synthesising the demo campaign into $(DEMO_DIR) (about 3 minutes on 2 cores)"; \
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

# The tests, and the checks that keep the code even: formatting (rustfmt.toml), clippy's lints
# as errors, and documentation that builds without a warning (every public item documented).
test: deps
	$(CARGO) fmt --check
	$(CARGO) test
	$(CARGO) clippy --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps

bench: deps
	$(CARGO) bench

# Coverage-guided fuzzing of every parser of user input (cargo-fuzz, nightly Rust): each target
# FUZZ_SECONDS (default 10 minutes) from its seed corpus (fuzz/seeds/); what it grows goes to
# fuzz/corpus/, what it finds to fuzz/artifacts/ (copy a fixed finding into fuzz/regressions/, which
# `make test` replays with the seeds). FUZZ_TARGETS picks targets.
FUZZ_SECONDS ?= 600
FUZZ_TARGETS ?= glider_toml campaign_toml synth_spec board_toml onboard_log camera_yaml track_table measurements units
fuzz: deps
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz
	cd fuzz && for t in $(FUZZ_TARGETS); do \
	  mkdir -p corpus/$$t && \
	  $(CARGO) +nightly fuzz run --dev $$t corpus/$$t seeds/$$t -- -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=4096 -timeout=10 || exit 1; \
	done

clean:
	$(CARGO) clean
