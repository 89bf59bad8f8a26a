"""`prctl serve`: the board's owner on the lab PC, taking moves over a Unix socket.

The rooms: `daemon` (start to stop, in two processes), then from the socket inwards
`listener` and `systemd` (the sockets systemd hands over, its notifications), `server`
(connections and request lines), `protocol` (the requests and the reply envelope),
`handlers` (a request to a backend call), `api_process` (the API process, and its link
to the loop process), `channel` (the socket pair between them), `messages` (what crosses
it), `snapshot` (the status the loop publishes in shared memory), `loop_end` (the
channel's end in the loop process), `controller` (the control thread that owns the
board), `jobs` (a move or a zero, and how each is answered), `replies` (the typed
answers and their JSON), `watchdog` (systemd's watchdog fed from the loop), `records`
(the run records `status` and `runs` show). Clients: `client`, `follow`. The API's
error codes live with the exit codes, in `prctl.errors`.
"""
