#!/usr/bin/env bash
# `glint report` opens in headless Chromium without missing images or console messages, and
# `--pdf` prints it with a page per section.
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
# Chromium on a loaded VM at times hangs in its start-up (the zygote never answers): a run the
# 120 s timeout kills is retried once with a fresh profile; any other failure fails the test.
chromium_run() {  # OUT ERR PROFILE ARGS...
  local out=$1 err=$2 profile=$3 rc=0 attempt
  shift 3
  for attempt in 1 2; do
    rc=0
    timeout 120 "$chromium" "${flags[@]}" --user-data-dir="$profile.$attempt" "$@" >"$out" 2>"$err" || rc=$?
    [ "$rc" -eq 124 ] || return "$rc"
    echo "report_chromium: chromium timed out (attempt $attempt)" >&2
  done
  return "$rc"
}
chromium_run "$work/dom.html" "$work/chromium1.log" "$work/ud1" --virtual-time-budget=10000 --enable-logging=stderr --v=0 \
  --dump-dom "file://$html" || { cat "$work/chromium1.log" >&2; exit 1; }
# The page writes nothing to the console: any console message (an error, an uncaught
# exception, a resource it may not load) is a failure.
if grep -q ":CONSOLE" "$work/chromium1.log"; then
  echo "report_chromium: console messages:" >&2; grep ":CONSOLE" "$work/chromium1.log" >&2; exit 1
fi
body=$(grep -o '<body[^>]*>' "$work/dom.html" || true)
echo "report_chromium: $tags <img> tags; loaded page: $body"
case "$body" in
  *"data-images=\"$tags\""*"data-missing-images=\"0\""*) ;;
  *) echo "report_chromium: images missing or the page did not finish loading" >&2; exit 1 ;;
esac
chromium_run "$work/chromium2.log" "$work/chromium2.err" "$work/ud2" --window-size=1300,2400 --hide-scrollbars \
  --virtual-time-budget=10000 --screenshot="$work/shot.png" "file://$html" || { cat "$work/chromium2.log" "$work/chromium2.err" >&2; exit 1; }
size=$(stat -c %s "$work/shot.png")
magic=$(head -c 8 "$work/shot.png" | od -An -tx1 | tr -d ' \n')
echo "report_chromium: screenshot $size bytes"
[ "$magic" = "89504e470d0a1a0a" ] || { echo "report_chromium: the screenshot is not a PNG" >&2; exit 1; }
[ "$size" -gt 20000 ] || { echo "report_chromium: the screenshot looks blank ($size bytes)" >&2; exit 1; }
# The PDF (glint report --pdf): one page per section or more (every <h2> starts a page).
if [ "$figures" = png ]; then
  command -v pdfinfo >/dev/null || { echo "report_chromium: pdfinfo is missing (scripts/setup.sh installs poppler-utils)" >&2; exit 1; }
  "$glint" report "$src/scenes/mouse4.toml" --out "$work/report" --width 600 --pdf --quiet >"$work/pdf.log"
  sections=$(grep -o '<h2 ' "$html" | wc -l)
  pages=$(pdfinfo "$work/report/report.pdf" | awk '/^Pages:/ { print $2 }')
  echo "report_chromium: report.pdf has $pages pages for $sections sections"
  [ "$sections" -ge 6 ] || { echo "report_chromium: only $sections sections" >&2; exit 1; }
  [ "$pages" -ge "$sections" ] || { echo "report_chromium: $pages pages for $sections sections" >&2; exit 1; }
  # A Chromium that fails: exit 1 naming the PDF, no report.pdf (the stale one removed), the page still there.
  rc=0
  GLINT_CHROMIUM=/bin/false "$glint" report "$src/scenes/mouse4.toml" --out "$work/report" --width 600 --pdf --quiet \
    >"$work/fail.log" 2>&1 || rc=$?
  [ "$rc" = 1 ] || { echo "report_chromium: a failing Chromium gave exit $rc, not 1" >&2; cat "$work/fail.log" >&2; exit 1; }
  grep -q "report.pdf" "$work/fail.log" || { echo "report_chromium: the error does not name report.pdf" >&2; exit 1; }
  [ ! -e "$work/report/report.pdf" ] || { echo "report_chromium: a stale report.pdf survived a failed print" >&2; exit 1; }
  ls "$work/report/"*.partial >/dev/null 2>&1 && { echo "report_chromium: a partial PDF was left" >&2; exit 1; }
  [ -s "$html" ] || { echo "report_chromium: the page is missing after a failed print" >&2; exit 1; }
fi
echo "report_chromium: ok ($figures figures)"
