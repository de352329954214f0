"""The wamit format package."""
