from tablegen.check.sections import *  # noqa: F401,F403
from tablegen.check.sections import __all__  # noqa: F401
