"""Fault injection: a full disk, a killed writer, two runs into one folder at once.

The full disk comes from RLIMIT_FSIZE in the child process (works unprivileged: a write beyond
the limit fails with EFBIG, Python ignores SIGXFSZ) and, where this process may mount, from a
small tmpfs (ENOSPC over the whole folder). Every run is the matrix engine for 0.01 s.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
from reliability_helpers import previous_result, wait_for

from exudyn_drive.cli import main

REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
RUN = [sys.executable, "-m", "exudyn_drive.cli", "run", "--engine", "matrix", "--modes", "20", "--t-end", "0.005"]


def _cli(args, limit_bytes=None, **kw):
    """The command line in a child process, optionally with RLIMIT_FSIZE = limit_bytes."""
    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return subprocess.run(RUN + args, capture_output=True, text=True, env=ENV, cwd=REPO,
                          preexec_fn=limit if limit_bytes else None, timeout=300, **kw)


def _own(folder: Path) -> list[str]:
    """The package's lock file and temporaries in the folder (names .exudyn-drive-*; .tmp-* before)."""
    return [p.name for p in folder.rglob("*") if p.name.startswith((".exudyn-drive", ".tmp-"))]


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def previous(tmp_path_factory):
    """A complete result with figures at s0 = 0.005 (the data's), to be overwritten."""
    return previous_result(tmp_path_factory)


def _one_error_line(r) -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("exudyn-drive: error: "), r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    return lines[0]


def test_a_full_disk_leaves_the_previous_result_whole_and_says_so_in_one_line(previous, tmp_path):
    """A full disk by RLIMIT_FSIZE (files may not exceed 24 KiB): sensors.csv (11 kB) and summary.json
    fit, the first figure (40 kB) does not; a writer without a transaction leaves the new sensors.csv
    and summary.json beside the old figures (a mixed result) and a traceback. Now --overwrite with another s0 is refused in one line (exit 2) and the
    folder keeps the previous result, byte for byte."""
    out = tmp_path / "run"
    shutil.copytree(previous, out)
    before = _snapshot(out)
    assert (out / "sensors.csv").stat().st_size < 24 * 1024 < (out / "figures" / "creepage.png").stat().st_size
    r = _cli(["--s0", "0.004", "--overwrite", "--out", str(out)], limit_bytes=24 * 1024)
    assert _snapshot(out) == before and not _own(out)
    assert json.loads((out / "summary.json").read_text())["operating_point"]["s0"] == 0.005
    line = _one_error_line(r)
    assert "File too large" in line and "nothing in the folder was changed" in line, line
    from exudyn_drive.files import verify_output

    verify_output(out)


def test_a_full_disk_in_a_fresh_folder_leaves_no_result_file(tmp_path):
    """Files may not exceed 4 KiB: sensors.csv fails; nothing of the result appears."""
    out = tmp_path / "fresh"
    r = _cli(["--no-figures", "--out", str(out)], limit_bytes=4 * 1024)
    assert "File too large" in _one_error_line(r)
    assert not out.exists() or not [p for p in out.rglob("*")]  # nothing: no lone sensors.csv, no temporaries


