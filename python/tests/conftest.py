"""Shared fixtures: where the reference data is, and whether optional packages are present.

A test that needs something outside the package (``../shared``, ``overcooked_ai``, gymnasium,
pettingzoo) skips with the reason on a laptop and fails when ``CI`` is set.
"""

import os
import pathlib
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SOURCE = REPO / "python"

# The tests are of the installed package, never the source tree (which has no `_native`): drop
# python/ from the import path, whatever directory pytest was started in.
sys.path[:] = [
    p for p in sys.path if pathlib.Path(p or os.getcwd()).resolve() != SOURCE.resolve()
]
import coach_kitchen  # noqa: E402

if pathlib.Path(coach_kitchen.__file__).resolve().parent == (SOURCE / "coach_kitchen").resolve():
    raise ImportError(
        "coach_kitchen was imported from the source tree; install it (pip install ./python) and "
        "run pytest from outside python/"
    )
SHARED = pathlib.Path(os.environ.get("COACH_SHARED", REPO.parent / "shared"))


def need(ok, why):
    """Skips (or fails under CI) unless ``ok``."""
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{why} (CI is set, so this is a failure)")
    pytest.skip(why)


def need_module(name):
    """Imports ``name`` or skips (fails under CI)."""
    try:
        return __import__(name)
    except ImportError as e:
        need(False, f"{name} is not installed ({e}); pip install -r python/requirements-test.txt")


@pytest.fixture
def oracle_dir():
    d = SHARED / "reference" / "overcooked_ai" / "oracle"
    need(d.is_dir(), f"reference data not found at {d} (the recordings kept in ../shared)")
    return d


@pytest.fixture
def reference_layouts():
    d = SHARED / "reference" / "overcooked_ai" / "layouts"
    need(d.is_dir(), f"reference layouts not found at {d}")
    return d
