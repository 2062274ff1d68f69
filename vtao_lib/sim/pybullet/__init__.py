"""The PyBullet backend of the bottle-cap task (the simulator the compendium was asked for)."""
