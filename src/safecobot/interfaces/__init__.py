"""Robot backends and devices: the KUKA Sunrise Toolbox client and server, the SICK TiM, the IMU stream.

The ``Robot`` protocol they implement is :class:`safecobot.robots.Robot`.
"""
