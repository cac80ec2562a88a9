"""Golden files: each stage rerun from its stored golden input must reproduce its stored output.

The golden artifacts under tests/golden were made once by `make golden` and checked by eye
(tests/golden/pictures). Stages are compared one by one, within per-kind tolerances.
"""

from __future__ import annotations

import pytest
import trimesh

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.golden.pipeline import GOLDEN, STEPS, argv, compare


@pytest.mark.parametrize("name,args,output", STEPS, ids=[s[0] for s in STEPS])
def test_stage_reproduces_golden(name, args, output, tmp_path, monkeypatch, warm_cache):
    # reach: --no-cache recomputes the slab map compared here; the 3-D table it attaches comes from
    # a cache holding the stock table (built once per test run, the same bytes as computed here)
    monkeypatch.setenv("SSK_CACHE", str(warm_cache(tmp_path / "cache") if name == "reach" else tmp_path / "cache"))
    out = tmp_path / output
    run_ssk(*argv(args, out), check=True)
    if out.suffix == ".ply":
        new, old = trimesh.load(out, process=False), trimesh.load(GOLDEN / output, process=False)
        assert new.vertices.shape == old.vertices.shape
        assert abs(new.vertices - old.vertices).max() < 1e-9
        assert (new.faces == old.faces).all()
        return
    problems = compare(A.load(GOLDEN / output), A.load(out))
    assert not problems, "\n".join(problems)


def test_golden_files_are_valid_and_versioned():
    for _, _, output in STEPS:
        if output.endswith(".h5"):
            art = A.load(GOLDEN / output)
            assert art.schema.endswith("/1")
            assert art.provenance["inputs"] or art.kind == "reach"


def test_earlier_schema_version_is_refused_clearly(tmp_path):
    out = tmp_path / "p.h5"
    proc = run_ssk("sample", GOLDEN / "legacy" / "points_v0.h5", "-o", out)
    line = assert_one_line_error(proc, "ssk.points/0", "reads ssk.points/1")
    assert "rerun" in line
    assert not out.exists()
    proc = run_ssk("info", GOLDEN / "legacy" / "points_v0.h5")
    assert_one_line_error(proc, "ssk.points/0")
