#!/bin/bash
# Replays the README's tour of the app under Xvfb with real mouse and keyboard input
# (xdotool) and captures the window after each step: screenshots/app-*.png.
# Needs: xvfb xauth xdotool imagemagick, a release build (cargo build --release).
# The coordinates are those of the default 1400×900 window with fresh settings.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-screenshots}
bin=target/release/visage
shots=$(mktemp -d)
printf 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n' > "$shots/broken.obj"
storage=${XDG_DATA_HOME:-$HOME/.local/share}/visage

run() { # run ARGS -- steps (a bash snippet using drag/shot)
  local args=$1 steps=$2
  rm -rf "$storage"
  xvfb-run -a -s "-screen 0 1400x900x24" bash -c "
    drag() { xdotool mousemove \$1 \$2; sleep 0.3; xdotool mousedown 1; sleep 0.2
      for i in 1 2 3 4 5 6 7 8 9 10; do
        xdotool mousemove \$(( \$1 + (\$3-\$1)*i/10 )) \$(( \$2 + (\$4-\$2)*i/10 )); sleep 0.12
      done; xdotool mouseup 1; sleep 1.5; }
    shot() { import -window root $shots/\$1.png; }
    $bin $args >/dev/null 2>&1 &
    sleep 8
    xdotool windowfocus \$(xdotool search --name Visage | head -1) 2>/dev/null || true
    $steps
  "
}

run "" '
shot app-main
xdotool key 4; sleep 0.5                       # 4: cheeks, paint tool
xdotool mousemove 1147 437 click 1; sleep 2    # View: Regions
drag 700 575 735 575                           # paint across the nose (mirrored)
shot app-paint
xdotool key ctrl+z; sleep 2                    # one undo step for the drag
xdotool mousemove 188 61 click 1; sleep 0.5    # Sculpt (inflate)
xdotool mousemove 1147 368 click 1; sleep 1    # View: Image
drag 728 560 728 590
drag 718 575 740 575
xdotool mousemove 1147 483 click 1; sleep 3    # View: Displacement
shot app-sculpt
xdotool mousemove 1147 368 click 1; sleep 1
xdotool mousemove 254 61 click 1; sleep 0.5    # Measure: two eyes and the chin
xdotool mousemove 655 470 click 1; sleep 0.6
xdotool mousemove 800 470 click 1; sleep 0.6
xdotool mousemove 728 765 click 1; sleep 1.5
shot app-measure
xdotool mousemove 47 85 click 1; sleep 0.5     # Landmarks, in the Regions view
xdotool mousemove 1147 437 click 1; sleep 2
drag 795 669 835 675                           # the left mouth corner outward
sleep 2
shot app-landmarks
xdotool key ctrl+z; sleep 2
xdotool mousemove 1147 368 click 1; sleep 1
xdotool mousemove 139 85 click 1; sleep 0.5    # Inspect pixel, zoomed on the cheek
xdotool mousemove 620 560; sleep 0.3
for i in $(seq 1 7); do xdotool click 4; sleep 0.1; done; sleep 3
xdotool mousemove 660 520 click 1; sleep 2
xdotool mousemove 1230 600; sleep 0.3          # scroll the right panel down
for i in $(seq 1 30); do xdotool click 5; sleep 0.05; done; sleep 1
xdotool mousemove 660 520; sleep 1.5
shot app-inspector
'
run "$shots/broken.obj" 'sleep 0.5; shot app-error'
scan=$(realpath ../shared/assets/scans/leeperrysmith/LeePerrySmith.obj 2>/dev/null || true)
if [ -n "$scan" ]; then
  run "" "
xdotool key ctrl+o; sleep 1                     # the path window, the field focused
xdotool key ctrl+a; xdotool type --delay 5 '$scan'
xdotool key Return; sleep 4                     # loads in the background
xdotool key 3; sleep 0.5; xdotool mousemove 1147 437 click 1; sleep 3
shot app-open-scan
"
else
  echo "../shared/assets/scans is absent: app-open-scan.png not regenerated"
fi
mkdir -p "$out"
cp "$shots"/app-*.png "$out"/
echo "wrote $(ls "$shots"/app-*.png | wc -l) pictures to $out"
