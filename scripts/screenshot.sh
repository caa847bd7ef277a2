#!/bin/sh
# Screenshot a page (an exported playback or a live meshcat URL) with headless Chromium.
# Usage: scripts/screenshot.sh URL_OR_FILE OUT.png [WIDTHxHEIGHT] [VIRTUAL_TIME_MS]
# WebGL renders through SwiftShader; see the toolchain notes for why these flags.
set -eu
url=$1
out=$2
size=${3:-1024x768}
budget=${4:-1500}
case $url in
    http://*|https://*|file://*) ;;
    *) url="file://$(cd "$(dirname "$url")" && pwd)/$(basename "$url")" ;;
esac
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
    --enable-unsafe-swiftshader --window-size="$(echo "$size" | tr x ,)" \
    --virtual-time-budget="$budget" --screenshot="$out" "$url" 2>/dev/null
