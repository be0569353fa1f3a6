import json

from haulcli import __version__
from haulcli.profiles import available_trucks


def test_version(run):
    result = run("--version")
    assert result.exit_code == 0 and result.stdout.strip() == f"haulcli {__version__}"


def test_profiles_list_and_show(run):
    result = run("profiles")
    assert result.exit_code == 0, result.output
    assert "cat-797b" in result.stdout and "lab-0368m" in result.stdout
    result = run("profiles", "show", "cat-797b")
    assert result.exit_code == 0, result.output
    assert "LR.cylinder_area_m2" in result.stdout and "m²" in result.stdout
    assert "3757.4" in result.stdout  # k_r [3.4] in kN/m
    result = run("profiles", "show", "30-00r51")
    assert result.exit_code == 0 and "0.762" in result.stdout


def test_profiles_show_unknown_is_one_line_and_exit_2(run):
    """A usage error, as --truck komatsu-930 is for analyze; every kind of profile named."""
    result = run("profiles", "show", "komatsu-930")
    assert result.exit_code == 2
    told = " ".join(result.stderr.split())  # the console wraps a long line
    known = ", ".join(available_trucks())
    assert f"unknown profile 'komatsu-930'; known trucks: {known}; tires: 30-00r51" in told
    assert "grounds: oilsand-11pct-bitumen" in result.stderr
    assert "Traceback" not in result.output


def test_profiles_show_bad_file(run, tmp_path):
    path = tmp_path / "t.toml"
    path.write_text('name = "x"\n')
    result = run("profiles", "show", path)
    assert result.exit_code == 1 and result.stdout == ""  # a file, but not a valid profile
    assert "positions: missing" in result.stderr and "tire: missing" in result.stderr


def test_validate_model_table(run):
    from haulcli.thesis import validation_checks

    result = run("validate-model")
    assert result.exit_code == 0, result.output
    assert f"{len(validation_checks())} figures, all within tolerance." in result.stdout
    assert "OUT" not in result.stdout


def test_validate_model_json(run):
    result = run("validate-model", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["failed"] == 0
    tables = {c["table"] for c in data["checks"]}
    assert {"3.1", "3.2", "3.3"} <= tables
    field = [c for c in data["checks"] if c["table"] == "3.3" and c["quantity"] == "deflection"]
    assert abs(field[0]["model"] - 0.277) < 0.0005 and field[0]["measured"] == 0.270


def test_validate_model_fails_when_a_row_is_out(run, monkeypatch):
    from haulcli.thesis import Check

    bad = Check("x", "case", "q", "m", 1.0, 2.0, None, 0.1, False)
    monkeypatch.setattr("haulcli.thesis.validation_checks", lambda: [bad])
    result = run("validate-model")
    assert result.exit_code == 1 and "1 figures, 1 out of tolerance." in result.stdout
    row = next(line for line in result.stdout.splitlines() if "case" in line and "│ x" in line)
    assert [cell.strip() for cell in row.split("│")[1:-1]] == [
        "x", "case", "q", "m", "1", "2.0000", "+1.0000", "0.1", "", "OUT",
    ]  # fmt: skip
