"""Moved to rrarm.model.spec_types (the control and sim layers define specs too); kept as an alias."""
from rrarm.model.spec_types import *  # noqa: F401,F403
from rrarm.model.spec_types import most_relevant, message, location, one_line  # noqa: F401
