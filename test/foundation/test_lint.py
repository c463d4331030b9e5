"""Lint and docstring checks (ruff, configured in ruff.toml to the ament conventions)."""

import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_ruff_check_passes():
    ruff = shutil.which('ruff')
    if ruff is None:
        pytest.fail('ruff is not installed: run scripts/setup_env.sh (requirements/test.txt)')
    out = subprocess.run([ruff, 'check', '--no-cache', '.'], cwd=ROOT, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stdout + out.stderr
