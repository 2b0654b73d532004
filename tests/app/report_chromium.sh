#!/usr/bin/env bash
# Issue 6 acceptance: `glint report` opens in headless Chromium without missing images.
# Usage: report_chromium.sh GLINT_EXE SOURCE_DIR
# 1. writes a report of scenes/mouse4.toml;
# 2. loads it in Chromium (--dump-dom after the load event): the page's own script marks
#    <body data-images="N" data-missing-images="M">; N must equal the number of <img> tags and
#    M must be 0;
# 3. takes a screenshot and checks it is a PNG that is not blank (> 20 kB).
set -euo pipefail
glint="$1"
src="$2"
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then
  echo "report_chromium: chromium is not installed (scripts/setup.sh installs Debian's chromium)" >&2
  exit 1
fi
work=$(mktemp -d /tmp/glint_report_chromium.XXXXXX)
trap 'rm -rf "$work"' EXIT
figures=${GLINT_REPORT_FIGURES:-png}
"$glint" report "$src/scenes/mouse4.toml" --out "$work/report" --width 600 --figures "$figures" >"$work/report.log"
html="$work/report/report.html"
if [ "$figures" = svg ]; then
  svgs=$(grep -o '<img src="[^"]*\.svg"' "$html" | wc -l)
  [ "$svgs" -ge 5 ] || { echo "report_chromium: --figures svg: only $svgs SVG images in the page" >&2; exit 1; }
fi
tags=$(grep -o '<img ' "$html" | wc -l)
# The flags the machine notes ask for: no sandbox as root, no GPU, no network chatter.
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --disable-dev-shm-usage --allow-file-access-from-files)
timeout 120 "$chromium" "${flags[@]}" --user-data-dir="$work/ud1" --virtual-time-budget=10000 --dump-dom \
  "file://$html" >"$work/dom.html" 2>"$work/chromium1.log" || { cat "$work/chromium1.log" >&2; exit 1; }
body=$(grep -o '<body[^>]*>' "$work/dom.html" || true)
echo "report_chromium: $tags <img> tags; loaded page: $body"
case "$body" in
  *"data-images=\"$tags\""*"data-missing-images=\"0\""*) ;;
  *) echo "report_chromium: images missing or the page did not finish loading" >&2; exit 1 ;;
esac
timeout 120 "$chromium" "${flags[@]}" --user-data-dir="$work/ud2" --window-size=1300,2400 --hide-scrollbars --virtual-time-budget=10000 \
  --screenshot="$work/shot.png" "file://$html" >"$work/chromium2.log" 2>&1 || { cat "$work/chromium2.log" >&2; exit 1; }
size=$(stat -c %s "$work/shot.png")
magic=$(head -c 8 "$work/shot.png" | od -An -tx1 | tr -d ' \n')
echo "report_chromium: screenshot $size bytes"
[ "$magic" = "89504e470d0a1a0a" ] || { echo "report_chromium: the screenshot is not a PNG" >&2; exit 1; }
[ "$size" -gt 20000 ] || { echo "report_chromium: the screenshot looks blank ($size bytes)" >&2; exit 1; }
echo "report_chromium: ok ($figures figures)"
