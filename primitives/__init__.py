"""Movement primitives: ProMPs, hand primitives and the primitive library (numpy/scipy only)."""

from primitives.continuity import StateDistribution
from primitives.errors import PrimitiveError
from primitives.library import Primitive, PrimitiveLibrary
from primitives.promp import ProMP
from primitives.segment import Segment

__all__ = [
    "Primitive",
    "PrimitiveError",
    "PrimitiveLibrary",
    "ProMP",
    "Segment",
    "StateDistribution",
]
