# Several machines with compose: on every machine, start the router of its site and the
# services that run there, e.g.
#   site A:  docker-compose -f docker-compose.yml -f zenoh/sites/docker-compose.site.yml \
#              up -d router sim controller
#   site B:  HANDSYNC_SITE=b docker-compose -f docker-compose.yml -f zenoh/sites/docker-compose.site.yml \
#              up -d router grasp tactile segmenter
# with HANDSYNC_ROUTER_BIND=0.0.0.0 (the other site's router must reach this one), after editing the other site's address in zenoh/sites/router-site-<a|b>.json5. Services
# reach their own site's router by the compose name `router`; a service on a machine without a
# router gets HANDSYNC_ZENOH_CONNECT=tcp/<site router>:7447 instead (its only setting).
# Plain TCP between the sites, no identities; the hardened form (mutual TLS over QUIC between
# the site routers, the hardened ACL at each) is docker-compose.site-hardened.yml.
version: "2.4"
services:
  router:
    command: ["--config", "/etc/handsync/zenoh/sites/router-site-${HANDSYNC_SITE:-a}.json5"]
