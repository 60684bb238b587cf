"""The Jinja2 templates of the generated files (shipped in the wheel as ``mmsgen.templates``)."""
from pathlib import Path

DIRECTORY = Path(__file__).resolve().parent     # the one place the templates are found (codegen.emit.templates_dir)
