#!/usr/bin/env bash
# Which heavy libraries a command maps: `glint check` of a scene without meshes maps neither
# assimp nor OSMesa (nor OSMesa's LLVM); a mesh scene maps assimp through its plugin and not
# OSMesa; `glint render` maps OSMesa through its plugin. The dynamic loader's own record
# (LD_DEBUG=files) is the evidence, not timing.
#   tests/app/plugins_loaded.sh GLINT SOURCE_DIR
set -euo pipefail
glint=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
loaded() {  # loaded LOG NAME: did the loader open a file whose name contains NAME?
  grep -E "file=[^ ]*$2" "$1" | grep -q -E "generating link map|needed by|dynamically loaded"
}
expect() {  # expect LOG NAME yes|no WHAT
  if loaded "$1" "$2"; then got=yes; else got=no; fi
  if [ "$got" != "$3" ]; then echo "FAIL: $4: $2 loaded=$got, expected $3"; fail=1; else echo "ok: $4: $2 loaded=$got"; fi
}
LD_DEBUG=files "$glint" check "$src/scenes/mouse4.toml" >/dev/null 2>"$work/check.log"
expect "$work/check.log" libOSMesa no "glint check mouse4"
expect "$work/check.log" libLLVM no "glint check mouse4"
expect "$work/check.log" libassimp no "glint check mouse4"
expect "$work/check.log" libglint_scenes.so yes "glint check mouse4 (control: the loader log is read)"

LD_DEBUG=files "$glint" check "$src/scenes/hand-left.toml" >/dev/null 2>"$work/hand.log"
expect "$work/hand.log" libglint_scenes_assimp yes "glint check hand-left (a mesh)"
expect "$work/hand.log" libassimp yes "glint check hand-left (a mesh)"
expect "$work/hand.log" libOSMesa no "glint check hand-left (a mesh)"

LD_DEBUG=files "$glint" render "$src/scenes/mouse4.toml" --out "$work/s.png" --width 64 --height 48 >/dev/null 2>"$work/render.log"
expect "$work/render.log" libglint_render_gl yes "glint render"
expect "$work/render.log" libOSMesa yes "glint render"
[ -s "$work/s.png" ] || { echo "FAIL: glint render wrote no picture"; fail=1; }
exit $fail
