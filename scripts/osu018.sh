#!/bin/bash
# Fetches the open OSU 0.18 µm standard cells (Debian's qflow-tech-osu018) without
# installing the package, which would pull in all of qflow: downloads the .deb and
# unpacks it under ${VISAGE_CACHE:-~/.cache/visage}/osu018. visage rtl --synth and the
# synthesis tests look for the library there.
set -euo pipefail
cache=${VISAGE_CACHE:-$HOME/.cache/visage}
lib=$cache/osu018/usr/share/qflow/tech/osu018/osu018_stdcells.lib
if [ -f "$lib" ]; then
    echo "$lib"
    exit 0
fi
work=$(mktemp -d)
chmod 777 "$work"  # apt downloads as the _apt user
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download qflow-tech-osu018 >/dev/null)
mkdir -p "$cache/osu018"
dpkg-deb -x "$work"/qflow-tech-osu018_*.deb "$cache/osu018"
echo "$lib"
