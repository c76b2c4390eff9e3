#!/usr/bin/env bash
# Installs the Debian packages the project builds and tests with, when any is missing.
# Needs root (CI and the development machines run as root); without it, it only reports.
set -u
pkgs="libosmesa6-dev libccd-dev libsuitesparse-dev libpng-dev pkg-config gnuplot-nox libinih-dev clang-14 libclang-rt-14-dev cppcheck"
[ "${ASH_WITH_FFMPEG:-1}" = 1 ] && pkgs="$pkgs ffmpeg"
missing=""
for p in $pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "install-deps: missing:$missing"
if [ "$(id -u)" != 0 ]; then
  echo "install-deps: not root; install them with: apt-get install -y$missing" >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >/dev/null 2>&1 || apt-get update
apt-get install -y -qq --no-install-recommends $missing >/tmp/ash-apt.log 2>&1 || {
  echo "install-deps: apt-get install failed; see /tmp/ash-apt.log" >&2; tail -20 /tmp/ash-apt.log >&2; exit 1; }
echo "install-deps: installed:$missing"
