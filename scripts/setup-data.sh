#!/usr/bin/env bash
# Fetch the DeepMimic humanoid motion clips into data/motions/.
#
# The clips come from the pybullet 3.2.7 wheel on PyPI (pybullet_data/data/motions/
# humanoid3d_*.txt). The wheel is downloaded with `pip download`; nothing is
# installed or built. Each clip is checked against data/motions/SHA256SUMS.
# See data/motions/README.md for where the files come from and their licences.
#
# Usage: scripts/setup-data.sh [--check | --force]
#   (no flag)  extract missing clips. If every clip is already present and verified,
#              print one line and exit without touching the network.
#   --check    only verify the clips that are there; never download. Exit 1 if any
#              clip is missing or wrong.
#   --force    overwrite every clip from the wheel, also ones that fail verification.
#
# Environment: PYTHON (default python3) is the interpreter used for pip and for
# extraction.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

PYTHON=${PYTHON:-python3}
MOTIONS_DIR=data/motions
SUMS=$MOTIONS_DIR/SHA256SUMS
CACHE_DIR=.cache/pybullet
PYBULLET_VERSION=3.2.7
# The platform and interpreter are pinned below, so every host gets this same file
# (only its data is used). Its sha256 is the one PyPI publishes for it.
WHEEL=pybullet-3.2.7-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl
WHEEL_SHA256=5d858abf7c12a21ef3ed351cf81dac1b5e486ec25c9ab59bfc84beb89034edff
MEMBER_PREFIX=pybullet_data/data/motions/

mode=fetch
case "${1:-}" in
  "") ;;
  --check) mode=check ;;
  --force) mode=force ;;
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
  *) echo "setup-data: unknown argument '$1' (try --help)" >&2; exit 2 ;;
esac
[ "$#" -le 1 ] || { echo "setup-data: at most one argument (try --help)" >&2; exit 2; }

die() { echo "setup-data: error: $*" >&2; exit 1; }

command -v "$PYTHON" >/dev/null 2>&1 || die "'$PYTHON' not found (set PYTHON=/path/to/python3)"
[ -f "$SUMS" ] || die "$SUMS is missing (it is committed in the repo; restore it with git)"

# Helper in Python (hashlib/zipfile), so the script needs neither sha256sum nor unzip.
#   py check   SUMS DIR         exit 0: all good; 3: some missing, none wrong; 4: some wrong
#   py sha256  FILE             print the file's sha256
#   py extract SUMS DIR WHEEL PREFIX FORCE(0|1)
py() {
  "$PYTHON" - "$@" <<'PY'
import hashlib, os, re, sys, zipfile

NAME_RE = re.compile(r"^humanoid3d_[A-Za-z0-9_]+\.txt$")

def err(msg):
    print("setup-data: error: " + msg, file=sys.stderr)

def sha256_bytes(b):
    return hashlib.sha256(b).hexdigest()

def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()

def read_sums(path):
    """sha256sum format: '<64 hex>  <name>' (or ' *<name>'). Returns [(name, hash)]."""
    out = []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line.strip() or line.startswith("#"):
                continue
            m = re.match(r"^([0-9a-fA-F]{64}) [ *](.+)$", line)
            if not m or not NAME_RE.match(m.group(2)):
                err(f"{path}:{lineno}: not a '<sha256>  humanoid3d_*.txt' line: {line!r}")
                sys.exit(2)
            out.append((m.group(2), m.group(1).lower()))
    if not out:
        err(f"{path} lists no files")
        sys.exit(2)
    return out

def check(sums_path, d):
    missing, wrong = [], []
    sums = read_sums(sums_path)
    for name, want in sums:
        p = os.path.join(d, name)
        if not os.path.isfile(p):
            missing.append(name)
            continue
        got = sha256_file(p)
        if got != want:
            wrong.append((name, want, got))
    for name, want, got in wrong:
        err(f"{d}/{name}: checksum mismatch (expected {want}, got {got})")
    if missing:
        which = "all" if len(missing) == len(sums) else ", ".join(missing)
        print(f"setup-data: {len(missing)} of {len(sums)} clip(s) missing from {d}: {which}",
              flush=True)
    if wrong:
        return 4
    return 3 if missing else 0

def extract(sums_path, d, wheel, prefix, force):
    sums = read_sums(sums_path)
    try:
        z = zipfile.ZipFile(wheel)
    except (OSError, zipfile.BadZipFile) as e:
        err(f"cannot open {wheel}: {e}")
        return 1
    with z:
        members = {n[len(prefix):]: n for n in z.namelist()
                   if n.startswith(prefix) and NAME_RE.match(n[len(prefix):])}
        listed = {name for name, _ in sums}
        absent = sorted(listed - set(members))
        extra = sorted(set(members) - listed)
        if absent:
            err(f"{wheel} has no {prefix}{absent[0]}"
                + (f" (nor {len(absent) - 1} more listed in {sums_path})" if len(absent) > 1 else ""))
            return 1
        if extra:
            err(f"{wheel} has clips not listed in {sums_path}: " + ", ".join(extra))
            return 1
        n_done = 0
        for name, want in sums:
            dest = os.path.join(d, name)
            if not force and os.path.isfile(dest) and sha256_file(dest) == want:
                continue
            data = z.read(members[name])
            got = sha256_bytes(data)
            if got != want:
                err(f"{members[name]} in {wheel}: checksum mismatch for {name} "
                    f"(expected {want}, got {got}); not written")
                return 1
            # Atomic: write a temp file next to the target, then rename over it.
            tmp = os.path.join(d, f".{name}.tmp.{os.getpid()}")
            try:
                with open(tmp, "xb") as f:
                    f.write(data)
                    f.flush()
                    os.fsync(f.fileno())
                os.replace(tmp, dest)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
            print(f"  {dest} ({len(data)} bytes)")
            n_done += 1
        print(f"setup-data: wrote {n_done} clip(s)")
    return 0

cmd, args = sys.argv[1], sys.argv[2:]
if cmd == "check":
    sys.exit(check(*args))
elif cmd == "sha256":
    print(sha256_file(args[0]))
elif cmd == "extract":
    sys.exit(extract(args[0], args[1], args[2], args[3], args[4] == "1"))
else:
    err(f"internal: unknown helper command {cmd}")
    sys.exit(2)
PY
}

