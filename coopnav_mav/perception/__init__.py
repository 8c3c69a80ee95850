"""Perception: the high vehicle's camera makes the known map (docs/perception.md).

``settings`` (the ``[sensor]`` table) and ``report`` import nothing heavy; ``camera``,
``render``, ``classify``, ``fusion`` and ``mission`` load numpy and OpenCV, and are
imported only by a camera mission."""
