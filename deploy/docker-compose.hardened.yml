# The hardened bus, on top of docker-compose.yml: TLS links, user/password authentication and
# access control (zenoh/hardened/router.json5: only the controller may publish torque
# commands, the dashboard only reads). First generate test secrets:
#   zenoh/hardened/gen-secrets.sh
#   docker-compose -f docker-compose.yml -f docker-compose.hardened.yml up -d
# Each service reads its own client config (its user and password) from the secrets folder.
version: "2.4"

x-secrets: &secrets
  - ${HANDSYNC_SECRETS_DIR:-./zenoh/hardened/secrets}:/etc/handsync/secrets:ro

services:
  router:
    command: ["--config", "/etc/handsync/zenoh/hardened/router.json5"]
    volumes: *secrets
  sim:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/sim.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
  tactile:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/tactile.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
  grasp:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/grasp.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
  controller:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/controller.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
  segmenter:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/segmenter.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
  monitor:
    volumes: *secrets
    environment: { HANDSYNC_ZENOH_CONFIG: /etc/handsync/secrets/clients/monitor.json5, HANDSYNC_ZENOH_CONNECT: "tls/router:7447" }
