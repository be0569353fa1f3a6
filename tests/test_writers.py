import pyarrow as pa
import pytest

from haulcli.io.writers import OutputSet, TableWriter, atomic_path, dumps_json, write_text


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
    write_text(target, dumps_json({"old": 1}))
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


# -- the writer thread of TableWriter ------------------------------------------------------


def _pieces(count=6, rows=1000):
    """Pieces of a table with the per-second table's kinds of column (a time, text, NaN,
    a bool, an int with nulls, a dictionary)."""
    import numpy as np

    schema = pa.schema(
        [
            ("time", pa.timestamp("ms", tz="UTC")),
            ("p", pa.string()),
            ("x", pa.float64()),
            ("b", pa.bool_()),
            ("cycle", pa.int64()),
            ("state", pa.dictionary(pa.int8(), pa.string())),
        ]
    )
    states = pa.array(["loading", 'a "quoted", state'])
    pieces = []
    for k in range(count):
        x = np.arange(rows) / 3.0 + k
        x[::7] = np.nan
        pieces.append(
            pa.table(
                {
                    "time": pa.array(np.arange(rows) * 1000 + k, pa.timestamp("ms", tz="UTC")),
                    "p": (["LF", "RR"] * rows)[:rows],
                    "x": x,
                    "b": x > k + 100,
                    "cycle": pa.array(np.arange(rows), mask=np.arange(rows) % 5 == 0),
                    "state": pa.DictionaryArray.from_arrays(
                        pa.array(np.arange(rows) % 2, pa.int8()), states
                    ),
                },
                schema=schema,
            )
        )
    return schema, pieces


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
@pytest.mark.parametrize("count", [0, 1, 6])
def test_the_writer_thread_writes_the_bytes_the_callers_thread_would(tmp_path, fmt, count):
    """Byte for byte, however many pieces (none: the header alone), an empty one too."""
    schema, pieces = _pieces(count, rows=999)
    pieces[1:1] = [pieces[0].slice(0, 0)] if pieces else []
    for background in (True, False):
        with TableWriter(tmp_path / f"{background}.{fmt}", schema, fmt, background=background) as w:
            for piece in pieces:
                w.write(piece)
        assert w.rows == 999 * count
    assert (tmp_path / f"True.{fmt}").read_bytes() == (tmp_path / f"False.{fmt}").read_bytes()


@pytest.mark.parametrize("failing", [0, 5])
def test_an_error_of_the_writer_thread_is_raised_in_the_callers(tmp_path, monkeypatch, failing):
    """The writer's own error (a full disk on the first piece, or on the last, which only
    the end of the block can raise), the temporary removed and the thread gone."""
    import pyarrow.parquet as pq

    real, written = pq.ParquetWriter.write_table, []

    def write_table(self, table, *args, **kwargs):
        if len(written) == failing:
            raise OSError(27, "File too large")
        written.append(table.num_rows)
        return real(self, table, *args, **kwargs)

    monkeypatch.setattr(pq.ParquetWriter, "write_table", write_table)
    schema, pieces = _pieces()
    with pytest.raises(OSError, match=r"^\[Errno 27\] File too large$"), OutputSet() as outputs:
        with TableWriter(outputs.path(tmp_path / "log.seconds.parquet"), schema) as writer:
            for piece in pieces:
                writer.write(piece)
    assert not writer._thread.is_alive()
    assert len(written) == failing
    assert list(tmp_path.iterdir()) == []


def test_an_interruption_while_the_thread_writes_leaves_nothing(tmp_path, monkeypatch):
    """Ctrl-C (or a signal's exception) with pieces still waiting: they are dropped, the
    thread has closed the file when the block is left, and no file is left behind."""
    import threading

    import pyarrow.parquet as pq

    real, started, release = pq.ParquetWriter.write_table, threading.Event(), threading.Event()

    def slow(self, table, *args, **kwargs):
        started.set()
        release.wait(5)
        return real(self, table, *args, **kwargs)

    monkeypatch.setattr(pq.ParquetWriter, "write_table", slow)
    schema, pieces = _pieces()
    with pytest.raises(KeyboardInterrupt), OutputSet() as outputs:
        with TableWriter(outputs.path(tmp_path / "log.seconds.parquet"), schema) as writer:
            writer.write(pieces[0])
            writer.write(pieces[1])  # waits while the first is written
            started.wait(5)
            threading.Timer(0.05, release.set).start()
            raise KeyboardInterrupt
    assert not writer._thread.is_alive()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("background", [True, False])
def test_a_parquet_table_is_hashed_as_it_is_written(tmp_path, monkeypatch, background):
    """The set's record of a streamed Parquet table (its size and sha256) is made from the
    bytes as they were written, the file not read again; the digest is the file's."""
    import hashlib

    schema, pieces = _pieces()
    with OutputSet() as outputs:
        tmp = outputs.path(tmp_path / "log.seconds.parquet")
        with TableWriter(tmp, schema, background=background) as writer:
            for piece in pieces:
                writer.write(piece)
        expected = "sha256:" + hashlib.sha256(tmp.read_bytes()).hexdigest()

        def unread(*args, **kwargs):
            raise AssertionError("the table was read back to hash it")

        with monkeypatch.context() as patched:
            patched.setattr(hashlib, "file_digest", unread)
            records = outputs.records()
        size = tmp.stat().st_size
    assert records == {"log.seconds.parquet": {"bytes": size, "sha256": expected}}


def test_a_table_changed_after_writing_is_hashed_again(tmp_path):
    """A file changed since its writer hashed it is read for its record, not trusted."""
    import hashlib

    schema, pieces = _pieces(2)
    with OutputSet() as outputs:
        tmp = outputs.path(tmp_path / "log.seconds.parquet")
        with TableWriter(tmp, schema, background=False) as writer:
            writer.write(pieces[0])
        with open(tmp, "ab") as fh:
            fh.write(b"x")
        record = outputs.records()["log.seconds.parquet"]
        assert record["sha256"] == "sha256:" + hashlib.sha256(tmp.read_bytes()).hexdigest()
        assert record["bytes"] == tmp.stat().st_size
