#!/usr/bin/env bash
# The patched rapier3d in vendor/rapier3d is the crates.io release 0.36.1 with
# patches/rapier-multibody.diff applied (docs/PERFORMANCE.md, "The patched rapier").
#
# Usage: scripts/rapier-patch.sh check   # vendor/rapier3d == release + diff (CI runs this)
#        scripts/rapier-patch.sh write   # rewrite the diff from vendor/rapier3d after a change
#
# The release is fetched from static.crates.io (or taken from cargo's cache) and checked against
# the sha256 that crates.io publishes for it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

version=0.36.1
sha256=033e2edc815d61ab97bd74ed5d1cbea5ebe575218774a7cfedbd3551f0033317
diff_file=patches/rapier-multibody.diff
mode=${1:-check}

crate=.cache/rapier3d-$version.crate
if [ ! -f "$crate" ]; then
  mkdir -p .cache
  cached=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/rapier3d-$version.crate 2>/dev/null | head -1 || true)
  if [ -n "$cached" ]; then
    cp "$cached" "$crate.part"
  else
    curl -sSfL -o "$crate.part" "https://static.crates.io/crates/rapier3d/rapier3d-$version.crate"
  fi
  mv "$crate.part" "$crate"
fi
if ! echo "$sha256  $crate" | sha256sum --check --quiet; then
  echo "rapier-patch: $crate does not have the sha256 of rapier3d $version ($sha256)" >&2
  exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
tar xzf "$crate" -C "$work"
pristine=$work/rapier3d-$version

case "$mode" in
  check)
    (cd "$pristine" && git apply "$OLDPWD/$diff_file")
    if ! diff -r --exclude=target "$pristine" vendor/rapier3d >"$work/differences"; then
      echo "rapier-patch: vendor/rapier3d is not rapier3d $version + $diff_file:" >&2
      head -40 "$work/differences" >&2
      echo "(after changing vendor/rapier3d, run: scripts/rapier-patch.sh write)" >&2
      exit 1
    fi
    echo "rapier-patch: vendor/rapier3d is rapier3d $version + $diff_file"
    ;;
  write)
    # Two trees named a and b, compared without prefixes: the paths come out as a/src/... and
    # b/src/..., the form `git apply` takes in the crate's root. git diff --no-index exits 1
    # when the trees differ.
    cp -r vendor/rapier3d "$work/b"
    rm -rf "$work/b/target"
    mv "$pristine" "$work/a"
    mkdir -p patches
    (cd "$work" && { git diff --no-index --no-prefix a b || [ $? -eq 1 ]; }) |
      sed -e 's|^diff --git b/\(.*\) b/|diff --git a/\1 b/|' >"$work/out.diff"
    mv "$work/out.diff" "$diff_file"
    echo "rapier-patch: wrote $diff_file ($(grep -c '^diff --git' "$diff_file") files changed)"
    ;;
  *)
    echo "usage: scripts/rapier-patch.sh check|write" >&2
    exit 2
    ;;
esac
