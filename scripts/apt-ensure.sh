#!/usr/bin/env bash
# Installs Debian packages a set-up script needs, once: sourced by setup-viewer.sh and
# setup-mpi.sh, which call `apt_ensure TAG HINT [--check] -- PACKAGE...`. No-op when every
# package is installed; `--check` only reports; APT_NO_RECOMMENDS=1 skips recommendations; without root (and no sudo) or without
# apt-get it prints what to install (HINT says it for other systems) and returns 0.
apt_ensure() {
  local tag=$1 hint=$2 check=""
  shift 2
  if [ "${1:-}" = "--check" ]; then check=1; shift; fi
  [ "${1:-}" = "--" ] && shift
  local pkgs=("$@") missing=() p
  for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "$tag: ok (${pkgs[*]} installed)"
    return 0
  fi
  if [ -n "$check" ]; then
    echo "$tag: missing ${missing[*]}" >&2
    return 1
  fi
  if ! command -v apt-get >/dev/null; then
    echo "$tag: no apt-get; $hint (missing: ${missing[*]})" >&2
    return 0
  fi
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then sudo="sudo"; else
      echo "$tag: not root and no sudo; run: apt-get install -y ${missing[*]}" >&2
      return 0
    fi
  fi
  echo "$tag: installing ${missing[*]}"
  $sudo apt-get update -qq
  local flags=(-y -qq)
  [ -n "${APT_NO_RECOMMENDS:-}" ] && flags+=(--no-install-recommends)
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install "${flags[@]}" "${missing[@]}" >/dev/null
  echo "$tag: ok"
}
