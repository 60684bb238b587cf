"""Layer 5, studies of a compiled model: linearisation and eigenvalues (:mod:`.linear`), plots
(:mod:`.plots`), design sweeps (:mod:`.sweep`) and the independent numerical reference the tests
check the C against (:mod:`.reference`)."""
