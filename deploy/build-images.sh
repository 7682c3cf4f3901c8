#!/usr/bin/env bash
# Builds handsync's container images from binaries already built on this machine, with no
# registry: nothing is pulled.
#
#   handsync-base:<tag>      glibc, libstdc++, libgcc_s (from this machine, found with ldd),
#                            /etc/passwd with an unprivileged user; made by `tar | docker import`
#   handsync-<svc>:<tag>     FROM handsync-base: one service binary, the extra shared libraries
#                            it needs (libmujoco for sim, libtorch for tactile, from .deps), the
#                            models it reads
#   handsync-zenohd:<tag>    FROM handsync-base: zenohd
#   handsync-ros2-bridge:<tag>  FROM handsync-base: zenoh-bridge-ros2dds, when built
#                            (make ros2-bridge; for docker-compose.ros2.yml)
#
# Usage: deploy/build-images.sh [--profile debug|release] [--tag TAG] [--zenohd PATH]
#                               [--ros2-bridge PATH]
#   --profile  which target/<profile>/handsync-* binaries to package (default: release if
#              built, else debug; `make test` reuses the debug binaries it already built)
#   --zenohd   the zenohd binary (default: $ZENOHD, else .deps/zenohd/bin/zenohd)
#   --ros2-bridge  the zenoh-bridge-ros2dds binary (default: .deps/ros2-bridge/bin/...; its
#              image is skipped when there is none)
# Where images CAN be pulled, deploy/docker/service.Dockerfile builds the same images from
# source FROM debian:bookworm-slim instead.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/.." && pwd)"
cd "$repo"

profile=""
tag="local"
zenohd="${ZENOHD:-$repo/.deps/zenohd/bin/zenohd}"
ros2_bridge="$repo/.deps/ros2-bridge/bin/zenoh-bridge-ros2dds"
while [ $# -gt 0 ]; do
    case "$1" in
    --profile) profile="$2"; shift 2 ;;
    --tag) tag="$2"; shift 2 ;;
    --zenohd) zenohd="$2"; shift 2 ;;
    --ros2-bridge) ros2_bridge="$2"; shift 2 ;;
    -h | --help) sed -n '2,23p' "$0"; exit 0 ;;
    *) echo "build-images.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
target="${CARGO_TARGET_DIR:-$repo/target}"
if [ -z "$profile" ]; then
    if [ -x "$target/release/handsync-sim" ]; then profile=release; else profile=debug; fi
fi
bindir="$target/$profile"
prefix="${HANDSYNC_IMAGE_PREFIX:-handsync}"
SERVICES=(sim tactile grasp controller segmenter monitor ros2)

command -v docker >/dev/null || { echo "build-images.sh: docker not found" >&2; exit 1; }
[ -x "$zenohd" ] || { echo "build-images.sh: no zenohd at $zenohd (make zenohd)" >&2; exit 1; }
compgen -G "$bindir/handsync-*" >/dev/null || {
    echo "build-images.sh: no binaries in $bindir (cargo build --workspace --bins${profile:+ --$profile})" >&2
    exit 1
}
[ -x "$ros2_bridge" ] || ros2_bridge=""

stage="$(mktemp -d "${TMPDIR:-/tmp}/handsync-images.XXXXXX")"
trap 'rm -rf "$stage"' EXIT
t0=$(date +%s)

# Shared libraries of an ELF file, as resolved on this machine (absolute paths).
libs_of() { ldd "$1" | awk '/=> \//{print $3} /^[ \t]*\/[^ ]+ \(/{print $1}' | sort -u; }

