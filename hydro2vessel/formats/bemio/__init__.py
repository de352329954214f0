"""WEC-Sim BEMIO HDF5 files (writer and reader)."""
