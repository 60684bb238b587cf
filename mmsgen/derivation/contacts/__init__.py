"""The contact models' symbolic rows (paper §6.2), one module per model: a contact model is
declared once, as plain data, in :mod:`mmsgen.model.contact_types`, and its rows are written here
in the module that declaration names (:mod:`.kinematics` dispatches to it)."""
