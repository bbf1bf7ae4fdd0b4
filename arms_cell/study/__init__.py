"""Studies over many cells: a SPEC of factors, one cell per run on Ray, a table and a report."""
