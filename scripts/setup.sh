#!/usr/bin/env bash
# Installs what geokeep needs beyond a Rust toolchain: HiGHS (built from source by highs-sys)
# needs cmake, a C++ compiler and libclang. Debian/Ubuntu; uses sudo when not root.
# Idempotent: does nothing when everything is present.
set -euo pipefail

# bindgen loads libclang.so / libclang-N.so (package libclang1-N); libclang-cpp is another
# library and does not count.
# (A loop over the globs, not `ls … | grep`: under `set -o pipefail` an unmatched glob made ls,
# and so the check, fail while libclang was there.)
have_libclang() {
  local f
  for f in /usr/lib/llvm-*/lib/libclang.so* /usr/lib/llvm-*/lib/libclang-[0-9]*.so* \
           /usr/lib/*/libclang.so* /usr/lib/*/libclang-[0-9]*.so*; do
    [ -e "$f" ] && return 0
  done
  return 1
}

missing=()
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
command -v c++ >/dev/null 2>&1 || missing+=(g++)
have_libclang || missing+=(libclang-dev)

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: cmake, c++ and libclang present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
