"""Post-processing and analyses: dominant orders, spectra, migration, conicity, stability,
bifurcation, curving; ``commands`` the analysis commands of every model (``railwear wheelset|vehicle
stability|simulate|bifurcation|curving``)."""
