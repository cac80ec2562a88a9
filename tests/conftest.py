"""Shared fixtures: the repository root, ../shared data, and ways to run the CLI."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SSK_SHARED", ROOT.parent / "shared"))


def _build_each_app_once() -> None:
    """typer's CliRunner builds the click command of the ``app`` (every command's parameters from
    its signature) again on each ``invoke``: half the CPU of a quick in-process ``ssk`` call (about
    50 ms of 100 in tests/hostile/test_values.py). ``python -m ssk_cli`` builds it once per process
    and so do the tests now: the build is memoised per app (and per count of its registered commands
    and groups, should a test add one); the command run is the one typer would build."""
    import typer.testing

    build = typer.testing._get_command
    built: dict = {}

    def once(app):
        key = (id(app), len(app.registered_commands), len(app.registered_groups))
        if key not in built:
            built[key] = (app, build(app))      # the app kept, so its id is not reused
        return built[key][1]

    typer.testing._get_command = once


_build_each_app_once()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (third-party SVGs and meshes); tests using it skip when it is absent."""
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"third-party SVGs and meshes not found at {data} (../shared/data beside the checkout; "
                    "set SSK_SHARED to the folder holding data/ to run this test)")
    return data


@pytest.fixture(scope="session")
def assets() -> Path:
    return ROOT / "assets"


@pytest.fixture(scope="session")
def warm_cache(tmp_path_factory):
    """``warm_cache(folder)``: ``folder`` made an ssk cache (``$SSK_CACHE``) that already holds
    the built-in robot's 3-D reach table for the default pen, tip, seed and safety, and its
    secret; returns ``folder``. The table (about 20 s of CPU) is computed once per test run, by
    the first worker that asks (the others wait for it; a lock file beside the run's temporary
    folders), in a subprocess with that folder as its cache; each test gets its own copy, so a
    test's cache is still its own. For tests whose point is not the table's computation."""
    import fcntl
    import shutil

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent                       # pytest-of-USER/pytest-N, shared by the workers
    seed, done = root / "ssk-table-cache", root / "ssk-table-cache.done"

    def warm(folder: Path) -> Path:
        if not done.exists():
            with open(root / "ssk-table-cache.lock", "w") as lock:
                fcntl.flock(lock, fcntl.LOCK_EX)
                if not done.exists():
                    shutil.rmtree(seed, ignore_errors=True)
                    code = "from ssk_cli.robot import reach_table as RT; RT.cached_table_reach()"
                    subprocess.run([sys.executable, "-c", code], env={**os.environ, "SSK_CACHE": str(seed)},
                                   check=True, capture_output=True, timeout=900)
                    done.touch()
        shutil.copytree(seed, folder, dirs_exist_ok=True)
        return Path(folder)

    return warm


@pytest.fixture(scope="session")
def shared_artifact(tmp_path_factory):
    """``shared_artifact(name, make)``: the artifact ``make()`` returns (a simulated run, say),
    computed once per test run for every module and xdist worker that asks by the same ``name``
    (the first computes it under a lock file beside the run's temporary folders and writes it with
    ``A.save``; the others wait and read it). Every caller, the first too, gets what ``A.load``
    reads back, so a test sees the same object whichever worker made it. For results two modules
    compute alike (the same plan, seed and options): ``name`` must say all of those."""
    import fcntl

    from ssk_cli import artifacts as A

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent                       # pytest-of-USER/pytest-N, shared by the workers
    memo: dict = {}

    def get(name: str, make):
        if name not in memo:
            path, done = root / f"ssk-shared-{name}.h5", root / f"ssk-shared-{name}.done"
            if not done.exists():
                with open(root / f"ssk-shared-{name}.lock", "w") as lock:
                    fcntl.flock(lock, fcntl.LOCK_EX)
                    if not done.exists():
                        A.save(make(), path)
                        done.touch()
            memo[name] = A.load(path)
        return memo[name]

    return get


#: ``SSK_TEST_SUBPROCESS=1`` runs every :func:`run_ssk` in its own process, as before
SUBPROCESS = bool(os.environ.get("SSK_TEST_SUBPROCESS"))


def run_ssk(*args: str, input: bytes | None = None, cwd: Path | None = None, check: bool = False,
            timeout: float = 600, process: bool = False) -> subprocess.CompletedProcess:
    """Run ``ssk ARGS``: in this process by default (typer's CliRunner on the same ``app`` that
    ``python -m ssk_cli`` runs, in ``cwd``; exit code, stdout and stderr bytes as a subprocess
    gives them), which saves the interpreter's and the libraries' start-up (0.5-1.5 s of CPU
    a call); with ``process=True`` (or ``$SSK_TEST_SUBPROCESS``) in a subprocess,
    ``python -m ssk_cli ARGS`` with real stdin/stdout pipes, for what only a process shows
    (signals, exit at interpreter shutdown, file descriptors, a timeout)."""
    if not (process or SUBPROCESS):
        proc = _run_in_process([str(a) for a in args], input, cwd)
    else:
        proc = subprocess.run([sys.executable, "-m", "ssk_cli", *map(str, args)], input=input,
                              capture_output=True, cwd=cwd, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"ssk {' '.join(map(str, args))} failed ({proc.returncode}):\n"
                             f"{proc.stderr.decode(errors='replace')}")
    return proc


