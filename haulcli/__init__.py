"""haulcli: what a haul truck's struts, tires and the ground under them went through.

The physics lives in :mod:`haulcli.models` (pure functions of arrays), truck and tire
parameters in :mod:`haulcli.profiles`, the per-second pipeline in
:mod:`haulcli.pipeline`, readers and writers in :mod:`haulcli.io`, and the command line
in :mod:`haulcli.cli`.
"""

__version__ = "0.1.0"
