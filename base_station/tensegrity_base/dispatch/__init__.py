"""Primitive dispatch: LOAD_PRIMITIVE per strut from the gait tables, then EXECUTE with a
synchronised start and step synchronisation (STEP_REACHED from all three -> STEP_ADVANCE)."""
