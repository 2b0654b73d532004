#!/usr/bin/env bash
# Every plot command writes the format its output's extension names: SVG that an XML parser
# reads, with its text as <text> elements and no glyph outlines; PDF that poppler's pdfinfo
# reads (one page of the figure's size) with its fonts embedded (pdffonts); any other
# extension is an input error (exit 2) that writes nothing; snapshots are PNG only.
# Usage: vector_plots.sh GLINT_EXE SOURCE_DIR
set -euo pipefail
glint="$1"
src="$2"
for tool in pdfinfo pdffonts python3; do
  command -v "$tool" >/dev/null || { echo "vector_plots: $tool is missing (scripts/setup.sh installs poppler-utils)" >&2; exit 1; }
done
work=$(mktemp -d /tmp/glint_vector_plots.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "vector_plots: $*" >&2; exit 1; }

# check_svg FILE WIDTH HEIGHT: parses as XML, the size in px, at least 5 <text>, no glyphs.
check_svg() {
  python3 - "$1" "$2" "$3" <<'PY' || fail "$1: not a valid SVG figure"
import sys, xml.etree.ElementTree as ET
path, w, h = sys.argv[1], sys.argv[2], sys.argv[3]
root = ET.parse(path).getroot()
ns = "{http://www.w3.org/2000/svg}"
assert root.tag == ns + "svg", root.tag
assert root.get("width") == w + "px" and root.get("height") == h + "px", (root.get("width"), root.get("height"))
texts = [t.text for t in root.iter(ns + "text")]
assert len(texts) >= 5 and all(texts), texts
assert "glyph" not in open(path).read()
print(f"vector_plots: {path}: {len(texts)} <text> elements")
PY
}
# check_pdf FILE WIDTH HEIGHT: one page of WIDTH x HEIGHT points, every font embedded.
check_pdf() {
  local info fonts
  info=$(pdfinfo "$1") || fail "$1: pdfinfo cannot read it"
  grep -q "^Pages: *1$" <<<"$info" || fail "$1: not one page: $info"
  grep -q "^Page size: *$2 x $3 pts" <<<"$info" || fail "$1: page size: $info"
  fonts=$(pdffonts "$1" | tail -n +3)
  [ -n "$fonts" ] || fail "$1: no fonts (the text is missing)"
  awk '$(NF-4) != "yes" { bad = 1 } END { exit bad }' <<<"$fonts" || fail "$1: a font is not embedded: $fonts"
  echo "vector_plots: $1: $(wc -l <<<"$fonts") embedded fonts"
}
both() {  # both STEM WIDTH HEIGHT COMMAND...: runs COMMAND with --out STEM.svg and STEM.pdf
  local stem="$1" w="$2" h="$3"
  shift 3
  "$glint" "$@" --out "$stem.svg" >/dev/null || fail "$* --out $stem.svg failed"
  "$glint" "$@" --out "$stem.pdf" >/dev/null || fail "$* --out $stem.pdf failed"
  check_svg "$stem.svg" "$w" "$h"
  check_pdf "$stem.pdf" "$w" "$h"
}
both int 800 600 plot intensity "$src/scenes/mouse4.toml" --grid 11 --size 800x600
both irr 900 500 plot irradiance "$src/scenes/mouse4-lambert.toml" --res 8 --set simulation.samples=500 \
  --set 'simulation.model="raytrace"' --size 900x500
both lay 700 600 plot layout "$src/scenes/mouse4.toml" --size 700x600
both crlb 1800 820 plot crlb "$src/scenes/mouse4.toml" --grid 9
"$glint" gap "$src/scenes/mouse4.toml" --out gap --quiet >/dev/null
for fmt in svg pdf; do
  "$glint" plot gap gap --format "$fmt" --out-dir "plots-$fmt" >/dev/null || fail "plot gap --format $fmt failed"
  for f in gap-map gap-hist gap-bias gap-vectors gap-cdf; do
    h=900
    [ "$f" = gap-vectors ] && h=2370  # a row of two views per method (6)
    [ "$f" = gap-cdf ] && h=1000      # one panel
    [ "$fmt" = svg ] && check_svg "plots-svg/$f.svg" 1500 "$h"
    [ "$fmt" = pdf ] && check_pdf "plots-pdf/$f.pdf" 1500 "$h"
  done
done
for fmt in svg pdf; do
  "$glint" plot pairs gap --format "$fmt" --out-dir "pairs-$fmt" >/dev/null || fail "plot pairs --format $fmt failed"
done
for f in pairs-ratio pairs-exponent; do
  check_svg "pairs-svg/$f.svg" 2080 1940
  check_pdf "pairs-pdf/$f.pdf" 2080 1940
done
for fmt in svg pdf; do
  "$glint" paper fig8 --plot "fig8.$fmt" >/dev/null || fail "paper fig8 --plot fig8.$fmt failed"
  "$glint" paper fig10 --plot "fig10.$fmt" >/dev/null || fail "paper fig10 --plot fig10.$fmt failed"
  "$glint" paper fig11 --plot "fig11.$fmt" --ny 5 --nz 4 --samples 200 >/dev/null || fail "paper fig11 --plot fig11.$fmt failed"
done
check_svg fig8.svg 1600 760; check_pdf fig8.pdf 1600 760
check_svg fig10.svg 1800 700; check_pdf fig10.pdf 1800 700
check_svg fig11.svg 1600 720; check_pdf fig11.pdf 1600 720

# Unknown extensions and formats: exit 2, a message naming the flag, nothing written.
expect2() {  # expect2 FILE COMMAND...
  local file="$1" rc=0
  shift
  "$glint" "$@" >out.log 2>err.log || rc=$?
  [ "$rc" = 2 ] || fail "$* exited $rc, not 2"
  [ ! -e "$file" ] || fail "$*: wrote $file"
  grep -q -- "$file\|--format\|--figures" err.log || fail "$*: the message names neither the flag nor the file: $(cat err.log)"
}
expect2 x.jpg plot intensity "$src/scenes/mouse4.toml" --out x.jpg
expect2 x.jpg plot irradiance "$src/scenes/mouse4-lambert.toml" --out x.jpg
expect2 x.gif plot crlb "$src/scenes/mouse4.toml" --out x.gif
expect2 x.eps plot layout "$src/scenes/mouse4.toml" --out x.eps
expect2 noext plot layout "$src/scenes/mouse4.toml" --out noext
expect2 plots-jpg plot gap gap --format jpg --out-dir plots-jpg
expect2 pairs-jpg plot pairs gap --format jpg --out-dir pairs-jpg
expect2 f10.jpg paper fig10 --plot f10.jpg
expect2 f11.jpg paper fig11 --plot f11.jpg
expect2 f8.jpg paper fig8 --plot f8.jpg
expect2 s.jpg render "$src/scenes/mouse4.toml" --out s.jpg
expect2 s.svg render "$src/scenes/mouse4.toml" --out s.svg
expect2 rep report "$src/scenes/mouse4.toml" --out rep --figures pdf
echo "vector_plots: ok"
