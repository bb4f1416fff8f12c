"""The PyBullet kitchen: scene, robot, perception, demonstrations and faults.

Implements :class:`groundsym.world.World`.
"""