def _run_in_process(argv: list[str], input: bytes | None, cwd: Path | None) -> subprocess.CompletedProcess:
    """``ssk ARGV`` through CliRunner in ``cwd``; an exception escaping the CLI is what the
    interpreter would make of it: its traceback on stderr and exit 1."""
    import traceback

    from typer.testing import CliRunner

    from ssk_cli.cli import app

    here = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        result = CliRunner().invoke(app, argv, input=input)
    finally:
        os.chdir(here)
    code, err = result.exit_code, result.stderr_bytes or b""
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        err += "".join(traceback.format_exception(result.exception)).encode()
        code = 1
    return subprocess.CompletedProcess(["ssk", *argv], code, result.stdout_bytes, err)


@pytest.fixture
def ssk():
    """Fixture form of :func:`run_ssk`."""
    return run_ssk


#: a live progress line of long work ('ssk: place: 11 s so far', 'ssk: place: stopped, in 18 s'):
#: printed while a stage runs, so also before the error line of a long stage that then fails
PROGRESS_LINE = re.compile(r"^ssk: (?!error: |warning: )[^:]+: (?:.* so far(?:, ETA .*)?|(?:done|stopped), .*in .*)$")


def without_progress(lines: list[str]) -> list[str]:
    """``lines`` less the progress lines."""
    return [ln for ln in lines if not PROGRESS_LINE.match(ln)]


def assert_one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit 2, exactly one stderr line starting 'ssk: error:' (after any progress lines of a
    long stage), holding each fragment."""
    err = proc.stderr.decode(errors="replace")
    lines = without_progress([ln for ln in err.splitlines() if ln.strip()])
    assert proc.returncode == 2, f"exit {proc.returncode}, stderr:\n{err}"
    assert len(lines) == 1 and lines[0].startswith("ssk: error: "), f"stderr was:\n{err}"
    assert "Traceback" not in err
    for frag in fragments:
        assert frag.lower() in lines[0].lower(), f"'{frag}' not in: {lines[0]}"
    return lines[0]


def pen_states(header: list[str], table, urdf_text: str, folder: Path):
    """Play a joint CSV (``header``: ``time`` then joint names; ``table`` (K, 1 + J) rows) on the
    URDF ``urdf_text`` in pybullet, setting each joint by its name: the pen tip's world positions
    (K, 3) and its frame's z axes (K, 3) at every row (pybullet's own kinematics, the tests'
    independent truth for ``export --format joints``)."""
    import numpy as np
    import pybullet as p

    urdf = Path(folder) / "robot.urdf"
    urdf.write_text(urdf_text)
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        joints = range(p.getNumJoints(body, physicsClientId=cid))
        index = {p.getJointInfo(body, i, physicsClientId=cid)[1].decode(): i for i in joints}
        tip = next(i for i in joints if p.getJointInfo(body, i, physicsClientId=cid)[12].decode() == "pen_tip")
        pos, axis = [], []
        for row in table:
            for name, value in zip(header[1:], row[1:]):
                p.resetJointState(body, index[name], value, physicsClientId=cid)
            state = p.getLinkState(body, tip, computeForwardKinematics=True, physicsClientId=cid)
            pos.append(state[4])
            axis.append(np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)[:, 2])
        return np.array(pos), np.array(axis)
    finally:
        p.disconnect(cid)


def assert_run_goals(run) -> None:
    """The goals a run report must meet on a wall 5 cm off its model (issue 12): full contact, no
    ink gap over 5 mm, force peaks and spread bounded, no pen-up contact."""
    assert run.contact_ratio >= 0.995
    assert run.ink_gap_max <= 0.005
    assert run.force_max <= 10.0 and run.force_std <= 0.5
    assert run.pen_up_contact_time == 0.0


@pytest.fixture(scope="module")
def stock_table(warm_cache, tmp_path_factory):
    """For a module whose core calls read the stock 3-D reach table (``RT.cached_table_reach()``):
    ``$SSK_CACHE`` set, for the module, to a copy of the table built once per test run
    (:func:`warm_cache`), not the user's ~/.cache/ssk (computed there again on a fresh machine:
    ~20 s of CPU). Use as ``pytestmark = pytest.mark.usefixtures("stock_table")``, or request it
    from a module fixture that runs ssk."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SSK_CACHE", str(warm_cache(tmp_path_factory.mktemp("cache"))))
        yield
