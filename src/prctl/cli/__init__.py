"""The `prctl` command line: one module a command, heavy imports inside the commands."""
