"""Lint tier: flake8 rules (pycodestyle + pyflakes, 99 columns) via ruff."""
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _ruff():
    exe = Path(sys.executable).with_name('ruff')
    return str(exe) if exe.exists() else shutil.which('ruff')


def test_flake8_rules_pass():
    ruff = _ruff()
    if ruff is None:
        pytest.skip('ruff is not installed (it is in requirements.txt)')
    result = subprocess.run([ruff, 'check', '--no-cache', '--config', str(ROOT / '.ruff.toml'),
                             str(ROOT)], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
