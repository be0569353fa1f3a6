"""The faults and the payload-true scenarios a sample log can hold, by name: plain data,
so the command line's ``--help`` lists them without loading the generator
(:mod:`haulcli.synth.cycles`) or numpy."""

from __future__ import annotations

from dataclasses import dataclass

#: Faults ``haulcli sample --fault`` can inject, each a kind ``haulcli check`` finds.
FAULTS = (
    "missing-sample",
    "non-positive",
    "implausible",
    "text-in-number",
    "duplicate-time",
    "time-backwards",
    "gap",
    "truncated-line",
)


@dataclass(frozen=True)
class Scenario:
    """What the payload-true cycles of a sample log hold.

    Attributes
    ----------
    name : str
        The scenario's name, as ``haulcli sample --scenario`` takes it.
    off_centre : bool
        Every third load off centre to one side, every third after it to the front or rear.
    overload : bool
        Every fifth load at 112–117 % of the nominal payload, and every fifth at 121–125 %.
    leak : str or None
        A strut (LF, RF, LR, RR) that loses 7 % of its gas charge each cycle (to 35 %).
    lean_left : float
        Every load's left share above the ideal. [-]
    empty_factor : float
        The empty truck's strut forces against the profile's (another body, a liner,
        carry-back: a truck heavier or lighter empty). [-]
    """

    name: str
    off_centre: bool = False
    overload: bool = False
    leak: str | None = None
    lean_left: float = 0.0
    empty_factor: float = 1.0


#: The scenarios ``haulcli sample --scenario`` knows; ``field`` is the thesis-field truck.
SCENARIOS = {
    "field": Scenario("field", lean_left=0.02),
    "haul": Scenario("haul"),
    "off-centre": Scenario("off-centre", off_centre=True),
    "overload": Scenario("overload", overload=True),
    "leak": Scenario("leak", leak="LR"),
    "mixed": Scenario("mixed", off_centre=True, overload=True, leak="LR"),
}
