"""pint's answers for the units prctl reads most, so that reading them needs no pint.

Written by `scripts/unit_table.py` (run it again after adding a unit to a shipped config
or to the code); tests/unit/test_unit_table.py checks every entry against pint and that
the shipped configs need nothing else. Maps a unit expression's factors (`units.Factors`)
to its SI factor and dimensions (`units.Dimensions`).
"""

from __future__ import annotations

SI_FACTORS: dict[tuple[tuple[str, int], ...], tuple[float, tuple[tuple[str, float], ...]]] = {
    (): (1.0, ()),
    (("A", 1),): (1.0, (("[current]", 1.0),)),
    (("H", 1),): (1.0, (("[current]", -2.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0))),
    (("N", 1), ("m", 1)): (1.0, (("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0))),
    (("N", 1), ("m", 1), ("A", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("N", 1), ("m", 1), ("s", 1), ("rad", -1)): (
        1.0,
        (("[length]", 2.0), ("[mass]", 1.0), ("[time]", -1.0)),
    ),
    (("V", 1),): (1.0, (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -3.0))),
    (("V", 1), ("m", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 1.0), ("[mass]", 1.0), ("[time]", -3.0)),
    ),
    (("V", 1), ("m", -1), ("s", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 1.0), ("[mass]", 1.0), ("[time]", -4.0)),
    ),
    (("V", 1), ("rad", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -3.0)),
    ),
    (("V", 1), ("rad", -1), ("s", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -4.0)),
    ),
    (("V", 1), ("s", 1), ("m", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 1.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("V", 1), ("s", 1), ("rad", -1)): (
        1.0,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("cm", 1),): (0.01, (("[length]", 1.0),)),
    (("deg", 1),): (0.017453292519943295, ()),
    (("degree", 1),): (0.017453292519943295, ()),
    (("dimensionless", 1),): (1.0, ()),
    (("ft", 1),): (0.30479999999999996, (("[length]", 1.0),)),
    (("in", 1),): (0.0254, (("[length]", 1.0),)),
    (("in", 1), ("V", -1)): (
        0.0254,
        (("[current]", 1.0), ("[length]", -1.0), ("[mass]", -1.0), ("[time]", 3.0)),
    ),
    (("kg", 1),): (1.0, (("[mass]", 1.0),)),
    (("kg", 1), ("m", 2)): (1.0, (("[length]", 2.0), ("[mass]", 1.0))),
    (("m", 1),): (1.0, (("[length]", 1.0),)),
    (("m", 1), ("V", -1)): (
        1.0,
        (("[current]", 1.0), ("[length]", -1.0), ("[mass]", -1.0), ("[time]", 3.0)),
    ),
    (("mH", 1),): (
        0.001,
        (("[current]", -2.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("mV", 1),): (
        0.001,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -3.0)),
    ),
    (("min", 1),): (60.0, (("[time]", 1.0),)),
    (("mm", 1),): (0.001, (("[length]", 1.0),)),
    (("mrad", 1),): (0.001, ()),
    (("ms", 1),): (0.001, (("[time]", 1.0),)),
    (("ohm", 1),): (
        1.0,
        (("[current]", -2.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -3.0)),
    ),
    (("ozf", 1), ("in", 1)): (
        0.007061551814226044,
        (("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("ozf", 1), ("in", 1), ("A", -1)): (
        0.007061551814226044,
        (("[current]", -1.0), ("[length]", 2.0), ("[mass]", 1.0), ("[time]", -2.0)),
    ),
    (("ozf", 1), ("in", 1), ("rad", -1), ("s", 1)): (
        0.007061551814226044,
        (("[length]", 2.0), ("[mass]", 1.0), ("[time]", -1.0)),
    ),
    (("ozf", 1), ("in", 1), ("s", 1), ("rad", -1)): (
        0.007061551814226044,
        (("[length]", 2.0), ("[mass]", 1.0), ("[time]", -1.0)),
    ),
    (("ozf", 1), ("in", 1), ("s", 2)): (0.007061551814226044, (("[length]", 2.0), ("[mass]", 1.0))),
    (("ozf", 1), ("s", 2), ("in", -1)): (10.945427202904778, (("[mass]", 1.0),)),
    (("rad", 1),): (1.0, ()),
    (("rad", 1), ("V", -1)): (
        1.0,
        (("[current]", 1.0), ("[length]", -2.0), ("[mass]", -1.0), ("[time]", 3.0)),
    ),
    (("rad", 1), ("s", -1)): (1.0, (("[time]", -1.0),)),
    (("s", 1),): (1.0, (("[time]", 1.0),)),
    (("um", 1),): (1e-06, (("[length]", 1.0),)),
    (("µm", 1),): (1e-06, (("[length]", 1.0),)),
}
