"""A run's output is a transaction: all of its files with their manifest, or the previous result.

What a user can check: manifest.json lists every file of the result with its size and SHA-256
(`files.verify_output`); --overwrite replaces exactly the previous result's files; other files
in the folder, whatever their names, are kept.
"""
import json
import os
import re
import shutil

import pytest

from reliability_helpers import RUN, previous_result

from exudyn_drive.cli import main


def verify_output(folder):
    from exudyn_drive.files import verify_output as verify

    return verify(folder)


@pytest.fixture(scope="module")
def with_figures(tmp_path_factory):
    return previous_result(tmp_path_factory)


def test_the_manifest_lists_every_file_and_detects_a_change(with_figures, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(with_figures, out)
    files = verify_output(out)["files"]
    assert set(files) == {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {"manifest.json"}
    assert len([f for f in files if f.startswith("figures/")]) == 7
    (out / "sensors.csv").write_text((out / "sensors.csv").read_text().replace("0.005,", "0.006,", 1))
    from exudyn_drive.files import OutputError

    with pytest.raises(OutputError, match="sensors.csv differs from manifest.json"):
        verify_output(out)


def test_overwrite_replaces_exactly_the_previous_result(with_figures, tmp_path):
    """Guards against: --overwrite deleted every .tmp-* file under the folder, a user's included, and kept the
    figures of an earlier run after --no-figures."""
    out = tmp_path / "run"
    shutil.copytree(with_figures, out)
    mine = {".tmp-notes.txt": "a user's hidden file", "notes.md": "a user's notes", "figures/mine.png": "a user's figure",
            "figures/.tmp-draft.png": "another"}
    for name, text in mine.items():
        (out / name).write_text(text)
    assert main(RUN + ["--no-figures", "--overwrite", "--s0", "0.004", "--out", str(out)]) == 0
    assert all((out / n).read_text() == t for n, t in mine.items())
    assert sorted(p.name for p in (out / "figures").iterdir()) == [".tmp-draft.png", "mine.png"]  # ours are gone
    assert json.loads((out / "summary.json").read_text())["operating_point"]["s0"] == 0.004
    assert set(verify_output(out)["files"]) == {"sensors.csv", "summary.json"}


def test_a_folder_written_before_manifests_loses_its_old_figures_too(with_figures, tmp_path):
    out = tmp_path / "legacy"
    shutil.copytree(with_figures, out)
    (out / "manifest.json").unlink()
    assert main(RUN + ["--no-figures", "--overwrite", "--out", str(out)]) == 0
    assert not (out / "figures").exists() and set(verify_output(out)["files"]) == {"sensors.csv", "summary.json"}


def test_the_legacy_figure_names_are_the_figures_a_run_draws():
    from exudyn_drive.plots import EXTRA_FIGURES, PAPER_FIGURES
    from exudyn_drive.results import RUN_FIGURE_STEMS

    assert set(RUN_FIGURE_STEMS) == set(PAPER_FIGURES) | set(EXTRA_FIGURES)


def test_a_move_that_fails_during_the_commit_is_undone(with_figures, tmp_path, monkeypatch):
    """The commit's renames fail half-way (injected): the moves are undone, the previous result stays."""
    import exudyn_drive.files.transaction as transaction
    from exudyn_drive.api import paper_case, simulate
    from exudyn_drive.files import OutputError

    out = tmp_path / "run"
    shutil.copytree(with_figures, out)
    before = {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    result = simulate(paper_case(s0=0.004), engine="matrix", t_end=0.005)
    real, calls = transaction._move, []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 12:  # the previous result's 10 files are aside, the new sensors.csv is in place
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(transaction, "_move", failing)
    with pytest.raises(OutputError, match="cannot put 'summary.json' in place .No space left on device.; nothing"):
        result.write(out, overwrite=True, figures=False)
    assert {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    verify_output(out)


def test_files_produced_during_the_run_land_in_the_same_transaction(tmp_path):
    from exudyn_drive.api import paper_case, simulate

    result = simulate(paper_case(), engine="matrix", t_end=0.002)
    extra = tmp_path / "elsewhere" / "sensor_mesh.txt"
    extra.parent.mkdir()
    extra.write_text("# an engine's own sensor file\n0 1\n")
    paths = result.write(tmp_path / "run", figures=False, extra_files=[(extra, "exudyn/sensor_mesh.txt")])
    assert tmp_path / "run" / "exudyn" / "sensor_mesh.txt" in paths and not extra.exists()
    assert set(verify_output(tmp_path / "run")["files"]) == {"sensors.csv", "summary.json", "exudyn/sensor_mesh.txt"}
    with pytest.raises(ValueError, match="expected a relative name inside the output folder"):
        result.write(tmp_path / "run2", figures=False, extra_files=[(extra, "../escape.txt")])


def test_a_result_is_written_with_the_permissions_of_a_normal_file(tmp_path):
    from exudyn_drive.api import paper_case, simulate

    umask = os.umask(0o022)
    os.umask(umask)
    simulate(paper_case(), engine="matrix", t_end=0.002).write(tmp_path / "run", figures=False)
    for name in ("sensors.csv", "summary.json", "manifest.json"):
        assert (tmp_path / "run" / name).stat().st_mode & 0o777 == 0o666 & ~umask


@pytest.mark.parametrize("rel, message", [("sensors.csv", "the result already has a file of that name"),
                                          ("../x", "expected a relative name inside the output folder")])
def test_an_extra_file_cannot_replace_a_result_file_or_leave_the_folder(tmp_path, rel, message):
    """Guards against: extra_files named sensors.csv silently replaced the run's own (the manifest listed the
    1-byte file); '../x' was a plain ValueError (found by a fuzzing review)."""
    from exudyn_drive.api import paper_case, simulate
    from exudyn_drive.files import OutputError

    r = simulate(paper_case(), engine="matrix", t_end=0.002)
    extra = tmp_path / "extra.txt"
    extra.write_text("1")
    with pytest.raises(OutputError, match=re.escape(message)):
        r.write(tmp_path / "o", figures=False, extra_files=[(extra, rel)])
    assert not (tmp_path / "o" / "sensors.csv").exists() and not (tmp_path / "x").exists()
