#!/bin/sh
# Runs every command of docs/relight-blender.md, in order, in a scratch folder:
#   tools/blender/walkthrough.sh [WORK]        (from the repository root; WORK: /tmp/walk)
# Needs Blender 3.4 (`blender`), oiiotool and a built clshade (CLSHADE, default build/clshade).
set -eu
W=${1:-/tmp/walk}
CLSHADE=${CLSHADE:-build/clshade}
rm -rf "$W"
mkdir -p "$W"
set -x

# 1. A shot: the animated fixture's scene, saved as a .blend with its render settings.
blender -b --factory-startup --python tools/blender/make_fixtures.py -- "$W" --only anim --blend "$W" > "$W/make.log"
# 2. Render it as an artist would (the settings are in the .blend).
blender -b "$W/anim.blend" -o "$W/render/render.####" -a > "$W/render.log"
blender -b --factory-startup --python tools/blender/passes.py -- "$W/render/render.0001.exr" | grep -E '^(TYPE|PASSES)'
# 3. Export the camera, lights and proxies, a scene per frame.
blender -b "$W/anim.blend" --python tools/blender/export.py -- "$W/shot" --frames 1-3 | grep export.py
ls "$W/shot" "$W/shot/proxy"
# 4. Relight one frame; then the shot with its renders' channels kept and a layer per light.
"$CLSHADE" shade --scene "$W/shot/scene.0001.json" "$W/render/render.0001.exr" -o "$W/relit.0001.exr"
for f in 0001 0002 0003; do
    "$CLSHADE" shade --quiet --scene "$W/shot/scene.$f.json" "$W/render/render.$f.exr" -o "$W/relit/relit.$f.exr" \
        --keep-channels --aov lights
done
# 5. What DWAA does to the data passes.
oiiotool "$W/render/render.0001.exr" --compression dwaa -o "$W/dwaa.exr"
for c in Position.X Position.Y Normal.Z Normal.Y; do
    oiiotool "$W/render/render.0001.exr" --ch ViewLayer.$c "$W/dwaa.exr" --ch ViewLayer.$c --diff | grep -E 'PASS|Max error|over' || true
done
"$CLSHADE" shade --scene "$W/shot/scene.0001.json" "$W/dwaa.exr" -o "$W/relit_dwaa.0001.exr"
oiiotool --fail 0.05 --warn 0.05 "$W/relit.0001.exr" "$W/relit_dwaa.0001.exr" --diff | grep -E 'over' || true
# 6. Back into Blender's compositor.
blender -b --factory-startup --python tools/blender/passes.py -- "$W/relit/relit.0001.exr" | grep -E '^(TYPE|PASSES)'
blender -b --factory-startup --python tools/blender/composite.py -- "$W/relit/relit.0001.exr" "$W/comp.0001.png" \
    --pass Relit | grep composite.py
