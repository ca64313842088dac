"""Shared fixtures: the CLI binary whose JSON the Python results must equal."""

import json
import os
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs `wheelspeed ARGS… --json` and returns the parsed JSON. The binary is
    `$WHEELSPEED_BIN` (set by `cargo xtask python-test`) or `wheelspeed` on the PATH."""
    binary = os.environ.get("WHEELSPEED_BIN") or shutil.which("wheelspeed")
    if not binary:
        pytest.fail("no wheelspeed CLI: run the tests through `cargo xtask python-test`, or set WHEELSPEED_BIN")

    def run(*args):
        out = subprocess.run([binary, *map(str, args), "--json"], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)

    return run
