#!/usr/bin/env bash
# The outputs of the glint commands on the shipped scenes, as "NAME SHA256" lines:
#   tests/app/cli_outputs.sh GLINT_EXE SOURCE_DIR WORK_DIR > manifest
# tests/app/cli_same_outputs.sh compares them with tests/data/cli-outputs.sha256, the
# manifest recorded by the command line before the studies moved into their library (the
# move changed no byte), re-recorded only for outputs whose content was meant to change:
# crlb.csv (GDOP always, the note column, the bound from the QR factor of J), layout
# analyze/optimize and fig10 (that CRLB; the identifiability of the layout), check's stdout
# (its identifiability lines), simulate's meta.json (its non-finite scope, its estimator key), the gap summaries (the gain setting, the estimator, each entry's status
# counts, the status named in an empty row, the scene's length_unit), the calibrated models (their gain) and selig's estimates
# (its eigenproblem in units of the array's size: on ideal readings 10x closer to the point,
# Methods.ArraysOfAnySizeLocateToTheSameRelativeAccuracy). Wall times and dates are the only parts left out (meta.json's
# "date", the lines that report seconds).
set -euo pipefail
glint=$1
src=$2
w=$3
rm -rf "$w"
mkdir -p "$w"
cd "$w"
# Relative paths: the files name the scene as given, and the hand by its asset path.
ln -s "$src/scenes" scenes
ln -s "${GLINT_ASSETS:-$src/assets}" assets
export GLINT_ASSETS=assets
q=--quiet

sum() {  # NAME FILE
  printf '%s %s\n' "$1" "$(sha256sum < "$2" | cut -d' ' -f1)"
}
meta() {  # NAME FILE: meta.json without its date
  printf '%s %s\n' "$1" "$(grep -v '"date"' "$2" | sha256sum | cut -d' ' -f1)"
}
out() {  # NAME COMMAND...: stdout, without lines that report wall time
  local name=$1
  shift
  printf '%s %s\n' "$name" "$("$@" 2>/dev/null | grep -v -E ' s tracing|positions/s| s for the eq\. 9|s, [0-9.e+-]+ positions/s' | sha256sum | cut -d' ' -f1)"
}

m4=scenes/mouse4.toml
lam=scenes/mouse4-lambert.toml
hand=scenes/hand-left.toml

# simulate: ideal sum (000 Table II), ideal product, the ray tracer (mirror, Lambert + noise, hand).
"$glint" simulate "$m4" --out sim-sum $q >/dev/null
sum simulate-mouse4-sum/measurements.csv sim-sum/measurements.csv
meta simulate-mouse4-sum/meta.json sim-sum/meta.json
"$glint" simulate "$m4" --model ideal-product --out sim-prod $q >/dev/null
sum simulate-mouse4-product/measurements.csv sim-prod/measurements.csv
"$glint" simulate "$m4" --model raytrace --out sim-rt $q >/dev/null
sum simulate-mouse4-raytrace/measurements.csv sim-rt/measurements.csv
meta simulate-mouse4-raytrace/meta.json sim-rt/meta.json
"$glint" simulate "$lam" --model raytrace --set simulation.samples=4000 --out sim-lam $q >/dev/null
sum simulate-lambert/measurements.csv sim-lam/measurements.csv
meta simulate-lambert/meta.json sim-lam/meta.json
"$glint" simulate "$hand" --set simulation.samples=3000 --out sim-hand $q >/dev/null
sum simulate-hand/measurements.csv sim-hand/measurements.csv
meta simulate-hand/meta.json sim-hand/meta.json
"$glint" simulate "$hand" --model raytrace --set simulation.samples=2000 --out sim-hand-rt $q >/dev/null
sum simulate-hand-raytrace/measurements.csv sim-hand-rt/measurements.csv
meta simulate-hand-raytrace/meta.json sim-hand-rt/meta.json
"$glint" simulate "$m4" --set 'positions.grid={min=[2.0,2.0,1.0],max=[9.0,9.0,6.0],steps=[8,8,6]}' --out sim-grid $q >/dev/null
sum simulate-mouse4-grid/measurements.csv sim-grid/measurements.csv

