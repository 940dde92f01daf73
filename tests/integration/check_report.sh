#!/bin/sh
# check_report.sh FACEBOOTH SCAN EDITED OUT_DIR [SPREAD]: `facebooth report` writes OUT_DIR/report.pdf and the PNG
# pages; poppler's pdfinfo says 1-2 A4 pages and pdftoppm renders every page; with SPREAD (a measurement-spread file
# of this edit) the region volume is printed with its +/-. Exit 77 (skipped) without poppler-utils.
set -eu
facebooth=$1 scan=$2 edited=$3 out=$4 spread=${5:-}
command -v pdftoppm >/dev/null 2>&1 && command -v pdfinfo >/dev/null 2>&1 || { echo "poppler-utils missing"; exit 77; }
rm -rf "$out"
mkdir -p "$out"
set -- "$facebooth" -q report "$scan" --edited "$edited" --out "$out/report.pdf" --png "$out/png" \
  --patient "Test Patient" --session S-1
[ -n "$spread" ] && set -- "$@" --spread "$spread"
"$@"
test -s "$out/report.pdf" || { echo "no report.pdf"; exit 1; }
left=$(ls -A "$out" | tr '\n' ' ')
[ "$left" = "png report.pdf " ] || { echo "expected only png/ and report.pdf in $out, found: $left"; exit 1; }
left=$(ls -A "$out/png" | tr '\n' ' ')
[ "$left" = "page-1.png page-2.png " ] || { echo "expected only the two PNG pages in $out/png, found: $left"; exit 1; }
pages=$(pdfinfo "$out/report.pdf" | sed -n 's/^Pages: *//p')
size=$(pdfinfo "$out/report.pdf" | sed -n 's/^Page size: *//p')
echo "pages: $pages, page size: $size"
[ "$pages" -ge 1 ] && [ "$pages" -le 2 ] || { echo "expected 1-2 pages, got '$pages'"; exit 1; }
echo "$size" | grep -q "A4" || { echo "not A4: $size"; exit 1; }
pdftoppm -r 50 -png "$out/report.pdf" "$out/poppler"
rendered=$(ls "$out"/poppler*.png | wc -l)
[ "$rendered" -eq "$pages" ] || { echo "pdftoppm rendered $rendered of $pages pages"; exit 1; }
for p in $(seq 1 "$pages"); do test -s "$out/png/page-$p.png" || { echo "no PNG page $p"; exit 1; }; done
pdftotext "$out/report.pdf" - 2>/dev/null | grep -q "A simulation, not a promised outcome" ||
  { command -v pdftotext >/dev/null 2>&1 && { echo "the disclaimer is not in the PDF text"; exit 1; }; }
pdftotext "$out/report.pdf" - 2>/dev/null | grep -q "chin_projection" ||
  { command -v pdftotext >/dev/null 2>&1 && { echo "the measurement table is not in the PDF text"; exit 1; }; }
if [ -n "$spread" ] && command -v pdftotext >/dev/null 2>&1; then
  pdftotext "$out/report.pdf" - 2>/dev/null | grep -E "volume \+[0-9.]+ ± [0-9.]+ ml" ||
    { echo "the region volume has no +/- although the spread file is of this edit"; exit 1; }
fi
echo "ok"
