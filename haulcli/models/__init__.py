"""The truck–ground physics as pure, vectorised functions, one module per domain.

Every function takes floats, numpy arrays or pandas Series and returns the same kind;
a NaN sample gives NaN and no function raises on a bad sample. Units follow the thesis:
kPa, kN, m, m², kN/m, kN·s/m, s, kg; strains are fractions.
"""

from haulcli.models import dynamics, oilsand, suspension, tire

__all__ = ["dynamics", "oilsand", "suspension", "tire"]
