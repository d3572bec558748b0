"""The Green's-function (kernel) solution (17)–(21), an independent check of the FV DAE."""

from shaftpad.kernel.stepper import (
    DEFAULT_MODES,
    DEFAULT_STEP,
    HeatKernel,
    characteristic_roots,
    simulate_kernel,
)

__all__ = ["DEFAULT_MODES", "DEFAULT_STEP", "HeatKernel", "characteristic_roots",
           "simulate_kernel"]
