"""Robot assets: the Shadow Hand parameter table, its forward kinematics and URDF generation."""
