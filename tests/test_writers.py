import pyarrow as pa
import pytest

from haulcli.io.writers import OutputSet, TableWriter, atomic_path, dumps_json, write_json


def test_interrupted_table_leaves_nothing_behind(tmp_path):
    schema = pa.schema([("x", pa.float64())])
    target = tmp_path / "log.seconds.parquet"
    with pytest.raises(KeyboardInterrupt), OutputSet() as outputs:
        with TableWriter(outputs.path(target), schema) as writer:
            writer.write(pa.table({"x": [1.0, 2.0]}, schema=schema))
        outputs.text(tmp_path / "log.events.csv", "position\n")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_a_set_of_outputs_appears_together_with_its_metadata(tmp_path):
    schema = pa.schema([("x", pa.float64())])
    with OutputSet() as outputs:
        path = outputs.path(tmp_path / "log.seconds.parquet")
        with TableWriter(path, schema, metadata={"haulcli.input": "x"}) as writer:
            writer.write(pa.table({"x": [1.0, 2.0]}, schema=schema))
        outputs.json(tmp_path / "log.summary.json", {"a": 1})
        # Before the commit only the two hidden temporaries are there.
        hidden = sorted(p.name.rsplit(".", 2)[0] for p in tmp_path.iterdir())
        assert hidden == [".log.seconds.parquet", ".log.summary.json"]
        outputs.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.seconds.parquet", "log.summary.json"]
    import pyarrow.parquet as pq

    assert pq.read_schema(tmp_path / "log.seconds.parquet").metadata[b"haulcli.input"] == b"x"


def test_failed_rewrite_keeps_the_old_file(tmp_path):
    target = tmp_path / "a.summary.json"
    write_json(target, {"old": 1})
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk full")
    assert target.read_text() == '{\n  "old": 1\n}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["a.summary.json"]


def test_json_is_stable_and_nan_is_null():
    assert dumps_json({"b": float("nan"), "a": [1.5, float("inf")]}) == (
        '{\n  "b": null,\n  "a": [\n    1.5,\n    null\n  ]\n}\n'
    )


def _old_set(folder):
    for name in ("log.seconds.csv", "log.events.csv", "log.summary.json"):
        (folder / name).write_text(f"old {name}\n")


def test_a_rename_failing_mid_commit_puts_the_old_set_back(tmp_path, monkeypatch):
    """All or none: the second rename fails (a mount gone read-only): the first new file
    is taken back and every old file is where it was."""
    import os

    _old_set(tmp_path)
    real, placed = os.replace, []

    def replace(src, dst):
        if not str(dst).endswith(".tmp"):  # a new file onto its target
            placed.append(dst)
            if len(placed) == 2:
                raise OSError(30, "Read-only file system")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match="Read-only"), OutputSet() as outputs:
        for name in ("log.seconds.csv", "log.events.csv", "log.summary.json"):
            outputs.text(tmp_path / name, f"new {name}\n")
        outputs.commit()
    monkeypatch.undo()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["log.events.csv", "log.seconds.csv", "log.summary.json"]
    for name in names:
        assert (tmp_path / name).read_text() == f"old {name}\n"


def test_a_folder_in_the_way_of_an_output_moves_nothing(tmp_path):
    _old_set(tmp_path)
    (tmp_path / "log.cycles.csv").mkdir()
    with pytest.raises(IsADirectoryError, match="log.cycles.csv"), OutputSet() as outputs:
        for name in ("log.seconds.csv", "log.events.csv", "log.cycles.csv"):
            outputs.text(tmp_path / name, "new\n")
        outputs.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "log.cycles.csv",
        "log.events.csv",
        "log.seconds.csv",
        "log.summary.json",
    ]
    assert (tmp_path / "log.seconds.csv").read_text() == "old log.seconds.csv\n"


def test_a_signal_just_after_a_temporary_is_made_leaves_nothing(tmp_path, monkeypatch):
    """The temporary is named for removal before it is made: Ctrl-C landing right after
    the file appears (where a signal test sends it) leaves no hidden file (found by the
    signal tests on a loaded machine)."""
    import os

    real = os.open

    def then_interrupted(*args, **kwargs):
        real(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "open", then_interrupted)
    with pytest.raises(KeyboardInterrupt), OutputSet() as outputs:
        outputs.path(tmp_path / "log.seconds.parquet")
    with pytest.raises(KeyboardInterrupt), atomic_path(tmp_path / "log.summary.json"):
        pass
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_a_removed_output_comes_back_when_the_commit_fails(tmp_path, monkeypatch):
    """An earlier run's cycles file that this set removes is removed with the commit, not
    before: when the commit fails, it is there again (all or none)."""
    import os

    _old_set(tmp_path)
    (tmp_path / "log.cycles.csv").write_text("old cycles\n")
    real = os.replace

    def replace(src, dst):
        if str(src).endswith(".tmp") and "old-" not in str(src) and "summary" in str(dst):
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match="No space"), OutputSet() as outputs:
        outputs.text(tmp_path / "log.events.csv", "new\n")
        outputs.remove(tmp_path / "log.cycles.csv")
        outputs.text(tmp_path / "log.summary.json", "new\n")
        outputs.commit()
    monkeypatch.undo()
    assert (tmp_path / "log.cycles.csv").read_text() == "old cycles\n"
    assert (tmp_path / "log.events.csv").read_text() == "old log.events.csv\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "log.cycles.csv",
        "log.events.csv",
        "log.seconds.csv",
        "log.summary.json",
    ]
    with OutputSet() as outputs:  # and with a commit that succeeds, it goes
        outputs.remove(tmp_path / "log.cycles.csv")
        outputs.text(tmp_path / "log.summary.json", "new\n")
        outputs.commit()
    assert not (tmp_path / "log.cycles.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
