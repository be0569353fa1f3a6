import pytest

from haulcli.io.columns import fold


@pytest.mark.parametrize(
    ("header", "channel", "unit"),
    [
        ("Left Rear Suspension Cylinder", "LR", None),
        ("Suspension Cylinder Left Rear", "LR", None),
        ("LR", "LR", None),
        ("lr_kpa", "LR", "kpa"),
        ("LR (psi)", "LR", "psi"),
        ("Left Rear Suspension Cylinder Value kPa", "LR", "kpa"),
        ("RIGHT-FRONT strut pressure [bar]", "RF", "bar"),
        ("rf", "RF", None),
        ("Left Front Suspension Cylinder", "LF", None),
        ("rr_MPa", "RR", "mpa"),
        ("ReadTime", "time", None),
        ("Timestamp", "time", None),
        ("time_s", "time", None),
        ("Ground Speed", "speed", None),
        ("Ground Speed (km/h)", "speed", None),
        ("Payload (t)", "payload", None),
        ("Cycle", "cycle", None),
        ("Field", "field", None),
        ("Value", "value", None),
        ("Engine Speed", None, None),
        ("Left Suspension", None, None),
    ],
)
def test_fold(header, channel, unit):
    assert fold(header) == (channel, unit)
