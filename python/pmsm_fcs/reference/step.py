"""What one decision of the reference controller fixes (kept apart from the controller, so
that the searches can name it without importing the controller)."""

from __future__ import annotations


class _Step:
    """Everything one decision fixes: the speed terms of eq. 4-5 at ``w_e``, the reference,
    and the input terms of each horizon step. Built by :meth:`Controller.decide` and handed
    down the search, never stored on the controller (which stays a pure function)."""

    __slots__ = ("b_d", "c_q", "f_q", "ref", "inputs")

    def __init__(self, b_d, c_q, f_q, ref, inputs) -> None:
        self.b_d, self.c_q, self.f_q, self.ref, self.inputs = b_d, c_q, f_q, ref, inputs
