"""The capytaine format package."""
