import os

# Wide terminal for rich, so messages are not wrapped mid-phrase in assertions.
os.environ["COLUMNS"] = "250"

import signal
import threading

import pytest
from helpers import SUITE_EXAMPLES
from hypothesis import HealthCheck, Phase, settings
from typer.testing import CliRunner

from haulcli.cli import app

# Hypothesis profiles. "suite", loaded by default (make test): derandomized, so every run
# tries the same cases and CI is reproducible, with SUITE_EXAMPLES (20) cases a property
# (tests/helpers.py:cases). "fuzz" (make fuzz, or --hypothesis-profile fuzz): random cases,
# max_examples HAULCLI_FUZZ_EXAMPLES (2000 when unset), each fuzz test its share of them
# (tests/test_fuzz.py); failures kept in .hypothesis/ and replayed first on the next run.
# A fuzz case runs whole commands: no deadline, slow or large data is expected, and no
# explain phase (it reruns a failing case hundreds of times).
_FUZZ_CASES = {
    "deadline": None,
    "phases": [p for p in Phase if p is not Phase.explain],
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}
settings.register_profile(
    "suite", max_examples=SUITE_EXAMPLES, derandomize=True, database=None, **_FUZZ_CASES
)
settings.register_profile(
    "fuzz", max_examples=int(os.environ.get("HAULCLI_FUZZ_EXAMPLES") or 2000), **_FUZZ_CASES
)
settings.load_profile("fuzz" if os.environ.get("HAULCLI_FUZZ_EXAMPLES") else "suite")

_SIGNALS = [getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """Each test leaves the test run's SIGINT, SIGTERM and SIGHUP handlers as it found
    them (a command run in-process installs haulcli's own while it runs), so a signal to
    the test run (timeout, Ctrl-C) stops it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {s: signal.getsignal(s) for s in _SIGNALS}
    yield
    for signum, handler in saved.items():
        if handler is not None and signal.getsignal(signum) is not handler:
            signal.signal(signum, handler)


@pytest.fixture
def run():
    """Run the haulcli CLI in-process; returns the result (exit_code, stdout, stderr)."""
    runner = CliRunner()

    def invoke(*args, input=None):
        return runner.invoke(app, [str(a) for a in args], input=input, catch_exceptions=False)

    return invoke


# -- results made once a test run, read (never changed) by the tests that take them --------


@pytest.fixture(scope="session")
def analyzed_sample(tmp_path_factory):
    """``haulcli analyze sample_logs/cycle.csv`` into a folder of its own, as a user runs
    it (default options, the table printed): the folder and the command's result. Read
    it; copy it to change it."""
    from helpers import SAMPLES

    out = tmp_path_factory.mktemp("analyzed_sample")
    result = CliRunner().invoke(
        app, ["analyze", str(SAMPLES / "cycle.csv"), "--out", str(out)], catch_exceptions=False
    )
    assert result.exit_code == 0, result.output
    return out, result


@pytest.fixture(scope="session")
def sample_result():
    """``haulcli.analyze(sample_logs/cycle.csv)`` in memory, default options (read it:
    its tables are immutable; write it to a folder of the test's own)."""
    from helpers import SAMPLES

    import haulcli

    return haulcli.analyze(SAMPLES / "cycle.csv")


@pytest.fixture(scope="session")
def route_logs(tmp_path_factory):
    """The sample route's logs: two trucks, two days of 1.5 h, 1 Hz GPS in the logs,
    graded from day 1 (``synth.route.write_route``, seed 3). Read them; copy to change."""
    from haulcli.synth import route

    folder = tmp_path_factory.mktemp("route") / "logs"
    route.write_route(folder, trucks=2, days=2, hours=1.5, seed=3)
    return folder


@pytest.fixture(scope="session")
def dask_scheduler():
    """The address of a dask LocalCluster (two single-threaded worker processes, as
    docs/scaling.md starts one) kept for the whole test run, for the tests that run a
    batch on a cluster given by ``--scheduler``."""
    distributed = pytest.importorskip("distributed")
    import dask

    # It waits most of the run between the tests that use it: its processes look up from
    # waiting every second, not 50 times a second (the event loop's tick, the workers'
    # memory monitor), and sample no profile (about 0.1 CPU second a second idle, 0.03
    # so: dask's defaults are what test_batch.py's own cluster of docs/scaling.md has).
    quiet = {
        "distributed.admin.tick.interval": "1s",
        "distributed.worker.memory.monitor-interval": "1s",
        "distributed.worker.profile.enabled": False,
    }
    with dask.config.set(quiet):  # read as it starts (the other tests' clusters: defaults)
        cluster = distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        )
    with cluster:
        yield cluster.scheduler_address
