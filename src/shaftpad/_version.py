"""The version of shaftpad, in one place: setuptools reads it without importing the package
(``[tool.setuptools.dynamic]`` of pyproject.toml), ``shaftpad.__version__`` re-exports it and
the files' provenance records it. Imports nothing."""

__version__ = "0.2.0"