# The base: glibc's loader and libraries, libstdc++ and libgcc_s at their usual paths.
base="$stage/base"
mkdir -p "$base"/{etc,tmp,var/lib/handsync/plans,opt/handsync/bin,opt/handsync/lib}
chmod 1777 "$base/tmp"
is_system() { case "$1" in /lib/* | /lib64/* | /usr/lib/*) return 0 ;; *) return 1 ;; esac; }
{
    for b in "$bindir"/handsync-* "$zenohd" $ros2_bridge; do [ -x "$b" ] && [ -f "$b" ] && libs_of "$b"; done
    # Loaded at run time by glibc (name service, DNS: the router's hostname in compose).
    ls /lib/x86_64-linux-gnu/libnss_{files,dns}.so.2 /lib/x86_64-linux-gnu/libresolv.so.2 2>/dev/null || true
} | sort -u | while read -r lib; do
    if is_system "$lib"; then cp --parents -L "$lib" "$base/"; fi
done
printf 'root:x:0:0:root:/root:/bin/false\nhandsync:x:10001:10001:handsync:/var/lib/handsync:/bin/false\n' >"$base/etc/passwd"
printf 'root:x:0:\nhandsync:x:10001:\n' >"$base/etc/group"
printf 'hosts: files dns\n' >"$base/etc/nsswitch.conf"
chown -R 10001:10001 "$base/var/lib/handsync" 2>/dev/null || chmod -R 777 "$base/var/lib/handsync"
tar -C "$base" --numeric-owner -c . | docker import \
    --change 'ENV LD_LIBRARY_PATH=/opt/handsync/lib' \
    --change 'ENV PATH=/opt/handsync/bin' \
    --change 'WORKDIR /opt/handsync' \
    --change 'USER 10001:10001' \
    --change 'LABEL org.opencontainers.image.source=handsync' \
    - "$prefix-base:$tag" >/dev/null
echo "built $prefix-base:$tag"

# One image FROM the base, in one layer: $1 name, $2 binary, $3 entrypoint JSON, $4 CMD JSON,
# then "src:dest" folders copied to /opt/handsync/dest. The binary is copied without its debug
# information (debug builds carry hundreds of MB of it).
image() {
    local name="$1" bin="$2" entry="$3" cmd="$4"
    shift 4
    local ctx="$stage/$name" opt="$stage/$name/root/opt/handsync"
    mkdir -p "$opt/bin" "$opt/lib"
    objcopy --strip-debug "$bin" "$opt/bin/$(basename "$bin")"
    libs_of "$bin" | while read -r lib; do
        is_system "$lib" || cp -L "$lib" "$opt/lib/"
    done
    for extra in "$@"; do
        mkdir -p "$opt/${extra#*:}"
        cp -a "${extra%%:*}/." "$opt/${extra#*:}/"
    done
    cat >"$ctx/Dockerfile" <<EOF
FROM $prefix-base:$tag
COPY root/ /
ENV HANDSYNC_MODELS_DIR=/opt/handsync/models
LABEL org.opencontainers.image.title="$name" org.opencontainers.image.source="handsync"
ENTRYPOINT $entry
CMD $cmd
EOF
    if ! docker build -q -t "$prefix-$name:$tag" "$ctx" >"$stage/$name.log" 2>&1; then
        cat "$stage/$name.log" >&2
        echo "build-images.sh: building $prefix-$name:$tag failed" >&2
        exit 1
    fi
    echo "built $prefix-$name:$tag ($(du -sh "$ctx/root" | cut -f1) on the base)"
}

image zenohd "$zenohd" '["/opt/handsync/bin/zenohd"]' '["--config", "/etc/handsync/zenoh/router.json5"]'
if [ -n "$ros2_bridge" ]; then
    image ros2-bridge "$ros2_bridge" '["/opt/handsync/bin/zenoh-bridge-ros2dds"]' '["-c", "/etc/handsync/ros2/bridge.json5"]'
else
    echo "skipped ros2-bridge: no zenoh-bridge-ros2dds (make ros2-bridge)"
fi
for svc in "${SERVICES[@]}"; do
    bin="$bindir/handsync-$svc"
    if [ ! -x "$bin" ]; then
        echo "skipped $svc: $bin not built"
        continue
    fi
    case "$svc" in
    controller) image "$svc" "$bin" "[\"/opt/handsync/bin/handsync-$svc\"]" '[]' "models/controller:models/controller" ;;
    tactile) image "$svc" "$bin" "[\"/opt/handsync/bin/handsync-$svc\"]" '["--model", "/opt/handsync/models/tactile/synthetic.json"]' "models/tactile:models/tactile" ;;
    segmenter) image "$svc" "$bin" "[\"/opt/handsync/bin/handsync-$svc\"]" '["--plans-dir", "/var/lib/handsync/plans"]' ;;
    *) image "$svc" "$bin" "[\"/opt/handsync/bin/handsync-$svc\"]" '[]' ;;
    esac
done
# The images these replaced, now untagged.
docker image prune -f --filter "label=org.opencontainers.image.source=handsync" >/dev/null 2>&1 || true
echo "images ($profile binaries) built in $(($(date +%s) - t0)) s"
