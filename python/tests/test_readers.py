"""Run and ensemble readers: columns by name with units aside, optional files, and errors that
name the file and say what is wrong."""
import gzip
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import synthetic
from fracture import ReadError, member_cost, read_ensemble, read_run, read_summary, read_table


@pytest.fixture
def run_dir(tmp_path):
    synthetic.write_run(tmp_path / "run", np.random.default_rng(3))
    return tmp_path / "run"


def test_a_run_reads_into_arrays_by_name_with_units_aside(run_dir):
    run = read_run(run_dir)
    assert run.series.names[:4] == ["time", "stress", "strain", "broken_fraction"]
    assert run.series.units["stress"] == "Pa" and run.series.units["strain"] == "1"
    assert isinstance(run.series["strain"], np.ndarray) and len(run.series) == 61
    assert run.series["time"][-1] == pytest.approx(0.3)
    assert run.final("strain") == pytest.approx(run.series["strain"][-1])
    assert run.completed and run.invariants_held
    assert run.fragments.units["area"] == "m^2"
    assert run.fragments["area"].sum() == pytest.approx(synthetic.SAMPLE_AREA)
    assert len(run.fractures) == round(run.final("broken_fraction") * synthetic.INTERFACES)


def test_fragments_csv_is_optional(run_dir):
    (run_dir / "fragments.csv").unlink()
    assert read_run(run_dir).fragments is None


def test_a_kept_member_reads_from_its_gzip_compressed_tables(run_dir):
    plain = read_run(run_dir)
    for name in ("series", "fractures", "fragments"):
        f = run_dir / f"{name}.csv"
        (run_dir / f"{name}.csv.gz").write_bytes(gzip.compress(f.read_bytes()))
        f.unlink()
    packed = read_run(run_dir)
    for name in ("series", "fractures", "fragments"):
        a, b = getattr(plain, name), getattr(packed, name)
        assert a.names == b.names and a.units == b.units
        for column in a.names:
            np.testing.assert_array_equal(a[column], b[column])
    assert packed.series.path.name == "series.csv.gz"


def test_a_corrupt_gzip_table_names_the_compressed_file(run_dir):
    f = run_dir / "series.csv"
    (run_dir / "series.csv.gz").write_bytes(gzip.compress(f.read_bytes())[:40])
    f.unlink()
    with pytest.raises(ReadError, match=r"series\.csv\.gz.*cannot be read"):
        read_run(run_dir)


def test_a_header_only_table_has_empty_columns(tmp_path):
    f = tmp_path / "fractures.csv"
    f.write_text("time [s],step [1]\n")
    t = read_table(f)
    assert len(t) == 0 and t["time"].shape == (0,)


@pytest.mark.parametrize("text, message", [
    ("", "empty"),
    ("time [s],strain\n0,1\n", "bad header: column 2 is 'strain'"),
    ("time [s],time [s]\n0,1\n", "'time' appears twice"),
    ("time [s],strain [1]\n0,1\n0.1\n", "line 3: 1 values, the header has 2 columns"),
    ("time [s],strain [1]\n0,1\n0.1,abc\n", "line 3, column 'strain': 'abc' is not a number"),
])
def test_table_errors_name_the_file_and_the_fault(tmp_path, text, message):
    f = tmp_path / "series.csv"
    f.write_text(text)
    with pytest.raises(ReadError) as e:
        read_table(f)
    assert e.value.path == str(f) and message in str(e.value)


def test_run_errors_name_the_file(tmp_path, run_dir):
    with pytest.raises(ReadError, match="not a run directory"):
        read_run(tmp_path)
    with pytest.raises(ReadError, match="missing"):
        read_run(tmp_path / "nowhere")
    (run_dir / "series.csv").unlink()
    with pytest.raises(ReadError) as e:
        read_run(run_dir)
    assert e.value.path == str(run_dir / "series.csv") and "missing" in e.value.what
    (run_dir / "summary.json").write_text("{not json")
    with pytest.raises(ReadError) as e:
        read_run(run_dir)
    assert e.value.path == str(run_dir / "summary.json") and "not valid JSON" in e.value.what


def test_an_ensemble_uses_its_completed_members_in_index_order_and_reports_the_rest(tmp_path):
    root = synthetic.write_ensemble(
        tmp_path / "e", 6, np.random.default_rng(1),
        states=["completed", "pending", "completed", "failed", "stopped", "completed"],
        member_kw=[{}, {}, {}, {}, {}, {"invariants_held": False}])
    meta = json.loads((root / "ensemble.json").read_text())
    meta["members"].reverse()  # the file's order is not the member order
    (root / "ensemble.json").write_text(json.dumps(meta))
    e = read_ensemble(root)
    assert [r.name for r in e.members] == ["member_000", "member_002"]
    assert dict(e.skipped) == {"member_001": "pending", "member_003": "failed",
                               "member_004": "stopped", "member_005": "invariants broken: mass"}
    kept = read_ensemble(root, keep_broken_invariants=True)
    assert [r.name for r in kept.members] == ["member_000", "member_002", "member_005"]
    assert kept.kept_broken == ["member_005"]


def test_a_completed_member_whose_summary_says_otherwise_is_skipped(tmp_path):
    root = synthetic.write_ensemble(tmp_path / "e", 3, np.random.default_rng(1))
    s = json.loads((root / "member_001" / "summary.json").read_text())
    s["invariants"]["held"] = False
    s["invariants"]["checks"]["overlap"]["held"] = False
    (root / "member_001" / "summary.json").write_text(json.dumps(s))
    e = read_ensemble(root)
    assert len(e.members) == 2
    assert e.skipped == [("member_001", "invariants broken: overlap")]


