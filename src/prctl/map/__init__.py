"""`prctl map`: where in the workspace a table lands, from many simulated moves."""
