import json

import pandas as pd

from haulcli.reports.comparison import compare


def _table(path, values, positions=("LF", "RF")):
    pd.DataFrame({"time": [0.0, 0.0], "position": list(positions), "stroke_m": values}).to_csv(
        path, index=False
    )
    return path


def test_within_and_beyond_tolerance(tmp_path, run):
    a = _table(tmp_path / "a.seconds.csv", [0.1, 0.2])
    b = _table(tmp_path / "b.seconds.csv", [0.1, 0.2000001])
    assert compare(a, b, rtol=1e-5).same
    result = compare(a, b, rtol=1e-9)
    [d] = result.differences
    assert d.what == "column stroke_m"
    assert "1 of 2 rows differ; largest 1e-07 at row 2 (time=0.0, position=RF)" in d.detail
    cli = run("compare", a, b)
    assert cli.exit_code == 1 and "column stroke_m" in cli.stdout
    assert run("compare", a, b, "--rtol", "1e-5").exit_code == 0


def test_text_columns_rows_and_missing_columns(tmp_path):
    a = _table(tmp_path / "a.seconds.csv", [0.1, 0.2])
    b = _table(tmp_path / "b.seconds.csv", [0.1, 0.2], positions=("LF", "LR"))
    [d] = compare(a, b).differences
    assert d.what == "column position" and "expected 'RF', actual 'LR'" in d.detail
    pd.DataFrame({"time": [0.0], "stroke_m": [0.1]}).to_csv(tmp_path / "c.seconds.csv", index=False)
    whats = [d.what for d in compare(a, tmp_path / "c.seconds.csv").differences]
    assert whats == ["columns missing", "rows"]


def test_nan_equals_nan_and_summaries(tmp_path):
    a = _table(tmp_path / "a.seconds.csv", [float("nan"), 0.2])
    assert compare(a, a).same
    s1, s2 = tmp_path / "x.summary.json", tmp_path / "y.summary.json"
    s1.write_text(json.dumps({"input": {"file": "a.csv"}, "positions": {"LR": {"min": 0.03}}}))
    s2.write_text(json.dumps({"input": {"file": "b.csv"}, "positions": {"LR": {"min": 0.031}}}))
    [d] = compare(s1, s2).differences
    assert d.what == "positions.LR.min" and "expected 0.03, actual 0.031" in d.detail


def test_usage(tmp_path, run):
    result = run("compare", tmp_path / "none", tmp_path)
    assert result.exit_code == 2 and "no such file or folder" in result.stderr


def test_nan_columns_are_compared_as_numbers_within_tolerance(tmp_path):
    # damping_ratio is NaN on loaded front struts: such a column must still get --rtol.
    a, b = tmp_path / "a.seconds.csv", tmp_path / "b.seconds.csv"
    a.write_text("time,damping_ratio\n0,0.5\n1,nan\n2,\n", encoding="utf-8")
    b.write_text("time,damping_ratio\n0,0.50000000000001\n1,NaN\n2,nan\n", encoding="utf-8")
    assert compare(a, b, rtol=1e-9).same
    b.write_text("time,damping_ratio\n0,0.6\n1,nan\n2,\n", encoding="utf-8")
    [difference] = compare(a, b, rtol=1e-9).differences
    assert difference.what == "column damping_ratio" and "1 of 3 rows differ" in difference.detail


def test_at_80_columns_each_key_path_is_whole_and_each_file_named_once(tmp_path, run, monkeypatch):
    """Seen at 80 columns: every row repeated the file's name, folded mid-name
    (``cycle_faulty.summary.js``/``on``), and the key paths were folded where they
    differ (``…empty_pressure_kpa.L``/``F``); a time in a table read
    ``2024-03-04 06:13:16+00:00`` where the files write ``…Z``. Each file's name now
    heads its rows once, a key path is never broken, times are written as the files."""
    from rich.console import Console

    from haulcli.cli import compare as command

    monkeypatch.setattr(command, "console", Console(width=80))
    keys = {f"empty_pressure_kpa_{p}": 5000.0 for p in ("LF", "LR", "RF", "RR")}
    a, b = tmp_path / "a.summary.json", tmp_path / "b.summary.json"
    a.write_text(json.dumps({"cycles": {"levels": keys}}))
    b.write_text(json.dumps({"cycles": {"levels": {k: v + 1 for k, v in keys.items()}}}))
    times = pd.to_datetime(["2024-03-04T06:13:15Z", "2024-03-04T06:13:16Z"])
    for name, last in (("a", 1.0), ("b", 2.0)):
        pd.DataFrame({"time": times, "stroke_m": [0.1, last]}).to_parquet(
            tmp_path / f"{name}.seconds.parquet"
        )
    for left, right, file in ((a, b, "b.summary.json"), (tmp_path / "a.seconds.parquet",
                              tmp_path / "b.seconds.parquet", "b.seconds.parquet")):  # fmt: skip
        result = run("compare", left, right)
        assert result.exit_code == 1, result.output
        lines = result.stdout.splitlines()
        assert max(map(len, lines)) <= 80
        assert sum(file in line for line in lines) == 1, result.stdout
        if file.endswith("json"):
            for key in keys:
                assert f"cycles.levels.{key} " in result.stdout, key
        else:
            assert "(time=2024-03-04T06:13:16Z)" in " ".join(result.stdout.split())
