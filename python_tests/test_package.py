"""Packaging: version single-sourced from Cargo, typing marker and stubs shipped."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import crrt


def test_version_comes_from_cargo(root: Path):
    text = (root / "Cargo.toml").read_text()
    m = re.search(r'\[workspace\.package\][^\[]*?version\s*=\s*"([^"]+)"', text, re.S)
    assert m, "workspace version not found"
    assert crrt.__version__ == m.group(1)
    assert crrt._crrt.__version__ == crrt.__version__


def test_typing_files_ship_with_the_package():
    pkg = Path(crrt.__file__).parent
    assert (pkg / "py.typed").exists()
    assert (pkg / "_crrt.pyi").exists()


def test_exception_hierarchy():
    assert issubclass(crrt.InputError, crrt.CrrtError)
    assert issubclass(crrt.InputError, ValueError)
    assert issubclass(crrt.MapError, crrt.InputError)
    assert issubclass(crrt.NoSolutionError, crrt.CrrtError)
    assert not issubclass(crrt.NoSolutionError, ValueError)
    for cls in (crrt.CrrtError, crrt.InputError, crrt.MapError, crrt.NoSolutionError):
        assert cls.__module__ == "crrt"
        assert cls.__doc__


def test_import_does_not_need_matplotlib():
    code = (
        "import sys, crrt, crrt.plot; "
        "assert 'matplotlib' not in sys.modules, 'crrt imported matplotlib eagerly'; "
        "assert crrt.plot.map is crrt.__getattr__('plot').map"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_package_docstring_example_runs():
    import doctest

    failed, attempted = doctest.testmod(crrt, verbose=False)
    assert attempted > 0 and failed == 0
