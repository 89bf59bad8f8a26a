"""The `uldaq://` backend: MCC DAQ boards through MCC's libuldaq.

One package per URL scheme, so the registry imports it only when a `uldaq://` URL is
used, and the `uldaq` binding itself is imported only inside (`driver`), so even this
package loads on a machine without libuldaq. The layers: `driver` is the only module
that touches the binding, `errors` turns its codes into prctl errors with a hint,
`selection` picks a device from the URL, `fit` checks it can serve the rig, `board` is
the `Board` the control loop drives, and `discover` lists the devices plugged in.
"""

from prctl.boards.mcc.board import CAPABILITIES, FORM, OPTIONS, open_board
from prctl.boards.mcc.discover import discover
from prctl.boards.mcc.selection import check_url

__all__ = ["CAPABILITIES", "FORM", "OPTIONS", "check_url", "discover", "open_board"]
