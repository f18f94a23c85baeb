"""Distributed runs: Dask simulation sets and remote components (Dask, file exchange)."""
