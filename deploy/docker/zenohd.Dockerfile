# The zenoh router for machines that CAN pull images (without a registry: deploy/build-images.sh).
#   docker build -f deploy/docker/zenohd.Dockerfile -t handsync-zenohd:local deploy/docker
# zenohd 1.10.2 matches the workspace's zenoh 1.10; only the transports handsync uses (quic: the
# hardened bus).
ARG RUST_VERSION=1.95
FROM rust:${RUST_VERSION}-bookworm AS build
RUN cargo install zenohd --version =1.10.2 --locked --no-default-features \
    --features zenoh/transport_tcp,zenoh/transport_tls,zenoh/transport_quic,zenoh/auth_usrpwd --root /out

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 handsync
COPY --from=build /out/bin/zenohd /opt/handsync/bin/zenohd
USER 10001:10001
EXPOSE 7447
ENTRYPOINT ["/opt/handsync/bin/zenohd"]
CMD ["--config", "/etc/handsync/zenoh/router.json5"]
