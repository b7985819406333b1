"""The report for the design review: Table I, the figures and one HTML page."""
