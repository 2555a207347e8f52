"""Output folders never lose a user's file (issue 26, section 1): what ``--force`` replaces,
two runs into one folder, SIGTERM, stale staging, umask, an unwritable parent; and
``roadvib report`` on a damaged folder (section 4). Each test first reproduces what the
reliability review did (its command in the test's comment), then checks the fix."""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from roadvib import atomic
from roadvib.cli import main

from .test_cli import small


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One finished run of the small scenario (a roadvib result folder), copied per test."""
    root = tmp_path_factory.mktemp("finished")
    scenario = small(root)
    assert main(["run", str(scenario), "-o", str(root / "out"), "-q"]) == 0
    return scenario, root / "out"


def _hidden_left(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".roadvib-" in p.name)


# -- what --force may replace -------------------------------------------------------------


def test_force_refuses_a_users_folder(tmp_path, capsys):
    # review: `roadvib run small.toml -o userdir --force` deleted userdir/thesis.docx
    scenario = small(tmp_path)
    user = tmp_path / "userdir"
    user.mkdir()
    (user / "thesis.docx").write_bytes(b"years of work")
    assert main(["run", str(scenario), "-o", str(user), "--force", "-q"]) == 2
    err = capsys.readouterr().err
    assert "not a roadvib result folder" in err and "choose another folder" in err
    assert (user / "thesis.docx").read_bytes() == b"years of work"
    assert _hidden_left(tmp_path) == []


def test_force_refuses_a_file_and_the_current_folder(tmp_path, capsys, monkeypatch):
    # review: `-o small5.toml --force` turned the scenario into a result folder;
    # `-o . --force` failed with EBUSY and left `..old.2n9inbqg/`
    scenario = small(tmp_path)
    before = scenario.read_bytes()
    assert main(["run", str(scenario), "-o", str(scenario), "--force", "-q"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert scenario.read_bytes() == before
    monkeypatch.chdir(tmp_path)
    for here in (".", str(tmp_path), ".."):
        assert main(["run", str(scenario), "-o", here, "--force", "-q"]) == 2
        assert "the current folder or holds it" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [scenario.name]


def test_force_replaces_a_roadvib_folder_and_an_empty_one(finished, tmp_path, capsys):
    scenario, done = finished
    out = tmp_path / "out"
    shutil.copytree(done, out)
    (out / "report.html").write_text("old")
    assert main(["run", str(scenario), "-o", str(out), "-q"]) == 2  # exists, no --force
    assert "use --force" in capsys.readouterr().err
    assert main(["run", str(scenario), "-o", str(out), "--force", "-q"]) == 0
    assert (out / "report.html").read_text() != "old"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", str(scenario), "-o", str(empty), "-q"]) == 0
    assert (empty / "results.json").is_file()
    assert _hidden_left(tmp_path) == []


def test_a_results_json_of_another_program_is_not_ours(tmp_path):
    folder = tmp_path / "other"
    folder.mkdir()
    (folder / "results.json").write_text('{"schema": "someone-else/1"}')
    assert not atomic.is_roadvib_folder(folder)
    (folder / "results.json").write_text('{"schema": "roadvib-results/1", "scenarios": []}')
    assert atomic.is_roadvib_folder(folder)


# -- two runs, a changed folder, stale staging --------------------------------------------


def test_a_second_run_into_a_claimed_folder_is_refused(tmp_path, capsys):
    # review: two runs into one -o at once both exit 0 and one silently replaces the other
    scenario = small(tmp_path)
    out = tmp_path / "out"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock = tmp_path / ".out.roadvib-lock"
        lock.write_text(json.dumps({"pid": sleeper.pid, "host": os.uname().nodename}))
        assert main(["run", str(scenario), "-o", str(out), "-q"]) == 2
        assert f"being written by another roadvib (pid {sleeper.pid}" in capsys.readouterr().err
        assert not out.exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    # the same lock, its process dead: stale, taken over
    with atomic.claim(out) as claimed:
        assert json.loads(lock.read_text())["pid"] == os.getpid()
        assert claimed.output == out
    assert not lock.exists()


def test_a_folder_changed_during_the_run_is_kept_with_the_new_results(finished, tmp_path):
    # review: files a user adds to DIR during a run are deleted
    _, done = finished
    out = tmp_path / "out"
    shutil.copytree(done, out)
    with atomic.claim(out, force=True) as claimed:
        (out / "notes.txt").write_text("added while it ran")
        changed = pytest.raises(atomic.OutputFolderError, match="changed while roadvib")
        with changed, claimed.staging() as staging:
            (staging / "results.json").write_text('{"schema": "roadvib-results/1"}')
    assert (out / "notes.txt").read_text() == "added while it ran"
    kept = tmp_path / "out.roadvib-new"
    assert (kept / "results.json").is_file()
    assert _hidden_left(tmp_path) == ["out.roadvib-new"]


def test_stale_staging_is_removed_and_a_moved_folder_put_back(tmp_path):
    # review: a hidden staging folder is left behind that nothing removes
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    staging = tmp_path / f".out.roadvib-staging-{dead.pid}-abcd"
    staging.mkdir()
    (staging / "results.json").write_text("{}")
    old = tmp_path / f".out.roadvib-old-{dead.pid}-efgh"
    (old / "out").mkdir(parents=True)
    (old / "out" / "results.json").write_text("the old results")
    with atomic.claim(tmp_path / "out", force=True):
        pass
    assert not staging.exists() and not old.exists()
    assert (tmp_path / "out" / "results.json").read_text() == "the old results"


def test_the_swap_holds_signals_back():
    # a SIGTERM between moving the old folder aside and moving the new one in would leave
    # neither: it is delivered after the swap
    got = []
    previous = signal.signal(signal.SIGTERM, lambda *a: got.append("delivered"))
    try:
        with atomic._signals_held():
            os.kill(os.getpid(), signal.SIGTERM)
            got.append("swapped")
        assert got == ["swapped", "delivered"]
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    # review: SIGTERM gives exit -15, no message, and a staging folder left behind
    scenario = small(tmp_path)
    out = tmp_path / "out"
    code = textwrap.dedent(
        f"""
        import os, signal, sys
        from roadvib import report
        def killed(*args, **kwargs):  # SIGTERM while the results are being written
            os.kill(os.getpid(), signal.SIGTERM)
        report.write = killed
        from roadvib.cli import main
        sys.exit(main(["run", {str(scenario)!r}, "-o", {str(out)!r}, "-q"]))
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert "terminated (SIGTERM); no results were written" in done.stderr
    assert "Traceback" not in done.stderr
    assert not out.exists()
    assert _hidden_left(tmp_path) == []


