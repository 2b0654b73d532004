#!/usr/bin/env bash
# Installs a glint build into a fresh prefix and uses it as a user would:
#   tests/consumer/run.sh BUILD_DIR SOURCE_DIR [CXX_FLAGS]
# a C++ consumer configured with find_package(glint) builds and runs a simulation; the
# installed `glint` runs; the installed Python package imports and simulates.
set -euo pipefail
build=$1
src=$2
flags=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
cmake -S "$src/tests/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS=$flags" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer" "$prefix/share/glint/scenes/mouse4.toml"
"$prefix/bin/glint" --version
"$prefix/bin/glint" simulate "$prefix/share/glint/scenes/mouse4.toml" --out "$work/sim" --quiet
# The plugins (OpenGL, assimp) come from the prefix, not the build tree.
LD_DEBUG=files "$prefix/bin/glint" render "$prefix/share/glint/scenes/mouse4.toml" --out "$work/snap.png" --width 64 --height 48 \
  2>"$work/render.log" >/dev/null
grep -q "file=$prefix/[^ ]*/libglint_render_gl.so .*dynamically loaded" "$work/render.log" ||
  { echo "consumer: the installed glint did not load the installed OpenGL plugin" >&2; grep libglint_render_gl "$work/render.log" >&2; exit 1; }
LD_DEBUG=files "$prefix/bin/glint" mesh sphere --out "$work/ball.obj" 2>"$work/mesh.log" >/dev/null
grep -q "file=$prefix/[^ ]*/libglint_scenes_assimp.so .*dynamically loaded" "$work/mesh.log" ||
  { echo "consumer: the installed glint did not load the installed assimp plugin" >&2; grep libglint_scenes_assimp "$work/mesh.log" >&2; exit 1; }
site=$(find "$prefix" -type d -name site-packages | head -1)
if [ -n "$site" ]; then
  # A sanitized build's module needs its runtime first (GLINT_PY_PRELOAD, set by ctest).
  PYTHONPATH=$site LD_PRELOAD=${GLINT_PY_PRELOAD:-} /usr/bin/python3 -c "
import glint, sys
assert glint.__file__.startswith('$prefix'), glint.__file__
s = glint.Scene.load('$prefix/share/glint/scenes/mouse4.toml').simulate()
print('python: glint', glint.__version__, 'from', glint.__file__, 'P(F1 -> F2) =', s.power[0, 0, 1])
"
fi
echo "consumer: the installed package works"