# localize: every method on the ideal sweep, the product model, the ellipsoids, noisy readings.
"$glint" localize "$m4" --measurements sim-grid/measurements.csv --out est-grid.csv >/dev/null
sum localize-grid/estimates.csv est-grid.csv
"$glint" localize "$m4" --measurements sim-sum/measurements.csv --out est-sum.csv --ellipsoids ell.csv >/dev/null
sum localize-sum/estimates.csv est-sum.csv
sum localize-sum/ellipsoids.csv ell.csv
"$glint" localize "$m4" --measurements sim-grid/measurements.csv --noise rel=0.01 --method hanebeck --out est-h.csv --ellipsoids ell2.csv >/dev/null
sum localize-grid-hanebeck/estimates.csv est-h.csv
sum localize-grid-hanebeck/ellipsoids.csv ell2.csv
"$glint" localize "$lam" --measurements sim-lam/measurements.csv --column measured --noise rel=0.02 --method hanebeck --out est-h2.csv --ellipsoids ell3.csv >/dev/null
sum localize-lambert-hanebeck/ellipsoids.csv ell3.csv
"$glint" localize "$m4" --measurements sim-prod/measurements.csv --model product --method ml --out est-prod.csv >/dev/null
sum localize-product/estimates.csv est-prod.csv
"$glint" localize "$lam" --measurements sim-lam/measurements.csv --column measured --out est-lam.csv >/dev/null
sum localize-lambert-measured/estimates.csv est-lam.csv
"$glint" localize "$m4" --measurements sim-rt/measurements.csv --gain 1e-6 --noise rel=0.02 --out est-rt.csv >/dev/null
sum localize-raytrace-known-gain/estimates.csv est-rt.csv

# crlb
"$glint" crlb "$m4" --out crlb.csv >/dev/null
sum crlb-mouse4/crlb.csv crlb.csv
"$glint" crlb "$m4" --set 'positions.grid={min=[2.0,2.0,1.0],max=[9.0,9.0,6.0],steps=[4,4,3]}' --gain known --model product --noise abs=1e-9 --out crlb2.csv >/dev/null
sum crlb-mouse4-grid/crlb.csv crlb2.csv

# calibrate (both forms) and gap (with the calibrated localiser); the Lambert ball too.
"$glint" calibrate "$m4" --out cal/model.json $q >/dev/null
sum calibrate-mouse4/model.json cal/model.json
"$glint" calibrate "$m4" --form parametric --out cal/param.json $q >/dev/null
sum calibrate-mouse4-parametric/model.json cal/param.json
"$glint" gap "$m4" --calibrated cal/model.json --out gap-m4 $q >/dev/null
for f in gap.csv gap.npy pairs.csv summary.json summary.md; do sum "gap-mouse4/$f" "gap-m4/$f"; done
"$glint" localize "$m4" --measurements sim-rt/measurements.csv --model cal/model.json --out est-cal.csv >/dev/null
sum localize-calibrated/estimates.csv est-cal.csv
"$glint" gap "$lam" --set simulation.samples=2000 --methods selig,ml,spheroid --models sum --out gap-lam $q >/dev/null
for f in gap.csv gap.npy pairs.csv summary.json summary.md; do sum "gap-lambert/$f" "gap-lam/$f"; done
"$glint" gap "$hand" --set simulation.samples=1500 --set 'gap.grid={min=[5.0,5.5,9.0],max=[6.0,6.5,12.0],steps=[2,2,2]}' --out gap-hand $q >/dev/null
for f in gap.csv gap.npy pairs.csv summary.json summary.md; do sum "gap-hand/$f" "gap-hand/$f"; done

# layout
"$glint" layout analyze "$m4" --out lay >/dev/null 2>&1
for f in centres.csv layout.csv layout.npy analysis.json; do sum "layout-analyze/$f" "lay/$f"; done
out layout-optimize/stdout "$glint" layout optimize "$m4" --board "0,0;12,0;12,12;0,12" --restarts 1 --max-evaluations 60 \
  --global-evaluations 200 --out opt.toml
sum layout-optimize/opt.toml opt.toml

# check, mesh, paper
out check-mouse4/stdout "$glint" check "$m4"
out check-hand/stdout "$glint" check "$hand"
"$glint" mesh sphere --level 2 --out s.obj >/dev/null
sum mesh-sphere/s.obj s.obj
out paper-table1/stdout "$glint" paper table1
out paper-fig5/stdout "$glint" paper fig5
out paper-fig8/stdout "$glint" paper fig8 --out fig8
for f in fig8_grid.npy fig8_normal.npy fig8.json; do sum "paper-fig8/$f" "fig8/$f"; done
out paper-fig10/stdout "$glint" paper fig10 --out fig10
sum paper-fig10/fig10.json fig10/fig10.json
out paper-hanebeck/stdout "$glint" paper hanebeck --trials 500

# pictures
"$glint" render "$m4" --out r.png --width 320 --height 240 >/dev/null
sum render-mouse4/r.png r.png
"$glint" render "$m4" --out r2.png --width 320 --height 240 --show all >/dev/null
sum render-mouse4-overlays/r.png r2.png
"$glint" plot layout "$m4" --out pl.png --size 400x300 >/dev/null
sum plot-layout/pl.png pl.png
"$glint" plot intensity "$m4" --out pi.png --size 400x300 --grid 21 >/dev/null
sum plot-intensity/pi.png pi.png
"$glint" plot gap gap-m4 --out-dir pg >/dev/null
for f in gap-map.png gap-hist.png gap-bias.png gap-cdf.png; do sum "plot-gap/$f" "pg/$f"; done
