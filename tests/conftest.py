import os

# Wide terminal for rich, so messages are not wrapped mid-phrase in assertions.
os.environ["COLUMNS"] = "250"

import pytest
from typer.testing import CliRunner

from haulcli.cli import app


@pytest.fixture
def run():
    """Run the haulcli CLI in-process; returns the result (exit_code, stdout, stderr)."""
    runner = CliRunner()

    def invoke(*args, input=None):
        return runner.invoke(app, [str(a) for a in args], input=input, catch_exceptions=False)

    return invoke