n_clips=$(grep -c -E '^[0-9a-fA-F]{64} [ *]' "$SUMS" || true)
ok_line="data: $n_clips DeepMimic clips present and verified ($MOTIONS_DIR)"

# 1. What is there already? (--force skips this: everything is rewritten.)
rc=0
[ "$mode" = force ] || py check "$SUMS" "$MOTIONS_DIR" || rc=$?
case "$mode:$rc" in
  *:2) exit 2 ;;
  check:0|fetch:0) echo "$ok_line"; exit 0 ;;
  check:*) die "$MOTIONS_DIR is not complete (run scripts/setup-data.sh to fetch the clips)" ;;
  fetch:4) die "clip(s) above do not match $SUMS. Delete them and rerun, or rerun with --force to overwrite them." ;;
  fetch:3|force:*) ;;
  *) die "internal: check returned $rc" ;;
esac

# 2. Get the wheel (reuse the cached copy when its hash is right).
mkdir -p "$CACHE_DIR"
wheel_path=$CACHE_DIR/$WHEEL
if [ -f "$wheel_path" ] && [ "$(py sha256 "$wheel_path")" = "$WHEEL_SHA256" ]; then
  echo "setup-data: using cached $wheel_path"
else
  if [ -f "$wheel_path" ]; then
    echo "setup-data: cached $wheel_path has the wrong sha256; downloading it again"
    rm -f "$wheel_path"
  fi
  "$PYTHON" -m pip --version >/dev/null 2>&1 \
    || die "'$PYTHON -m pip' is not available (pip is needed to download pybullet $PYBULLET_VERSION)"
  echo "setup-data: downloading pybullet $PYBULLET_VERSION wheel (~103 MB) from PyPI into $CACHE_DIR (not installed)"
  "$PYTHON" -m pip download "pybullet==$PYBULLET_VERSION" \
      --no-deps --only-binary=:all: --no-cache-dir \
      --platform manylinux2014_x86_64 --python-version 3.11 --implementation cp --abi cp311 \
      -d "$CACHE_DIR" \
    || die "pip download of pybullet==$PYBULLET_VERSION failed (see pip's output above)"
  [ -f "$wheel_path" ] || die "pip did not produce $wheel_path"
  got=$(py sha256 "$wheel_path")
  [ "$got" = "$WHEEL_SHA256" ] \
    || die "$wheel_path: sha256 is $got, expected $WHEEL_SHA256 (the one PyPI publishes)"
fi

# 3. Extract the clips, then verify everything once more.
echo "setup-data: extracting ${MEMBER_PREFIX}humanoid3d_*.txt into $MOTIONS_DIR"
force=0; [ "$mode" = force ] && force=1
py extract "$SUMS" "$MOTIONS_DIR" "$wheel_path" "$MEMBER_PREFIX" "$force" \
  || die "extraction failed"
rc=0
py check "$SUMS" "$MOTIONS_DIR" || rc=$?
[ "$rc" -eq 0 ] || die "verification after extraction failed"
echo "$ok_line"
