#!/usr/bin/env bash
# Regenerates tests/data/viewer/reference.png, the picture viewer.chromium compares with, after
# an intended change to the viewer or the fixture. Look at the new picture before committing it.
#   bash tests/viewer/update_reference.sh [BUILD_DIR]     (default: build)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
cmake --build "$build" --target viewer_make_fixture_page -j "${JOBS:-2}"
fixture="$(find "$build" -name viewer_make_fixture_page -type f -perm -u+x | head -n 1)"
if [ -z "$fixture" ]; then
  echo "update_reference.sh: viewer_make_fixture_page not found in $build" >&2
  exit 1
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$fixture" "$work/plan.html"
node "$root/tests/viewer/check_page.mjs" --page "$work/plan.html" --viewer-dir "$root/bindings/viewer" \
  --reference "$root/tests/data/viewer/reference.png" --out "$work" --update-reference
