"""The planning stage: from a rig, a start pose and a picture point to the table a move plays.

Everything here is a pure function of its inputs, vectorised with numpy, and runs before
anything moves, so an unreachable target or a saturated command is refused while the rig
is still at rest. `moveplan` is the entry; `planner` makes the cubic path, `inverse_model`
the computed-torque volts, `links` the linkage's joint loads, `derived` the motor constants
the config implies.
"""
