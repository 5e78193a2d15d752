"""Every command line on output it cannot write: a full disk (/dev/full) is one line `error: …`
and exit 2, a reader that goes away (`| head`) ends the command quietly with exit 0, and a
terminal that cannot show λ or − gets escapes, never a traceback."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import model_files
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "tests" / "data" / "eliminate_example.json"
FULL = Path("/dev/full")
pytestmark = pytest.mark.slow  # (a subprocess per test; the table test regenerates the code)


@pytest.fixture(scope="module")
def commands(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[str]]:
    model = tmp_path_factory.mktemp("colmap")
    model_files.write_colmap(model, model_files.scene(views=12))
    py = sys.executable
    return {
        "verdicts": [py, "-m", "derivations", "--json"],
        "eliminate": [py, "-m", "derivations", "eliminate", "--method", "sylvester",
                      "--points", str(EXAMPLE)],
        "solve": [py, "-m", "resection", "solve", str(ROOT / "examples" / "eight_points.txt")],
        "model": [py, "-m", "resection", "model", "--json", str(model)],
        "bench": [py, "-m", "resection.bench", "-n", "300", "--single", "5"],
    }  # fmt: skip


@pytest.mark.skipif(not FULL.exists(), reason="no /dev/full on this operating system")
@pytest.mark.parametrize("name", ["verdicts", "eliminate", "solve", "model", "bench"])
def test_a_full_disk_is_one_line_and_exit_2(commands: dict, name: str) -> None:
    with FULL.open("w") as full:
        run = subprocess.run(commands[name], stdout=full, stderr=subprocess.PIPE, text=True)
    assert run.returncode == 2, run.stderr
    assert run.stderr == "error: cannot write the output: No space left on device\n"


@pytest.mark.parametrize("name", ["verdicts", "eliminate", "solve", "model", "bench"])
def test_a_reader_that_goes_away_ends_the_command_quietly(commands: dict, name: str) -> None:
    # the reader is gone before the first write (the outputs are smaller than a pipe's buffer,
    # so a reader leaving after a byte would never be noticed): every write is EPIPE
    read, write = os.pipe()
    os.close(read)
    proc = subprocess.Popen(commands[name], stdout=write, stderr=subprocess.PIPE)
    os.close(write)
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0, err
    assert "Traceback" not in err and "Exception ignored" not in err


def test_an_ascii_terminal_gets_the_same_json_and_an_escaped_table() -> None:
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    want = subprocess.run([sys.executable, "-m", "derivations", "--json"], capture_output=True,
                          text=True, encoding="utf-8", check=True).stdout  # fmt: skip
    got = subprocess.run([sys.executable, "-m", "derivations", "--json"], capture_output=True,
                         env=env, check=True).stdout  # fmt: skip
    assert got.isascii() and json.loads(got) == json.loads(want)
    table = subprocess.run([sys.executable, "-m", "derivations", "--check"], capture_output=True,
                           env=env, check=False)  # fmt: skip
    assert table.returncode == 0 and table.stdout.isascii(), table.stderr
    assert b"\\u2212" in table.stdout and b"Traceback" not in table.stderr
