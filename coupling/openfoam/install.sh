#!/usr/bin/env bash
# Installs what the CFD-DEM coupling needs on Debian bookworm (run as root or with sudo):
#   1. Debian's OpenFOAM 1912 (binaries and libraries; about 420 MB) and flex;
#   2. OpenFOAM's headers and wmake, which the binary packages do not ship, from Debian's
#      source package (45 MB), fetched through a private APT configuration (the system's
#      sources are not changed) and unpacked under coupling/openfoam/.openfoam-src;
#      wmake's tools are built and the lnInclude links made; nothing of OpenFOAM is rebuilt;
#   3. libtalus_cfd.so (cargo build --release -p talus-cfd);
#   4. the project's solver, when coupling/openfoam/solver exists (wmake).
# Idempotent: every step that is done already is skipped, so a second run takes seconds.
# Afterwards: source coupling/openfoam/env.sh (WM_PROJECT_DIR and the build variables).
# Usage: coupling/openfoam/install.sh [--no-apt]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
src="$here/.openfoam-src"
apt=1
[ "${1:-}" = "--no-apt" ] && apt=0
sudo_=""
[ "$(id -u)" -eq 0 ] || sudo_="sudo"

say() { printf 'install.sh: %s\n' "$*"; }

# 1. binaries
if ! command -v pimpleFoam >/dev/null 2>&1 || ! command -v flex >/dev/null 2>&1 || ! command -v python3 >/dev/null 2>&1; then
  [ $apt -eq 1 ] || { say "OpenFOAM is missing and --no-apt was given"; exit 2; }
  say "installing Debian's openfoam and flex"
  pkgs="openfoam flex g++ make python3"
  # shellcheck disable=SC2086
  $sudo_ apt-get install -y --no-install-recommends $pkgs >/dev/null 2>&1 \
    || { $sudo_ apt-get update -qq && $sudo_ apt-get install -y --no-install-recommends $pkgs >/dev/null; }
fi
say "OpenFOAM: $(dpkg-query -W -f '${Version}' openfoam 2>/dev/null || echo '?')"

# 2. headers and wmake from the source package
if [ ! -f "$src/.done" ]; then
  mkdir -p "$src/apt/lists/partial" "$src/apt/sources.d"
  # the system's deb line for the main archive, as deb-src
  uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  suite=$(awk '/^Suites:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  uri=${uri:-http://deb.debian.org/debian}; suite=${suite:-bookworm}
  cat > "$src/apt/sources.d/src.sources" <<SRC
Types: deb-src
URIs: $uri
Suites: $suite
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  cat > "$src/apt/apt.conf" <<CONF
Dir::Etc::sourcelist "/dev/null";
Dir::Etc::sourceparts "$src/apt/sources.d";
Dir::State::Lists "$src/apt/lists";
CONF
  say "fetching Debian's openfoam source package"
  APT_CONFIG="$src/apt/apt.conf" apt-get update -qq
  (cd "$src" && APT_CONFIG="$src/apt/apt.conf" apt-get source --download-only -qq openfoam)
  tarball=$(ls "$src"/openfoam_*.orig.tar.* | head -1)
  say "unpacking $(basename "$tarball")"
  tar -xf "$tarball" -C "$src"
  tree=$(find "$src" -maxdepth 1 -mindepth 1 -type d -name 'OpenFOAM*' -o -maxdepth 1 -mindepth 1 -type d -name 'openfoam*' | head -1)
  ln -sfn "$tree" "$src/tree"
  touch "$src/.done"
fi
tree="$src/tree"

# the build configuration of Debian's packages (debian/rules)
cat > "$here/env.sh" <<ENV
# sourced by the coupling's build and run scripts (written by install.sh)
export WM_PROJECT=OpenFOAM WM_PROJECT_VERSION=v1912
export WM_PROJECT_DIR=/usr/share/openfoam
export WM_DIR="$tree/wmake"
export WM_ARCH=linux64 WM_COMPILER=Gcc WM_COMPILER_TYPE=system WM_PRECISION_OPTION=DP
export WM_LABEL_SIZE=32 WM_COMPILE_OPTION=Opt WM_OPTIONS=linux64GccDPInt32Opt WM_MPLIB=SYSTEMOPENMPI
export WM_ARCH_OPTION=64 WM_LABEL_OPTION=Int32 WM_CC=gcc WM_CXX=g++
export FOAM_SRC="$tree/src" LIB_SRC="$tree/src" FOAM_LIBBIN=/usr/lib
export FOAM_USER_APPBIN="$here/bin" FOAM_USER_LIBBIN="$here/lib"
export TALUS_CFD_LIB="$root/target/release" TALUS_CFD_INCLUDE="$root/crates/talus-cfd/include"
export PATH="\$WM_DIR:\$FOAM_USER_APPBIN:\$PATH"
export LD_LIBRARY_PATH="\$TALUS_CFD_LIB:\$FOAM_USER_LIBBIN\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
ENV
# shellcheck disable=SC1091
. "$here/env.sh"

if [ ! -f "$src/.wmake-done" ] || [ ! -x "$tree/platforms/tools/linux64Gcc/wmkdepend" ]; then
  say "building wmake's tools and the lnInclude links"
  (cd "$tree/wmake/src" && WM_PROJECT_DIR="$tree" make -s >/dev/null)
  for d in OpenFOAM OSspecific/POSIX finiteVolume meshTools fvOptions; do
    (cd "$tree/src/$d" && "$WM_DIR/wmakeLnInclude" -u . >/dev/null 2>&1)
  done
  touch "$src/.wmake-done"
fi

# 3. the coupling library
say "building libtalus_cfd.so"
(cd "$root" && cargo build --release --quiet -p talus-cfd)

# 4. the applications (apps/: the solver pimpleTalusFoam, talusLambda)
for app in "$here"/apps/*/; do
  [ -d "$app" ] || continue
  say "building $(basename "$app")"
  mkdir -p "$here/bin" "$here/lib"
  (cd "$app" && WM_PROJECT_DIR="$tree" wmake >/dev/null)
done
say "done; source coupling/openfoam/env.sh before building or running a coupled case"
