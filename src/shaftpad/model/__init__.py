"""The model layer: parameters, friction law, forcing, contact modes and the hybrid rules.

Nothing here knows a discretisation; :mod:`shaftpad.fv` and :mod:`shaftpad.kernel` build on it.
"""
