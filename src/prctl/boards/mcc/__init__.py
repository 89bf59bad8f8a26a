"""The `uldaq://` backend: MCC DAQ boards through MCC's libuldaq.

One package per URL scheme, so the registry imports it only when a `uldaq://` URL is
opened, and the `uldaq` binding itself is imported only inside (`driver`), so even
this package loads on a machine without libuldaq. The layers: `driver` is the only
module that touches the binding, `errors` turns its codes into prctl errors with a
hint, `selection` picks a device from the URL, `fit` checks it can serve the rig, and
`board` is the `Board` the control loop drives.
"""

from prctl.boards.mcc.board import FORM, OPTIONS, open_board

__all__ = ["FORM", "OPTIONS", "open_board"]
