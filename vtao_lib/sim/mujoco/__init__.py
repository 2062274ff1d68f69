"""The MuJoCo backend of the bottle-cap task: the same hands, bottles and measurements as PyBullet's."""
