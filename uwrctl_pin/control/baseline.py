"""What both baselines of Sect. 4.3 share: one adaptive switching gain D_hat, no envelope."""

from __future__ import annotations

from typing import Any

from .base import Controller

__all__ = ["BaselineController"]


class BaselineController(Controller):
    """Base of ASMC (47)(48) and AFTSMC (49)(50).

    Their only internal state is the estimate D_hat of the bound of the uncertainties,
    adapted as ``dD/dt = gamma s^T sign(s) - gamma' D``. They do not use a(t): the
    envelope is only monitored (``diagnostics["margin"]``).
    """

    def _reset_states(self) -> None:
        self._params[self.PARAMS["estimate"]] = 0.0

    def _kernel_arguments(self) -> tuple:
        return (self._params, self._work)

    def _state_items(self) -> dict[str, Any]:
        return {"D_hat": float(self._params[self.PARAMS["estimate"]])}
