"""Layer 1, the model a user writes: the model file's schema and loader (:mod:`.loader`, frozen
dataclasses in :mod:`.schema`), the contact models' declarations as plain data
(:mod:`.contact_types`), parameter expressions and their validity conditions, URDF import
(:mod:`.urdf`), scenarios (:mod:`.scenario`) and the command line's value syntax (:mod:`.specs`)."""
