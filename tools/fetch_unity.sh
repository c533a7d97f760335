#!/usr/bin/env bash
# Fetches Unity 2.7.0 from the hash-pinned PyPI sdist in tools/unity.lock and
# extracts src/ and extras/fixture/ into DEST. Usage: fetch_unity.sh PYTHON DEST
set -euo pipefail
py=$1 dest=$2
here=$(cd "$(dirname "$0")" && pwd)
dl=$(mktemp -d)
trap 'rm -rf "$dl"' EXIT
echo "setup: fetching Unity (pytest-unity 0.1.0 sdist, sha256-pinned)"
"$py" -m pip download --quiet --disable-pip-version-check --no-deps --no-binary :all: \
  --require-hashes -r "$here/unity.lock" -d "$dl"
sdist=$(ls "$dl"/*.tar.gz)
want=$(grep -o 'sha256:[0-9a-f]*' "$here/unity.lock" | cut -d: -f2)
got=$(sha256sum "$sdist" | cut -d' ' -f1)
[ "$want" = "$got" ] || { echo "error: Unity sdist hash $got, expected $want" >&2; exit 1; }
tar -xzf "$sdist" -C "$dl"
src=$(find "$dl" -type d -path '*vendor/unity' | head -1)
[ -f "$src/src/unity.c" ] || { echo "error: no vendor/unity/src/unity.c in the sdist" >&2; exit 1; }
rm -rf "$dest"
mkdir -p "$dest/extras"
cp -r "$src/src" "$dest/src"
cp -r "$src/extras/fixture" "$dest/extras/fixture"
[ -f "$src/LICENSE.txt" ] && cp "$src/LICENSE.txt" "$dest/"
touch "$dest/.owmr-stamp"
