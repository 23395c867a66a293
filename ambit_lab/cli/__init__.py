"""The ``ambit`` command line."""
