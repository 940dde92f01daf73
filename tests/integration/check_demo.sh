#!/bin/sh
# check_demo.sh DEMO_OUT: `facebooth demo` wrote every step of the main job: the capture, the scan with its landmarks,
# the edit (mesh, edit list, before/after, measurements.json with a measured change), the report (PDF and its pages).
set -eu
out=$1
for f in capture/manifest.json scan/mesh.ply scan/landmarks.json edit/mesh.ply edit/edits.json \
         edit/before_after.png edit/measurements.json report.pdf report/page-1.png report/page-2.png; do
  test -s "$out/$f" || { echo "the demo did not write $f"; exit 1; }
done
grep -q '"control": "chin"' "$out/edit/edits.json" || { echo "edits.json lacks the chin edit"; exit 1; }
# The chin's length edit (+1.5 mm) shows in the lower third (the keys are written sorted: "delta" before "name").
grep -B3 '"name": "facial_third_lower"' "$out/edit/measurements.json" | grep -q '"delta": 1\.[0-9]' ||
  { echo "measurements.json: no +1.x mm change of facial_third_lower"; exit 1; }
if command -v pdftotext >/dev/null 2>&1; then
  pdftotext "$out/report.pdf" - | grep -q "A simulation, not a promised outcome" || { echo "no disclaimer in the PDF"; exit 1; }
fi
echo "demo output complete"
