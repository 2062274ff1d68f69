"""PyBullet scene, tactile readout, head camera, rewards, honesty checks and the gymnasium env."""