# -- permissions and an unwritable parent ------------------------------------------------


def test_results_keep_the_users_umask(finished, tmp_path):
    # review: the folder was 0700 and atomically written files 0600
    scenario, _ = finished
    out = tmp_path / "out"
    previous = os.umask(0o022)
    try:
        assert main(["run", str(scenario), "-o", str(out), "-q"]) == 0
        atomic.write_text(out / "extra.txt", "x")
    finally:
        os.umask(previous)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    assert stat.S_IMODE((out / "report.html").stat().st_mode) == 0o644
    assert stat.S_IMODE((out / "extra.txt").stat().st_mode) == 0o644


def test_an_unwritable_parent_is_found_before_computing(tmp_path, capsys, monkeypatch):
    # review: read-only or full disks were reported only after the whole computation
    scenario = small(tmp_path)
    real_open = os.open

    def read_only(path, flags, *args):
        if str(path).endswith(".roadvib-lock"):
            raise OSError(30, "Read-only file system")
        return real_open(path, flags, *args)

    ran = []
    monkeypatch.setattr(os, "open", read_only)
    monkeypatch.setattr("roadvib.runner.run_scenario", lambda *a, **k: ran.append(1))
    assert main(["run", str(scenario), "-o", str(tmp_path / "out"), "-q"]) == 2
    assert "cannot write in" in capsys.readouterr().err and not ran
    parent_file = tmp_path / "afile"
    parent_file.write_text("")
    assert main(["run", str(scenario), "-o", str(parent_file / "out"), "-q"]) == 2
    assert f"{parent_file} is a file" in capsys.readouterr().err


# -- roadvib report on a damaged folder ----------------------------------------------------


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda f: (f / "results.json").write_text(""), "results.json is empty"),
        (lambda f: (f / "results.json").write_text("[]"), "not a roadvib results document"),
        (
            lambda f: (f / "results.json").write_text((f / "results.json").read_text()[:200]),
            "not valid JSON at line",
        ),
        (
            lambda f: (f / "results.json").write_text(
                (f / "results.json").read_text().replace("roadvib-results/1", "roadvib-results/2")
            ),
            "written by another roadvib: schema 'roadvib-results/2'",
        ),
        (lambda f: (f / "results.json").write_bytes(b"\xff\xfe\x00binary"), "not UTF-8 text"),
        (
            lambda f: (f / "data.npz").write_bytes((f / "data.npz").read_bytes()[:500]),
            "data.npz cannot be read",
        ),
        (lambda f: np.savez(f / "data.npz", unrelated=np.zeros(3)), "do not match"),
        (lambda f: (f / "data.npz").unlink(), "data.npz not found"),
    ],
)
def test_report_on_a_damaged_folder_names_the_file(finished, tmp_path, capsys, damage, expected):
    _, done = finished
    folder = tmp_path / "out"
    shutil.copytree(done, folder)
    before = (folder / "report.html").read_bytes()
    damage(folder)
    assert main(["report", str(folder), "-q"]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert "Traceback" not in err
    assert (folder / "report.html").read_bytes() == before  # the old report stays
    assert not [p for p in folder.iterdir() if "staging" in p.name]


def test_report_rebuilds_in_a_unique_staging_folder(finished, tmp_path):
    # review: a fixed `.report-staging` was left behind and two reports collided
    _, done = finished
    folder = tmp_path / "out"
    shutil.copytree(done, folder)
    (folder / ".report-staging").mkdir()  # what an older roadvib left
    assert main(["report", str(folder), "-q"]) == 0
    assert [p.name for p in folder.iterdir() if "staging" in p.name] == [".report-staging"]


# -- the designer ------------------------------------------------------------------------

DESIGN = Path(__file__).resolve().parent.parent / "examples" / "hump_design.toml"


def test_design_refuses_a_users_folder_before_its_search(tmp_path, capsys, monkeypatch):
    user = tmp_path / "userdir"
    user.mkdir()
    (user / "thesis.docx").write_bytes(b"years of work")
    searched = []
    monkeypatch.setattr("roadvib.design.run._search", lambda *a: searched.append(1))
    assert main(["design", str(DESIGN), "-o", str(user), "--force", "-q"]) == 2
    assert "not a roadvib result folder" in capsys.readouterr().err
    assert not searched and (user / "thesis.docx").read_bytes() == b"years of work"


def test_design_interrupted_says_its_candidates_are_kept(tmp_path, capsys, monkeypatch):
    # review: the design said "no results were written" while its candidates are kept
    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr("roadvib.design.run._search", interrupted)
    out = tmp_path / "design"
    assert main(["design", str(DESIGN), "-o", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    assert "interrupted; the candidates judged so far are kept" in err
    assert "run the same command again to resume" in err
    assert _hidden_left(tmp_path) == [] and not (tmp_path / ".design.roadvib-lock").exists()
