"""Applications: command-line interface, benchmarks, demo, scenarios and reports."""
