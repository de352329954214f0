"""OpenFAST HydroDyn potential-flow input (WAMIT set + state-space .ss)."""
