"""Input/output: configs, profile files, result datasets."""
