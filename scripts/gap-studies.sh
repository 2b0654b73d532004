#!/usr/bin/env bash
# The gap studies of docs/gap.md: every shipped study scene through `glint gap`, the diffuse
# and glossy ones also through `glint calibrate` and `glint gap --calibrated`, and the sphere
# radius sweep. Writes out/studies/<study>/ and out/studies/README.md (all summary tables).
# About 3 minutes on two cores (the hand poses included) after the build (scripts/demo.sh or scripts/test.sh builds).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
glint="${GLINT:-$root/build/app/glint}"
[ -x "$glint" ] || { echo "gap-studies.sh: $glint not built (run scripts/demo.sh first)" >&2; exit 2; }
out="${1:-$root/out/studies}"
mkdir -p "$out"

study() {  # study NAME SCENE CALIBRATE(yes|no) [--set ...]
  local name=$1 scene=$2 calibrate=$3
  shift 3
  echo "== $name: $scene $*"
  mkdir -p "$out/$name"
  if [ "$calibrate" = yes ]; then
    "$glint" calibrate "$root/$scene" --out "$out/$name/model.json" --quiet "$@"
    "$glint" gap "$root/$scene" --out "$out/$name" --calibrated "$out/$name/model.json" --quiet "$@"
  else
    "$glint" gap "$root/$scene" --out "$out/$name" --quiet "$@"
  fi
}

study mouse4-mirror scenes/mouse4.toml yes
study mouse4-lambert scenes/mouse4-lambert.toml yes
study trapezoidal-cone scenes/trapezoidal-icositetrahedron.toml yes
study pentagonal-cone scenes/pentagonal-icositetrahedron.toml yes
study hand-left scenes/hand-left.toml yes
study mouse4-offset scenes/mouse4-offset.toml yes
# Accuracy against ball size (000 Section X.B): 1 mm to 2 cm, mirror and matt, the sweep
# raised to z >= 3 cm so that the largest ball clears the board.
for material in mirror lambert; do
  for r in 0.1 0.2 0.5 1.0 2.0; do
    study "radius-$material-$r" scenes/mouse4-lambert.toml no --set "object.radius=$r" --set "material.model=\"$material\"" \
      --set 'gap.grid={ min = [3.5, 3.5, 3.0], max = [7.5, 8.5, 6.0], steps = [5, 6, 4] }'
  done
done
# The same mirror balls seen by isotropic emitters and receivers (exponent 0): the object's
# own law, without the cos^m patterns.
for r in 0.1 0.2 0.5 1.0 2.0; do
  study "radius-mirror-isotropic-$r" scenes/mouse4-lambert.toml no --set "object.radius=$r" --set 'material.model="mirror"' \
    --set emitter.exponent=0 --set receiver.exponent=0 \
    --set 'gap.grid={ min = [3.5, 3.5, 3.0], max = [7.5, 8.5, 6.0], steps = [5, 6, 4] }'
done
# Hand poses (scenes/hand-poses.toml): calibrated once on the open hand, every named pose
# localised with that calibration and with the ideal models.
mkdir -p "$out/hand-poses"
"$glint" calibrate "$root/scenes/hand-poses.toml" --out "$out/hand-poses/open-model.json" --quiet
for pose in open fist point pinch flat; do
  study "hand-pose-$pose" scenes/hand-poses.toml no --set "object.pose=\"$pose\"" --calibrated "$out/hand-poses/open-model.json"
done

{
  echo "# glint gap studies"
  echo
  for d in "$out"/*/; do
    [ -f "$d/summary.md" ] || continue
    sed 's/^# Gap study:/## Gap study:/' "$d/summary.md"
    echo
  done
} > "$out/README.md"
echo "gap-studies.sh: $out/README.md"
