"""Experiment sweeps: a YAML spec expands into runs (instance x agent count x solver x
seed x kind), each run is executed in its own forked process under a hard wall-clock and
memory limit, in parallel on a Dask cluster, and every finished run is appended to a
Parquet table that a rerun resumes from.

The data flow: `spec` (the YAML model, expansion into run descriptions) -> `runner`
(Dask, progress, resume) -> `isolate` (one run in a child process, limits) -> `kinds`
(what a run does, through the public API) -> `table` (one Parquet file per finished run)
-> `report` (plots and a Markdown table).

Importing this package imports neither Dask nor pyarrow; the modules that need them import
them when called.
"""
