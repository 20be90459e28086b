#!/usr/bin/env bash
# The pictures of docs/replay.md and the README, from the real Rerun viewer under Xvfb:
# ur5_spatial's approach (t = 16 s) and contact (t = 45 s), and moving_target's tumbling target;
# with the example-robot-data meshes (MESH_PATH, default ../shared/models/example-robot-data)
# also the UR5 and the Kinova drawn from their COLLADA meshes.
#   bash scripts/replay-screenshots.sh [OUT_DIR]     (default docs/)
# Needs: a deorbit built with --features replay (DEORBIT, default target/release/deorbit), Xvfb, xdotool and
# ImageMagick (apt-get install xvfb xdotool imagemagick mesa-vulkan-drivers), and the viewer
# (pip install rerun-sdk==0.36.3) on PATH or in RERUN_VENV. It renders with Mesa's software
# Vulkan (llvmpipe): no GPU is needed.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs}
venv=${RERUN_VENV:-}
rerun=${venv:+$venv/bin/}rerun
python=${venv:+$venv/bin/}python3
deorbit=${DEORBIT:-target/release/deorbit}
meshes=${MESH_PATH:-../shared/models/example-robot-data}
work=$(mktemp -d)
trap 'kill $xvfb 2>/dev/null || true; rm -rf "$work"' EXIT
export DISPLAY=:77 XDG_RUNTIME_DIR=$work/xdg RERUN_ANALYTICS=false HOME=$work
mkdir -m 700 "$XDG_RUNTIME_DIR"
Xvfb :77 -screen 0 2400x1400x24 >/dev/null 2>&1 &
xvfb=$!
sleep 2
# shot RRD RBL PNG: the viewer's own screenshot (--screenshot-to), the pointer kept off the window.
shot() {
    ( for _ in $(seq 1 300); do xdotool mousemove 2399 1399 2>/dev/null || true; sleep 0.1; done ) &
    local mover=$!
    # The viewer exits non-zero after saving the picture (a panic on quit in 0.36.3); the
    # picture is what counts.
    timeout 120 "$rerun" "$1" "$2" --port auto --window-size 1600x1000 --screenshot-to "$work/raw.png" \
        >"$work/viewer.log" 2>&1 || true
    kill $mover 2>/dev/null || true
    [ -s "$work/raw.png" ] || { echo "no screenshot for $1; viewer log:"; cat "$work/viewer.log"; exit 1; }
    # The 3-D view and the plots, at half size.
    convert "$work/raw.png" -crop 3200x1500+0+60 -resize 50% "$3"
    rm -f "$work/raw.png"
    echo "wrote $3"
}
sed -e "s|urdf = \"../models/|urdf = \"$PWD/models/|" -e 's|^duration = 45.0|duration = 16.0|' \
    examples/ur5_spatial.toml >"$work/ur5_approach.toml"
"$deorbit" simulate "$work/ur5_approach.toml" --out "$work/approach" >/dev/null
"$deorbit" simulate examples/ur5_spatial.toml --out "$work/contact" >/dev/null
"$deorbit" simulate examples/moving_target.toml --out "$work/moving" >/dev/null
"$python" scripts/replay_view.py "$work/ur5.rbl" --eye -0.3 -1.6 1.5 --look -0.7 0 -0.1 --name ur5_spatial
"$python" scripts/replay_view.py "$work/moving.rbl" --eye -0.2 -1.2 1.1 --look -0.6 0 -0.1 --name moving_target
shot "$work/approach/replay.rrd" "$work/ur5.rbl" "$out/ur5_approach.png"
shot "$work/contact/replay.rrd" "$work/ur5.rbl" "$out/ur5_contact.png"
shot "$work/moving/replay.rrd" "$work/moving.rbl" "$out/moving_target.png"
if [ -d "$meshes" ]; then
    for arm in ur5 kinova; do
        "$deorbit" simulate "examples/${arm}_spatial.toml" --out "$work/${arm}_meshes" --mesh-path "$meshes" >/dev/null
        "$python" scripts/replay_view.py "$work/$arm.rbl" --eye -0.35 -0.85 0.55 --look -0.8 -0.25 0.15 --name "${arm}_spatial"
        shot "$work/${arm}_meshes/replay.rrd" "$work/$arm.rbl" "$out/${arm}_meshes.png"
    done
else
    echo "no meshes at $meshes (MESH_PATH): the arms' COLLADA pictures are not made" >&2
    exit 1
fi
