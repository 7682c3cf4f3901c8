# The hardened bus, on top of docker-compose.yml: mutual TLS links (QUIC), user/password
# authentication and access control (zenoh/hardened/router.json5: default deny, a publisher
# allow-list per key family, each queryable served only by its owner). First generate test
# secrets:
#   zenoh/hardened/gen-secrets.sh
#   docker-compose -f docker-compose.yml -f docker-compose.hardened.yml up -d
# Each container mounts ONLY its own folder of the secrets (the router: router/; a service:
# <service>/ with its client certificate, key, password and client config) at
# /etc/handsync/secrets; the CA key (secrets/ca-key.pem) is mounted nowhere. The secrets live
# in deploy/secrets (HANDSYNC_SECRETS_DIR), outside ./zenoh, which the router mounts whole.
version: "2.4"

services:
  router:
    command: ["--config", "/etc/handsync/zenoh/hardened/router.json5"]
    # QUIC is UDP: the host's clients (lab, observer) reach the router at this port over UDP
    # (the base file's TCP port then has no listener behind it).
    ports:
      - "${HANDSYNC_ROUTER_BIND:-127.0.0.1}:${HANDSYNC_ROUTER_PORT:-7447}:7447/udp"
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/router:/etc/handsync/secrets:ro
  sim:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/sim:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
  tactile:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/tactile:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
  grasp:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/grasp:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
  controller:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/controller:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
  segmenter:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/segmenter:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
  # The dashboard's identity may publish only its two operator commands (task goals, sim
  # disturbances), which it sends only with an operator token (HANDSYNC_MONITOR_TOKEN).
  monitor:
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/monitor:/etc/handsync/secrets:ro
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/client.json5, HANDSYNC_ZENOH_CONNECT: "quic/router:7447" }
