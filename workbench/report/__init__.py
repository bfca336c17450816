"""Report layer: tables and figures computed from result CSVs; the only place matplotlib is used."""
