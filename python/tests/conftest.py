"""Shared fixtures: the repository root and the `deorbit` binary the Python results are compared
with (`target/debug/deorbit`, built by `cargo build --bin deorbit` or `cargo test`; `DEORBIT_BIN`
overrides, e.g. with `target/release/deorbit`)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("DEORBIT_BIN", ROOT / "target" / "debug" / "deorbit"))
    if not path.exists():
        raise RuntimeError(
            f"{path} is missing: run `cargo build --bin deorbit` first (the tests compare with it)"
        )
    return path


def run_cli(cli: pathlib.Path, *args: str) -> subprocess.CompletedProcess:
    out = subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return out
