"""Studies: the sweep spec's schema and running sweeps (threads, processes, Dask)."""
