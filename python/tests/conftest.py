"""Shared fixtures: the repository's command-line binaries, built by scripts/python-test.sh."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def _binary(env: str, default: pathlib.Path) -> pathlib.Path:
    path = pathlib.Path(os.environ.get(env, default))
    if not path.is_file():
        pytest.fail(
            f"{path} is missing: build it with `cargo build --release --bin geokeep "
            f"--example custom_quantizer` (scripts/python-test.sh does), or set {env}"
        )
    return path


@pytest.fixture(scope="session")
def cli():
    """Runs the `geokeep` command line; returns its stdout."""
    binary = _binary("GEOKEEP_BIN", TARGET / "release" / "geokeep")

    def call(*args):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return call


@pytest.fixture(scope="session")
def custom_quantizer_example():
    """The path of the built `examples/custom_quantizer.rs`."""
    return _binary(
        "GEOKEEP_CUSTOM_QUANTIZER", TARGET / "release" / "examples" / "custom_quantizer"
    )
