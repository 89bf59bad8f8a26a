"""`prctl serve`: the board's owner on the lab PC, taking moves over a Unix socket."""
