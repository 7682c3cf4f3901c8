#!/usr/bin/env bash
# Installs Debian's chromium for the monitor's browser test; idempotent and quiet.
# Without apt-get (not Debian/Ubuntu) it only says so: the browser test then skips, unless
# HANDSYNC_REQUIRE_CHROMIUM=1.
set -euo pipefail
for b in chromium chromium-browser google-chrome; do
    command -v "$b" >/dev/null 2>&1 && exit 0
done
if ! command -v apt-get >/dev/null 2>&1; then
    echo "setup-chromium: no apt-get here; install Chromium yourself (or set HANDSYNC_CHROMIUM) for the monitor's browser test" >&2
    exit 0
fi
SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
        echo "setup-chromium: not root and no sudo: run 'apt-get install -y chromium' as root" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y -qq chromium >/dev/null 2>&1; then
    $SUDO apt-get update -qq >/dev/null
    $SUDO apt-get install -y -qq chromium >/dev/null
fi
command -v chromium >/dev/null
