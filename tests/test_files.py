"""Output paths: inputs and other outputs refused, symlinks written through, stale
temporaries removed, a failed write leaves nothing behind."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from shaftpad.io.files import (
    OutputPathError,
    atomic_write,
    check_output_path,
    check_outputs,
    deferred_signals,
    partial_path,
    remove_stale_temporaries,
)

DEAD_PID = 2**22 + 12345  # above Linux's largest pid


def test_same_file_under_any_name_is_refused(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text("m0 = 0\n")
    (tmp_path / "sub").mkdir()
    for alias in (case, tmp_path / "sub" / ".." / "case.toml", tmp_path / "hard.toml"):
        if alias.name == "hard.toml":
            os.link(case, alias)
        with pytest.raises(OutputPathError, match="it is the input"):
            check_output_path(alias, [case])
    link = tmp_path / "soft.nc"
    link.symlink_to(case)
    with pytest.raises(OutputPathError, match="it is the input"):
        check_output_path(link, [case])
    with pytest.raises(OutputPathError, match="also the output"):
        check_outputs([tmp_path / "a.png", tmp_path / "a.png"])
    check_outputs([tmp_path / "a.nc", tmp_path / "a.png"], [case])  # distinct: accepted


def test_non_regular_and_read_only_targets_are_refused(tmp_path):
    with pytest.raises(OutputPathError, match="not a regular file"):
        check_output_path("/dev/null")
    locked = tmp_path / "locked.nc"
    locked.write_bytes(b"keep")
    locked.chmod(0o400)
    with pytest.raises(OutputPathError, match="read-only"):
        atomic_write(locked, lambda tmp: Path(tmp).write_bytes(b"new"))
    assert locked.read_bytes() == b"keep"


def test_symlink_target_replaced_and_link_kept(tmp_path):
    target = tmp_path / "real.nc"
    target.write_bytes(b"old")
    link = tmp_path / "link.nc"
    link.symlink_to(target.name)  # relative, as users make them
    atomic_write(link, lambda tmp: Path(tmp).write_bytes(b"new"))
    assert link.is_symlink() and target.read_bytes() == b"new"
    dangling = tmp_path / "dangling.nc"
    dangling.symlink_to(tmp_path / "later.nc")
    atomic_write(dangling, lambda tmp: Path(tmp).write_bytes(b"x"))
    assert dangling.is_symlink() and (tmp_path / "later.nc").read_bytes() == b"x"


def test_stale_temporaries_removed_live_ones_kept(tmp_path):
    out = tmp_path / "r.nc"
    dead = tmp_path / f".r.nc.{DEAD_PID}-k2j.tmp"
    live = tmp_path / f".r.nc.{os.getpid()}-k2j.tmp"
    unrelated = tmp_path / ".r.nc.notes"  # not of the .NAME.*.tmp form
    for path in (dead, live, unrelated):
        path.write_bytes(b"x")
    assert remove_stale_temporaries(out) == [dead]
    assert live.exists() and unrelated.exists()


def test_failed_write_removes_its_temporary(tmp_path):
    out = tmp_path / "r.nc"

    def fails(tmp: str) -> None:
        Path(tmp).write_bytes(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError) as info:
        atomic_write(out, fails)
    assert info.value.filename == str(out)  # the user's path, not the temporary's
    assert not out.exists() and not list(tmp_path.iterdir())


def test_partial_path():
    assert partial_path("out/run.nc") == Path("out/run.partial.nc")


def test_stale_temporary_folders_removed(tmp_path):
    # a writer killed midway leaves its temporary folder with the half-written file
    dead = tmp_path / f".r.nc.{DEAD_PID}-k2j.tmp"
    dead.mkdir()
    (dead / "r.nc").write_bytes(b"half")
    live = tmp_path / f".r.nc.{os.getpid()}-x7q.tmp"
    live.mkdir()
    assert remove_stale_temporaries(tmp_path / "r.nc") == [dead]
    assert not dead.exists() and live.is_dir()


def test_a_signal_in_a_deferred_block_stops_after_it():
    # Python's own SIGINT handler, whatever this process inherited: a job started in the
    # background of a shell (as CI may start it) begins with SIGINT ignored
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _deferred_sigint_stops_after_the_block()
    finally:
        signal.signal(signal.SIGINT, previous)


def _deferred_sigint_stops_after_the_block() -> None:
    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_signals() as pending:
            # raised in this thread, so that its handler runs at once: a signal sent to the
            # process may land on another thread and reach the handler only later
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.05)  # the handler holds it: the block goes on
            done.append(list(pending))
    assert done == [[signal.SIGINT]]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
