import pyarrow as pa
import pytest

from haulcli.io.writers import TableWriter, atomic_path, dumps_json, write_json


def test_interrupted_table_leaves_nothing_behind(tmp_path):
    schema = pa.schema([("x", pa.float64())])
    target = tmp_path / "log.seconds.parquet"
    with pytest.raises(KeyboardInterrupt), TableWriter(target, schema) as writer:
        writer.write(pa.table({"x": [1.0, 2.0]}, schema=schema))
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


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
