"""The Green's-function (kernel) solution (17)–(21), an independent check of the FV DAE:
the roots of (21) and the kernels (20) (:mod:`~shaftpad.kernel.kernels`), and the stepper
(:mod:`~shaftpad.kernel.stepper`). Shares nothing with :mod:`shaftpad.fv` but the model."""

from shaftpad.kernel.kernels import HeatKernel, characteristic_roots
from shaftpad.kernel.stepper import DEFAULT_MODES, DEFAULT_STEP, KernelStepper, integrate_kernel

__all__ = ["DEFAULT_MODES", "DEFAULT_STEP", "HeatKernel", "KernelStepper", "characteristic_roots",
           "integrate_kernel"]
