# handsync on one machine: a zenoh router and every service in its own container, each a
# zenoh *client* of the router. Images come from deploy/build-images.sh (no registry needed)
# or from deploy/docker/*.Dockerfile (where images can be pulled). Start it with
# `make deploy-up` (README); the router's port is published on the host so that `handsync
# bus echo --mode client --connect tcp/127.0.0.1:7447 'handsync/**'` or a dashboard on the
# host (or another machine) can join.
#
# On several machines: run the router (or one per site, see zenoh/sites/) and give each
# service ONE thing: HANDSYNC_ZENOH_CONNECT=tcp/<its site's router>:7447.
version: "2.4"

x-service: &service
  restart: "no"
  depends_on: [router]
  environment: &bus
    HANDSYNC_HAND: ${HANDSYNC_HAND:-left}
    HANDSYNC_ZENOH_MODE: client
    HANDSYNC_ZENOH_CONNECT: ${HANDSYNC_ZENOH_CONNECT:-tcp/router:7447}
    RUST_LOG: ${RUST_LOG:-info}
  # The controller's loop runs better without being throttled; nothing here needs privileges.
  init: true
  stop_grace_period: 5s

services:
  router:
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-zenohd:${HANDSYNC_IMAGE_TAG:-local}
    command: ["--config", "/etc/handsync/zenoh/router.json5"]
    volumes:
      - ${HANDSYNC_ROUTER_CONFIG_DIR:-./zenoh}:/etc/handsync/zenoh:ro
    ports:
      - "${HANDSYNC_ROUTER_BIND:-127.0.0.1}:${HANDSYNC_ROUTER_PORT:-7447}:7447"
    init: true
    stop_grace_period: 5s

  sim:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-sim:${HANDSYNC_IMAGE_TAG:-local}
    # --hold-hand: the hand kept at its start configuration until the controller's first
    # ACTIVE command (as a hand's position servo holds it). The containers start side by side
    # and that command comes 0.004-3 s after the sim's start on a loaded machine (`handsync
    # demo`: 20-50 ms); without the hold the hand fell under gravity meanwhile, and from where
    # it had fallen the grasp got no force-closure plan and lost the cuboid in some runs
    # (docs/notes/2026-12-18-compose-hold.md).
    command: ["--scene", "${HANDSYNC_SCENE:-cuboid}", "--hold-hand"]

  tactile:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-tactile:${HANDSYNC_IMAGE_TAG:-local}

  grasp:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-grasp:${HANDSYNC_IMAGE_TAG:-local}
    # Plans from the tactile service's estimated contact frames (as in `handsync demo`);
    # `command: ["--ground-truth-contacts"]` plans from the sim's ground truth instead.

  controller:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-controller:${HANDSYNC_IMAGE_TAG:-local}
    # A container shares the CPU with the others: a joint state is "stale" after 100 periods
    # (100 ms at 1 kHz) rather than the bare-metal default of 5.
    command: ["--stale-periods", "${HANDSYNC_STALE_PERIODS:-100}", "--status-every", "5"]

  segmenter:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-segmenter:${HANDSYNC_IMAGE_TAG:-local}
    command: ["--plans-dir", "/var/lib/handsync/plans", "--threads", "1"]

  # The web dashboard (services/monitor): http://127.0.0.1:8080/ on the host. Read-only
  # unless HANDSYNC_MONITOR_TOKEN is set (operator commands: task goals, sim disturbances).
  monitor:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-monitor:${HANDSYNC_IMAGE_TAG:-local}
    command: ["--http", "0.0.0.0:8080"]
    ports:
      - "${HANDSYNC_MONITOR_BIND:-127.0.0.1}:${HANDSYNC_MONITOR_PORT:-8080}:8080"
