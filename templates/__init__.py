"""The Jinja2 templates of the generated files (shipped in the wheel as ``mmsgen.templates``)."""
