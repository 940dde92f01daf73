#!/usr/bin/env bash
# edit-gallery.sh FACEBOOTH SCAN_DIR OUT.jpg: the README's before/after of every edit control (appliance/edit/README.md).
# Runs `facebooth edit` once per control at a clearly visible value inside its fold-free range, takes the clay
# (shape-only) three-quarter pair of each before_after.png, and tiles them with their settings into one JPEG.
# A documentation tool, not part of the build or the tests: it needs ImageMagick (`convert`, `montage`).
set -euo pipefail
facebooth=$1 scan=$2 out=$3
command -v montage >/dev/null || { echo "edit-gallery.sh: needs ImageMagick (apt-get install imagemagick)" >&2; exit 1; }
convert="$(dirname "$(command -v montage)")/convert"  # ImageMagick's own, beside montage
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
edits=(
  "eyes.size=2"
  "nose_bridge.height=3"
  "nose_tip.projection=2"
  "nose_tip_curvature.curvature=1"
  "alae.width=-1.5"
  "upper_lip.fullness=1.5"
  "lower_lip.fullness=1.5"
  "forehead.vertical=3"
  "masseter.right=-3 masseter.left=-3"
  "apple_cheeks.right=3 apple_cheeks.left=3"
  "chin.projection=3"
  "double_chin.reduction=4"
)
tiles=()
i=0
for e in "${edits[@]}"; do
  args=()
  for s in $e; do args+=(--set "$s"); done
  "$facebooth" -q edit "$scan" "${args[@]}" --out "$work/e$i" --force
  # before_after.png: 2 × 2 views of 560 × 640 px; the bottom row is the clay pair.
  "$convert" "$work/e$i/before_after.png" -crop 1120x640+0+640 +repage -resize 50% \
    -gravity south -background white -splice 0x22 -pointsize 15 -annotate +0+3 "${e// /, } mm" "$work/t$i.png"
  tiles+=("$work/t$i.png")
  i=$((i + 1))
done
montage "${tiles[@]}" -tile 2x -geometry +4+4 -background white "$work/sheet.png"
"$convert" "$work/sheet.png" -quality 82 "$out"
echo "edit-gallery.sh: $out ($i controls)"
