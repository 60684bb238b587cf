"""Layer 4, the generated C at run time: compiling it (:mod:`.build`), calling it from numpy
(:mod:`.compiled`), initial states (:mod:`.initial`), integration (:mod:`.integrate`), the validity
events of a run (:mod:`.events`), the one run pipeline used by the CLI, the demo and the Python API
(:mod:`.run`), and the CSV and run-description files (:mod:`.tables`)."""
