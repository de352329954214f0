"""MCSimPython (NTNU) vessel JSON files."""
