"""Sample logs made here, for the examples, tests and benchmarks: haul cycles
(:mod:`~haulcli.synth.cycles`), and a route with GPS and planted road defects
(:mod:`~haulcli.synth.route`)."""
