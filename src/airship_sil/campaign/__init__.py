"""Robustness campaigns: many in-process runs over axes of scenario fields, on Dask, into a
Parquet dataset and a report of where each controller holds."""
