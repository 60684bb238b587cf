"""Layer 0, the foundation every other layer stands on: the state layout named once
(:mod:`~mmsgen.core.layout`), the C interface the generator writes and the runtime reads
(:mod:`~mmsgen.core.interface`), the errors a user sees (:mod:`~mmsgen.core.errors`), the one
escaping point per output language (:mod:`~mmsgen.core.text`), the files mmsgen reads and writes
(:mod:`~mmsgen.core.files`), rotations as numbers and the run-time tolerances. Nothing here
imports another layer.

The layers, bottom to top (``tests/unit/test_layers.py`` holds the order):
``core`` < ``model`` < ``derivation`` < ``codegen`` < ``runtime`` < ``analysis``, ``export`` <
the application (``api``, ``cli``, ``demo``).
"""