def test_ensemble_errors_name_the_file(tmp_path):
    root = synthetic.write_ensemble(tmp_path / "e", 3, np.random.default_rng(1))
    meta = json.loads((root / "ensemble.json").read_text())
    import shutil
    shutil.rmtree(root / "member_002")
    with pytest.raises(ReadError) as e:
        read_ensemble(root)
    assert e.value.path == str(root / "member_002")
    meta["format"] = "fracture ensemble 9"
    (root / "ensemble.json").write_text(json.dumps(meta))
    with pytest.raises(ReadError) as e:
        read_ensemble(root)
    assert e.value.path == str(root / "ensemble.json") and "fracture ensemble 9" in e.value.what
    (tmp_path / "empty").mkdir()
    with pytest.raises(ReadError, match="not an ensemble"):
        read_ensemble(tmp_path / "empty")
    with pytest.raises(ReadError, match="a run directory, not an ensemble"):
        read_ensemble(root / "member_000")


def test_a_directory_of_run_directories_is_an_ensemble(tmp_path):
    rng = np.random.default_rng(2)
    for name in ("r2", "r1", "r3"):
        synthetic.write_run(tmp_path / "runs" / name, rng, completed=name != "r3")
    e = read_ensemble(tmp_path / "runs")
    assert [r.name for r in e.members] == ["r1", "r2"] and e.skipped == [("r3", "not completed")]
    assert e.meta is None


def test_the_studies_read_series_delegates_and_keeps_its_lists(run_dir):
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
    import common
    cols = common.read_series(run_dir / "series.csv")
    assert list(cols) == read_run(run_dir).series.names
    assert all(type(v) is list and all(type(x) is float for x in v) for v in cols.values())
    assert cols["strain"] == list(read_run(run_dir).series["strain"])


def test_a_summary_alone_reads_and_its_errors_name_the_file(tmp_path, run_dir):
    # A directory fracture writes only a summary into (a mesh, generated shapes) reads as one.
    mesh = tmp_path / "mesh"
    mesh.mkdir()
    (mesh / "summary.json").write_text(json.dumps({"particles": 12, "units": {"area": "m^2"}}))
    assert read_summary(mesh) == {"particles": 12, "units": {"area": "m^2"}}
    assert read_summary(run_dir) == read_run(run_dir).summary
    with pytest.raises(ReadError, match="missing") as e:
        read_summary(tmp_path / "none")
    assert e.value.path == str(tmp_path / "none" / "summary.json")
    (mesh / "summary.json").write_text("[1, 2]")
    with pytest.raises(ReadError, match="not a JSON object"):
        read_summary(mesh)
    (mesh / "summary.json").write_text("{")
    with pytest.raises(ReadError, match="not valid JSON"):
        read_summary(mesh)


def test_a_runs_cost_comes_from_the_most_complete_record_there_is(tmp_path, run_dir):
    run = read_run(run_dir)
    assert member_cost(run) == (None, None, False)  # the synthetic summary has no wall time
    (run_dir / "cost.json").write_text(json.dumps({"wall_s": 30.0, "cpu_s": 20.0}))
    assert member_cost(read_run(run_dir)) == (30.0, 20.0, True)
    (tmp_path / "ensemble.json").write_text(json.dumps({"members": [
        {"dir": "run", "state": "completed", "wall_s": 50.0, "cpu_s": 40.0}]}))
    assert member_cost(read_run(run_dir), tmp_path) == (50.0, 40.0, True)
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["cost_all_processes"] = {"wall_s": 70.0, "cpu_s": 60.0, "processes": 3,
                                     "complete": True}
    (run_dir / "summary.json").write_text(json.dumps(summary))
    assert member_cost(read_run(run_dir), tmp_path) == (70.0, 60.0, True)
    summary["cost_all_processes"]["complete"] = False  # an older checkpoint had no record
    (run_dir / "summary.json").write_text(json.dumps(summary))
    assert member_cost(read_run(run_dir), tmp_path) == (50.0, 40.0, True)
    (tmp_path / "ensemble.json").unlink()
    (run_dir / "cost.json").write_text("[1, 2]")
    with pytest.raises(ReadError, match=r"cost\.json.*wall_s"):
        member_cost(read_run(run_dir))


def test_a_kept_ensemble_reads_its_member_folders(tmp_path):
    # workflow/scripts/kept_results.py keeps the settings in ensemble.json (no members list)
    # and each completed member in member_<k>, its CSV files gzip-compressed.
    kept = tmp_path / "kept"
    for k in (0, 3):
        synthetic.write_run(kept / f"member_00{k}", np.random.default_rng(k))
        for name in ("series", "fractures", "fragments"):
            f = kept / f"member_00{k}" / f"{name}.csv"
            f.with_name(f.name + ".gz").write_bytes(gzip.compress(f.read_bytes()))
            f.unlink()
    (kept / "ensemble.json").write_text(json.dumps({
        "format": "fracture ensemble 1", "scene": "pipeline/scenes/oedometer.toml",
        "overrides": ["loading.duration=20.0"], "realisations": 8, "first_seed": 1,
        "vary": "sample"}))
    e = read_ensemble(kept)
    assert [r.path.name for r in e.members] == ["member_000", "member_003"]
    assert e.meta["realisations"] == 8
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "ensemble.json").write_text((kept / "ensemble.json").read_text())
    with pytest.raises(ReadError, match="no member_\\* run directory"):
        read_ensemble(empty)
