import os

# Wide terminal for rich, so messages are not wrapped mid-phrase in assertions.
os.environ["COLUMNS"] = "250"

import pytest
from hypothesis import HealthCheck, Phase, settings
from typer.testing import CliRunner

from haulcli.cli import app

# Hypothesis profiles. "suite", loaded by default (make test): derandomized, so every run
# tries the same cases and CI is reproducible, with hypothesis's max_examples of 100; each
# fuzz test (tests/test_fuzz.py) runs its share of that, a few dozen cases. "fuzz" (make
# fuzz, or --hypothesis-profile fuzz): random cases, max_examples HAULCLI_FUZZ_EXAMPLES
# (2000 when unset), so 20 times the suite's cases; failures kept in .hypothesis/ and
# replayed first on the next run. A fuzz case runs whole commands: no deadline, slow or
# large data is expected, and no explain phase (it reruns a failing case hundreds of times).
_FUZZ_CASES = {
    "deadline": None,
    "phases": [p for p in Phase if p is not Phase.explain],
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}
settings.register_profile("suite", derandomize=True, database=None, **_FUZZ_CASES)
settings.register_profile(
    "fuzz", max_examples=int(os.environ.get("HAULCLI_FUZZ_EXAMPLES") or 2000), **_FUZZ_CASES
)
settings.load_profile("fuzz" if os.environ.get("HAULCLI_FUZZ_EXAMPLES") else "suite")


@pytest.fixture
def run():
    """Run the haulcli CLI in-process; returns the result (exit_code, stdout, stderr)."""
    runner = CliRunner()

    def invoke(*args, input=None):
        return runner.invoke(app, [str(a) for a in args], input=input, catch_exceptions=False)

    return invoke