def _mount_tmpfs(path: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


def test_a_tmpfs_too_small_for_two_results_keeps_the_first(tmp_path, capsys):
    """On a real full disk (ENOSPC): a tmpfs sized for one and a half results holds one result
    (sensors.csv, summary.json, manifest.json and the lock file while it runs) but not a second one
    staged beside it: the rerun is refused in one line, the first result stays."""
    run = RUN[3:] + ["--no-figures", "--out"]  # in this process: ENOSPC needs no child
    assert main(run + [str(tmp_path / "sized")]) == 0  # the size of one result, in 4 KiB pages
    pages = sum(-(-p.stat().st_size // 4096) for p in (tmp_path / "sized").rglob("*") if p.is_file())
    mnt = tmp_path / "mnt"
    if not _mount_tmpfs(mnt, f"{4 * (pages + pages // 2 + 1)}k"):
        pytest.skip("mounting a tmpfs needs root and mount(8); RLIMIT_FSIZE tests the same paths unprivileged")
    try:
        out = mnt / "r"
        run = run + [str(out)]
        assert main(run) == 0
        before = _snapshot(out)
        capsys.readouterr()
        assert main(run + ["--s0", "0.004", "--overwrite"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "No space left on device" in err[0] and "nothing in the folder was changed" in err[0]
        assert _snapshot(out) == before and not _own(out)
        from exudyn_drive.files import verify_output

        verify_output(out)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_writer_killed_between_its_final_moves_is_undone_by_the_next_run(previous, tmp_path):
    """The state a SIGKILL during the commit leaves (previous result half moved aside, new files half in
    place, no manifest) is put back to the previous result by the next run into the folder."""
    from exudyn_drive.files import prepare_output_dir, verify_output
    from exudyn_drive.files.names import host_id

    out = tmp_path / "run"
    shutil.copytree(previous, out)
    before = _snapshot(out)
    old = out / f".exudyn-drive-old-{_dead_pid()}-{host_id()}-x1"
    old.mkdir()
    (out / "manifest.json").rename(old / "manifest.json")  # the commit moves the manifest aside first
    (out / "sensors.csv").rename(old / "sensors.csv")
    (out / "sensors.csv").write_text("time [s]\n0\n")  # a new file already moved into place
    prepare_output_dir(out, overwrite=True)
    assert _snapshot(out) == before and not _own(out)
    verify_output(out)


def test_a_second_run_into_a_folder_in_use_is_refused_and_the_first_completes(tmp_path, capsys):
    """Guards against: two runs into one folder at once; both reported success and one result was lost. Now the
    second is refused in one line naming the first."""
    out = tmp_path / "shared"
    lock = out / ".exudyn-drive.lock"
    first = subprocess.Popen(RUN[:-1] + ["0.05", "--no-figures", "--out", str(out)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=ENV, cwd=REPO)
    try:
        wait_for(lambda: lock.exists() and lock.read_text(), first, "it locked the folder", timeout=120.0)
        assert main(RUN[3:] + ["--s0", "0.004", "--no-figures", "--overwrite", "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "in use by another exudyn-drive process" in err[0] and f"pid {first.pid}" in err[0]
    finally:
        _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    assert json.loads((out / "summary.json").read_text())["operating_point"]["s0"] == 0.005  # the first one's
    assert not _own(out)  # the lock file is gone with its run
    from exudyn_drive.files import verify_output

    verify_output(out)


def test_the_lock_of_a_killed_run_is_released(tmp_path):
    from exudyn_drive.files import output_lock

    out = tmp_path / "killed"
    code = ("import sys, time; from exudyn_drive.files import output_lock\n"
            f"with output_lock({str(out)!r}):\n    print('locked', flush=True); time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert p.stdout.readline().strip() == "locked"
        from exudyn_drive.files import OutputError

        with pytest.raises(OutputError, match="in use by another exudyn-drive process"):
            with output_lock(out):
                pass
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    with output_lock(out):  # the kernel released the dead holder's lock; its lock file is reused
        assert (out / ".exudyn-drive.lock").read_text().startswith(f"pid {os.getpid()} ")
    assert not any(out.iterdir())  # the lock file goes with its holder


def test_cleaning_removes_only_the_temporaries_of_dead_processes_of_this_machine(tmp_path):
    """Guards against a run's clean-up deleting another's temporary files, and against deleting every .tmp-*."""
    from exudyn_drive.files import clean_dead_leftovers
    from exudyn_drive.files.names import host_id

    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        h = host_id()
        names = {"dead": f".exudyn-drive-tmp-{_dead_pid()}-{h}-abc-sensors.csv",
                 "live": f".exudyn-drive-tmp-{live.pid}-{h}-abc-sensors.csv",
                 "elsewhere": f".exudyn-drive-tmp-{_dead_pid()}-{'0' * 8 if h != '0' * 8 else '1' * 8}-abc-x.csv",
                 "user": ".tmp-notes.txt", "user2": ".exudyn-drive-tmp-mine.txt"}
        (tmp_path / "cases").mkdir()
        for k, n in names.items():
            (tmp_path / n).write_text(k)
        dead_in_sub = tmp_path / "cases" / f".exudyn-drive-tmp-{_dead_pid()}-{h}-q-case.json"
        dead_in_sub.write_text("{")
        removed = clean_dead_leftovers(tmp_path)
    finally:
        live.kill()
        live.wait()
    assert sorted(p.name for p in removed) == sorted([names["dead"], dead_in_sub.name])
    assert {p.name for p in tmp_path.iterdir() if p.is_file()} == set(names.values()) - {names["dead"]}


def test_the_lock_is_reentrant_within_a_process_and_a_flock_for_anyone_else(tmp_path):
    import fcntl

    from exudyn_drive.files import LOCK_NAME, holds_lock, output_lock

    out = tmp_path / f"re-{uuid.uuid4().hex[:6]}"
    with output_lock(out):
        with output_lock(out):  # a command holding the lock calls RunResult.write, which takes it again
            assert holds_lock(out)
        assert holds_lock(out)
        fd = os.open(out / LOCK_NAME, os.O_RDWR)  # any other open file description is refused
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            os.close(fd)
    assert not holds_lock(out) and not out.exists()
