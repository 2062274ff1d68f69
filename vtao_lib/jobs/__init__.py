"""The workflow's jobs as processes: what a finished job prints on the console (``console``)."""
