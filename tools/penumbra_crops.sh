#!/bin/sh
# The penumbra crops of docs/picture.md: a 160 x 80 window of two `clshade demo` images
# (960 x 540) under the gold sphere, where the area light's penumbrae of the gold and red
# spheres cross the floor, enlarged 3x with nearest-neighbour (no filter).
#   tools/penumbra_crops.sh BEFORE.png AFTER.png OUTDIR   -> OUTDIR/penumbra_{before,after}.png
set -eu
[ $# -eq 3 ] || { echo "usage: $0 BEFORE.png AFTER.png OUTDIR" >&2; exit 2; }
mkdir -p "$3"
for pair in "before:$1" "after:$2"; do
    name=${pair%%:*}
    oiiotool "${pair#*:}" --cut 160x80+590+350 --resample:interp=0 480x240 -o "$3/penumbra_$name.png"
done
