"""The veres format package."""
