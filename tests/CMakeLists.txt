# Tests are added as the suite grows; see tests/README.md.
