# handsync: the two commands a newcomer needs (both do all set-up themselves).
#   make demo   every service in peer mode on loopback with the simulated hand
#   make test   the whole test suite
# Set-up installs, inside the repository only: MuJoCo 3.17.0 (PyPI wheel) in .deps/mujoco,
# libtorch 2.13.0 (PyPI torch wheel, CPU use, ~540 MB) in .deps/torch,
# and a Python venv in .venv for the Python interop example and test.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
DEMO_SECONDS ?= 30
export HANDSYNC_PYTHON := $(abspath $(PY))

.PHONY: demo test setup setup-mujoco setup-libtorch setup-python setup-chromium build-release bench clean-deps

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

# Headless Chromium for the monitor's browser test (Debian's package; the test skips without it).
setup-chromium:
	@bash services/monitor/scripts/install-chromium.sh

build-release: setup-mujoco setup-libtorch
	cargo build --release --workspace --bins

demo: build-release
	./target/release/handsync demo --duration $(DEMO_SECONDS)

test: setup
	cargo test --workspace --no-fail-fast

bench: setup-mujoco setup-libtorch
	cargo bench --workspace

clean-deps:
	rm -rf .deps $(VENV) examples/python/.gen
