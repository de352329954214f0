"""The nemoh format package."""
