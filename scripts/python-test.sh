#!/usr/bin/env bash
# The Python package's tests: installs the package (`pip install ./python`) into a virtual
# environment under the target directory, with pytest, pandas, tqdm and matplotlib (for
# examples/python/quantizers.py), builds the command
# line and examples/custom_quantizer.rs that the tests compare against, and runs pytest on
# python/tests. Arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

target="${CARGO_TARGET_DIR:-$PWD/target}"
venv="$target/python-venv"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
  if ! "$python" -m venv "$venv" 2>/dev/null; then
    # Debian's python3 keeps venv in its own package.
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
      python3-venv >/dev/null
    rm -rf "$venv"
    "$python" -m venv "$venv"
  fi
fi
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q pytest pandas tqdm matplotlib
"$venv/bin/python" -m pip install -q ./python
cargo build --release --bin geokeep --example custom_quantizer
"$venv/bin/python" -m pytest python/tests -q "$@"
