# handsync: the two commands a newcomer needs (both do all set-up themselves).
#   make demo   every service in peer mode on loopback with the simulated hand
#   make test   the whole test suite
# Set-up installs, inside the repository only: MuJoCo 3.17.0 (PyPI wheel) in .deps/mujoco,
# libtorch 2.13.0 (PyPI torch wheel, CPU use, ~540 MB) in .deps/torch,
# and a Python venv in .venv for the Python interop example and test.
# Deployment (deploy/): zenohd 1.10.2 (tcp, tls and quic) built once into .deps/zenohd (quick
# dev build, for the tests; ZENOHD_DIR moves it) and, for `make images`/`deploy-up`, optimised
# into .deps/zenohd-release.
# ROS 2: zenoh-bridge-ros2dds 1.10.2 built once into .deps/ros2-bridge (dev build) and
# CycloneDDS's Python binding in .deps/cyclonedds, for handsync-ros2's end-to-end test.
#   make deploy-up / deploy-down   the compose stack (release binaries) on this machine
#   make compose-test              the compose test (debug binaries of `cargo test`)
#   make compose-test-hardened     the hardened stack (QUIC, mutual TLS, ACL) under load, 90 s

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
DEMO_SECONDS ?= 30
export HANDSYNC_PYTHON := $(abspath $(PY))
ZENOHD_DIR ?= .deps/zenohd
ZENOHD_RELEASE_DIR ?= .deps/zenohd-release
export ZENOHD := $(abspath $(ZENOHD_DIR))/bin/zenohd
CYCLONEDDS_VENV ?= .deps/cyclonedds
CYCLONEDDS_PY := $(CYCLONEDDS_VENV)/bin/python
export HANDSYNC_CYCLONEDDS_PYTHON := $(abspath $(CYCLONEDDS_PY))
COMPOSE := docker-compose -p handsync -f deploy/docker-compose.yml
# The tag of the compose tests' images (never `local`, the deployed ones).
TEST_IMAGE_TAG ?= test

.PHONY: demo test lint compose-test compose-test-hardened deploy-up deploy-down zenohd zenohd-release ros2-bridge images setup setup-mujoco setup-libtorch setup-python setup-chromium setup-cyclonedds build-release bench clean-deps

setup: setup-mujoco setup-libtorch setup-python setup-chromium

setup-mujoco:
	@bash services/sim/scripts/install-mujoco.sh >/dev/null

setup-libtorch:
	@bash services/tactile/scripts/install-libtorch.sh >/dev/null

$(PY): examples/python/requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r examples/python/requirements.txt
	@touch $(PY)

setup-python: $(PY)

# CycloneDDS's Python binding (pinned; its wheel carries libddsc) for the ROS 2 end-to-end test.
$(CYCLONEDDS_PY): services/ros2/tests/fixtures/requirements.txt
	$(PYTHON) -m venv $(CYCLONEDDS_VENV)
	$(CYCLONEDDS_PY) -m pip install --quiet --disable-pip-version-check -r services/ros2/tests/fixtures/requirements.txt
	@touch $(CYCLONEDDS_PY)

setup-cyclonedds: $(CYCLONEDDS_PY)

# Headless Chromium for the monitor's browser test (Debian's package; the test skips without it).
setup-chromium:
	@bash services/monitor/scripts/install-chromium.sh

build-release: setup-mujoco setup-libtorch
	cargo build --release --workspace --bins

demo: build-release
	./target/release/handsync demo --duration $(DEMO_SECONDS)

zenohd:
	@bash deploy/install-zenohd.sh $(ZENOHD_DIR)

# zenoh's ROS 2 bridge (deploy/ros2/build-bridge.sh): built once, rebuilt when
# deploy/ros2/bridge changes.
ros2-bridge:
	@bash deploy/ros2/build-bridge.sh

# The deployed stack's router, optimised (≈ 10 min of CPU once): with the quick dev build the
# router alone kept the 2-core test machine's CPUs saturated and the controller missed
# hundreds of deadlines a second (deploy/README.md). The compose test keeps the dev build.
zenohd-release:
	@ZENOHD_RELEASE=1 bash deploy/install-zenohd.sh $(ZENOHD_RELEASE_DIR)

# The compose test reuses the debug binaries `cargo test` built (a plain `cargo build` would
# rebuild much of the tree: without dev-dependencies the features differ); it skips without
# Docker.
test: setup zenohd ros2-bridge setup-cyclonedds
	cargo test --workspace --no-fail-fast
	$(MAKE) --no-print-directory compose-test COMPOSE_REUSE_BINS=1

# The lint gate CI runs before the tests (.ci/run).
lint: setup-mujoco setup-libtorch
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings

compose-test: setup zenohd
	@if docker info >/dev/null 2>&1; then \
	  if [ -z "$(COMPOSE_REUSE_BINS)" ]; then cargo build --workspace --bins; fi && \
	  bash deploy/build-images.sh --profile debug --tag $(TEST_IMAGE_TAG); \
	else echo "compose-test: no Docker engine: the test will say SKIPPED"; fi
	HANDSYNC_IMAGE_TAG=$(TEST_IMAGE_TAG) cargo test --workspace --test compose compose_stack -- --ignored --nocapture

# The hardened stack (docker-compose.hardened.yml: QUIC links with mutual TLS, the ACL) with
# the same debug images for 90 s (HANDSYNC_HARDENED_SECS): no service exits, no undecodable
# payload, joint states and ACTIVE commands throughout. Not part of `make test`.
compose-test-hardened: setup zenohd
	@if docker info >/dev/null 2>&1; then \
	  if [ -z "$(COMPOSE_REUSE_BINS)" ]; then cargo build --workspace --bins; fi && \
	  bash deploy/build-images.sh --profile debug --tag $(TEST_IMAGE_TAG); \
	else echo "compose-test-hardened: no Docker engine: the test will say SKIPPED"; fi
	HANDSYNC_IMAGE_TAG=$(TEST_IMAGE_TAG) cargo test --workspace --test compose hardened_stack -- --ignored --nocapture

images: build-release zenohd-release
	ZENOHD=$(abspath $(ZENOHD_RELEASE_DIR))/bin/zenohd bash deploy/build-images.sh --profile release

deploy-up: images
	$(COMPOSE) up -d
	@echo "stack up: handsync bus echo --mode client --connect tcp/127.0.0.1:7447 'handsync/left/**'"

deploy-down:
	$(COMPOSE) down -v

bench: setup-mujoco setup-libtorch
	cargo bench --workspace

clean-deps:
	rm -rf .deps $(VENV) examples/python/.gen
