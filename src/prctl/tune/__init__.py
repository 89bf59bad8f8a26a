"""`prctl tune`: PID gains derived from the rig's motor model (`gains`)."""
