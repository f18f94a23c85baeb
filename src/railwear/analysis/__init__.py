"""Post-processing: dominant orders, spectra, migration, conicity."""
