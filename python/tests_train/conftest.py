"""The training tests' shared pieces: the `coach` binary, skipping (or failing under CI) without
the training venv's libraries."""

import os
import pathlib
import subprocess

import pytest


def need(ok, why):
    """Skips (or fails under CI) unless ``ok``."""
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{why} (CI is set, so this is a failure)")
    pytest.skip(why)


def need_module(name):
    try:
        return __import__(name)
    except ImportError as e:
        need(False, f"{name} is not installed ({e}); pip install -r python/requirements-train.txt")


@pytest.fixture
def coach_play(tmp_path):
    """Runs `coach play` with an `onnx:` agent beside greedy and returns the log's text; fails if
    coach refuses the file."""
    exe = os.environ.get("COACH_BIN")
    need(exe and pathlib.Path(exe).is_file(), f"COACH_BIN={exe!r} is not the coach binary")

    def play(model, layout="cramped_room", horizon=50):
        out = tmp_path / "game.jsonl"
        r = subprocess.run(
            [exe, "play", "--layout", layout, "--agents", f"onnx:{model},greedy", "--seed", "1",
             "--horizon", str(horizon), "--out", str(out)],
            capture_output=True, text=True,
        )
        assert r.returncode == 0, f"coach play refused {model}: {r.stderr}"
        return out.read_text()

    return play
