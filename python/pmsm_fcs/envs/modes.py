"""The spelling ``vectorization_mode="vector_entrypoint"`` that issue 22 writes, accepted by
``gymnasium.make_vec`` next to gymnasium's own ``"vector_entry_point"``.

gymnasium (1.0 to 1.x) turns the string into ``gymnasium.envs.registration.VectorizeMode``
and raises ``ValueError`` for a value it does not know. :func:`accept_entrypoint_alias`
gives that enum a ``_missing_`` hook (the standard ``enum`` mechanism for extra lookups)
that maps exactly one more string, ``"vector_entrypoint"``, to
``VectorizeMode.VECTOR_ENTRY_POINT`` and defers everything else to the hook it replaces,
so every other value, for every environment, behaves as before. Installing it twice is a
no-op.
"""

from __future__ import annotations

from typing import Any

#: The issue's spelling of gymnasium's ``"vector_entry_point"``.
ALIAS = "vector_entrypoint"
#: The attribute that marks the installed hook.
MARK = "_pmsm_fcs_entrypoint_alias"


def accept_entrypoint_alias() -> None:
    """Make ``VectorizeMode("vector_entrypoint")`` the ``VECTOR_ENTRY_POINT`` mode
    (idempotent: a hook already installed, by this or a reloaded copy of this module, is
    left as it is)."""
    from gymnasium.envs.registration import VectorizeMode

    installed = VectorizeMode.__dict__.get("_missing_")
    if getattr(getattr(installed, "__func__", None), MARK, False):
        return
    previous = VectorizeMode._missing_  # bound to the class; Enum's default returns None

    def _missing_(cls: Any, value: object) -> Any:
        if value == ALIAS:
            return cls.VECTOR_ENTRY_POINT
        return previous(value)

    setattr(_missing_, MARK, True)
    VectorizeMode._missing_ = classmethod(_missing_)  # type: ignore[method-assign,assignment]


__all__ = ["ALIAS", "accept_entrypoint_alias"]
