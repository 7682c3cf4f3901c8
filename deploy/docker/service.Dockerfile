# handsync service images for machines that CAN pull images (on a machine without a registry,
# use deploy/build-images.sh, which packages binaries built on the host instead).
#
#   docker build -f deploy/docker/service.Dockerfile --build-arg SERVICE=sim -t handsync-sim:local .
#   (SERVICE: sim, tactile, grasp, controller, segmenter, monitor; context: the repository root)
#
# The builder installs MuJoCo and libtorch the way `make setup` does (PyPI wheels into .deps)
# and builds one binary; the runtime image holds the binary, the shared libraries it links
# (found with ldd) and the models.
ARG RUST_VERSION=1.95
FROM rust:${RUST_VERSION}-bookworm AS build
ARG SERVICE
RUN apt-get update && apt-get install -y --no-install-recommends python3 python3-pip python3-venv \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN case "${SERVICE}" in \
      sim) PYTHON=python3 PIP_BREAK_SYSTEM_PACKAGES=1 bash services/sim/scripts/install-mujoco.sh ;; \
      tactile) PYTHON=python3 PIP_BREAK_SYSTEM_PACKAGES=1 bash services/tactile/scripts/install-libtorch.sh ;; \
    esac
RUN cargo build --release -p handsync-${SERVICE} --bin handsync-${SERVICE} \
    && mkdir -p /out/bin /out/lib \
    && cp target/release/handsync-${SERVICE} /out/bin/ \
    && ldd /out/bin/handsync-${SERVICE} | awk '/=> \/src\//{print $3}' | xargs -r -I{} cp -L {} /out/lib/

FROM debian:bookworm-slim
ARG SERVICE
RUN useradd --system --uid 10001 --home-dir /var/lib/handsync --create-home handsync \
    && mkdir -p /var/lib/handsync/plans && chown -R handsync /var/lib/handsync
COPY --from=build /out/bin/ /opt/handsync/bin/
COPY --from=build /out/lib/ /opt/handsync/lib/
COPY models/ /opt/handsync/models/
ENV LD_LIBRARY_PATH=/opt/handsync/lib PATH=/opt/handsync/bin:$PATH \
    HANDSYNC_MODELS_DIR=/opt/handsync/models HANDSYNC_SERVICE=${SERVICE}
WORKDIR /opt/handsync
USER 10001:10001
# A shell form so that one Dockerfile serves every service; compose's `command` appends flags.
ENTRYPOINT ["/bin/sh", "-c", "case \"$HANDSYNC_SERVICE\" in tactile) set -- --model /opt/handsync/models/tactile/synthetic.json \"$@\" ;; segmenter) set -- --plans-dir /var/lib/handsync/plans \"$@\" ;; esac; exec /opt/handsync/bin/handsync-$HANDSYNC_SERVICE \"$@\"", "handsync"]
