"""The README's examples and figures, checked against what the tool prints."""
