# handsync against a real Allegro hand on ROS 2: no simulator, the hand is the plant. The ROS 2
# side is yours (allegro_hand_ros2 with joint_state_broadcaster and an
# effort_controllers/JointGroupEffortController; README "Drive a real Allegro hand through
# ROS 2"); this file runs handsync's side on a machine on the ROS 2 machine's DDS network:
#
#   bridge      zenoh-bridge-ros2dds 1.10.2 (deploy/ros2/build-bridge.sh), DDS domain 0 ↔ zenoh;
#               it is the zenoh router, on 127.0.0.1:7447 (deploy/ros2/bridge.json5)
#   ros2        handsync-ros2: /joint_states → handsync joint states; handsync torque commands →
#               /<controller>/commands, clamped to the hand model's motor limits (±0.7 N·m,
#               tightened by HANDSYNC_ROS2_MAX_TORQUE) and zero torque after 100 ms without a
#               command (an effort controller otherwise holds its last command)
#   controller  the adaptive controller; zero torque (IDLE) until a plan or the object's
#               position arrives, SAFE_STOP (zero torque) when the hand's joint state is stale
#   grasp       plans from the tactile service's contact estimates
#   tactile     contact estimates from tactile/<finger>/raw (idle until something publishes them:
#               on this path nothing does unless you bridge your hand's tactile sensors)
#   monitor     the dashboard, http://127.0.0.1:8080/ (task goals with HANDSYNC_MONITOR_TOKEN)
#
# Every service has the profile `ros2`: nothing starts without it (this file drives a hand).
#   deploy/build-images.sh --profile release        # with .deps/ros2-bridge built: make ros2-bridge
#   ROS_DISTRO=humble docker-compose -p handsync-ros2 -f deploy/docker-compose.ros2.yml --profile ros2 up -d
# ROS_DISTRO is required: the bridge reads ros_discovery_info in that distribution's layout.
#
# Host networking, for every container: DDS discovers peers by multicast (SPDP, 239.255.0.1)
# and then talks unicast UDP to the addresses each participant announces. In a container on
# Docker's bridge network the bridge's DDS participant would announce a container address the
# ROS 2 machine cannot reach, and multicast does not cross Docker's NAT, so the bridge runs on
# the host's network; the handsync services, zenoh clients of the bridge's router, reach it on
# the host's 127.0.0.1:7447 and so share that network too. Do not run this beside
# docker-compose.yml's stack on the same host: both routers want port 7447.
version: "2.4"

x-service: &service
  restart: "no"
  profiles: ["ros2"]
  network_mode: host
  depends_on: [bridge]
  environment: &bus
    HANDSYNC_HAND: ${HANDSYNC_HAND:-left}
    HANDSYNC_ZENOH_MODE: client
    # The bridge's router: what its bridge.json5 listens on.
    HANDSYNC_ZENOH_CONNECT: ${HANDSYNC_ROS2_ROUTER:-tcp/127.0.0.1:7447}
    RUST_LOG: ${RUST_LOG:-info}
  init: true
  stop_grace_period: 5s

services:
  bridge:
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-ros2-bridge:${HANDSYNC_IMAGE_TAG:-local}
    profiles: ["ros2"]
    network_mode: host
    command: ["-c", "/etc/handsync/ros2/bridge.json5"]
    environment:
      ROS_DISTRO: ${ROS_DISTRO:?set ROS_DISTRO to the ROS 2 distribution of the hand (humble, jazzy, ...)}
      # CycloneDDS's own configuration (e.g. the network interface to use), when needed.
      CYCLONEDDS_URI: ${CYCLONEDDS_URI:-}
      RUST_LOG: ${RUST_LOG:-info}
    volumes:
      - ${HANDSYNC_ROS2_CONFIG_DIR:-./ros2}:/etc/handsync/ros2:ro
    init: true
    stop_grace_period: 5s

  ros2:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-ros2:${HANDSYNC_IMAGE_TAG:-local}
    # The command timeout is fixed here: on a real hand it is the plant-side fail-safe.
    command:
      - --joint-prefix
      - ${HANDSYNC_ROS2_JOINT_PREFIX:-}
      - --controller-name
      - ${HANDSYNC_ROS2_CONTROLLER:-allegro_hand_effort_controller}
      - --finger-order
      - ${HANDSYNC_ROS2_FINGER_ORDER:-thumb-first}
      - --command-timeout-ms
      - "100"
      - --max-torque
      - ${HANDSYNC_ROS2_MAX_TORQUE:-0.7}

  controller:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-controller:${HANDSYNC_IMAGE_TAG:-local}
    # A joint state is stale after 100 periods (100 ms at 1 kHz): the hand's joint_state_broadcaster
    # publishes far slower than 1 kHz.
    command: ["--stale-periods", "${HANDSYNC_STALE_PERIODS:-100}", "--status-every", "5"]

  grasp:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-grasp:${HANDSYNC_IMAGE_TAG:-local}

  tactile:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-tactile:${HANDSYNC_IMAGE_TAG:-local}

  monitor:
    <<: *service
    image: ${HANDSYNC_IMAGE_PREFIX:-handsync}-monitor:${HANDSYNC_IMAGE_TAG:-local}
    command: ["--http", "${HANDSYNC_MONITOR_BIND:-127.0.0.1}:${HANDSYNC_MONITOR_PORT:-8080}"]
    environment:
      <<: *bus
      # Unset or empty: a read-only dashboard.
      HANDSYNC_MONITOR_TOKEN: ${HANDSYNC_MONITOR_TOKEN:-}
