"""Deprecated module path: each name warns (DeprecationWarning).

The names are those of :mod:`vbi_env.envs.actuator_config`, where the code now is.
"""

import vbi_env.envs.actuator_config as _new
from vbi_env.errors import deprecated_aliases

__all__: list[str] = []
__getattr__ = deprecated_aliases(
    __name__, {n: (f"{_new.__name__}.{n}", getattr(_new, n)) for n in _new.__all__}
)
