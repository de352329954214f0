"""OrcaFlex vessel-type text data (YAML)."""
