"""Layer 5, what mmsgen writes for other tools: the FMI 2.0 co-simulation FMU (:mod:`.fmu`) and
the standalone 3D view of a run (:mod:`.view`)."""
