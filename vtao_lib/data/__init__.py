"""The VTAO dataset: synthetic human capture, the paper's processing, retargeting, HDF5 store."""
