"""Movement primitives: ProMPs, hand primitives and the primitive library (numpy/scipy only)."""

from primitives.contextual import ContextualProMP
from primitives.continuity import StateDistribution
from primitives.errors import PrimitiveError
from primitives.library import PrimitiveLibrary
from primitives.primitive import Primitive, PrimitiveContext
from primitives.promp import ProMP
from primitives.segment import Segment

__all__ = [
    "ContextualProMP",
    "Primitive",
    "PrimitiveContext",
    "PrimitiveError",
    "PrimitiveLibrary",
    "ProMP",
    "Segment",
    "StateDistribution",
]
