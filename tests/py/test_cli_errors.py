"""One error policy for every command: a one-line message, exit code 2 for bad input and 1 for a
failure while working, output paths checked before the work, nothing half-written."""

from __future__ import annotations

import argparse
import errno
import json
import os
import threading
from pathlib import Path

import pytest

from emonav import cli, io


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code = cli.main(args)
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    return code, err


def _sgan(path: Path, rows: list[str]) -> Path:
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["estimate", "--scene", "hotel", "--seed", "-1"], "argument --seed: expected a seed"),
        (["estimate", "--scene", "hotel", "--seed", str(2**70)], "--seed: expected a seed"),
        (["estimate", "--scene", "hotel", "--members", "100000000"], "members must be <= 1000000"),
        (["bench", "nav", "--scene", "hotel", "--gvo", "horizon=1e7"], "gvo horizon must be <= "),
        (["bench", "nav", "--scene", "hotel", "--gvo", "horizon=100"], "horizon must be <= 60 s"),
    ],
)  # fmt: skip
def test_bad_arguments_give_one_line_and_exit_2(
    args: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, err = _run(args, capsys)
    assert code == 2
    assert expected in err
    assert "Traceback" not in err


def test_an_output_path_is_checked_before_the_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A folder as --json, or a --plots folder under a file, is refused at once (before the
    estimator runs), naming the path."""
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "a_file").write_text("x")
    for flag, bad, why in [
        ("--json", tmp_path / "a_folder", "is a folder, not a file"),
        ("--json", tmp_path / "a_file" / "out.json", "cannot write into"),
        ("--plots", tmp_path / "a_file", "is not a folder"),
    ]:
        code, err = _run(["estimate", "--scene", "hotel", flag, str(bad)], capsys)
        assert code == 2, err
        assert f"argument {flag}" in err and why in err and err.count("\n") == 1


def test_a_fifo_as_scene_is_refused_instead_of_blocking(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = tmp_path / "scene.txt"
    os.mkfifo(fifo)
    result: list[tuple[int, str]] = []
    worker = threading.Thread(
        target=lambda: result.append(_run(["estimate", "--scene", str(fifo)], capsys))
    )
    worker.start()
    worker.join(timeout=20)
    if worker.is_alive():  # unblock the reader before failing
        with open(fifo, "w", encoding="utf-8"):
            pass
        worker.join()
        pytest.fail("a FIFO as --scene blocked")
    code, err = result[0]
    assert code == 2 and "is neither a regular file nor a folder" in err


@pytest.mark.parametrize(
    ("rows", "expected"),
    [
        (["0\t1\t1.0\t2.0"], "all of its rows are in one frame; a scene needs two"),
        (["0\t1\t1.0\t2.0", "10\t1e19\t1.1\t2.0"], "line 2: pedestrian id 1e+19 is beyond ±2**53"),
        (["0\t1\t1.0\t2.0", "1e300\t1\t1.1\t2.0"], "line 2: frame 1e+300 is beyond ±2**53"),
        (["0\t1\t1.0\t2.0", "10\t1\t1e300\t2.0"], "line 2: position (1e+300, 2) is outside"),
    ],
)  # fmt: skip
def test_a_bad_scene_file_is_named_with_its_line(
    tmp_path: Path, rows: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = _sgan(tmp_path / "bad.txt", rows)
    for command in (["estimate", "--scene", str(scene)], ["bench", "nav", "--scene", str(scene)]):
        code, err = _run(command, capsys)
        assert code == 2, err
        assert str(scene) in err and expected in err and err.count("\n") == 1


def test_failures_while_working_exit_1_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    def disk_full(_: argparse.Namespace) -> int:
        raise OSError(errno.ENOSPC, "No space left on device", "report.json")

    def robot_gone(_: argparse.Namespace) -> int:
        raise RuntimeError("the robot stopped answering\nafter 3 tries")

    def interrupted(_: argparse.Namespace) -> int:
        raise KeyboardInterrupt

    ns = argparse.Namespace()
    assert cli.run_command(disk_full, ns) == 1
    assert capsys.readouterr().err == "emonav: error: No space left on device: report.json\n"
    assert cli.run_command(robot_gone, ns) == 1
    err = capsys.readouterr().err
    assert err == "emonav: error: RuntimeError: the robot stopped answering after 3 tries\n"
    assert cli.run_command(interrupted, ns) == 130


def test_a_folder_of_outputs_is_written_whole_or_not_at_all(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with pytest.raises(RuntimeError), io.atomic_folder(out) as tmp:
        io.write_text(tmp / "metrics.md", "half")
        raise RuntimeError("the plots failed")
    assert not out.exists() and list(tmp_path.iterdir()) == []
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    (out / "metrics.md").write_text("old")
    with io.atomic_folder(out) as tmp:
        io.write_text(tmp / "metrics.md", "new")
    assert (out / "metrics.md").read_text() == "new" and (out / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_symlinked_output_keeps_its_link(tmp_path: Path) -> None:
    target = tmp_path / "real.json"
    target.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    io.write_json(link, {"a": 1})
    assert link.is_symlink() and json.loads(target.read_text()) == {"a": 1}
