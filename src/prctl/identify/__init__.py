"""`prctl identify`: the rig's motor model measured from the rig itself.

`excitation` designs the experiment, `experiment` plays it on the runner, `windows` and
`fit` fit the plant model to the record, `rigfile` writes the identified rig.
"""
