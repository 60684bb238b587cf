"""Layer 3, code generation from a derivation: the C printer (:mod:`.printer`) and the emitter
(:mod:`.emit`) that renders the templates of the top-level ``templates/`` directory (shipped in the
wheel as ``mmsgen/templates``)."""
