"""Movement primitives: ProMPs, hand primitives and the primitive library (numpy/scipy only)."""

from primitives.errors import PrimitiveError
from primitives.library import Primitive, PrimitiveLibrary, Segment
from primitives.promp import ProMP

__all__ = ["Primitive", "PrimitiveError", "PrimitiveLibrary", "ProMP", "Segment"]
