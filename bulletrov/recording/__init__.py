"""Run outputs: timeseries.csv, summary.json, scenario.resolved.yaml, plots."""
