"""Profiles fitted to a user's own data: a ground to measured ruts or strains
(:mod:`~haulcli.calibrate.ground`), a truck's payload calibration to its logs, on-board or
against weighbridge tickets (:mod:`~haulcli.calibrate.payload`), and a truck's struts to
its logs (:mod:`~haulcli.calibrate.truck`)."""
