# Several sites on the hardened bus, on top of docker-compose.yml and docker-compose.hardened.yml:
# on every machine, the router of its site and the services that run there, each mounting only
# its own folder of the secrets (deploy/README.md, "Hardened, several sites"), e.g.
#   site A:  docker-compose -f docker-compose.yml -f docker-compose.hardened.yml \
#              -f zenoh/sites/docker-compose.site-hardened.yml up -d router sim controller
#   site B:  HANDSYNC_SITE=b HANDSYNC_ROUTER_BIND=0.0.0.0 docker-compose -f docker-compose.yml \
#              -f docker-compose.hardened.yml -f zenoh/sites/docker-compose.site-hardened.yml \
#              up -d router grasp tactile segmenter monitor
# Site A's router connects to site B's (QUIC, UDP 7447: site B must be reachable there from
# site A, hence HANDSYNC_ROUTER_BIND=0.0.0.0 at B); site A's need not be reachable from B.
version: "2.4"
services:
  router:
    # gen-secrets.sh's router-<site>/router.json5: zenoh/hardened/router-site-<site>.json5
    # filled in with this folder, site B's address and (site A) router-a's password.
    command: ["--config", "/etc/handsync/secrets/router.json5"]
    volumes:
      - ${HANDSYNC_SECRETS_DIR:-./secrets}/router-${HANDSYNC_SITE:-a}:/etc/handsync/secrets:ro
    environment:
      # zenohd logs its whole configuration at info level on start ("Initial conf"), site A's
      # password included; its own messages at warn keep it out of the container's log.
      RUST_LOG: "zenoh=info,zenohd=warn"
