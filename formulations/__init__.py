"""Problem statements built from setnmpc objects: walls, distances, rewards, planning."""

from .geometry import HalfPlane as HalfPlane
from .geometry import Line as Line
from .geometry import Polygon as Polygon
from .geometry import Segment as Segment
from .geometry import Wall as Wall
from .geometry import Walls as Walls
