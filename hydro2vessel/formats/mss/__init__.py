"""The mss format package."""
