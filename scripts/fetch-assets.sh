#!/usr/bin/env bash
# Fetch the built-in hand meshes (WebXR generic hands, MIT licence) into assets/.
# Source: the npm package @webxr-input-profiles/assets@1.0.20, fetched with `npm pack`,
# checked against a pinned sha256, then only the two meshes and the licence are kept.
# Does nothing when the files are already present.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/assets/hands"
pkg="@webxr-input-profiles/assets@1.0.20"
sha256="${GLINT_ASSETS_SHA256:-30df2a2268220fc0d0e034bed1550aabdd7a2500573c5216f64fc70d59c3d91e}"

if [ -f "$dest/left.glb" ] && [ -f "$dest/right.glb" ] && [ -f "$dest/LICENSE.md" ]; then
  exit 0
fi
command -v npm >/dev/null || { echo "fetch-assets: npm not found" >&2; exit 1; }

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "fetch-assets: npm pack $pkg"
( cd "$tmp" && npm pack --silent "$pkg" >/dev/null )
tarball="$(ls "$tmp"/*.tgz)"
got="$(sha256sum "$tarball" | cut -d' ' -f1)"
if [ "$got" != "$sha256" ]; then
  echo "fetch-assets: sha256 mismatch for $pkg: got $got, expected $sha256" >&2
  exit 1
fi
tar -xzf "$tarball" -C "$tmp" \
  package/dist/profiles/generic-hand/left.glb \
  package/dist/profiles/generic-hand/right.glb \
  package/LICENSE.md
mkdir -p "$dest.partial"
cp "$tmp/package/dist/profiles/generic-hand/left.glb" "$tmp/package/dist/profiles/generic-hand/right.glb" "$dest.partial/"
cp "$tmp/package/LICENSE.md" "$dest.partial/LICENSE.md"
rm -rf "$dest"
mv "$dest.partial" "$dest"
echo "fetch-assets: hands in $dest"
