"""The aqwa format package."""
